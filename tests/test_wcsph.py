"""WCSPH loops against brute force: the pairs (and density) the rate passes read."""

import numpy as np
import pytest

from molstress import config, kernels
from molstress.cases.initial import initial_state
from molstress.core.box import pad3
from molstress.schemes.wcsph import WCSPH, _loops
from molstress.simulation import _Lists


@pytest.mark.nojit
@pytest.mark.parametrize("smoothing", ["constant", "adaptive"])
def test_pairs_are_every_pair_inside_the_support_with_its_kernel_gradient(smoothing):
    """pair_kernels (each pair once, written to both rows) and pairs_density keep, per row,
    exactly the j != i with r < H_i (constant H) or r < max(H_i, H_j) (adaptive; symmetrised
    gradient), with dWr = (dW/dr)/r, out of candidate lists that reach beyond (a skin); the
    density is Σ_j m_j W(r_ij, H_i), self included."""
    cfg = config.load("taylor-green", ["lattice.spacing=0.1", "lattice.jitter=0.3",
                                       "lattice.seed=7", "output.progress=false"])
    x, _, m, H0, box = initial_state(cfg)
    n = len(m)
    rng = np.random.default_rng(1)
    H = np.full(n, H0) if smoothing == "constant" else H0 * rng.uniform(0.8, 1.2, n)
    m = m * rng.uniform(0.5, 1.5, n)
    scheme = WCSPH(cfg)
    lists = _Lists(0.3, box)
    x3 = pad3(x)
    nl, _ = lists.get(x3, float(H.max()))
    size = nl.indices.size
    rho, p = np.empty(n), np.empty(n)
    f, g = np.full(size, np.nan), np.full(size, np.nan)
    count, pair_j, pair_dWr = np.empty(n, np.int64), np.empty(size, np.int64), np.empty(size)
    _loops.pair_kernels(x3, H, smoothing == "adaptive", nl.offsets, nl.indices, lists.mirror(),
                        lists.lengths3, lists.periodic3, 2, scheme.sigma, scheme.table, f, g)
    _loops.pairs_density(m, H, nl.offsets, nl.indices, f, g, 2, scheme.sigma, scheme.table,
                         scheme.rho_ref, scheme.p_ref, scheme.c_s, rho, p, count, pair_j,
                         pair_dWr)
    kern = kernels.get(cfg.kernel.name)
    d = box.minimum_image(x[:, None, :] - x[None, :, :])
    r = np.sqrt(np.einsum("ijk,ijk->ij", d, d))
    Hi, Hj = H[:, None], H[None, :]
    np.testing.assert_allclose(rho, (m[None, :] * kern.w(r, Hi, 2)).sum(axis=1), rtol=1e-13)
    np.testing.assert_allclose(p, cfg.fluid.p_ref + cfg.fluid.c_s**2 * (rho - cfg.fluid.rho_ref),
                               rtol=1e-13)
    with np.errstate(divide="ignore", invalid="ignore"):
        if smoothing == "constant":
            inside = r < Hi
            g = kern.dwdr(r, Hi, 2) / r
        else:
            inside = (r < Hi) | (r < Hj)
            g = 0.5 * (kern.dwdr(r, Hi, 2) + kern.dwdr(r, Hj, 2)) / r
    np.fill_diagonal(inside, False)
    assert count.sum() == inside.sum() < size
    for i in range(n):
        row = slice(nl.offsets[i], nl.offsets[i] + count[i])
        js = pair_j[row]
        assert list(js) == sorted(np.flatnonzero(inside[i]))
        # (near the edge of a support W' -> 0 and the relative rounding grows)
        np.testing.assert_allclose(pair_dWr[row], g[i, js], rtol=1e-12,
                                   atol=1e-12 * np.abs(g[i, js]).max())


@pytest.mark.parametrize("n", [32, 64])
def test_edac_pressure_rate_is_compression_plus_diffusion(n):
    """EDAC's dp/dt = -ρ c_s² ∇·v + ν_e ∇²p on a lattice (uniform masses): for
    v = A sin(kx) e_x at uniform p, -ρ c_s² A k cos(kx); for p = p_ref + P sin(kx) at rest,
    -ν_e k² P sin(kx), ν_e = α c_s (H/2)/8; amplitudes fitted by least squares. Measured:
    the divergence is 1.7 % (32²) and 0.9 % (64²) low, going to the 0.7 % floor of the lattice
    sums at 128²; the Laplacian 2.8 % and 2.4 % low, most of it the 0.01 h² in r² + ε²."""
    cfg = config.load("taylor-green", [f"lattice.spacing={1.0 / n!r}",
                                       "scheme.transport_velocity=true",
                                       "scheme.pressure=edac", "output.progress=false"])
    x, _, _, H0, box = initial_state(cfg)
    f = cfg.fluid
    m = np.full(len(x), f.rho_ref / n**2)
    H = np.full(len(m), H0)
    k = 2 * np.pi
    scheme = WCSPH(cfg)

    def dpdt(v, p):
        rates = scheme.rates(pad3(x), pad3(v), np.zeros((len(m), 3)), m, H,
                             _Lists(cfg.scheme.skin, box), p_old=p, dt=1.0)
        return rates[1] - p, rates[0]

    A, P = 0.1, 0.2
    v = np.zeros_like(x)
    v[:, 0] = A * np.sin(k * x[:, 0])
    dp, rho = dpdt(v, np.full(len(m), f.p_ref))
    e = np.cos(k * x[:, 0])
    amp = (dp @ e) / (e @ e)
    assert amp == pytest.approx(-rho.mean() * f.c_s**2 * A * k, rel=0.02 if n == 32 else 0.01)
    e = np.sin(k * x[:, 0])
    dp, _ = dpdt(np.zeros_like(x), f.p_ref + P * e)
    nu_e = cfg.scheme.edac_alpha * f.c_s * H0 / 2 / 8
    assert (dp @ e) / (e @ e) == pytest.approx(-nu_e * k**2 * P, rel=0.03)
