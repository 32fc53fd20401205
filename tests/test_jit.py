"""numba's cache directory follows the compiled sources (STYLE habit 2)."""

import shutil

import pytest

from molstress import _jit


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
