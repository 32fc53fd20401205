"""What an installed molstress holds: a wheel (``pip install .``, not the editable install of
``make venv``) carries a package's non-Python files only where ``package-data`` names them."""

import tomllib

import pytest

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
