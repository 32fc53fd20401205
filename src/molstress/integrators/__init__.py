"""Time integration: kick–drift–kick (velocity Verlet) and the time-step limits."""

from __future__ import annotations

import numpy as np


def time_step(H: float, signal_speed: float, nu: float, cfl: float, cfl_visc: float,
              fixed: float = 0.0) -> float:
    """Δt = min(C H / v_sig, C_ν H² / ν), or the fixed Δt when given   [s]."""
    if fixed > 0.0:
        return fixed
    dt = cfl * H / signal_speed
    if nu > 0.0:
        dt = min(dt, cfl_visc * H * H / nu)
    return dt


def kick_drift_kick(x3, v3, a3, ab3, dt, wrap, rates):
    """One second-order KDK step in place: v += a dt/2; x += ṽ dt; a = rates(...); v += a dt/2.

    ṽ = v (plain) or, with a transport velocity, ṽ = v + ab dt/2 (ab3 not None; Adami et al.
    2013). ``rates(x3, v_half, ṽ - v)`` returns (rho, p, a3, ab3) at the new positions;
    velocity-dependent terms (viscosity, drag) see the half-step velocity. Returns (rho, p).
    """
    v3 += 0.5 * dt * a3
    if ab3 is None:
        dv3 = np.zeros((1, 3))
        x3 += dt * v3
    else:
        dv3 = 0.5 * dt * ab3
        x3 += dt * (v3 + dv3)
    wrap(x3)
    rho, p, a_new, ab_new = rates(x3, v3, dv3)
    v3 += 0.5 * dt * a_new
    a3[...] = a_new
    if ab3 is not None:
        ab3[...] = ab_new
    return rho, p
