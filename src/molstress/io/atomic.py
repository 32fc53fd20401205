"""Atomic file writes: write a temporary file beside the target, then rename it into place."""

from __future__ import annotations

import contextlib
import errno
import os
import secrets
from collections.abc import Iterator
from pathlib import Path
from typing import NoReturn


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike) -> Iterator[Path]:
    """Yield a temporary path in the target's directory; on success rename it to ``path``.

    On any exception the temporary file is removed and an existing ``path`` is left untouched;
    an OSError names ``path``, not the temporary file. The file gets the permissions of any
    file the process creates (0666 less the umask, 0644 usually), as GIZMO's outputs do:
    ``tempfile.mkstemp`` would make every snapshot readable by its owner alone (0600), which
    hides a run from the group that shares its directory.
    """
    path = Path(path)
    make_dir(path.parent)
    tmp = None
    try:
        while True:
            tmp = path.parent / f".{path.name}.{secrets.token_hex(4)}.tmp"
            try:
                os.close(os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666))
                break
            except FileExistsError:  # pragma: no cover - 32 random bits taken already
                continue
        yield tmp
        os.replace(tmp, path)
    except OSError as exc:
        raise_naming(exc, path, tmp)
    finally:
        if tmp is not None and tmp.exists():
            tmp.unlink()


def write_text(path: str | os.PathLike, text: str) -> None:
    """Write ``text`` to ``path`` atomically (``atomic_path``), as UTF-8 whatever the locale
    (under an ASCII one, Path.write_text's default fails on a Δ or a χ)."""
    with atomic_path(path) as tmp:
        tmp.write_text(text, encoding="utf-8")


def make_dir(path: str | os.PathLike) -> Path:
    """Make the directory ``path`` and its parents where missing; where a file stands in the
    way, the error is ``check_dir``'s."""
    path = Path(path)
    try:
        path.mkdir(parents=True, exist_ok=True)
    except (FileExistsError, NotADirectoryError):
        check_dir(path)
        raise
    return path


def check_dir(path: str | os.PathLike) -> None:
    """Raise NotADirectoryError naming the file that stands where the directory ``path`` or
    one of its parents would be (``--out`` names a file, or a directory inside one): mkdir's
    own error names the directory it was making and, for ``path`` itself, says "File
    exists"."""
    path = Path(path)
    file = next((p for p in reversed((path, *path.parents)) if p.exists() and not p.is_dir()),
                None)
    if file is not None:
        raise NotADirectoryError(errno.ENOTDIR, "a file, not a directory", str(file))


def raise_naming(exc: OSError, path: str | os.PathLike, tmp: Path | None = None) -> NoReturn:
    """Raise ``exc`` as an OSError that names ``path`` where it names no file (a failed
    write's error: a full disk, a quota) or the temporary file ``tmp``, which is gone by then;
    else ``exc`` as it is."""
    if exc.errno is not None and exc.filename in (None, None if tmp is None else str(tmp)):
        raise OSError(exc.errno, os.strerror(exc.errno), str(path)) from exc
    raise exc
