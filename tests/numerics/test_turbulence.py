"""Grid sampling, vorticity, statistics, energy balance and spectra (paper Sec. IV.B)."""

import numpy as np
import pytest

from molstress import Box, kernels
from molstress.analysis import (energy_balance, energy_spectrum, enstrophy, fit_power_law,
                                grid_points, mean_spectrum, sample_grid, time_average, u_rms,
                                vorticity)
from molstress.cases import lattice
from molstress.cases.initial import (kolmogorov_mode, taylor_green_kernel_error,
                                     taylor_green_mode, taylor_green_velocity)


@pytest.mark.nojit
def test_nearest_sampling_of_a_lattice_is_exact(rng):
    box = Box([0.042, 0.042])
    x = lattice(42, box)
    v = rng.normal(size=x.shape)
    g = sample_grid(x, v, box, (42, 42))
    np.testing.assert_array_equal(g.reshape(-1, 2), v)
    # twice as fine (the paper's choice): every cell takes one of its four nearest particles
    g2 = sample_grid(x, v, box, 84)
    np.testing.assert_array_equal(g2[::2, ::2].reshape(-1, 2), v)
    np.testing.assert_array_equal(g2[1::2, 1::2].reshape(-1, 2), v)


@pytest.mark.nojit
def test_nearest_sampling_wraps_around(rng):
    box = Box([1.0, 1.0])
    x = np.array([[0.99, 0.5], [0.5, 0.5]])
    g = sample_grid(x, np.array([1.0, 2.0]), box, (10, 10))
    assert g[0, 5] == 1.0          # cell centre 0.05 is closer to 0.99 across the face


@pytest.mark.nojit
@pytest.mark.parametrize("periodic", [(False, False), (True, False), (False, True)])
def test_nearest_sampling_of_an_open_axis_does_not_wrap(rng, periodic):
    """Along an open axis the nearest particle is the nearest in the box, not across its
    faces: brute force over the particles, with the minimum image on the periodic axes only.
    A box periodic on one axis alone (a channel) was refused."""
    box = Box([1.0, 0.5], periodic=periodic)
    x = rng.uniform(0, 1, (200, 2)) * box.lengths
    x[0] = [0.999, 0.499]                   # beside both far faces: across them, it is nearest
    v = rng.normal(size=x.shape)
    g = sample_grid(x, v, box, (20, 10))
    _, pts = grid_points(box, (20, 10))
    d = box.minimum_image(pts[:, None, :] - x[None, :, :])
    np.testing.assert_array_equal(g.reshape(-1, 2), v[np.argmin(np.einsum("ija,ija->ij", d, d),
                                                                axis=1)])
    # and it is not the sampling across every face, which particle 0 shows at the corners
    assert (g != sample_grid(x, v, Box(box.lengths), (20, 10))).any()


def test_kernel_sampling_reproduces_a_linear_field():
    box = Box([1.0, 1.0], periodic=False)
    x = lattice(60, box, jitter=0.3, seed=4)
    G = np.array([[0.2, -0.5], [0.7, 0.1]])
    H = kernels.support_radius(32, 1 / 60, 2)
    g = sample_grid(x, x @ G.T, box, 20, method="kernel", m=1.0, H=H)
    c = (np.arange(20) + 0.5) / 20
    X, Y = np.meshgrid(c, c, indexing="ij")
    inner = (X > H) & (X < 1 - H) & (Y > H) & (Y < 1 - H)
    # the Shepard average of a linear field is linear up to the kernel-centroid offset
    np.testing.assert_allclose(g[..., 0][inner], (G[0, 0] * X + G[0, 1] * Y)[inner], atol=2e-3)


def test_kernel_velocity_error_passes_the_vortex_and_averages_out_the_particle_scale(rng):
    """taylor_green_kernel_error on a jittered lattice of equal masses: a vortex scaled by 1.02
    reads +2 % (the kernel's smoothing cancels against the exact field's), while a ±5 %
    checkerboard on the particles, which max|v| reads in full, leaves the kernel velocity's
    maximum within 0.5 %, and white noise is cut to under half."""
    box, a, n = Box([1.0, 1.0]), 0.8, 50
    x = lattice(n, box, jitter=0.2, seed=3)
    m = np.full(n * n, 1.0 / n**2)
    exact = taylor_green_velocity(x, box, a)
    assert taylor_green_kernel_error(x, 1.02 * exact, m, box, a) == pytest.approx(0.02,
                                                                                abs=1e-12)
    i, j = np.divmod(np.arange(n * n), n)         # the lattice's indices, row by row
    noises = {"checkerboard": 0.05 * a * (-1.0) ** (i + j)[:, None] * np.ones(2),
              "white": 0.05 * a * rng.normal(size=x.shape)}
    for name, noise in noises.items():
        v = exact + noise
        err_v = np.sqrt((v**2).sum(axis=1)).max() / a - 1
        err_U = taylor_green_kernel_error(x, v, m, box, a)
        assert err_v > 0.05
        assert abs(err_U) < (0.005 if name == "checkerboard" else err_v / 2), name


@pytest.mark.nojit
@pytest.mark.parametrize("mode", ["kolmogorov", "taylor_green"])
def test_mode_projections_are_exact_on_any_arrangement(rng, mode):
    """kolmogorov_mode and taylor_green_mode on a jittered lattice whose rows are bunched
    towards the crests, unequal masses: particles that carry A e give A to round-off and no
    share off the mode (the lattice form 2<v1 sin(k2 x2)> is 15 % off here); 5 % white noise
    reads as its rms against that of A e."""
    box, A, k = Box([1.0, 1.0]), 0.7, 6 * np.pi
    x = lattice(40, box, jitter=0.3, seed=2)
    x[:, 1] = box.wrap(x + np.c_[np.zeros(len(x)), 0.15 / k * np.sin(2 * k * x[:, 1])])[:, 1]
    m = rng.uniform(0.5, 1.5, len(x))
    kolmogorov = mode == "kolmogorov"
    e = (np.c_[np.sin(k * x[:, 1]), np.zeros(len(x))] if kolmogorov
         else taylor_green_velocity(x, box, 1.0))

    def project(v):
        return kolmogorov_mode(x, v, m, k) if kolmogorov else taylor_green_mode(x, v, m, box)

    if kolmogorov:
        assert 2 * np.mean(A * e[:, 0] ** 2) == pytest.approx(1.15 * A, rel=0.01)
    a, off = project(A * e)
    assert a == pytest.approx(A, rel=1e-13)
    assert off < 1e-13
    noise = 0.05 * A * rng.normal(size=x.shape)
    a, off = project(A * e + noise)
    assert a == pytest.approx(A, rel=0.01)
    assert off == pytest.approx(np.sqrt(np.sum(m[:, None] * noise**2)
                                        / np.sum(m[:, None] * (A * e) ** 2)), rel=0.05)


@pytest.mark.nojit
def test_vorticity_is_second_order():
    """Taylor–Green: ω = 2 k U cos kx cos ky; the central-difference error falls as Δx²."""
    errs = []
    for n in (32, 64):
        c = (np.arange(n) + 0.5) / n
        X, Y = np.meshgrid(c, c, indexing="ij")
        k = 2 * np.pi
        u, v = -np.cos(k * X) * np.sin(k * Y), np.sin(k * X) * np.cos(k * Y)
        w = vorticity(u, v, (1.0, 1.0))
        errs.append(np.abs(w - 2 * k * np.cos(k * X) * np.cos(k * Y)).max())
    order = np.log2(errs[0] / errs[1])
    assert order == pytest.approx(2.0, abs=0.05)


@pytest.mark.nojit
def test_vorticity_of_sampled_taylor_green_particles():
    box = Box([1.0, 1.0])
    errs = []
    for n in (40, 80):
        x = lattice(n, box)
        k = 2 * np.pi
        v = np.column_stack([-np.cos(k * x[:, 0]) * np.sin(k * x[:, 1]),
                             np.sin(k * x[:, 0]) * np.cos(k * x[:, 1])])
        g = sample_grid(x, v, box, n)
        c = (np.arange(n) + 0.5) / n
        X, Y = np.meshgrid(c, c, indexing="ij")
        w = vorticity(g[..., 0], g[..., 1], box.lengths)
        errs.append(np.abs(w - 2 * k * np.cos(k * X) * np.cos(k * Y)).max())
    assert np.log2(errs[0] / errs[1]) == pytest.approx(2.0, abs=0.1)


@pytest.mark.nojit
def test_energy_balance_of_the_laminar_state():
    """u1 = χ/(νk²+μ) sin(k x2): <f·v> = ν Ω + μ u_rms² (Eq. 19) up to the O((kΔ)²) error of
    the central-difference vorticity."""
    chi, k, nu, mu, L = 1.75, 1047.2, 1.6e-6, 0.7, 0.042
    n = 672                                   # the paper's grid: twice as fine as Δl
    c = (np.arange(n) + 0.5) * L / n
    X, Y = np.meshgrid(c, c, indexing="ij")
    U = chi / (nu * k * k + mu)
    u, v = U * np.sin(k * Y), np.zeros_like(Y)
    eps_inj = float(np.mean(chi * np.sin(k * Y) * u))
    w = vorticity(u, v, (L, L))
    bal = energy_balance(eps_inj, nu, enstrophy(w), mu, u_rms(u, v))
    dx = L / n
    assert abs(bal["relative_residual"]) < 0.6 * (k * dx) ** 2 * nu * k * k / (nu * k * k + mu)
    assert abs(bal["relative_residual"]) < 2e-3
    # <sin²> = 1/2 up to k2 L = 43.982 not being exactly 14π
    assert bal["eps_inj"] == pytest.approx(chi * U / 2, rel=1e-5)


@pytest.mark.nojit
def test_time_average():
    t = np.linspace(0, 10, 101)
    avg, span = time_average(t, 2 * t, (3.0, 8.4))
    assert span == (3.0, 8.4) and avg == pytest.approx(2 * (3 + 8.4) / 2)
    assert time_average(t[:20], t[:20], (3.0, 8.4)) is None          # run too short
    avg, span = time_average(t[:60], t[:60], (3.0, 8.4))               # clipped to the run
    assert span == (3.0, pytest.approx(5.9)) and avg == pytest.approx((3 + 5.9) / 2)


@pytest.mark.nojit
@pytest.mark.parametrize("m", [1, 5, 17])
def test_single_mode_puts_a_squared_over_four_in_its_bin(m):
    n, L, A = 64, 0.042, 0.3
    c = np.arange(n) * L / n
    X, Y = np.meshgrid(c, c, indexing="ij")
    s = energy_spectrum(A * np.cos(2 * np.pi * m * X / L), np.zeros((n, n)), L)
    assert s.E[m] * s.dk == pytest.approx(A**2 / 4, rel=1e-12)
    others = np.delete(s.E, m)
    assert np.all(np.abs(others) < 1e-12 * s.E[m])


@pytest.mark.nojit
def test_parseval(rng):
    n, L = 48, 2.0
    u, v = rng.normal(size=(n, n)), rng.normal(size=(n, n))
    s = energy_spectrum(u, v, L)
    ke = 0.5 * np.mean((u - u.mean()) ** 2 + (v - v.mean()) ** 2)
    assert np.sum(s.E) * s.dk == pytest.approx(ke, rel=1e-12)
    r = s.resolved()
    assert r.k.max() <= s.nyquist and r.k.min() == s.dk


@pytest.mark.nojit
def test_the_mean_spectrum_is_the_time_average_of_the_energy(rng):
    """Snapshots at uneven times (a run's last one off the schedule): the mean spectrum with
    their times holds the trapezoidal time average of ½⟨|u|²⟩ that time_average gives, and
    for an energy linear in t exactly the energy at the middle of the span; the plain mean,
    which weighs the close pair twice, does not."""
    n, L = 32, 1.0
    t = np.array([0.0, 1.0, 2.0, 2.1])
    base = rng.normal(size=(2, n, n))
    amp = np.sqrt(1.0 + t)                           # energy ∝ 1 + t
    spectra = [energy_spectrum(a * base[0], a * base[1], L) for a in amp]
    energy = np.array([np.sum(s.E) * s.dk for s in spectra])
    avg, _ = time_average(t, energy, (0.0, 2.1))
    mean = mean_spectrum(spectra, t)
    assert np.sum(mean.E) * mean.dk == pytest.approx(avg, rel=1e-12)
    assert avg == pytest.approx(energy[0] * (1 + 1.05), rel=1e-12)
    plain = mean_spectrum(spectra)
    assert np.sum(plain.E) * plain.dk == pytest.approx(energy[0] * (1 + 5.1 / 4), rel=1e-12)
    with pytest.raises(ValueError, match="t must be 4 increasing times"):
        mean_spectrum(spectra, t[::-1])


def isotropic_field(rng, n, L, slope):
    """A divergence-free random field with E(k) ∝ k^slope (random phases, stream function)."""
    kk = np.fft.fftfreq(n, d=1.0 / n) * 2 * np.pi / L
    KX, KY = np.meshgrid(kk, kk, indexing="ij")
    K = np.hypot(KX, KY)
    K[0, 0] = 1.0
    # E(k) ~ |û|² k (annulus) and |û| = k |ψ̂|, so |ψ̂| ∝ k^((slope - 3)/2)
    psi_h = K ** ((slope - 3) / 2) * np.exp(2j * np.pi * rng.uniform(size=K.shape))
    psi_h[0, 0] = 0
    psi = np.real(np.fft.ifft2(psi_h))
    # u = -∂2 ψ, v = ∂1 ψ by spectral derivatives (they keep the slope exact)
    u = np.real(np.fft.ifft2(-1j * KY * np.fft.fft2(psi)))
    v = np.real(np.fft.ifft2(1j * KX * np.fft.fft2(psi)))
    return u, v


@pytest.mark.nojit
def test_fit_of_a_k_minus_3_field(rng):
    n, L = 256, 1.0
    u, v = isotropic_field(rng, n, L, -3.0)
    s = energy_spectrum(u, v, L).resolved()
    slope, err = fit_power_law(s.k, s.E, 4 * s.dk, 60 * s.dk)
    assert slope == pytest.approx(-3.0, abs=0.1)
    assert 0 < err < 0.1
    # compensated by its own law, E k^3 is flat: the fit's slope moves by exactly 3
    flat, flat_err = fit_power_law(s.k, s.compensated(-3.0), 4 * s.dk, 60 * s.dk)
    assert flat == pytest.approx(slope + 3.0, abs=1e-12) and flat_err == pytest.approx(err)
    with pytest.raises(ValueError, match="fewer than 3"):
        fit_power_law(s.k, s.E, 1e9, 2e9)
    with pytest.raises(ValueError, match="fewer than 3"):       # was numpy's LinAlgError
        fit_power_law([2.0, 2.0, 2.0, 2.0], [1.0, 2.0, 3.0, 4.0], 1.0, 3.0)
    with pytest.raises(ValueError, match=r"k and E must be 1D arrays of one length, got "
                                         r"\(4,\) and \(3,\)"):
        fit_power_law([1.0, 2.0, 3.0, 4.0], [1.0, 2.0, 3.0], 1.0, 3.0)


@pytest.mark.nojit
def test_bad_grids():
    with pytest.raises(ValueError, match="square"):
        energy_spectrum(np.zeros((4, 5)), np.zeros((4, 5)), 1.0)
    with pytest.raises(ValueError, match="one shape"):
        vorticity(np.zeros((4, 4)), np.zeros((4, 5)), (1, 1))
    with pytest.raises(ValueError, match=r"lengths must .* have shape \(2,\), got \(1,\)"):
        vorticity(np.zeros((4, 4)), np.zeros((4, 4)), [1.0])
    with pytest.raises(ValueError, match=r"lengths must be > 0 \(index 1 is -1\)"):
        vorticity(np.zeros((4, 4)), np.zeros((4, 4)), (1.0, -1.0))
    with pytest.raises(ValueError, match="at least 3 cells per axis"):
        vorticity(np.zeros((2, 4)), np.zeros((2, 4)), (1, 1))
    with pytest.raises(ValueError, match="unknown sampling method"):
        sample_grid(np.zeros((3, 2)) + 0.5, np.zeros((3, 2)), Box([1, 1]), 4, method="cubic")
    x3 = np.zeros((3, 2)) + 0.5
    for args, kw, why in [
            ((x3, np.zeros((3, 2)), Box([1, 1]), (4, 1)), {},
             r"grid shape must have at least 2 cells per axis, got \(4, 1\)"),
            ((x3, np.zeros((2, 2)), Box([1, 1]), 4), {},
             r"values must be finite with 3 rows, got shape \(2, 2\)"),
            ((x3, np.array([0.0, np.inf, 0.0]), Box([1, 1]), 4), {},
             r"values must be finite with 3 rows, got shape \(3,\)"),
            ((x3, np.zeros((3, 2)), Box([1, 1]), 4), {"method": "kernel", "m": 1.0},
             "kernel sampling needs the masses m and the support radius H"),
            ((x3, np.zeros(3), Box([1, 1]), 4), {"method": "kernel", "m": 1.0, "H": 0.3},
             r"kernel sampling averages velocity vectors \(N, dim\)")]:
        with pytest.raises(ValueError, match=f"^{why}$"):
            sample_grid(*args, **kw)
    with pytest.raises(ValueError, match="^t and values must be 1D arrays of one length$"):
        time_average([0.0, 1.0, 2.0], [1.0, 2.0], (0.0, 2.0))
    with pytest.raises(ValueError, match=r"L must be a finite box side > 0 \[m\], got -1.0"):
        energy_spectrum(np.zeros((4, 4)), np.zeros((4, 4)), -1.0)
    with pytest.raises(ValueError, match=r"u and v must have one shape, got \(4, 4\) and \(4, 5\)"):
        u_rms(np.zeros((4, 4)), np.zeros((4, 5)))
    with pytest.raises(ValueError, match="t and values must be finite"):
        time_average([0.0, 1.0, 2.0], [1.0, np.nan, 2.0], (0.0, 2.0))
    # each gave a number (NaN of an empty mean, with numpy's RuntimeWarning; a trapezoid of
    # negative weights, 0.5 over "(0, 1)" here; 0/0, a NaN) or took 2.5 cells for 2
    with pytest.raises(ValueError, match="u and v hold no grid points"):
        u_rms(np.zeros((0, 4)), np.zeros((0, 4)))
    with pytest.raises(ValueError, match="omega holds no grid points"):
        enstrophy(np.zeros(0))
    with pytest.raises(ValueError, match=r"t must not decrease \(t\[2\] = 1 s after "
                                         r"t\[1\] = 2 s\)"):
        time_average([0.0, 2.0, 1.0], [1.0, 2.0, 3.0], (0.0, 2.0))
    assert time_average([0.0, 1.0, 1.0, 2.0], [1.0, 1.0, 3.0, 3.0], (0.0, 2.0)) == (2.0, (0.0, 2.0))
    assert time_average([0.0, 1.0, 1.0, 2.0], [1.0, 1.0, 3.0, 3.0], (0.5, 1.5)) is None  # 0/0
    with pytest.raises(ValueError, match=r"grid shape must be whole numbers of cells, got "
                                         r"\[2.5, 4.0\]"):
        grid_points(Box([1, 1]), (2.5, 4.0))
    np.testing.assert_array_equal(grid_points(Box([1, 1]), (2.0, 4))[0][0], [0.25, 0.75])
