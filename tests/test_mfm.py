"""The meshless finite-mass scheme: face terms, exact properties of the rates, laminar
Kolmogorov and the comparison with GIZMO's own MFM on the same initial condition."""

import numpy as np
import pytest

from molstress import config
from molstress.cases.initial import (initial_state, kolmogorov_mode, taylor_green_kernel_error,
                                     taylor_green_mode)
from molstress.core.box import Box, pad3, padded_box
from molstress.physics._riemann import cell_limiter, hllc_pressure, pair_limiter
from molstress.schemes import mfm
from molstress.schemes.mfm import LIMITERS, _loops
from molstress.simulation import Simulation, _Lists

from .conftest import gizmo_snapshot, needs_jit, scheme_rates


def tgv(*sets):
    return config.load("taylor-green", ["lattice.spacing=0.05", "scheme.name=mfm",
                                        "output.progress=false", *sets])


def rates_of(cfg, v=None, H=None):
    """(rho, p, a3, vsig, m, x) of the initial set of ``cfg`` with velocities v (default: its
    own)."""
    x, v0, m, H0, box = initial_state(cfg)
    Hs = np.full(len(m), H0) if H is None else H
    rho, p, a3, _, vsig = scheme_rates(cfg, x, v0 if v is None else v, m, Hs, box)
    return rho, p, a3, vsig, m, x, Hs


# -- face terms -------------------------------------------------------------------------------

@pytest.mark.nojit
def test_hllc_equal_states_and_mirror_symmetry():
    assert hllc_pressure(1000.0, 400.0, 0.3, 1000.0, 400.0, 0.3, 2.0, 1.0) == \
        pytest.approx(400.0, rel=1e-14)
    rng = np.random.default_rng(1)
    for _ in range(50):
        rL, rR = rng.uniform(990, 1010, 2)
        pL, pR = 400 + 4 * (rL - 1000), 400 + 4 * (rR - 1000)
        uL, uR = rng.normal(0, 0.3, 2)
        P = hllc_pressure(rL, pL, uL, rR, pR, uR, 2.0, 1.0)
        # the mirrored problem (R on the left, velocities reversed) has the same star pressure
        assert hllc_pressure(rR, pR, -uR, rL, pL, -uL, 2.0, 1.0) == pytest.approx(P, rel=1e-13)
        # Galilean invariance
        assert hllc_pressure(rL, pL, uL + 0.7, rR, pR, uR + 0.7, 2.0, 1.0) == \
            pytest.approx(P, rel=1e-12)
        # equal densities: in expansion (u_L <= u_R) the wave speeds are u_L - c and u_R + c
        # and P* is the linearised (acoustic) star pressure; in compression Davis' speeds are
        # faster and P* exceeds it
        acoustic = 0.5 * (pL + pL) - 0.5 * rL * 2.0 * (uR - uL)
        P_eq = hllc_pressure(rL, pL, uL, rL, pL, uR, 2.0, 1.0)
        if uL <= uR:
            assert P_eq == pytest.approx(acoustic, rel=1e-13)
        else:
            assert P_eq > acoustic


@pytest.mark.nojit
def test_low_mach_correction_scales_the_upwind_term():
    """With z < 1 the velocity jump enters P* scaled by z: for equal densities in expansion
    P* = p̄ - z ρ c (u_R - u_L)/2 exactly; in general the upwind part P* - p̄ shrinks about
    z-fold for small jumps, and P* stays Galilean invariant and mirror-symmetric."""
    rng = np.random.default_rng(3)
    for _ in range(50):
        rL, rR = rng.uniform(990, 1010, 2)
        pL, pR = 400 + 4 * (rL - 1000), 400 + 4 * (rR - 1000)
        uL, uR = rng.normal(0, 0.03, 2)
        z = rng.uniform(0.05, 0.9)
        lo, hi = min(uL, uR), max(uL, uR)
        P = hllc_pressure(rL, pL, lo, rL, pL, hi, 2.0, z)
        assert P == pytest.approx(pL - 0.5 * z * rL * 2.0 * (hi - lo), rel=1e-13)
        P_full = hllc_pressure(rL, pL, uL, rR, pR, uR, 2.0, 1.0)
        P_low = hllc_pressure(rL, pL, uL, rR, pR, uR, 2.0, z)
        upwind = -0.5 * 1000.0 * 2.0 * (uR - uL)       # the jump's part of P* at z = 1
        assert P_low - P_full == pytest.approx((z - 1) * upwind, rel=0.05)
        assert hllc_pressure(rR, pR, -uR, rL, pL, -uL, 2.0, z) == pytest.approx(P_low, rel=1e-13)
        assert hllc_pressure(rL, pL, uL + 0.7, rR, pR, uR + 0.7, 2.0, z) == \
            pytest.approx(P_low, rel=1e-12)


@pytest.mark.nojit
def test_hllc_falls_back_on_a_negative_reconstructed_density():
    P = hllc_pressure(-1.0, 400.0, 0.0, 1000.0, 404.0, 0.0, 2.0, 1.0)
    assert np.isfinite(P) and P == pytest.approx(402.0)


@pytest.mark.nojit
def test_pair_limiter_keeps_the_face_value_near_the_pair():
    std = LIMITERS["standard"][3:]
    # a value inside [q_i, q_j] near the linear interpolant passes
    assert pair_limiter(1.5, 1.0, 2.0, 0.5, *std) == 1.5
    # an overshoot beyond the interpolant + 3/8 |Δq| is clipped to it
    assert pair_limiter(3.0, 1.0, 2.0, 0.5, *std) == pytest.approx(1.875)
    # an undershoot below q_min - |Δq|/2 is clipped to it
    assert pair_limiter(-5.0, 1.0, 2.0, 0.5, *std) == pytest.approx(0.5)
    # a positive value is not pushed through zero
    assert pair_limiter(-5.0, 0.1, 2.0, 0.5, *std) > 0
    assert pair_limiter(7.0, 3.0, 3.0, 0.5, *std) == 3.0
    # GIZMO's aggressive limiters: 0.4 |Δq| past the interpolant, 3/4 |Δq| outside the pair
    agg = LIMITERS["aggressive"][3:]
    assert pair_limiter(3.0, 1.0, 2.0, 0.5, *agg) == pytest.approx(1.9)
    assert pair_limiter(-5.0, 1.0, 2.0, 0.5, *agg) == pytest.approx(0.25)
    # the conservative ones: no further than the interpolant, never outside [q_i, q_j]
    con = LIMITERS["conservative"][3:]
    assert pair_limiter(3.0, 1.0, 2.0, 0.5, *con) == 1.5
    assert pair_limiter(0.5, 1.0, 2.0, 0.5, *con) == 1.0
    # from the larger side the bands mirror
    assert pair_limiter(-3.0, 2.0, 1.0, 0.5, *std) == pytest.approx(1.125)
    assert pair_limiter(9.0, 2.0, 1.0, 0.5, *std) == pytest.approx(2.5)


@pytest.mark.nojit
def test_cell_limiter_scales_overshooting_gradients_only():
    # reconstruction to alim H = 0.25 reaches 0.25 |g|; the neighbours span ±1
    assert cell_limiter(2.0, 1.0, -1.0, 0.25, 1.0, 0.0) == 1.0
    assert cell_limiter(8.0, 1.0, -0.5, 0.25, 1.0, 0.0) == pytest.approx(0.5 / 2.0)
    assert cell_limiter(0.0, 0.0, 0.0, 0.25, 1.0, 0.0) == 1.0


# -- exact properties of the rates --------------------------------------------------------------

@pytest.mark.nojit
@pytest.mark.parametrize("kernel, dim", [("wendland_c4", 2), ("cubic_spline", 2),
                                         ("wendland_c4", 3), ("quintic_spline", 3)])
def test_gradients_of_linear_fields_are_exact_on_an_irregular_set(kernel, dim):
    """∇ρ, ∇p, ∇v and the viscous stress of linear fields, exact to round-off on a jittered
    set, with GIZMO's standard cell limiter on (it must leave linear fields alone); the
    Wendland rows run vectorised, the splines through the general kernel loop."""
    sets = [f"kernel.name={kernel}", "lattice.jitter=0.35", "lattice.seed=4"]
    if dim == 3:
        sets += ["domain.dim=3", "domain.lengths=[1.0, 1.0, 1.0]", "lattice.spacing=0.1",
                 "initial.velocity=rest"]
    cfg = tgv(*sets)
    x, _, m, H, box = initial_state(cfg)
    n = len(m)
    x3 = pad3(x)
    nl, _ = _Lists(0.0, box).get(x3, H)
    lengths3, periodic3 = padded_box(box)
    scheme = mfm.MFM(cfg)
    rng = np.random.default_rng(dim)
    G = rng.normal(size=(dim, dim))
    g_r, g_q = rng.normal(size=dim), rng.normal(size=dim)
    # a linear field unwrapped about each particle: f_j - f_i = g · x_ji holds for the minimum
    # image, so use the local linear field f = g · x with x relative to the box centre and only
    # test particles whose neighbourhoods do not straddle the periodic seam
    c = x - 0.5
    rho = 1.0 + 0.1 * c @ g_r
    p = 3.0 + c @ g_q
    v3 = pad3(c @ G.T)
    B, g_v, Pi = np.empty((n, 3, 3)), np.empty((n, 3, 3)), np.empty((n, 3, 3))
    g_rho, g_p, cond = np.empty((n, 3)), np.empty((n, 3)), np.empty(n)
    _loops.gradients(x3, v3, rho, p, np.full(n, H), nl.offsets, nl.indices, lengths3, periodic3,
                     dim, scheme.sigma, scheme.table, scheme.cell_limiter, 1.0, B, g_rho, g_p,
                     g_v, Pi, cond)
    inner = np.all(np.abs(c) < 0.5 - H, axis=1)
    k = inner.sum()
    assert k > (50 if dim == 2 else 20)
    np.testing.assert_allclose(g_rho[inner, :dim], np.broadcast_to(0.1 * g_r, (k, dim)),
                               atol=1e-12)
    np.testing.assert_allclose(g_p[inner, :dim], np.broadcast_to(g_q, (k, dim)), atol=1e-12)
    np.testing.assert_allclose(g_v[inner, :dim, :dim], np.broadcast_to(G, (k, dim, dim)),
                               atol=1e-12)
    assert np.all(cond[inner] < 10)
    # the viscous stress of a linear field: η (G + G^T) - (2η/d) tr(G) I
    S = (G + G.T) - 2.0 / dim * np.trace(G) * np.eye(dim)
    np.testing.assert_allclose(Pi[inner, :dim, :dim], np.broadcast_to(S, (k, dim, dim)),
                               atol=1e-11)


@pytest.mark.nojit
@pytest.mark.parametrize("smoothing, low_mach", [("constant", 1.0), ("adaptive", 1.0),
                                                 ("constant", 0.1)])
def test_faces_are_antisymmetric_so_momentum_is_conserved(smoothing, low_mach):
    """Σ_i m_i a_i = -Σ_ij F_ij = 0 to round-off for random velocities on a jittered set (any
    asymmetry of A_ij, P* or the viscous face stress would show)."""
    cfg = tgv("lattice.jitter=0.3", f"kernel.smoothing={smoothing}", "fluid.nu=0.05",
              f"scheme.low_mach={low_mach}")
    x, _, m, H, box = initial_state(cfg)
    rng = np.random.default_rng(7)
    v = rng.normal(0, 0.5, x.shape)
    rho, p, a3, vsig, m, x, Hs = rates_of(cfg, v=v)
    if smoothing == "adaptive":
        assert np.ptp(Hs) > 0.05 * Hs.mean()
    F = m[:, None] * a3
    np.testing.assert_allclose(F.sum(axis=0), 0.0, atol=1e-14 * np.abs(F).sum())
    assert np.abs(F).max() > 0.1


@needs_jit
@pytest.mark.parametrize("low_mach", [1.0, 0.1])
def test_uniform_flow_changes_nothing_on_a_perturbed_lattice(tmp_path, low_mach):
    """Galilean invariance: a uniform velocity added to a perturbed lattice changes no
    acceleration beyond round-off (the Riemann problem sees only relative motion, the viscous
    stress only gradients); run for 40 steps the velocity deviations stay at round-off."""
    lm = f"scheme.low_mach={low_mach}"
    cfg = tgv("lattice.jitter=0.25", "initial.velocity=rest", "fluid.nu=0.05", lm)
    x, _, m, H, box = initial_state(cfg)
    U = np.array([0.4, -0.25])
    rest = rates_of(cfg, v=np.zeros_like(x))[2]
    moving = rates_of(cfg, v=np.broadcast_to(U, x.shape).copy())[2]
    np.testing.assert_allclose(moving, rest, atol=1e-12 * np.abs(rest).max())
    # and over 40 steps of a run (fixed Δt, so both runs take the same steps)
    runs = []
    for name, u in (("rest", np.zeros(2)), ("moving", U)):
        c = tgv("lattice.jitter=0.25", "initial.velocity=rest", "time.dt=1e-3", lm,
                "output.snapshot_interval=0", f'output.dir="{tmp_path / name}"')
        sim = Simulation(c, tmp_path / name)
        sim.state.v3[:, :2] += u
        runs.append(sim.run(max_steps=40, progress=False).state)
    dv = runs[1].v3[:, :2] - U - runs[0].v3[:, :2]
    assert np.abs(dv).max() < 1e-12
    assert np.abs(runs[0].v3).max() > 1e-6      # the perturbed lattice does move


@needs_jit
@pytest.mark.parametrize("smoothing", ["constant", "adaptive"])
def test_uniform_pressure_gives_no_acceleration_on_the_lattice(smoothing):
    """On the lattice the faces of each particle close (Σ_j A_ij = 0) and a uniform pressure
    exerts no force beyond round-off. (On a 25 % perturbed lattice Σ_j A_ij does not vanish:
    p_ref Σ_j A_ij / m_i is about 0.5 p_ref/(ρ Δl); MFM, like GIZMO's, is not zeroth-order
    exact on irregular sets.)"""
    cfg = tgv("fluid.c_s=1e-9", "fluid.p_ref=1.0", f"kernel.smoothing={smoothing}",
              "fluid.nu=0", "initial.velocity=rest")
    rho, p, a3, vsig, m, x, Hs = rates_of(cfg, v=np.zeros((400, 2)))
    np.testing.assert_array_equal(p, p[0])
    assert np.abs(a3).max() < 1e-13 * p[0] / (rho[0] * 0.05)


@needs_jit
@pytest.mark.parametrize("scheme", ["mfm", "wcsph"])
def test_adaptive_H_meets_the_neighbour_number(scheme):
    """Both schemes' adaptive H is GIZMO's rule, as analysis.adaptive_H solves it; with equal
    masses ρ_i = m N_eff / (π H_i²) in 2D."""
    from molstress.analysis import adaptive_H

    cfg = tgv("lattice.jitter=0.3", "kernel.smoothing=adaptive", "initial.velocity=rest",
              f"scheme.name={scheme}")
    rho, p, a3, vsig, m, x, Hs = rates_of(cfg)
    x0, _, _, _, box = initial_state(cfg)
    np.testing.assert_allclose(Hs, adaptive_H(x0, box, 32.0), rtol=1e-7)
    np.testing.assert_allclose(rho * (Hs**2) * np.pi / m, 32.0, rtol=1e-7)


# -- flows ------------------------------------------------------------------------------------

@needs_jit
def test_laminar_kolmogorov_amplitude(tmp_path):
    """From rest to the laminar profile u1 = χ/(νk²+μ) sin(k x2): Table I fluid, forcing and k2
    at Δl = 125 µm in a box of one wavelength (48 x 48). MFM's numerical viscosity at this
    resolution (≈ 2.6e-7 m²/s, see the closing note) would be 12 % of νk² + μ with Table I's
    drag; μ = 25 1/s makes it ≈ 1 % and spins the flow up by t = 0.25 s (e^{-λt} = 0.1 %)."""
    cfg = config.load("kolmogorov-laminar", [
        "scheme.name=mfm", "forcing.chi=1.75", "forcing.mu=25", "time.t_end=0.25",
        f'output.dir="{tmp_path}"', "output.progress=false", "output.snapshot_interval=0"])
    res = Simulation(cfg, tmp_path).run(progress=False)
    s = res.state
    k, lam = cfg.forcing.k2, cfg.fluid.nu * cfg.forcing.k2**2 + cfg.forcing.mu
    A = kolmogorov_mode(s.x3, s.v3, s.m, k)[0]
    assert A == pytest.approx(cfg.forcing.chi / lam, rel=0.02)
    fit = A * np.sin(k * s.x3[:, 1])
    assert np.sqrt(np.mean((s.v3[:, 0] - fit) ** 2)) < 0.02 * abs(A)
    assert np.sqrt(np.mean(s.v3[:, 1] ** 2)) < 0.01 * abs(A)
    np.testing.assert_array_equal(s.m, s.m[0])            # no mass crosses a face


@needs_jit
@pytest.mark.parametrize("nu", [0.01, 0.1])
def test_taylor_green_decays_at_the_viscous_rate_until_the_lattice_breaks_up(tmp_path, nu):
    """Taylor–Green (Re = 100 and 10) on 64 x 64 to t = 0.06 s, before the stretched lattice
    breaks up at the hyperbolic points (t ≈ 0.1, see benchmarks/taylor_green_error.py): the
    amplitude projected onto the vortex decays at 2νk² and the velocities stay the vortex.
    Measured: the rate 0.96 % (Re = 100) and 1.13 % (Re = 10) slow, 0.7 % and 0.6 % of the
    velocity off the mode; a viscous stress off by a factor, or a pressure that did not hold
    the vortex together, misses both by far."""
    cfg = config.load("taylor-green", [
        "lattice.spacing=0.015625", "scheme.name=mfm", f"fluid.nu={nu}", "time.t_end=0.06",
        f'output.dir="{tmp_path}"', "output.progress=false", "output.snapshot_interval=0"])
    s = Simulation(cfg, tmp_path).run(progress=False).state
    amp, off = taylor_green_mode(s.x3, s.v3, s.m, Box(cfg.domain.lengths))
    rate = -np.log(amp / cfg.initial.amplitude) / s.t
    assert rate == pytest.approx(2 * nu * (2 * np.pi) ** 2, rel=0.025)
    assert off < 0.02


@pytest.mark.slow
def test_taylor_green_with_the_low_mach_correction(tmp_path):
    """Taylor–Green at Re = 100 on 100 x 100 to t = 2 (make validate), past the lattice's
    break-up: with the Riemann problems' velocity jumps scaled by M = 0.1 the amplitude projected
    onto the vortex stays within 1 % of U e^{-2νk²t} (measured -0.58 %; GIZMO's solver, M = 1,
    loses 4.84 %), and so does the largest kernel velocity U (Eq. 4) on the grid twice as fine,
    against the same average of the exact field (-0.26 %; M = 1: -5.45 %). The particles' own
    max|v| is not asserted: it carries their peculiar velocities (4.6 % of the velocity off the
    mode at t = 2), +1.8 % here."""
    cfg = config.load("taylor-green", [
        "lattice.spacing=0.01", "scheme.name=mfm", "scheme.low_mach=0.1",
        f'output.dir="{tmp_path}"', "output.progress=false", "output.snapshot_interval=0"])
    s = Simulation(cfg, tmp_path).run(progress=False).state
    box = Box(cfg.domain.lengths)
    amp, off = taylor_green_mode(s.x3, s.v3, s.m, box)
    decay = cfg.initial.amplitude * np.exp(-2 * cfg.fluid.nu * (2 * np.pi) ** 2 * s.t)
    assert s.t == pytest.approx(2.0)
    assert amp == pytest.approx(decay, rel=0.01)
    assert abs(taylor_green_kernel_error(s.x3, s.v3, s.m, box, decay)) < 0.01
    assert off < 0.08


def free_mode_nu_eff(out, *sets):
    """(ν_eff, ν) of the free Kolmogorov mode u1 = A sin(k2 x2) of the Table I fluid at
    Δl = 420 µm over 10 ms, from ln(A0/A) = ν_eff k2² t (benchmarks/numerical_viscosity.py
    fits 20 ms)."""
    base = config.load("kolmogorov")
    A0 = base.forcing.chi / (base.fluid.nu * base.forcing.k2**2 + base.forcing.mu)
    cfg = config.load("kolmogorov", [
        "scheme.name=mfm", "lattice.spacing=420e-6", "initial.velocity=kolmogorov",
        f"initial.amplitude={A0!r}", "forcing.chi=0", "forcing.mu=0", "time.t_end=0.01",
        f'output.dir="{out}"', "output.progress=false", "output.snapshot_interval=0", *sets])
    s = Simulation(cfg, out).run(progress=False).state
    k = cfg.forcing.k2
    A = kolmogorov_mode(s.x3, s.v3, s.m, k)[0]
    return np.log(A0 / A) / (k * k * s.t), cfg.fluid.nu


@pytest.fixture(scope="module")
def standard_free_mode(tmp_path_factory):
    """``free_mode_nu_eff`` with GIZMO's standard limiters and solver, run once for the tests
    that compare against it."""
    return free_mode_nu_eff(tmp_path_factory.mktemp("standard"))


@needs_jit
def test_conservative_limiters_are_more_dissipative(tmp_path, standard_free_mode):
    """GIZMO's conservative limiters (no overshoot at faces) damp the free Kolmogorov mode at
    Δl = 420 µm far more than its standard ones: ν_eff ≈ 16 ν against 5.8 ν over 20 ms (see the
    closing note)."""
    standard, nu = standard_free_mode
    conservative, _ = free_mode_nu_eff(tmp_path / "conservative",
                                       'scheme.slope_limiter="conservative"')
    assert 3 * nu < standard < 9 * nu
    assert conservative > 2 * standard


@needs_jit
def test_low_mach_correction_cuts_the_numerical_viscosity(tmp_path, standard_free_mode):
    """The free Kolmogorov mode's numerical viscosity ν_eff - ν comes from the Riemann
    solver's upwind term (the limiters leave jumps at the faces): with the velocity jumps
    scaled by M = 0.1 it falls about tenfold (20 ms fits: 5.82 ν to 0.49 ν), and the scheme
    does not turn anti-dissipative."""
    standard, nu = standard_free_mode
    low, _ = free_mode_nu_eff(tmp_path / "low", "scheme.low_mach=0.1")
    assert nu < low < nu + 0.15 * (standard - nu)


@needs_jit
def test_against_gizmo_on_its_own_initial_condition(tmp_path):
    """GIZMO's MFM (same kernel, N_NGB, EOS and ν) decays the mode of snapshot_000 from 0.7127
    to 0.6330 m/s in 0.01 s (snapshot_002). Ours from the same particles: within 0.5 % in
    amplitude and 0.5 % of it in the rms velocity difference, particle by particle (measured
    -0.08 % and 0.06 %, positions 0.005 Δl apart in rms)."""
    from molstress.io import read_snapshot

    s0, s2 = gizmo_snapshot("snapshot_000.hdf5"), gizmo_snapshot("snapshot_002.hdf5")
    cfg = config.load("kolmogorov", [
        "lattice.spacing=420e-6", "scheme.name=mfm", "kernel.smoothing=adaptive",
        f'initial.snapshot="{s0}"', "forcing.chi=0", "forcing.mu=0", "time.t_end=0.01",
        f'output.dir="{tmp_path}"', "output.progress=false", "output.snapshot_interval=0.01"])
    sim = Simulation(cfg, tmp_path)
    g0 = read_snapshot(s0)
    np.testing.assert_allclose(sim.state.rho, g0.rho, rtol=1e-5)   # GIZMO's density pass
    res = sim.run(progress=False)
    ours = read_snapshot(tmp_path / "snapshot_001.hdf5")
    gz = read_snapshot(s2)
    k = cfg.forcing.k2

    def amp(s):
        return kolmogorov_mode(s.x, s.v, s.m, k)[0]

    assert amp(g0) == pytest.approx(0.7127, abs=1e-4)
    assert amp(ours) == pytest.approx(amp(gz), rel=0.005)
    oa, og = np.argsort(ours.ids), np.argsort(gz.ids)
    np.testing.assert_array_equal(ours.ids[oa], gz.ids[og])
    dv = ours.v[oa] - gz.v[og]
    assert np.sqrt(np.mean(np.sum(dv**2, axis=1))) < 0.005 * amp(gz)
    dx = ours.box.minimum_image(ours.x[oa] - gz.x[og])
    assert np.sqrt(np.mean(np.sum(dx**2, axis=1))) < 0.05 * cfg.lattice.spacing
    assert res.finished
