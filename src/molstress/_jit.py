"""Where numba keeps its on-disk cache, a check of the thread count it is given, and how long
it has compiled in this process (``compiling``), which a run's wall-time estimate leaves out and
``compile_notice`` tells a person of.

numba's ``cache=True`` keys a cached function on its own file only, so an edit to a function it
inlines from another file would be missed. We therefore point numba at a cache directory named
after a hash of all of molstress's compiled (``_``-prefixed) sources: any edit to any of them
selects a fresh directory. A user's own ``NUMBA_CACHE_DIR`` always wins.
"""

from __future__ import annotations

import contextlib
import hashlib
import os
import sys
import threading
import time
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


#: seconds of compiling in one process after which ``compile_notice`` speaks: more than a run
#: with a warm cache spends (a WCSPH run compiles its uncached rate pass, ~2 s; see
#: schemes._support.RATE_MATH), far less than a cold one (one to two and a half minutes on 2
#: cores)
NOTICE_AFTER_S = 8.0


class _Compiling:
    """The seconds numba has spent compiling in this process, summed over its top-level
    compilations (a compilation compiles what it calls, nested; a cache hit is none)."""

    def __init__(self):
        self.lock = threading.Lock()
        self.depth = 0
        self.spent = 0.0                # finished top-level compilations
        self.since = 0.0                # start of the one under way (depth > 0)

    def seconds(self) -> float:
        with self.lock:
            return self.spent + (time.perf_counter() - self.since if self.depth else 0.0)

    def on_start(self) -> None:
        with self.lock:
            self.depth += 1
            if self.depth == 1:
                self.since = time.perf_counter()

    def on_end(self) -> None:
        with self.lock:
            self.depth -= 1
            if self.depth == 0:
                self.spent += time.perf_counter() - self.since


_compiling: _Compiling | None = None


def compiling() -> _Compiling:
    """The process's compile clock (``_Compiling``), started on first call: numba's
    compilations before it are not counted."""
    global _compiling
    if _compiling is None:
        from numba.core import event

        clock = _Compiling()

        class Listener(event.Listener):
            def on_start(self, ev):
                clock.on_start()

            def on_end(self, ev):
                clock.on_end()

        event.register("numba:compile", Listener())
        _compiling = clock
    return _compiling


@contextlib.contextmanager
def compile_notice(stream, after_s: float | None = None):
    """Within it, one line on ``stream`` once numba has spent ``after_s`` (default
    ``NOTICE_AFTER_S``) more seconds compiling (cache misses only): that it compiles for this
    machine, once, into ``numba.config.CACHE_DIR``. Without it a command's first run after an
    install or an edit of a compiled module said nothing for minutes. A stream that can no
    longer be written is left alone."""
    import numba
    from tqdm import tqdm

    after_s = NOTICE_AFTER_S if after_s is None else after_s
    clock = compiling()
    start = clock.seconds()
    done = threading.Event()

    def watch():
        while not done.wait(0.25):
            if clock.seconds() - start >= after_s:
                try:        # through tqdm, which clears a progress bar and draws it again
                    tqdm.write(f"molstress: compiling numba loops for this machine, once (a few "
                               f"minutes; later runs load them from {numba.config.CACHE_DIR})",
                               file=stream)
                    stream.flush()
                except (OSError, ValueError):       # the terminal is gone, or closed
                    pass
                return

    threading.Thread(target=watch, daemon=True).start()
    try:
        yield
    finally:
        done.set()
