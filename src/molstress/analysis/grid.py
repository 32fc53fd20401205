"""Particle data on a Cartesian grid, and grid diagnostics (paper Sec. IV.B, Eqs. 18–20)."""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from ..core import validate
from ..core.box import Box


def grid_points(box: Box, shape) -> tuple[list[np.ndarray], np.ndarray]:
    """Cell-centred grid: per-axis coordinates and the points (prod(shape), dim) in C order."""
    given = np.broadcast_to(np.asarray(shape), (box.dim,))
    if not all(float(n).is_integer() for n in given.tolist()):     # tolist: Python numbers
        raise ValueError(f"grid shape must be whole numbers of cells, got {given.tolist()}")
    shape = tuple(int(n) for n in given)
    if any(n < 2 for n in shape):
        raise ValueError(f"grid shape must have at least 2 cells per axis, got {shape}")
    axes = [(np.arange(n) + 0.5) * (L / n) for n, L in zip(shape, box.lengths, strict=True)]
    pts = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, box.dim)
    return axes, pts


def sample_grid(x, v, box: Box, shape, method: str = "nearest", m=None, H=None,
                kernel: str = "wendland_c4") -> np.ndarray:
    """Velocities (or any per-particle vectors) ``v`` sampled on a cell-centred grid.

    x: (N, dim) m; v: (N, dim) (or (N,)); shape: cells per axis. method "nearest" takes the
    value of the nearest particle (across the faces of periodic axes; the paper's choice on a
    grid twice as fine as Δl); "kernel" is the mass-weighted Shepard average Σ m v W / Σ m W
    (the kernel velocity of Eq. 4), which needs the masses m and the support radius H.
    Returns an array of shape (*shape, dim) (or (*shape,) for scalar input), indexed [i1, i2, ...].
    """
    validate.check_box(box)
    x = validate.inside("x", validate.vectors("x", x, box.dim), box)
    vals = np.asarray(v, dtype=np.float64)
    scalar = vals.ndim == 1
    vals2 = vals[:, None] if scalar else vals
    if vals2.shape[0] != x.shape[0] or not np.all(np.isfinite(vals2)):
        raise ValueError(f"values must be finite with {x.shape[0]} rows, got shape {vals.shape}")
    axes, pts = grid_points(box, shape)
    gshape = tuple(a.size for a in axes)
    if method == "nearest":
        # an open axis is one of period 3 L: x in [0, L] is inside it, and no image (at 2 L
        # or more) is nearer than a point of the box (at L or less)
        _, idx = cKDTree(x, boxsize=np.where(box.periodic, 1.0, 3.0) * box.lengths).query(pts)
        out = vals2[idx]
    elif method == "kernel":
        from .fields import kernel_fields

        if m is None or H is None:
            raise ValueError("kernel sampling needs the masses m and the support radius H")
        if vals2.shape[1] != box.dim:
            raise ValueError("kernel sampling averages velocity vectors (N, dim)")
        out = kernel_fields(x, vals2, m, H, box, kernel=kernel, points=pts).U
    else:
        raise ValueError(f"unknown sampling method {method!r}; choose nearest or kernel")
    out = out.reshape(*gshape, vals2.shape[1])
    return out[..., 0] if scalar else out


def vorticity(u: np.ndarray, v: np.ndarray, lengths) -> np.ndarray:
    """ω = ∂1 v2 - ∂2 v1 on a doubly periodic grid by second-order central differences   [1/s].

    u, v: (n1, n2) velocity components indexed [i1, i2]; lengths (L1, L2) m.
    """
    u, v = np.asarray(u, dtype=np.float64), np.asarray(v, dtype=np.float64)
    if u.ndim != 2 or u.shape != v.shape:
        raise ValueError(f"u and v must be 2D arrays of one shape, got {u.shape} and {v.shape}")
    if min(u.shape) < 3:
        # a central difference needs two neighbours besides the point: on 2 cells both are
        # the one other cell and ω would be 0 whatever the flow
        raise ValueError(f"the grid needs at least 3 cells per axis, got {u.shape}")
    L = validate.positive("lengths", lengths, 2)
    d1 = L[0] / u.shape[0]
    d2 = L[1] / u.shape[1]
    dv1 = (np.roll(v, -1, axis=0) - np.roll(v, 1, axis=0)) / (2 * d1)
    du2 = (np.roll(u, -1, axis=1) - np.roll(u, 1, axis=1)) / (2 * d2)
    return dv1 - du2


def u_rms(u: np.ndarray, v: np.ndarray) -> float:
    """sqrt of the area mean of |v|² on a uniform grid (Eq. 18, before the time average)  [m/s]."""
    u, v = np.asarray(u, dtype=np.float64), np.asarray(v, dtype=np.float64)
    if u.shape != v.shape:
        raise ValueError(f"u and v must have one shape, got {u.shape} and {v.shape}")
    if u.size == 0:                         # numpy's mean of nothing: NaN and a warning
        raise ValueError("u and v hold no grid points")
    return float(np.sqrt(np.mean(u**2 + v**2)))


def enstrophy(omega: np.ndarray) -> float:
    """Area mean of ω² on a uniform grid (Eq. 20, before the time average)   [1/s²]."""
    omega = np.asarray(omega, dtype=np.float64)
    if omega.size == 0:
        raise ValueError("omega holds no grid points")
    return float(np.mean(omega**2))


def time_average(t, values, interval=(3.0, 8.4)) -> tuple[float, tuple[float, float]] | None:
    """Trapezoidal time average of ``values`` over ``interval`` clipped to the samples.

    Returns (average, (t_start, t_end)) or None when the samples do not reach into the interval
    (fewer than two samples, or two times, inside it). t must not decrease.
    """
    t = np.asarray(t, dtype=np.float64)
    y = np.asarray(values, dtype=np.float64)
    if t.shape != y.shape or t.ndim != 1:
        raise ValueError("t and values must be 1D arrays of one length")
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(y))):
        raise ValueError("t and values must be finite")
    if np.any(np.diff(t) < 0):       # the trapezoid's weights would be negative
        i = int(np.argmax(np.diff(t) < 0))
        raise ValueError(f"t must not decrease (t[{i + 1}] = {t[i + 1]:g} s after "
                         f"t[{i}] = {t[i]:g} s)")
    lo, hi = float(interval[0]), float(interval[1])
    inside = (t >= lo) & (t <= hi)
    ts = t[inside]
    if ts.size < 2 or ts[-1] == ts[0]:          # no span to average over (0/0 of the weights)
        return None
    return float(trapezoid_weights(ts) @ y[inside]), (float(ts[0]), float(ts[-1]))


def trapezoid_weights(t: np.ndarray) -> np.ndarray:
    """Weights w (n,) of the trapezoidal time average over [t_0, t_n] of samples at the
    increasing times t (n,) [s], n >= 2: Σ w_i y_i, Σ w_i = 1."""
    w = np.zeros(t.size)
    w[1:] += 0.5 * np.diff(t)
    w[:-1] += 0.5 * np.diff(t)
    return w / (t[-1] - t[0])


def energy_balance(eps_inj: float, nu: float, Omega: float, mu: float, urms: float) -> dict:
    """Eq. (19): ε_inj = ν Ω + μ u_rms²; returns the three terms and the residual   [W/kg]."""
    eps_nu = nu * Omega
    eps_r = mu * urms**2
    return {"eps_inj": eps_inj, "eps_nu": eps_nu, "eps_rayleigh": eps_r,
            "residual": eps_inj - eps_nu - eps_r,
            "relative_residual": (eps_inj - eps_nu - eps_r) / eps_inj if eps_inj else float("nan")}
