"""Kernel-element fields (Eqs. 2–10, 27) against identities, analytic fields and finite
differences."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import integrate, special

from molstress import Box, kernels
from molstress.analysis import kernel_fields, principal_stresses
from molstress.cases import lattice

from ..conftest import JIT_DISABLED, random_set


def interior_points(rng, box, H, n):
    """Random points at least H from every wall."""
    return H + rng.uniform(0, 1, (n, box.dim)) * (box.lengths - 2 * H)


@pytest.mark.nojit
@pytest.mark.parametrize("dim", [1, 2, 3])
@pytest.mark.parametrize("periodic", [True, False])
def test_peculiar_momenta_vanish(rng, dim, periodic):
    """App. A, Eq. (7): Σ_j m_j w_j W(x - x_j) = 0 for any set, unequal masses, any velocities."""
    n = {1: 60, 2: 150, 3: 300}[dim]
    x, v, m, box = random_set(rng, n, dim, periodic=periodic)
    H = 0.45
    pts = box.lengths * rng.uniform(0, 1, (25, dim))
    f = kernel_fields(x, v + 10.0, m, H, box, points=pts)
    resid = f.peculiar_momentum_sum(x, v + 10.0, m)
    scale = f.rho * np.abs(f.U).max(axis=1)
    assert np.all(f.rho > 0)
    assert np.all(np.abs(resid).max(axis=1) <= 1e-13 * scale)


def assert_fields_close(f, g, V, what, **transform):
    """Each field of ``f`` equals ``transform[name](field of g)`` (default: itself) to
    round-off, NaN (an empty kernel) where g's is. Round-off is measured against the field's
    own scale of g's largest density R, the speed V [m/s] and H: R, V, V/H, R V², R V²/H."""
    R, H = np.nanmax(g.rho), g.H.max()
    scales = {"rho": R, "U": V, "grad_U": V / H, "tau": R * V**2, "div_tau": R * V**2 / H,
              "spherical_force": R * V**2 / H}
    for name, scale in scales.items():
        b = transform.get(name, lambda t: t)(getattr(g, name))
        np.testing.assert_allclose(getattr(f, name), b, rtol=0, atol=1e-9 * scale,
                                   err_msg=f"{what}: {name}")


@pytest.mark.nojit
@settings(max_examples=20, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), dim=st.integers(1, 3), n=st.integers(1, 40),
       H=st.floats(0.1, 0.5), boost=st.floats(-50.0, 50.0), shift=st.floats(-3.0, 3.0),
       scale=st.floats(1e-3, 1e3))
def test_symmetries_of_the_kernel_element(seed, dim, n, H, boost, shift, scale):
    """Exact symmetries of Eqs. (2)–(10) on a periodic box, for any particle set: a Galilean
    boost c shifts U by c and leaves rho, grad U and tau_mol (built of peculiar velocities,
    Eq. 5) as they were; a translation of particles and points, a relabelling of the
    particles, and masses scaled by s (rho, tau, div tau and the spherical force scale by s)
    change nothing else; a mirror x_1 -> L_1 - x_1, v_1 -> -v_1 turns the fields as vectors and
    tensors do; tau_mol is negative semi-definite (Eq. 10: -Σ m W w w^T)."""
    rng = np.random.default_rng(seed)
    x, v, m, box = random_set(rng, n, dim)
    pts = rng.uniform(0, 1, (6, dim)) * box.lengths
    base = kernel_fields(x, v, m, H, box, points=pts)
    c = boost * rng.normal(size=dim)
    V = np.abs(v).max() + np.abs(c).max()
    assert_fields_close(kernel_fields(x, v + c, m, H, box, points=pts), base, V, "boost",
                        U=lambda U: U + c)
    d = shift * rng.normal(size=dim)
    assert_fields_close(kernel_fields(box.wrap(x + d), v, m, H, box, points=box.wrap(pts + d)),
                        base, V, "translation")
    p = rng.permutation(n)
    assert_fields_close(kernel_fields(x[p], v[p], m[p], H, box, points=pts), base, V,
                        "relabelling")
    assert_fields_close(kernel_fields(x, v, scale * m, H, box, points=pts), base, V, "masses",
                        **{name: (lambda t: scale * t) for name in
                           ("rho", "tau", "div_tau", "spherical_force")})
    R = np.diag([-1.0] + [1.0] * (dim - 1))

    def mirrored(a):
        return box.wrap(np.where(np.arange(dim) == 0, box.lengths - a, a))

    assert_fields_close(kernel_fields(mirrored(x), v @ R, m, H, box, points=mirrored(pts)),
                        base, V, "mirror", U=lambda U: U @ R, div_tau=lambda t: t @ R,
                        spherical_force=lambda t: t @ R, grad_U=lambda G: R @ G @ R,
                        tau=lambda t: R @ t @ R)
    full = ~np.isnan(base.tau).any(axis=(1, 2))
    eig = np.linalg.eigvalsh(base.tau[full])
    assert np.all(eig <= 1e-12 * np.abs(eig).max(initial=0.0))


@pytest.mark.parametrize("dim", [1, 2, 3])
def test_linear_field_any_arrangement(rng, dim):
    """v = v0 + G x: tau = -G S G^T with S the kernel-weighted centroid second moment
    (methods.md)."""
    box = Box([1.0] * dim, periodic=False)
    n = {1: 200, 2: 1500, 3: 4000}[dim]
    x = rng.uniform(0, 1, (n, dim))
    m = rng.uniform(0.5, 2.0, n)
    G = rng.normal(size=(dim, dim))
    v0 = rng.normal(size=dim)
    v = v0 + x @ G.T
    H = 0.25
    pts = interior_points(rng, box, H, 30)
    f = kernel_fields(x, v, m, H, box, points=pts)
    k = kernels.get("wendland_c4")
    for i, p in enumerate(pts):
        W = k.w(np.linalg.norm(x - p, axis=1), H, dim)
        mW = m * W
        xbar = (mW[:, None] * x).sum(0) / mW.sum()
        d = x - xbar
        S = np.einsum("j,ja,jb->ab", mW, d, d)
        expect = -G @ S @ G.T
        np.testing.assert_allclose(f.tau[i], expect, rtol=1e-10, atol=1e-10 * np.abs(expect).max())
        np.testing.assert_allclose(f.U[i], v0 + G @ xbar, rtol=1e-12, atol=1e-12)
    # a linear field has constant w_j relative to x̄_W, so the exact divergence is zero only on a
    # symmetric set; here it must at least be the finite-difference divergence (tested below)


def square_lattice(n, dl, periodic=False):
    box = Box([n * dl, n * dl], periodic=periodic)
    return lattice(n, box), box


def test_linear_field_on_lattice_matches_continuum():
    """Square lattice, Wendland C4, N_NGB = 32: tau -> -rho σ² G G^T (σ² = 7/132 H²) within 0.6 %,
    and div tau ≈ 0."""
    dl, rho0, n = 1e-3, 1000.0, 40
    x, box = square_lattice(n, dl)
    H = kernels.support_radius(32, dl, 2)
    G = np.array([[0.3, 1.1], [-0.7, 0.2]])
    v = x @ G.T
    inner = np.all((x > H) & (x < n * dl - H), axis=1)
    f = kernel_fields(x, v, rho0 * dl * dl, H, box, points=x[inner])
    expect = -rho0 * 7 / 132 * H**2 * G @ G.T
    err = np.abs(f.tau - expect).max(axis=(1, 2)) / np.abs(expect).max()
    assert err.max() < 0.006
    # exactly zero by lattice symmetry at lattice sites, up to round-off
    assert np.abs(f.div_tau).max() < 1e-9 * np.abs(expect).max() / H


def _field_on(x):
    """A smooth periodic field on the unit box plus nothing random (analytic gradients)."""
    k = 2 * np.pi
    return np.column_stack([np.sin(k * x[:, 1]) + 0.3 * np.cos(k * x[:, 0]),
                            0.5 * np.sin(k * (x[:, 0] + x[:, 1]))])


@pytest.fixture(scope="module")
def noisy_periodic_set():
    rng = np.random.default_rng(7)
    box = Box([1.0, 1.0])
    x = lattice(40, box, jitter=0.3, seed=3)
    v = _field_on(x) + 0.05 * rng.normal(size=x.shape)
    m = rng.uniform(0.8, 1.2, len(x)) / len(x)
    return x, v, m, box, kernels.support_radius(32, 1 / 40, 2)


def _central_difference(x, v, m, H, box, pts, attr, h):
    """∂_b of the field attr at pts by central differences: (n, ..., dim)."""
    dim = box.dim
    out = []
    for b in range(dim):
        e = np.zeros(dim)
        e[b] = h
        fp = getattr(kernel_fields(x, v, m, H, box, points=pts + e), attr)
        fm = getattr(kernel_fields(x, v, m, H, box, points=pts - e), attr)
        out.append((fp - fm) / (2 * h))
    return np.stack(out, axis=-1)


def test_div_tau_is_the_divergence_of_the_tau_field(noisy_periodic_set, rng):
    x, v, m, box, H = noisy_periodic_set
    pts = rng.uniform(0, 1, (40, 2))
    f = kernel_fields(x, v, m, H, box, points=pts)
    d = _central_difference(x, v, m, H, box, pts, "tau", 1e-4 * H)   # (n, a, b, ∂_c)
    div = np.einsum("iabb->ia", d)
    scale = np.abs(f.div_tau).max()
    np.testing.assert_allclose(f.div_tau, div, atol=2e-6 * scale)


def test_spherical_force_is_minus_grad_of_mean_normal_stress(noisy_periodic_set, rng):
    """Eq. (27): -div(tr(tau)/d I) = -∇ tr(tau) / d."""
    x, v, m, box, H = noisy_periodic_set
    pts = rng.uniform(0, 1, (30, 2))
    f = kernel_fields(x, v, m, H, box, points=pts)
    h = 1e-4 * H
    grad_tr = []
    for b in range(2):
        e = np.zeros(2)
        e[b] = h
        tp = np.trace(kernel_fields(x, v, m, H, box, points=pts + e).tau, axis1=1, axis2=2)
        tm = np.trace(kernel_fields(x, v, m, H, box, points=pts - e).tau, axis1=1, axis2=2)
        grad_tr.append((tp - tm) / (2 * h))
    np.testing.assert_allclose(f.spherical_force, -np.stack(grad_tr, 1) / 2,
                               atol=2e-6 * np.abs(f.spherical_force).max())


def test_grad_U_matches_finite_differences(noisy_periodic_set, rng):
    x, v, m, box, H = noisy_periodic_set
    pts = rng.uniform(0, 1, (30, 2))
    f = kernel_fields(x, v, m, H, box, points=pts)
    d = _central_difference(x, v, m, H, box, pts, "U", 1e-4 * H)
    np.testing.assert_allclose(f.grad_U, d, atol=2e-6 * np.abs(f.grad_U).max())


def test_kernel_momentum_balance_eq9(rng):
    """Eq. (9) holds exactly: rho dU/dt = div tau + rho a_avg, with dU/dt the Lagrangian
    derivative along the kernel velocity, measured by moving the particles in time."""
    box = Box([1.0, 1.0])
    x0 = lattice(30, box, jitter=0.35, seed=1)
    v0 = _field_on(x0) + 0.1 * rng.normal(size=x0.shape)
    a = rng.normal(size=x0.shape) + 2.0
    m = rng.uniform(0.8, 1.2, len(x0))
    H = kernels.support_radius(32, 1 / 30, 2)
    pts = rng.uniform(0, 1, (25, 2))
    f = kernel_fields(x0, v0, m, H, box, points=pts, a=a)

    def U_at(t, p):
        x = box.wrap(x0 + v0 * t + 0.5 * a * t**2)
        return kernel_fields(x, v0 + a * t, m, H, box, points=box.wrap(p)).U

    dt = 1e-5
    dUdt = (U_at(dt, pts + f.U * dt) - U_at(-dt, pts - f.U * dt)) / (2 * dt)
    lhs = f.rho[:, None] * dUdt
    rhs = f.div_tau + f.rho[:, None] * f.a_avg
    np.testing.assert_allclose(lhs, rhs, atol=1e-5 * np.abs(rhs).max())
    # a_avg is the mass-weighted kernel average of the accelerations: constant a gives a
    f2 = kernel_fields(x0, v0, m, H, box, points=pts, a=np.full_like(a, 3.0))
    np.testing.assert_allclose(f2.a_avg, 3.0, rtol=1e-13)


def test_sinusoidal_field_matches_continuum():
    """v1 = A sin(k x2): tau_11 = -rho A² [1/2 - ĉ2/2 cos(2 k x2) - ĉ1² sin²(k x2)],
    ĉ_n = ∫ cos(n k s2) W ds (continuum kernel average; lattice sums within 1 %)."""
    n, L, A = 96, 0.042, 0.7
    dl = L / n
    box = Box([L, L])
    x = lattice(n, box)
    k2 = 2 * np.pi / L * 7
    v = np.column_stack([A * np.sin(k2 * x[:, 1]), np.zeros(len(x))])
    H = kernels.support_radius(32, dl, 2)
    rho0 = 1000.0
    f = kernel_fields(x, v, rho0 * dl * dl, H, box)
    W = kernels.get("wendland_c4")

    def c(nk):
        return integrate.quad(lambda r: W.w(r, H, 2) * 2 * np.pi * r * special.j0(nk * k2 * r),
                              0, H, epsrel=1e-12)[0]

    c1, c2 = c(1), c(2)
    y = x[:, 1]
    expect = -rho0 * A**2 * (0.5 - 0.5 * c2 * np.cos(2 * k2 * y) - c1**2 * np.sin(k2 * y) ** 2)
    assert np.abs(f.tau[:, 0, 0] - expect).max() < 0.01 * np.abs(expect).max()
    np.testing.assert_allclose(f.tau[:, 1, 1], 0.0, atol=1e-12 * np.abs(expect).max())
    np.testing.assert_allclose(f.U[:, 0], A * c1 * np.sin(k2 * y), atol=0.01 * A)


def test_simple_shear_and_solid_rotation():
    """Shear v = (γ x2, 0): principal stresses (0, -rho σ² γ²), tau_II axis along the flow;
    solid rotation: isotropic -rho σ² Ω²."""
    dl, rho0, n = 1e-3, 1000.0, 40
    x, box = square_lattice(n, dl)
    H = kernels.support_radius(32, dl, 2)
    inner = np.all((x > H) & (x < n * dl - H), axis=1)
    s2 = kernels.get("wendland_c4").second_moment(H, 2)
    gamma = 3.0
    f = kernel_fields(x, np.column_stack([gamma * x[:, 1], 0 * x[:, 1]]), rho0 * dl * dl, H, box,
                      points=x[inner])
    pr = principal_stresses(f.tau)
    ref = rho0 * s2 * gamma**2
    np.testing.assert_allclose(pr.values[:, 0], 0.0, atol=1e-12 * ref)
    np.testing.assert_allclose(pr.values[:, 1], -ref, rtol=0.006)
    np.testing.assert_allclose(np.abs(pr.directions[:, 0, 1]), 1.0, atol=1e-12)   # e1 = flow
    Om = 2.0
    f = kernel_fields(x, np.column_stack([-Om * x[:, 1], Om * x[:, 0]]), rho0 * dl * dl, H, box,
                      points=x[inner])
    pr = principal_stresses(f.tau)
    np.testing.assert_allclose(pr.values, -rho0 * s2 * Om**2, rtol=0.006)
    np.testing.assert_allclose(pr.values[:, 0], pr.values[:, 1], rtol=1e-10)


@pytest.mark.nojit
def test_per_point_H_equals_separate_calls(rng):
    x, v, m, box = random_set(rng, 200, 2)
    pts = rng.uniform(0, 1, (6, 2)) * box.lengths
    H = np.array([0.2, 0.3, 0.25, 0.4, 0.15, 0.35])
    f = kernel_fields(x, v, m, H, box, points=pts)
    for i in range(6):
        g = kernel_fields(x, v, m, H[i], box, points=pts[i:i + 1])
        np.testing.assert_allclose(f.tau[i], g.tau[0], rtol=1e-13, atol=1e-15)
        np.testing.assert_allclose(f.n_eff[i], g.n_eff[0], rtol=1e-13)


def test_n_eff_on_lattice():
    """n_eff = C_d H^d Σ W ≈ N_NGB for H from N_NGB (GIZMO: 32 to within its 0.05 tolerance)."""
    x, box = square_lattice(50, 0.01, periodic=True)
    H = kernels.support_radius(32, 0.01, 2)
    f = kernel_fields(x, np.zeros_like(x), 1.0, H, box)
    np.testing.assert_allclose(f.n_eff, 32.0, atol=0.1)
    np.testing.assert_allclose(f.rho, f.n_eff / (np.pi * H**2), rtol=1e-12)


@pytest.mark.nojit
def test_points_without_neighbours_are_nan():
    box = Box([10.0, 10.0], periodic=False)
    x = np.array([[1.0, 1.0], [1.2, 1.0]])
    f = kernel_fields(x, np.ones_like(x), 1.0, 0.5, box, points=np.array([[1.1, 1.0], [8.0, 8.0]]))
    assert f.rho[1] == 0.0 and np.all(np.isnan(f.tau[1])) and np.all(np.isnan(f.U[1]))
    assert f.rho[0] > 0 and np.all(np.isfinite(f.tau[0]))
    np.testing.assert_array_equal(f.momentum[1], 0.0)


@pytest.mark.skipif(JIT_DISABLED, reason="thread count is a compiled-code property")
def test_results_do_not_depend_on_thread_count(noisy_periodic_set):
    import numba

    x, v, m, box, H = noisy_periodic_set
    before = numba.get_num_threads()
    try:
        numba.set_num_threads(1)
        one = kernel_fields(x, v, m, H, box)
        numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
        many = kernel_fields(x, v, m, H, box)
    finally:
        numba.set_num_threads(before)
    for name in ("rho", "U", "tau", "div_tau", "spherical_force", "grad_U"):
        np.testing.assert_array_equal(getattr(one, name), getattr(many, name))


@pytest.mark.nojit
def test_bad_input_is_a_clear_value_error(rng):
    x, v, m, box = random_set(rng, 50, 2)
    H = 0.2
    cases = [
        (dict(v=v[:-1]), "v must have shape"),
        (dict(x=x[:, :1]), "x must have shape"),
        (dict(m=m[:-1]), "m must be a scalar or have shape"),
        (dict(v=np.where(np.arange(50)[:, None] == 3, np.nan, v)), "v contains NaN or inf"),
        (dict(x=np.where(np.arange(50)[:, None] == 3, np.inf, x)), "x contains NaN or inf"),
        (dict(m=np.where(np.arange(50) == 5, 0.0, m)), r"m must be > 0 \(index 5"),
        (dict(m=-1.0), "m must be > 0"),
        (dict(H=0.0), "H must be > 0"),
        (dict(H=-0.1), "H must be > 0"),
        (dict(H=np.nan), "H contains NaN"),
        (dict(H=0.7), "larger than half the periodic box"),
        (dict(kernel="wendland"), "unknown kernel"),
        (dict(a=np.ones((50, 3))), "a must have shape"),
        (dict(box=(1.0, 1.0)), "box must be a molstress.Box"),
        # complex positions lost their imaginary part (a ComplexWarning), None became NaN,
        # strings failed in numpy's words, and no points in a reduction's
        (dict(x=x + 1e-3j), "x must hold real numbers, not complex128"),
        (dict(H=None), "H must hold real numbers, not NoneType"),
        (dict(m="1 kg"), "m must hold real numbers, not <U4"),
        (dict(points=np.zeros((0, 2))), "points holds no evaluation points"),
    ]
    base = dict(x=x, v=v, m=m, H=H, box=box)
    for change, msg in cases:
        with pytest.raises(ValueError, match=msg):
            kernel_fields(**{**base, **change})
    closed = Box(box.lengths, periodic=False)
    with pytest.raises(ValueError, match="points.*outside the non-periodic box"):
        kernel_fields(x, v, m, H, closed, points=np.array([[0.5, 1.5]]))
    with pytest.raises(ValueError, match="x.*outside the non-periodic box"):
        kernel_fields(x - 0.5, v, m, H, closed)
