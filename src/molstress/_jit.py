"""Where numba keeps its on-disk cache, and a check of the thread count it is given.

numba's ``cache=True`` keys a cached function on its own file only, so an edit to a function it
inlines from another file would be missed. We therefore point numba at a cache directory named
after a hash of all of molstress's compiled (``_``-prefixed) sources: any edit to any of them
selects a fresh directory. A user's own ``NUMBA_CACHE_DIR`` always wins.
"""

from __future__ import annotations

import hashlib
import os
import sys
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


def threads_problem(value: str | None) -> str | None:
    """What is wrong with NUMBA_NUM_THREADS = value (None: unset), or None when numba can use
    it: a whole number >= 1. numba's import raises a bare 'Number of threads specified must be
    > 0' for 0 or less, and ignores anything else that is not a number behind a screen of
    warning; an empty value is taken as unset (NUMBA_NUM_THREADS=$SLURM_CPUS_PER_TASK outside
    a job)."""
    if value is None or not value.strip():
        return None
    try:
        if int(value) >= 1:
            return None
    except ValueError:
        pass
    return (f"NUMBA_NUM_THREADS = {value!r} is not a number of threads (a whole number >= 1); "
            f"unset it to use every core")


def _cli_process() -> bool:
    """Whether this process is the molstress command (its script, or python -m molstress)."""
    argv = getattr(sys, "orig_argv", [])
    if "-m" in argv[:-1]:
        return argv[argv.index("-m") + 1] == "molstress"
    return len(argv) > 1 and Path(argv[1]).name == "molstress"


def configure() -> None:
    """Check NUMBA_NUM_THREADS and set numba's cache directory unless the user chose one;
    call before numba is imported. An unusable thread count is a ValueError that names it,
    or for the command line its one-line error (it comes before the CLI's own handling: the
    package imports numba)."""
    if "numba" not in sys.modules:
        value = os.environ.get("NUMBA_NUM_THREADS")
        if value is not None and not value.strip():
            del os.environ["NUMBA_NUM_THREADS"]     # numba would warn of it, then ignore it
        problem = threads_problem(value)
        if problem:
            if _cli_process():
                print(f"molstress: error: {problem}", file=sys.stderr)
                raise SystemExit(1)
            raise ValueError(problem)
    if os.environ.get("NUMBA_CACHE_DIR"):
        return
    import numba

    numba.config.CACHE_DIR = str(cache_dir())
