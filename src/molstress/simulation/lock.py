"""One process at a time writes a run directory: an advisory lock held while a run runs there.

Two processes on one run (``run --resume`` of a run still going in another terminal or batch
job, ``--overwrite`` of it) would interleave its time series, checkpoints and snapshots, and
the overwrite would delete the files of the live run. The lock is ``flock`` on ``LOCK`` in the
directory: the kernel drops it when its process ends, however it ends (a crash or ``kill -9``
leaves no stale lock), and two open files conflict within one process too. The file holds the
holder's pid, for the messages. Where ``fcntl`` is missing (Windows), or the file system has
no locks, nothing is locked.
"""

from __future__ import annotations

import os
import time
from pathlib import Path

try:
    import fcntl
except ImportError:  # pragma: no cover - not POSIX
    fcntl = None

LOCK = ".lock"
#: Tries of a taken lock before it counts as held, RETRY_S [s] apart.
RETRIES, RETRY_S = 5, 0.02


class RunLock:
    """The lock of the run directory ``out`` while a run writes there (``with RunLock(out):``);
    entering raises ValueError, naming the holder's pid, when another run holds it."""

    def __init__(self, out: str | Path):
        self.out = Path(out)
        self._fd = None

    def __enter__(self) -> RunLock:
        if fcntl is None:  # pragma: no cover - not POSIX
            return self
        fd = os.open(self.out / LOCK, os.O_RDWR | os.O_CREAT, 0o644)
        for _ in range(RETRIES):
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
                break
            except BlockingIOError:
                # ``holder`` (molstress info) holds the lock shared for a moment
                time.sleep(RETRY_S)
            except OSError:
                # a file system that has no locks (ENOLCK on some network mounts): the run
                # goes on unguarded rather than not at all
                os.close(fd)
                return self
        else:
            from . import STOP_FILE

            pid = _pid(fd)
            os.close(fd)
            raise ValueError(
                f"{self.out}: another process{f' (pid {pid})' if pid else ''} is running this "
                f"run; let it finish, or stop it (touch {self.out / STOP_FILE})") from None
        os.ftruncate(fd, 0)
        os.write(fd, f"{os.getpid()}\n".encode())
        self._fd = fd
        return self

    def __exit__(self, *exc) -> None:
        if self._fd is not None:
            os.close(self._fd)       # closing the file releases the lock
            self._fd = None


def holder(out: str | Path) -> int | None:
    """The pid of the process running the run in ``out`` now, or None when none holds its
    lock (pid 0 when the holder's pid could not be read)."""
    path = Path(out) / LOCK
    if fcntl is None or not path.is_file():
        return None
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:          # another user's run whose lock we may not read: we cannot tell
        return None
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)
        except BlockingIOError:
            return _pid(fd) or 0
        except OSError:      # no locks on this file system (see RunLock)
            return None
        return None          # our shared lock goes with the file, closed below
    finally:
        os.close(fd)


def _pid(fd: int) -> int | None:
    """The pid written in the lock file open as fd, or None."""
    text = os.pread(fd, 32, 0).decode(errors="replace").strip()
    return int(text) if text.isdigit() else None
