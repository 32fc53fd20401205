"""Where numba keeps its on-disk cache.

numba's ``cache=True`` keys a cached function on its own file only, so an edit to a function it
inlines from another file would be missed. We therefore point numba at a cache directory named
after a hash of all of molstress's compiled (``_``-prefixed) sources: any edit to any of them
selects a fresh directory. A user's own ``NUMBA_CACHE_DIR`` always wins.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

PACKAGE_ROOT = Path(__file__).resolve().parent


def numba_sources(root: Path = PACKAGE_ROOT) -> list[Path]:
    """The ``_``-prefixed leaf modules under ``root`` (the ones holding numba code), sorted."""
    return sorted(p for p in root.rglob("_*.py") if not p.name.startswith("__"))


def source_hash(root: Path = PACKAGE_ROOT) -> str:
    """SHA-256 (first 16 hex digits) over the relative paths and bytes of the numba sources."""
    digest = hashlib.sha256()
    for path in numba_sources(root):
        digest.update(str(path.relative_to(root)).encode())
        digest.update(b"\0")
        digest.update(path.read_bytes())
        digest.update(b"\0")
    return digest.hexdigest()[:16]


def cache_dir(root: Path = PACKAGE_ROOT) -> Path:
    """``$XDG_CACHE_HOME/molstress/numba-<source hash>`` (``~/.cache`` by default)."""
    base = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
    return base / "molstress" / f"numba-{source_hash(root)}"


def configure() -> None:
    """Set numba's cache directory unless the user chose one; call before any ``@njit`` runs."""
    if os.environ.get("NUMBA_CACHE_DIR"):
        return
    import numba

    numba.config.CACHE_DIR = str(cache_dir())
