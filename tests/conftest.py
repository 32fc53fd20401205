import os
import shutil
from pathlib import Path

import h5py
import numpy as np
import pytest

import molstress
from molstress import Box

REPO = Path(__file__).resolve().parents[1]
GIZMO_DATA = REPO.parent / "shared" / "data" / "gizmo-kolmogorov-mode-100"
#: real PySPH output, made as its README says
PYSPH_DATA = Path(__file__).resolve().parent / "data" / "pysph"
JIT_DISABLED = os.environ.get("NUMBA_DISABLE_JIT", "0") not in ("", "0")
#: for a test that runs compiled loops or counts what numba compiles: with NUMBA_DISABLE_JIT
#: there are none
needs_jit = pytest.mark.skipif(JIT_DISABLED, reason="needs numba's JIT (NUMBA_DISABLE_JIT=1)")


@pytest.fixture
def rng():
    return np.random.default_rng(12345)


def random_set(rng, n, dim, L=1.0, periodic=True):
    """Random particles with unequal masses and random velocities in a box of side L."""
    box = Box([L * (1 + 0.1 * a) for a in range(dim)], periodic=periodic)
    x = rng.uniform(0, 1, (n, dim)) * box.lengths
    v = rng.normal(size=(n, dim))
    m = rng.uniform(0.5, 2.0, n)
    return x, v, m, box


def compile_fresh(seconds):
    """Compile new functions (each a fresh dispatcher, so never from numba's cache) until
    molstress's compile clock (``_jit.compiling``) has run ``seconds``; returns how long it
    ran. Needs the JIT."""
    import numba as nb

    from molstress import _jit

    clock = _jit.compiling()
    start = clock.seconds()
    while clock.seconds() - start < seconds:
        inner = nb.njit(lambda a: np.sqrt(a * a + 1.0))
        nb.njit(lambda a: inner(a).sum())(np.ones(3))
    return clock.seconds() - start


def scheme_rates(cfg, x, v, m, H, box):
    """What a new scheme of ``cfg`` gives (its own tuple: rho, p, a3, ab3, vsig) for particles
    at x with velocities v, each (N, dim), masses m and smoothing lengths H, each (N,), with
    no prior acceleration and fresh neighbour lists."""
    from molstress import schemes
    from molstress.core.box import pad3
    from molstress.simulation import _Lists

    return schemes.make(cfg).rates(pad3(x), pad3(v), np.zeros((len(m), 3)), m, H,
                                   _Lists(cfg.scheme.skin, box))


def changed_copy(source, path, change):
    """A writable copy at ``path`` of the HDF5 file ``source`` (the shared data are read-only)
    with ``change(f)`` made to it, open as f: a damaged or edited file, for readers' tests."""
    shutil.copy(source, path)
    Path(path).chmod(0o644)
    with h5py.File(path, "r+") as f:
        change(f)
    return Path(path)


def relink(name, data):
    """A change (``changed_copy``) that puts ``data`` (an array, a link, a dtype) where the
    object ``name`` is, or adds it (a checkpoint's vsig); removes it where data is None."""
    def change(f):
        if name in f:
            del f[name]
        if data is not None:
            f[name] = data
    return change


def unsealed(change, holder="/"):
    """``change`` as an older version's file would hold it: without the checksum of
    ``holder``'s attributes (``io.hdf5.seal``), which refuses any change to them."""
    def changed(f):
        change(f)
        del f[holder].attrs["checksum"]
    return changed


def attr(key, value):
    """A change of the file's attribute ``key`` to ``value`` (None: removed), unsealed."""
    def change(f):
        if value is None:
            del f.attrs[key]
        else:
            f.attrs[key] = value
    return unsealed(change)


def gizmo_snapshot(name):
    path = GIZMO_DATA / name
    if not path.exists():
        pytest.fail(f"the shared GIZMO data is missing: {path}")
    return path


__all__ = ["molstress", "random_set", "compile_fresh", "scheme_rates", "changed_copy", "relink",
           "unsealed", "attr", "gizmo_snapshot",
           "JIT_DISABLED", "needs_jit", "GIZMO_DATA", "PYSPH_DATA"]
