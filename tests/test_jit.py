"""numba's cache directory follows the compiled sources (STYLE habit 2); the thread count it
is given; the time it spends compiling, and the line that tells of it."""

import io
import os
import shutil
import subprocess
import sys
import time

import numba as nb
import pytest

from molstress import _jit

from .conftest import compile_fresh, needs_jit


@pytest.mark.nojit
def test_cache_key_changes_when_any_compiled_source_changes(tmp_path):
    root = tmp_path / "molstress"
    shutil.copytree(_jit.PACKAGE_ROOT, root, ignore=shutil.ignore_patterns("__pycache__"))
    sources = _jit.numba_sources(root)
    assert {p.name for p in sources} >= {"_eval.py", "_cells.py", "_fields.py"}
    key = _jit.source_hash(root)
    assert key == _jit.source_hash(_jit.PACKAGE_ROOT)
    # an edit to a leaf that other files inline (the kernel evaluator) selects a new cache
    ev = root / "kernels" / "_eval.py"
    ev.write_text(ev.read_text() + "\n# edited\n")
    assert _jit.source_hash(root) != key
    # pure-Python modules do not affect the compiled code's cache
    ev.write_text(ev.read_text().replace("\n# edited\n", ""))
    (root / "cli.py").write_text((root / "cli.py").read_text() + "\n# edited\n")
    assert _jit.source_hash(root) == key
    assert _jit.cache_dir(root).name == f"numba-{key}"


@pytest.mark.nojit
@pytest.mark.parametrize("value, ok", [(None, True), ("", True), (" ", True), ("1", True),
                                       (" 2 ", True), ("0", False), ("-2", False),
                                       ("abc", False), ("2.5", False)])
def test_the_thread_count_must_be_a_whole_number_of_threads(value, ok):
    problem = _jit.threads_problem(value)
    assert (problem is None) == ok
    if not ok:
        assert problem.startswith(f"NUMBA_NUM_THREADS = {value!r} is not a number of threads")


@pytest.mark.nojit
def test_a_bad_thread_count_is_one_line_from_the_command_and_an_error_from_the_import():
    """numba's import raised a traceback for NUMBA_NUM_THREADS = 0 (from any command: the
    package imports numba before the CLI runs) and ignored 'abc' behind a screen of warning.
    Now the command says it in one line, the import raises a ValueError that names it, and
    an empty value, as $SLURM_CPUS_PER_TASK outside a job gives, is no value."""
    def with_threads(value, *args):
        return subprocess.run([sys.executable, *args], capture_output=True, text=True,
                              timeout=120, env={**os.environ, "NUMBA_NUM_THREADS": value})

    for value in ("0", "abc"):
        r = with_threads(value, "-m", "molstress", "kernels")
        assert (r.returncode, r.stdout) == (1, "")
        assert r.stderr == f"molstress: error: {_jit.threads_problem(value)}\n"
    r = with_threads("0", "-c", "import molstress")
    assert r.returncode == 1
    assert r.stderr.strip().splitlines()[-1] == f"ValueError: {_jit.threads_problem('0')}"
    r = with_threads("", "-m", "molstress", "kernels")
    assert r.returncode == 0 and r.stderr == "" and "wendland_c4" in r.stdout


@needs_jit
def test_the_compile_clock_counts_a_compilation_once_and_a_compiled_call_not_at_all():
    """A function and the one it calls compile nested: their time is counted once, so it
    stays within the wall time they took; calling them again compiles nothing."""
    clock = _jit.compiling()
    inner = nb.njit(lambda a: a * 3.0)
    outer = nb.njit(lambda a: inner(a) + 1.0)
    before, wall = clock.seconds(), time.perf_counter()
    assert outer(1.0) == 4.0
    spent, wall = clock.seconds() - before, time.perf_counter() - wall
    assert 0.0 < spent <= wall
    before = clock.seconds()
    assert outer(2.0) == 7.0
    assert clock.seconds() == before


@needs_jit
def test_a_long_compilation_is_told_once_and_a_short_one_or_none_not_at_all():
    """A first run after an install compiled for minutes without a word. The notice comes
    once numba has compiled for after_s seconds within it, once; time spent otherwise, or
    compiling less, says nothing."""
    told = io.StringIO()
    with _jit.compile_notice(told, after_s=0.05):
        compile_fresh(0.2)
        time.sleep(0.6)                 # the watcher looks four times a second
        compile_fresh(0.2)
        time.sleep(0.6)
    assert told.getvalue() == (f"molstress: compiling numba loops for this machine, once (a "
                               f"few minutes; later runs load them from "
                               f"{nb.config.CACHE_DIR})\n")
    quiet = io.StringIO()
    with _jit.compile_notice(quiet, after_s=30.0):
        compile_fresh(0.2)
        time.sleep(0.6)
    with _jit.compile_notice(quiet, after_s=0.05):
        time.sleep(0.6)
    assert quiet.getvalue() == ""
