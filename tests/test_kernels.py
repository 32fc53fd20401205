"""Every registered kernel in every dimension: normalisation, moments, support, positivity."""

import math

import numpy as np
import pytest
from scipy import integrate

from molstress import kernels

ALL = [(name, dim) for name in kernels.names() for dim in (1, 2, 3)]
SPHERE = {1: 2.0, 2: 2 * math.pi, 3: 4 * math.pi}


def radial_integral(k, dim, H, weight):
    """S_d ∫_0^H weight(r) r^(d-1) dr by adaptive quadrature (independent of the tables)."""
    breaks = [0.0] + list(k.breaks[dim] * H)
    total = 0.0
    for lo, hi in zip(breaks[:-1], breaks[1:], strict=True):
        val, _ = integrate.quad(lambda r: weight(r) * r ** (dim - 1), lo, hi, epsabs=0,
                                epsrel=1e-12, limit=200)
        total += val
    return SPHERE[dim] * total


@pytest.mark.nojit
@pytest.mark.parametrize("name,dim", ALL)
def test_normalisation(name, dim):
    k = kernels.get(name)
    H = 0.37
    assert radial_integral(k, dim, H, lambda r: k.w(r, H, dim)) == pytest.approx(1.0, abs=1e-10)


@pytest.mark.parametrize("name,dim", ALL)
def test_normalisation_on_cartesian_grid(name, dim):
    """A plain Cartesian midpoint sum, no radial symmetry assumed; also the zero first moment."""
    k = kernels.get(name)
    H = 1.0
    n = {1: 20001, 2: 801, 3: 121}[dim]
    ax = np.linspace(-H, H, n)
    h = ax[1] - ax[0]
    grid = np.stack(np.meshgrid(*([ax] * dim), indexing="ij"), -1).reshape(-1, dim)
    W = k.w(np.linalg.norm(grid, axis=1), H, dim)
    tol = {1: 1e-7, 2: 2e-4, 3: 3e-3}[dim]
    assert W.sum() * h**dim == pytest.approx(1.0, abs=tol)
    first = (grid * W[:, None]).sum(axis=0) * h**dim
    np.testing.assert_allclose(first, 0.0, atol=1e-12)


@pytest.mark.nojit
@pytest.mark.parametrize("name,dim", ALL)
def test_gradient_moment(name, dim):
    """∫ s_a ∂_b W ds = -δ_ab, i.e. (S_d/d) ∫ r^d dW/dr dr = -1."""
    k = kernels.get(name)
    H = 2.5
    val = radial_integral(k, dim, H, lambda r: r * k.dwdr(r, H, dim)) / dim
    assert val == pytest.approx(-1.0, abs=1e-10)


@pytest.mark.parametrize("name,dim", ALL)
def test_derivative_matches_finite_difference(name, dim):
    k = kernels.get(name)
    H = 1.3
    r = np.linspace(0.01, 1.29, 257)
    eps = 1e-6
    fd = (k.w(r + eps, H, dim) - k.w(r - eps, H, dim)) / (2 * eps)
    np.testing.assert_allclose(k.dwdr(r, H, dim), fd, rtol=1e-6, atol=1e-7 * k.w(0.0, H, dim))


@pytest.mark.nojit
@pytest.mark.parametrize("name,dim", ALL)
def test_positive_and_compact(name, dim):
    k = kernels.get(name)
    H = 0.8
    r = np.linspace(0, H, 10001)
    W = k.w(r, H, dim)
    assert np.all(W[:-1] > 0)
    assert np.all(np.diff(W) <= 1e-12 * W[0])          # monotone non-increasing
    assert k.w(H, H, dim) == 0.0
    assert np.all(k.w(np.array([H, 1.0000001 * H, 2 * H, 10 * H]), H, dim) == 0.0)
    assert np.all(k.dwdr(np.array([H, 1.5 * H]), H, dim) == 0.0)
    # near the edge W stays positive (no cancellation in the table form)
    edge = H * (1 - np.logspace(-6, -2, 50))
    assert np.all(k.w(edge, H, dim) > 0)


def test_wendland_c4_matches_the_closed_form():
    """methods.md: W = σ_d/H^d (1-q)^6 (1 + 6q + 35/3 q²),
    dW/dr = -(56/3) σ_d/H^(d+1) q (1-q)^5 (1+5q)."""
    k = kernels.get("wendland_c4")
    H = 0.7
    q = np.linspace(0, 1, 101)
    for dim, sig in ((2, 9 / math.pi), (3, 495 / (32 * math.pi))):
        W = sig / H**dim * (1 - q) ** 6 * (1 + 6 * q + 35 / 3 * q**2)
        dW = -(56 / 3) * sig / H ** (dim + 1) * q * (1 - q) ** 5 * (1 + 5 * q)
        np.testing.assert_allclose(k.w(q * H, H, dim), W, rtol=1e-12, atol=1e-15)
        np.testing.assert_allclose(k.dwdr(q * H, H, dim), dW, rtol=1e-11, atol=1e-13)


@pytest.mark.nojit
@pytest.mark.parametrize("name,dim", [(n, d) for n in ("wendland_c2", "wendland_c4",
                                                       "wendland_c6") for d in (1, 2, 3)])
def test_slope_over_q_needs_no_division(name, dim):
    """The pair loops' dWr = σ/H^(d+2) (df/dq)/q from R(t) (``slope_over_q_coefs``): f as
    ``shape_and_slope`` gives it, bit for bit, and (df/dq)/q as dW/dr / r, with its finite
    limit at q = 0 (C4: -(56/3) (1 - q)^5 (1 + 5q), the closed form above)."""
    from molstress.kernels import _eval
    k = kernels.get(name)
    sigma, table = k.tables(dim)
    n, lead, b = int(table[0, _eval.NCOEF]), int(table[0, _eval.LEAD]), table[0, _eval.BREAK]
    coefs = _eval.piece_coefs(table, 0)
    rcoefs = _eval.slope_over_q_coefs(table, 0)
    H = 0.7
    for q in np.linspace(0.0, 1.0, 201):
        f, s = _eval.piece_and_gradient(max(b - q, 0.0), coefs, rcoefs, n, lead)
        assert f == _eval.shape_and_slope(q, table)[0]
        if q > 0:
            dwdr_over_r = k.dwdr(q * H, H, dim) / (q * H)
            assert math.isclose(sigma / H ** (dim + 2) * s, dwdr_over_r, rel_tol=1e-11,
                                abs_tol=1e-12 * abs(sigma / H ** (dim + 2)))
        if name == "wendland_c4" and dim > 1:
            assert math.isclose(s, -(56 / 3) * (1 - q) ** 5 * (1 + 5 * q), rel_tol=1e-12,
                                abs_tol=1e-13)


@pytest.mark.nojit
def test_slope_over_q_refuses_a_slope_that_does_not_vanish_at_0():
    """The cubic spline's outer piece, 2 (1 - q)^3, extended to q = 0 has slope -6 there: R
    does not exist and is refused, not made up."""
    from molstress.kernels import _eval
    _, table = kernels.get("cubic_spline").tables(2)
    _eval.slope_over_q_coefs(table, 0)                   # the inner piece's slope vanishes
    with pytest.raises(ValueError, match="does not vanish"):
        _eval.slope_over_q_coefs(table, 1)


def test_second_moment_c4_2d():
    """methods.md: ∫ s s^T W ds = σ² I with σ² = 7/132 H² (Wendland C4, 2D)."""
    k = kernels.get("wendland_c4")
    assert k.second_moment(2.0, 2) == pytest.approx(7 / 132 * 4.0, rel=1e-13)
    H = 1.0
    s2 = radial_integral(k, 2, H, lambda r: r**2 * k.w(r, H, 2)) / 2
    assert k.second_moment(H, 2) == pytest.approx(s2, rel=1e-10)


def test_support_radius():
    # GIZMO: H = Δl (N_NGB/π)^(1/2) in 2D, 3.19 Δl for N_NGB = 32
    assert kernels.support_radius(32, 1.0, 2) == pytest.approx(3.1915, abs=1e-4)
    for dim, C in ((1, 2.0), (2, math.pi), (3, 4 * math.pi / 3)):
        H = kernels.support_radius(40, 0.1, dim)
        assert C * H**dim * (1 / 0.1) ** dim == pytest.approx(40)


@pytest.mark.nojit
def test_bad_input():
    k = kernels.get("wendland_c4")
    with pytest.raises(ValueError, match="did you mean 'wendland_c4'"):
        kernels.get("wendland_c44")
    with pytest.raises(ValueError, match="H must be"):
        k.w(0.1, 0.0, 2)
    with pytest.raises(ValueError, match="H must be"):
        k.w(0.1, np.nan, 2)
    with pytest.raises(ValueError, match="r must be"):
        k.w(-0.1, 1.0, 2)
    with pytest.raises(ValueError, match="dim"):
        k.w(0.1, 1.0, 4)
    with pytest.raises(ValueError, match="spacing"):
        kernels.support_radius(32, -1.0, 2)
