"""What an installed molstress holds: a wheel (``pip install .``, not the editable install of
``make venv``) carries a package's non-Python files only where ``package-data`` names them."""

import os
import shutil
import subprocess
import sys
import tomllib
import zipfile
from pathlib import Path

import pytest

from molstress import __version__ as molstress_version
from molstress.config import BUILTIN

from .conftest import REPO

PACKAGE = REPO / "src" / "molstress"
#: written beside the sources by Python and numba, never shipped
BUILT = {".py", ".pyc", ".nbi", ".nbc"}


@pytest.mark.nojit
def test_package_data_names_every_data_file_of_the_package():
    """The built-in cases (TOML) and py.typed are data: a wheel without them could run no
    built-in case (``molstress run kolmogorov``), as one built before this test could not."""
    globs = tomllib.loads((REPO / "pyproject.toml").read_text())["tool"]["setuptools"][
        "package-data"]["molstress"]
    shipped = {p for g in globs for p in PACKAGE.glob(g)}
    data = {p for p in PACKAGE.rglob("*") if p.is_file() and p.suffix not in BUILT
            and "__pycache__" not in p.parts}
    assert {p.name for p in data} >= {"kolmogorov.toml", "taylor-green.toml", "py.typed"}
    assert sorted(str(p.relative_to(PACKAGE)) for p in data - shipped) == []


@pytest.mark.slow
def test_a_built_wheel_holds_the_package_and_runs_its_cases(tmp_path):
    """The wheel that ``pip install .`` builds (with build isolation, so setuptools >= 77 comes
    from the index) holds every file of the package, Python and data, and nothing else; run
    from it alone, molstress gives its version, resolves every built-in case and runs one."""
    src = tmp_path / "src"          # a copy: building in the tree would leave build/ there
    shutil.copytree(PACKAGE, src / "src" / "molstress",
                    ignore=shutil.ignore_patterns("__pycache__", "*.nbi", "*.nbc", "*.pyc"))
    for name in ("pyproject.toml", "README.md", "LICENSE"):
        shutil.copy(REPO / name, src / name)
    built = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w",
                            str(tmp_path / "dist"), str(src)], capture_output=True, text=True,
                           timeout=600)
    assert built.returncode == 0, built.stderr
    (wheel,) = (tmp_path / "dist").glob("molstress-*.whl")
    with zipfile.ZipFile(wheel) as z:
        names = z.namelist()
        z.extractall(tmp_path / "site")
        entry = next(z.read(n).decode() for n in names if n.endswith("entry_points.txt"))
    sources = {str(p.relative_to(PACKAGE.parent)) for p in PACKAGE.rglob("*")
               if p.is_file() and p.suffix not in BUILT - {".py"} and "__pycache__" not in p.parts}
    assert sorted(n for n in names if ".dist-info/" not in n) == sorted(sources)
    assert "molstress = molstress.cli:main" in entry

    env = {**os.environ, "PYTHONPATH": str(tmp_path / "site")}

    def molstress(*args):
        return subprocess.run([sys.executable, "-m", "molstress", *args], cwd=tmp_path,
                              env=env, capture_output=True, text=True, timeout=600)

    where = subprocess.run([sys.executable, "-c", "import molstress; print(molstress.__file__)"],
                           cwd=tmp_path, env=env, capture_output=True, text=True)
    assert Path(where.stdout.strip()).is_relative_to(tmp_path / "site"), where
    version = molstress("--version")
    assert version.stdout.split() == ["molstress", molstress_version], version
    for case in BUILTIN:
        checked = molstress("check", case)
        assert checked.returncode == 0 and f'case = "{case}"' in checked.stdout, checked.stderr
    ran = molstress("run", "taylor-green", "--set", "lattice.spacing=0.1", "--set",
                    "time.t_end=0.01", "--quiet")
    assert ran.returncode == 0, ran.stderr
    assert (tmp_path / "runs" / "taylor-green" / "snapshot_001.hdf5").is_file()
