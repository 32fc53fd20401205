"""WCSPH loops against brute force: the pairs (and density) the rate passes read."""

import numpy as np
import pytest

from molstress import config, kernels
from molstress.cases.initial import initial_state
from molstress.cases.synthetic import lattice
from molstress.core.box import Box, pad3, padded_box
from molstress.schemes.wcsph import WCSPH, _loops
from molstress.simulation import _Lists


#: (kernel, smoothing, dim): the one-pass density of the Wendland kernels at common H (in the
#: plane, and in space with one closed axis), and the two-pass one of every other case
PAIR_CASES = [("wendland_c4", "constant", 2), ("wendland_c2", "constant", 2),
              ("wendland_c6", "constant", 2), ("wendland_c4", "constant", 3),
              ("wendland_c2", "constant", 3), ("wendland_c6", "constant", 3),
              ("wendland_c4", "adaptive", 2), ("cubic_spline", "constant", 2),
              ("quintic_spline", "adaptive", 3)]


def _pairs(kernel, smoothing, dim, one_pass):
    """(x, m, H, box, nl, rho, p, count, pair_j, pair_dWr) of a jittered lattice with unequal
    masses (and H in adaptive), from ``density_pairs_one_piece`` or from ``pair_kernels`` and
    ``pairs_density``."""
    box = Box([1.0, 0.9, 0.8][:dim], periodic=[True, True, False][:dim])
    x = lattice([7, 6, 6][:dim] if dim == 3 else [12, 11], box, jitter=0.3, seed=7)
    n = len(x)
    rng = np.random.default_rng(1)
    H0 = kernels.support_radius(32, 0.14 if dim == 3 else 0.085, dim)
    H = np.full(n, H0) if smoothing == "constant" else H0 * rng.uniform(0.8, 1.2, n)
    m = rng.uniform(0.5, 1.5, n)
    sigma, table = kernels.get(kernel).tables(dim)
    lists = _Lists(0.3, box)
    x3 = pad3(x)
    nl, _ = lists.get(x3, float(H.max()))
    size = nl.indices.size
    rho, p = np.empty(n), np.empty(n)
    count, pair_j, pair_dWr = np.empty(n, np.int64), np.empty(size, np.int64), np.empty(size)
    fluid = (1.0, 1.0, 10.0)                                # rho_ref, p_ref, c_s
    if one_pass:
        _loops.density_pairs_one_piece(x3, m, H, nl.offsets, nl.indices, lists.lengths3,
                                       lists.periodic3, dim, sigma, table, *fluid, rho, p,
                                       count, pair_j, pair_dWr)
    else:
        f, g = np.full(size, np.nan), np.full(size, np.nan)
        _loops.pair_kernels(x3, H, smoothing == "adaptive", nl.offsets, nl.indices,
                            lists.mirror(), lists.lengths3, lists.periodic3, dim, sigma, table,
                            f, g)
        _loops.pairs_density(m, H, nl.offsets, nl.indices, f, g, dim, sigma, table, *fluid,
                             rho, p, count, pair_j, pair_dWr)
    return x, m, H, box, nl, rho, p, count, pair_j, pair_dWr


@pytest.mark.nojit
@pytest.mark.parametrize("kernel, smoothing, dim", PAIR_CASES)
def test_pairs_are_every_pair_inside_the_support_with_its_kernel_gradient(kernel, smoothing,
                                                                           dim):
    """The density passes keep, per row, exactly the j != i with r < H_i (constant H) or
    r < max(H_i, H_j) (adaptive; symmetrised gradient), with dWr = (dW/dr)/r, out of candidate
    lists that reach beyond (a skin), across a periodic and a closed axis; the density is
    Σ_j m_j W(r_ij, H_i), self included. The Wendland kernels at common H take the one-pass
    density, the rest the pair pass with mirror slots."""
    one_pass = smoothing == "constant" and kernel.startswith("wendland")
    x, m, H, box, nl, rho, p, count, pair_j, pair_dWr = _pairs(kernel, smoothing, dim,
                                                               one_pass)
    kern = kernels.get(kernel)
    d = box.minimum_image(x[:, None, :] - x[None, :, :])
    r = np.sqrt(np.einsum("ijk,ijk->ij", d, d))
    Hi, Hj = H[:, None], H[None, :]
    np.testing.assert_allclose(rho, (m[None, :] * kern.w(r, Hi, dim)).sum(axis=1), rtol=1e-13)
    np.testing.assert_allclose(p, 1.0 + 10.0**2 * (rho - 1.0), rtol=1e-13)
    with np.errstate(divide="ignore", invalid="ignore"):
        if smoothing == "constant":
            inside = r < Hi
            g = kern.dwdr(r, Hi, dim) / r
        else:
            inside = (r < Hi) | (r < Hj)
            g = 0.5 * (kern.dwdr(r, Hi, dim) + kern.dwdr(r, Hj, dim)) / r
    np.fill_diagonal(inside, False)
    assert count.sum() == inside.sum() < nl.indices.size
    for i in range(len(x)):
        row = slice(nl.offsets[i], nl.offsets[i] + count[i])
        js = pair_j[row]
        assert list(js) == sorted(np.flatnonzero(inside[i]))
        # (near the edge of a support W' -> 0 and the relative rounding grows)
        np.testing.assert_allclose(pair_dWr[row], g[i, js], rtol=1e-12,
                                   atol=1e-12 * np.abs(g[i, js]).max())


@pytest.mark.parametrize("kernel, dim", [("wendland_c4", 2), ("wendland_c6", 3)])
def test_one_pass_density_is_the_pair_pass_bit_for_bit(kernel, dim):
    """The vectorised one-pass density evaluates each kernel with the same operations as the
    pair pass, so the two agree exactly (the run's results do not depend on which one ran)."""
    one = _pairs(kernel, "constant", dim, True)
    two = _pairs(kernel, "constant", dim, False)
    nl = one[4]
    assert np.array_equal(one[5], two[5]) and np.array_equal(one[7], two[7])
    for i in range(len(one[0])):
        row = slice(nl.offsets[i], nl.offsets[i] + one[7][i])
        assert np.array_equal(one[8][row], two[8][row])
        assert np.array_equal(one[9][row], two[9][row])


@pytest.mark.nojit
@pytest.mark.parametrize("viscosity", [_loops.MORRIS, _loops.MCG])
@pytest.mark.parametrize("smoothing, dim", [("constant", 2), ("adaptive", 2), ("constant", 3)])
def test_accelerations_are_the_pressure_and_viscous_sums(viscosity, smoothing, dim):
    """The force pass against the sums written out over all pairs: -Σ m_j (P_i + P_j) ∇_i W_ij
    plus Morris' Σ m_j 4ν/(ρ_i + ρ_j) (x_ij·∇_i W_ij)/(r² + η²) v_ij or the MCG form
    2(d+2)ν Σ m_j 2/(ρ_i + ρ_j) (v_ij·x_ij)/(r² + η²) ∇_i W_ij, η² = 0.01 H_ij²/4, across a
    periodic and a closed axis; both conserve momentum (antisymmetric pair forces)."""
    kernel = "wendland_c4"
    x, m, H, box, nl, rho, p, count, pair_j, pair_dWr = _pairs(kernel, smoothing, dim,
                                                               smoothing == "constant")
    n = len(x)
    v = np.random.default_rng(3).normal(size=(n, dim))
    P = p / rho**2
    nu = 0.3
    a3 = np.empty((n, 3))
    lengths3, periodic3 = padded_box(box)
    _loops.accelerations(pad3(x), pad3(v), m, rho, p, H, smoothing == "adaptive", nl.offsets,
                         count, pair_j, pair_dWr, lengths3, periodic3, dim, nu, viscosity, a3)
    kern = kernels.get(kernel)
    xij = box.minimum_image(x[:, None, :] - x[None, :, :])
    vij = v[:, None, :] - v[None, :, :]
    r2 = np.einsum("ijk,ijk->ij", xij, xij)
    r = np.sqrt(r2)
    Hi, Hj = H[:, None], H[None, :]
    with np.errstate(divide="ignore", invalid="ignore"):
        if smoothing == "constant":
            dWr, Hij = kern.dwdr(r, Hi, dim) / r, Hi
        else:
            dWr, Hij = 0.5 * (kern.dwdr(r, Hi, dim) + kern.dwdr(r, Hj, dim)) / r, 0.5 * (Hi + Hj)
    np.fill_diagonal(dWr, 0.0)
    mj, rs = m[None, :], rho[:, None] + rho[None, :]
    eta2 = 0.01 * Hij**2 / 4
    a = (-mj * (P[:, None] + P[None, :]) * dWr)[..., None] * xij
    if viscosity == _loops.MORRIS:
        a += (mj * 4 * nu / rs * dWr * r2 / (r2 + eta2))[..., None] * vij
    else:
        vx = np.einsum("ijk,ijk->ij", vij, xij)
        a += (2 * (dim + 2) * nu * mj * 2 / rs * vx / (r2 + eta2) * dWr)[..., None] * xij
    a = a.sum(axis=1)
    scale = np.abs(a).max()
    np.testing.assert_allclose(a3[:, :dim], a, rtol=0, atol=1e-12 * scale)
    assert np.all(a3[:, dim:] == 0.0)
    assert np.abs(m @ a3).max() < 1e-12 * scale * m.sum()


@pytest.mark.nojit
@pytest.mark.parametrize("dim", [2, 3])
def test_transport_velocity_accelerations_are_their_sums(dim):
    """The transport-velocity force pass against its sums over all pairs (Adami, Hu & Adams
    2013): -(1/m_i) Σ (V_i² + V_j²) p̃_ij ∇_i W_ij with p̃_ij = (ρ_j p_i + ρ_i p_j)/(ρ_i + ρ_j)
    and pressures taken from p0_i, the extra stress (1/2m_i) Σ (V_i² + V_j²) (A_i + A_j) ·
    ∇_i W_ij with A = ρ v (ṽ - v)^T, Morris viscosity, and the background acceleration
    -(p_b/m_i) Σ (V_i² + V_j²) ∇_i W_ij of ṽ."""
    kernel = "wendland_c4"
    x, m, H, box, nl, rho, p, count, pair_j, pair_dWr = _pairs(kernel, "constant", dim, True)
    n = len(x)
    rng = np.random.default_rng(4)
    v, u = rng.normal(size=(n, dim)), 0.1 * rng.normal(size=(n, dim))
    p = p + rng.normal(size=n)
    p0 = rng.normal(size=n)
    nu, p_b = 0.3, 50.0
    a3, ab3 = np.empty((n, 3)), np.empty((n, 3))
    lengths3, periodic3 = padded_box(box)
    _loops.accelerations_tvf(pad3(x), pad3(v), pad3(u), m, rho, p, p0, H[0], nl.offsets, count,
                             pair_j, pair_dWr, lengths3, periodic3, dim, nu, p_b, a3, ab3)
    kern = kernels.get(kernel)
    xij = box.minimum_image(x[:, None, :] - x[None, :, :])
    r2 = np.einsum("ijk,ijk->ij", xij, xij)
    with np.errstate(divide="ignore", invalid="ignore"):
        dWr = kern.dwdr(np.sqrt(r2), H[0], dim) / np.sqrt(r2)
    np.fill_diagonal(dWr, 0.0)
    V = m / rho
    V2 = V[:, None] ** 2 + V[None, :] ** 2
    ri, rj = rho[:, None], rho[None, :]
    pt = (rj * (p - p0)[:, None] + ri * (p[None, :] - p0[:, None])) / (ri + rj)
    a = (-V2 * pt * dWr / m[:, None])[..., None] * xij
    ux = np.einsum("ik,ijk->ij", u, xij)                          # u_i · x_ij
    uxj = np.einsum("jk,ijk->ij", u, xij)                         # u_j · x_ij
    g = 0.5 * V2 / m[:, None] * dWr
    a += (g * ri * ux)[..., None] * v[:, None, :] + (g * rj * uxj)[..., None] * v[None, :, :]
    morris = m[None, :] * 4 * nu / (ri + rj) * dWr * r2 / (r2 + 0.01 * H[0] ** 2 / 4)
    a += morris[..., None] * (v[:, None, :] - v[None, :, :])
    a, b = a.sum(axis=1), ((-p_b * V2 * dWr / m[:, None])[..., None] * xij).sum(axis=1)
    np.testing.assert_allclose(a3[:, :dim], a, rtol=0, atol=1e-12 * np.abs(a).max())
    np.testing.assert_allclose(ab3[:, :dim], b, rtol=0, atol=1e-12 * np.abs(b).max())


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


def test_one_pass_density_refuses_other_tables():
    """The one-pass density has copies for the tables of ONE_PIECE only; any other table is
    refused, not evaluated as one of them."""
    x, m, H, box, nl, rho, p, count, pair_j, pair_dWr = _pairs("wendland_c4", "constant", 2,
                                                               True)
    lengths3, periodic3 = padded_box(box)
    for name in ("cubic_spline", "quintic_spline"):
        sigma, table = kernels.get(name).tables(2)
        with pytest.raises(ValueError, match="ONE_PIECE"):
            _loops.density_pairs_one_piece(pad3(x), m, H, nl.offsets, nl.indices, lengths3,
                                           periodic3, 2, sigma, table, 1.0, 1.0, 10.0, rho, p,
                                           count, pair_j, pair_dWr)
