"""Exact symmetries of both schemes' rates on an irregular periodic set with a non-uniform flow:
Galilean invariance, mirror symmetry, the exchange of two axes and relabelling. Each holds to
round-off for the continuum equations and for a discretisation built from relative positions
and velocities; a term written in the lab frame, a limiter that prefers one side, an axis
treated unlike another or a list that depends on the particles' order would break one."""

import numpy as np
import pytest

from molstress import config
from molstress.cases.initial import initial_state

from .conftest import needs_jit, scheme_rates

VARIANTS = {
    "wcsph": [],
    "wcsph-mcg": ["scheme.viscosity=mcg"],
    "wcsph-tvf": ["scheme.transport_velocity=true"],
    "wcsph-edac": ["scheme.transport_velocity=true", "scheme.pressure=edac"],
    "wcsph-delta": ["scheme.density=continuity", "scheme.delta=0.1"],
    "wcsph-adaptive": ["kernel.smoothing=adaptive"],
    "mfm": ["scheme.name=mfm"],
    "mfm-adaptive": ["scheme.name=mfm", "kernel.smoothing=adaptive"],
    "mfm-conservative": ["scheme.name=mfm", "scheme.slope_limiter=conservative"],
    "mfm-low-mach": ["scheme.name=mfm", "scheme.low_mach=0.1"],
}


def rates(cfg, x, v, m):
    """(rho, p, a, ab, vsig) of a new scheme of ``cfg`` for particles at x with velocities v
    and masses m, each (N,) or (N, dim); ab (the transport velocity's background acceleration)
    and vsig are None where the scheme has none."""
    _, _, _, H, box = initial_state(cfg)
    dim = box.dim
    H = np.full(len(m), H, dtype=np.float64)        # the start of adaptive H, solved in place
    rho, p, a3, ab3, vsig = scheme_rates(cfg, x, v, m, H, box)
    return rho, p, a3[:, :dim], None if ab3 is None else ab3[:, :dim], vsig


def assert_close(got, want, what):
    for name, g, w in zip(("rho", "p", "a", "ab", "vsig"), got, want):
        if w is None:
            assert g is None, f"{what}: {name}"
            continue
        scale = np.abs(w).max()
        assert scale > 0, f"{what}: {name} is zero, so tests nothing"
        np.testing.assert_allclose(g, w, rtol=0, atol=1e-11 * scale, err_msg=f"{what}: {name}")


# without the JIT a 2D variant takes about 3 s, a 3D one about 25 s: 3D runs compiled only
@pytest.mark.parametrize("dim", [pytest.param(2, marks=pytest.mark.nojit),
                                 pytest.param(3, marks=needs_jit)])
@pytest.mark.parametrize("variant", VARIANTS)
def test_rates_are_galilean_invariant_mirror_symmetric_and_order_free(variant, dim):
    """On a lattice jittered by 0.3 Δl (the density varies by ±20 % over the set), with random
    velocities (0.3 m/s, c_s = 10 m/s):
    - a uniform velocity c added to the flow changes no density, pressure, acceleration or
      signal speed (beyond round-off);
    - the mirror x_1 -> L_1 - x_1, v_1 -> -v_1 gives the mirrored accelerations, and so does
      the exchange of the x_1 and x_2 axes;
    - the particles relabelled give the same rates, relabelled.
    The transport velocity's term ∇·(ρ v (ṽ - v)) (Adami et al. 2013) is in the lab frame and
    changes under a boost where ṽ ≠ v; it is zero here (ṽ = v), as at the start of a run."""
    sets = ["lattice.jitter=0.3", "fluid.nu=0.05", *VARIANTS[variant]]
    if dim == 3:
        sets += ["domain.dim=3", "domain.lengths=[1.0, 1.0, 0.8]", "kernel.n_ngb=64",
                 "lattice.spacing=0.1", "initial.velocity=rest"]
    else:
        sets += ["lattice.spacing=0.05"]
    cfg = config.load("taylor-green", [*sets, "output.progress=false"])
    x, _, m, _, box = initial_state(cfg)
    rng = np.random.default_rng(11)
    v = rng.normal(0.0, 0.3, x.shape)
    base = rates(cfg, x, v, m)
    assert np.ptp(base[0]) > 0.2 * base[0].mean()       # an irregular set

    c = np.array([0.8, -0.5, 0.3][:dim])
    assert_close(rates(cfg, x, v + c, m), base, "boost")

    R = np.ones(dim)
    R[0] = -1.0
    mirrored_x = box.wrap(np.where(R < 0, box.lengths - x, x))
    rho, p, a, ab, vsig = base
    assert_close(rates(cfg, mirrored_x, v * R, m), (rho, p, a * R, None if ab is None else ab * R,
                                                 vsig), "mirror")

    swap = [1, 0, 2][:dim]                                # x1 <-> x2: L1 = L2 here
    assert box.lengths[0] == box.lengths[1]
    assert_close(rates(cfg, x[:, swap], v[:, swap], m),
                 (rho, p, a[:, swap], None if ab is None else ab[:, swap], vsig), "axes swapped")

    order = rng.permutation(len(m))
    got = rates(cfg, x[order], v[order], m[order])
    assert_close(got, tuple(None if f is None else f[order] for f in base), "relabelling")
