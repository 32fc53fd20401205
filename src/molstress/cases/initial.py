"""Initial particle states built from a configuration, and the measures of the flows that have
an analytic solution: the Taylor–Green vortex's decay and the Kolmogorov mode's amplitude."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .. import kernels
from ..analysis import sample_grid
from ..core.box import Box
from .synthetic import lattice


def taylor_green_velocity(x, box, U):
    """Velocities (N, 2) [m/s] of the Taylor–Green vortex at positions x (N, 2):
    u = -U cos kx sin ky, v = U sin kx cos ky with k = 2π/L (2D, on the first two axes)."""
    if box.dim != 2:
        raise ValueError("initial.velocity = taylor_green needs dim = 2")
    k = 2 * np.pi / box.lengths[0]
    v = np.zeros_like(x)
    v[:, 0] = -U * np.cos(k * x[:, 0]) * np.sin(k * x[:, 1])
    v[:, 1] = U * np.sin(k * x[:, 0]) * np.cos(k * x[:, 1])
    return v


def taylor_green_rate(nu, L, mu=0.0):
    """b = -(2νk² + μ) [1/s], k = 2π/L: the decay rate of the Taylor–Green vortex's amplitude
    U e^{bt} in a box of side L [m], with kinematic viscosity ν [m²/s] and Rayleigh drag μ
    [1/s] (Eq. 16 without forcing; the vortex is an eigenfunction of both)."""
    k = 2 * np.pi / L
    return -(2 * nu * k * k + mu)


def taylor_green_amplitude(U, nu, L, t, mu=0.0):
    """U e^{bt} [m/s] (b of ``taylor_green_rate``): the amplitude of the decaying Taylor–Green
    vortex at time t [s] (scalar or array), started with amplitude U [m/s]."""
    return U * np.exp(taylor_green_rate(nu, L, mu) * np.asarray(t))


def _project(v, e, m):
    """(a, off): the amplitude a of the velocities v (N, 2+) projected onto the field e (N, 2)
    by mass-weighted least squares (masses m (N,)), and the share of the velocity off it,
    rms |v - a e| / rms |a e| (mass weighted: the particle noise)."""
    w = m[:, None]
    vv = v[:, :2]
    a = float(np.sum(w * vv * e) / np.sum(w * e * e))
    off = float(np.sqrt(np.sum(w * (vv - a * e) ** 2) / np.sum(w * (a * e) ** 2)))
    return a, off


def taylor_green_mode(x, v, m, box):
    """(a, off): the amplitude a [m/s] of the velocities v (N, 2+) at x (N, 2+) projected onto
    the unit Taylor–Green field e (mass-weighted least squares over the particles, masses m
    (N,)), and the share of the velocity off that mode, rms |v - a e| / rms |a e| (mass
    weighted: the particle noise)."""
    return _project(v, taylor_green_velocity(x[:, :2], box, 1.0), m)


def taylor_green_kernel_error(x, v, m, box, a, n_ngb=32.0, kernel="wendland_c4"):
    """max|U| / max|U_a| - 1: the error of the largest kernel velocity of the particles.

    U is the kernel velocity of Eq. (4) of Okraschevski et al. (2021), the velocity of the
    kernel's fluid element, sampled on the grid twice as fine as the particles' mean spacing
    Δl (``sample_grid``'s kernel method, constant H from n_ngb and Δl). U_a is the same average
    of the exact field a e that the same particles would carry (a [m/s], e the unit
    Taylor–Green field at x). The kernel's smoothing and the particles' arrangement thus appear
    in both and cancel: particles that carry a e give 0, a velocity field scaled by (1 + ε)
    gives ε, and peculiar velocities at the particle scale (Eq. 5, the particles' noise) are
    mostly averaged out, where max|v| picks the noisiest particle.

    x, v: (N, 2+) [m], [m/s] (the first two axes are used); m: (N,) [kg]; box: the 2D box.
    """
    x, v = x[:, :2], v[:, :2]
    spacing = box.mean_spacing(x.shape[0])
    H = kernels.support_radius(n_ngb, spacing, 2)
    shape = [2 * int(round(L / spacing)) for L in box.lengths]
    ex = taylor_green_velocity(x, box, a)
    U, U_a = (sample_grid(x, w, box, shape, method="kernel", m=m, H=H, kernel=kernel)
              for w in (v, ex))
    return float(np.sqrt((U**2).sum(axis=-1)).max() / np.sqrt((U_a**2).sum(axis=-1)).max() - 1)


def taylor_green_errors(x, v, m, box, a, n_ngb=32.0, kernel="wendland_c4") -> dict:
    """The decay errors of one state of the Taylor–Green vortex against its analytic amplitude
    a [m/s] (``taylor_green_amplitude``), as fractions:

    - ``max_v``: max|v| / a - 1, the particles' largest speed (PySPH's metric, its L∞ error);
    - ``projected``: the amplitude of ``taylor_green_mode``, over a, minus 1;
    - ``kernel``: ``taylor_green_kernel_error``, the largest kernel velocity (Eq. 4);
    - ``noise``: the share of the velocity off the mode (``taylor_green_mode``'s).

    x, v: (N, 2+) [m], [m/s]; m: (N,) [kg]; box: the 2D box."""
    proj, noise = taylor_green_mode(x, v, m, box)
    return {"max_v": float(np.sqrt((v[:, :2] ** 2).sum(axis=1)).max() / a - 1),
            "projected": proj / a - 1,
            "kernel": taylor_green_kernel_error(x, v, m, box, a, n_ngb, kernel),
            "noise": noise}


def kolmogorov_mode(x, v, m, k2):
    """(A, off): ``taylor_green_mode`` for the Kolmogorov mode sin(k2 x2) e1 (k2 [1/m]): the
    amplitude A [m/s] of the velocities v (N, 2+) at x (N, 2+) by mass-weighted least squares
    (exact for any arrangement of particles that carry A sin(k2 x2) e1, where 2<v1 sin(k2 x2)>
    is exact only on a lattice), and the share of the velocity off that mode."""
    e = np.zeros((x.shape[0], 2))
    e[:, 0] = np.sin(k2 * x[:, 1])
    return _project(v, e, m)


VELOCITY_FIELDS = ("rest", "taylor_green", "kolmogorov")


def domain(cfg) -> tuple[Box, float]:
    """(box, H) of a configuration: the periodic box and H from N_NGB and Δl."""
    d = cfg.domain
    H = kernels.support_radius(cfg.kernel.n_ngb, cfg.lattice.spacing, d.dim)
    return Box(d.lengths, periodic=d.periodic), H


#: how far the neighbour number that the run's H holds at a snapshot's mean spacing may lie off
#: kernel.n_ngb (a factor either way) before a start from it is refused: the nearest spacing
#: that divides a box of 20 particles a side is within 2.5 %, 8 % in neighbours in 3D
SPACING_TOLERANCE = 1.25


def _check_spacing(cfg, box, n: int, path) -> None:
    """A ValueError unless lattice.spacing is about the mean spacing (V / n)^(1/dim) of the n
    particles a run starts from: H (constant, the guess of adaptive H) and the checks on it
    come from lattice.spacing, and a case's own spacing on a coarser snapshot (the 336²
    kolmogorov's 125 µm on GIZMO's 100²) gives kernels that hold their own particle alone,
    so the run blows up at its first step."""
    spacing = box.mean_spacing(n)
    ratio = (cfg.lattice.spacing / spacing) ** box.dim     # neighbours held / kernel.n_ngb
    if 1 / SPACING_TOLERANCE <= ratio <= SPACING_TOLERANCE:
        return
    held = ratio * cfg.kernel.n_ngb
    fit = box.lengths[0] / max(1, round(box.lengths[0] / spacing))      # divides the box
    raise ValueError(f"{path}: its {n} particles lie {spacing:.4g} m apart on average, not "
                     f"lattice.spacing = {cfg.lattice.spacing:g} m, from which H is set (H "
                     f"would hold {held:.3g} of them, not kernel.n_ngb = {cfg.kernel.n_ngb:g}); "
                     f"set lattice.spacing = {fit:.6g}")


def _from_snapshot(cfg, box, H):
    """(x, v, m, H, ids, t) of the snapshot named by ``initial.snapshot`` (checked against the
    box and lattice.spacing, ``_check_spacing``; its IDs, where it has them, must be unique).
    PySPH's output, which does not record its domain, is read in the configured box [0, L_a)
    (a periodic domain of PySPH's elsewhere folds into it as it is)."""
    from ..io import pysph
    from ..io.gizmo import BoxMismatch, read_snapshot, records_box

    path = Path(cfg.initial.snapshot)
    domain = [(0.0, L) for L in box.lengths]
    if path.is_file() and pysph.is_pysph(path):
        snap, whose = pysph.read_pysph(path, domain, box.periodic), "PySPH's"
    elif records_box(path):
        snap, whose = read_snapshot(path), None
    else:
        # GIZMO's header records BoxSize but not BOX_LONG_X/Y/Z: its own are read in this box
        try:
            snap, whose = read_snapshot(path, domain=domain), "GIZMO's"
        except BoxMismatch as exc:
            raise ValueError(f"{path}: a snapshot of GIZMO's (BoxSize {exc.box_size:g} m) "
                             f"that does not fit domain.lengths = {box.lengths.tolist()} m: "
                             f"{exc.reason}") from None
    if whose is not None:
        # the box is assumed, not read: the fluid must fill it at about its reference density
        fill = float(np.sum(snap.m)) / (cfg.fluid.rho_ref * box.volume)
        if abs(fill - 1.0) > 0.05:
            raise ValueError(f"{path}: its particles' mass fills {100 * fill:.3g} % of the box "
                             f"domain.lengths = {box.lengths.tolist()} m at fluid.rho_ref; is "
                             f"that {whose} box?")
    if snap.ids is not None:
        # GIZMO stops on a repeated ID too (test_id_uniqueness): the run's snapshots could not
        # tell those particles apart, and every comparison by ID would pair the wrong ones
        ids, counts = np.unique(snap.ids, return_counts=True)
        if ids.size != snap.ids.size:
            twice = ids[counts > 1]
            which = (f"ID {twice[0]}" if twice.size == 1 else
                     f"{twice.size} IDs, the smallest {twice[0]},")
            raise ValueError(f"{path}: its ParticleIDs are not unique ({which} more than once), "
                             "so they would not tell the run's particles apart; number them "
                             "1..N")
    if snap.box.dim != box.dim or not np.allclose(snap.box.lengths, box.lengths, rtol=1e-6):
        raise ValueError(f"{cfg.initial.snapshot}: its box {snap.box.lengths.tolist()} m "
                         f"({snap.box.dim}D) is not domain.lengths = {box.lengths.tolist()} m")
    _check_spacing(cfg, box, len(snap.m), path)
    # the snapshot's H is a starting guess for adaptive H; constant H is the lattice's
    adaptive = cfg.kernel.smoothing == "adaptive" and snap.H is not None
    Hs = snap.H.astype(float) if adaptive else np.full(len(snap.m), H)
    return (box.wrap(snap.x.astype(float)), snap.v.astype(float), snap.m.astype(float), Hs,
            snap.ids, float(snap.time))


def initial_state(cfg, start: bool = False):
    """(x, v, m, H, box) for ``cfg``: a cell-centred lattice (optionally jittered), masses
    ρ Δl^dim (ρ = ρ_ref, or for the Taylor–Green vortex the density of its analytic pressure
    through the Cole EOS), H from N_NGB and Δl, and the configured initial velocity; or the
    particles of ``initial.snapshot`` (then H is (N,): the snapshot's with adaptive
    smoothing). ``start`` appends what a run starts from besides: the particle IDs (the
    snapshot's, or None for the lattice) and the time t0 [s] (the snapshot's, as GIZMO starts
    from one, or 0)."""
    d = cfg.domain
    box, H = domain(cfg)
    if cfg.initial.snapshot:
        x, v, m, Hs, ids, t0 = _from_snapshot(cfg, box, H)
        return (x, v, m, Hs, box, ids, t0) if start else (x, v, m, Hs, box)
    dl = cfg.lattice.spacing
    counts = [int(round(L / dl)) for L in d.lengths]
    x = lattice(counts, box, jitter=cfg.lattice.jitter, seed=cfg.lattice.seed)
    U = cfg.initial.amplitude
    if cfg.initial.velocity == "rest":
        v = np.zeros_like(x)
    elif cfg.initial.velocity == "taylor_green":
        v = taylor_green_velocity(x, box, U)
    else:  # "kolmogorov": the laminar mode u1 = U sin(k2 x2)
        v = np.zeros_like(x)
        v[:, 0] = U * np.sin(cfg.forcing.k2 * x[:, 1])
    rho = np.full(x.shape[0], cfg.fluid.rho_ref)
    if cfg.initial.velocity == "taylor_green":
        # the analytic pressure p - p_ref = -(ρU²/4)(cos 2kx + cos 2ky) through the EOS: a
        # uniform density would start the vortex out of balance and send sound waves of
        # velocity ~ U²/(4 c_s) through it
        k = 2 * np.pi / box.lengths[0]
        dp = -0.25 * cfg.fluid.rho_ref * U**2 * (np.cos(2 * k * x[:, 0]) + np.cos(2 * k * x[:, 1]))
        rho += dp / cfg.fluid.c_s**2
    m = rho * dl**d.dim
    return (x, v, m, H, box, None, 0.0) if start else (x, v, m, H, box)
