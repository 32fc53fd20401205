"""GIZMO-style support radius from N_NGB (density.c): N_eff = C_d H^d Σ W = N_NGB per point."""

import numpy as np
import pytest

from molstress import Box, kernels
from molstress.analysis import adaptive_H, kernel_fields
from molstress.cases import lattice
from molstress.io import read_snapshot

from ..conftest import gizmo_snapshot


@pytest.mark.parametrize("dim", [1, 2, 3])
@pytest.mark.parametrize("kernel", ["wendland_c4", "cubic_spline"])
def test_effective_neighbour_number_is_met(dim, kernel):
    box = Box([1.0] * dim)
    n = {1: 200, 2: 40, 3: 14}[dim]
    x = lattice(n, box, jitter=0.4, seed=5)
    n_ngb = {1: 6, 2: 32, 3: 64}[dim]
    H = adaptive_H(x, box, n_ngb, kernel=kernel)
    f = kernel_fields(x, np.zeros_like(x), 1.0, H, box, kernel=kernel)
    np.testing.assert_allclose(f.n_eff, n_ngb, rtol=1e-9)
    # a uniform lattice: close to the N_NGB = C_d H^d n estimate
    H0 = adaptive_H(lattice(n, box), box, n_ngb, kernel=kernel)
    np.testing.assert_allclose(H0, kernels.support_radius(n_ngb, 1 / n, dim), rtol=0.02)


def test_reproduces_gizmos_smoothing_length():
    """GIZMO stops within its DesNumNgb tolerance (here |N_eff - 32| < 0.01); our converged H
    agrees with its SmoothingLength to ΔN/(d N) ≈ 1.3e-4."""
    s = read_snapshot(gizmo_snapshot("snapshot_002.hdf5"))
    H = adaptive_H(s.x, s.box, 32.0)
    giz = kernel_fields(s.x, s.v, s.m, s.H, s.box).n_eff
    bound = np.abs(giz - 32).max() / (2 * 32) * 1.5
    assert np.abs(H / s.H - 1).max() < bound
    assert bound < 3e-4


@pytest.mark.nojit
def test_bad_input():
    box = Box([1.0, 1.0])
    x = lattice(10, box)
    with pytest.raises(ValueError, match="fewer than N_NGB"):
        adaptive_H(x, box, 32, H_max=0.05)
    with pytest.raises(ValueError, match="n_ngb"):
        adaptive_H(x, box, -3)
    with pytest.raises(ValueError, match="larger than half"):
        adaptive_H(x, box, 32, H_max=0.9)
