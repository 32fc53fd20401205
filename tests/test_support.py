"""Kernel number densities shared by the schemes, against brute force."""

import numpy as np
import pytest

from molstress import kernels
from molstress.cases.synthetic import lattice
from molstress.core.box import Box, pad3
from molstress.schemes import _support
from molstress.simulation import _Lists


@pytest.mark.nojit
@pytest.mark.parametrize("kernel, dim", [("wendland_c4", 2), ("wendland_c2", 3),
                                         ("wendland_c6", 2)])
def test_one_piece_number_density_is_the_sum_over_the_support(kernel, dim):
    """The vectorised number density of the Wendland kernels at common H is Σ_j W(r_ij, H)
    (self included) over lists with a skin, across a periodic and a closed axis, and equals
    the general pass bit for bit; n_eff = C_d H^d Σ_j W."""
    box = Box([1.0, 0.9, 0.8][:dim], periodic=[True, True, False][:dim])
    x = lattice([7, 6, 6][:dim] if dim == 3 else [12, 11], box, jitter=0.3, seed=5)
    n = len(x)
    H = np.full(n, kernels.support_radius(32, 0.14 if dim == 3 else 0.085, dim))
    sigma, table = kernels.get(kernel).tables(dim)
    Cd_sigma = kernels.NGB_FACTOR[dim] * sigma
    lists = _Lists(0.3, box)
    x3 = pad3(x)
    nl, _ = lists.get(x3, float(H[0]))
    nd, n_eff = np.empty(n), np.empty(n)
    _support.number_density_one_piece(x3, H, nl.offsets, nl.indices, lists.lengths3,
                                      lists.periodic3, dim, sigma, Cd_sigma, table, nd, n_eff)
    d = box.minimum_image(x[:, None, :] - x[None, :, :])
    r = np.sqrt(np.einsum("ijk,ijk->ij", d, d))
    np.testing.assert_allclose(nd, kernels.get(kernel).w(r, H[0], dim).sum(axis=1), rtol=1e-13)
    np.testing.assert_allclose(n_eff, kernels.NGB_FACTOR[dim] * H[0] ** dim * nd, rtol=1e-13)
    nd2, n_eff2 = np.empty(n), np.empty(n)
    max_row = int(np.max(np.diff(nl.offsets)))
    _support.number_density(x3, H.copy(), 1.0, False, nl.offsets, nl.indices, lists.lengths3,
                            lists.periodic3, dim, sigma, Cd_sigma, table, 32.0, 1e-9, max_row,
                            nd2, n_eff2)
    assert np.array_equal(nd, nd2) and np.array_equal(n_eff, n_eff2)
