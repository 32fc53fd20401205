"""Time integration: kick–drift–kick (velocity Verlet) and the time-step limits."""

from __future__ import annotations

import numpy as np

from . import _kdk


def time_step(crossing: float, H: float, nu: float, cfl: float, cfl_visc: float,
              fixed: float = 0.0) -> float:
    """Δt = min(C t_cross, C_ν H² / ν), or the fixed Δt when given   [s]. crossing: the
    scheme's smallest signal crossing time H / v_sig [s]; H: the smallest support radius [m]."""
    if fixed > 0.0:
        return fixed
    dt = cfl * crossing
    if nu > 0.0:
        dt = min(dt, cfl_visc * H * H / nu)
    return dt


def max_speed(v3: np.ndarray) -> float:
    """max_i |v_i| [m/s] of padded (N, 3) velocities."""
    return float(_kdk.max_speed(v3))


def kick_drift_kick(x3, v3, a3, ab3, dt, wrap, rates, rho, p):
    """One second-order KDK step: v += a dt/2; x += ṽ dt; a = rates(...); v += a dt/2.

    ṽ = v (plain) or, with a transport velocity, ṽ = v + ab dt/2 (ab3 not None; Adami et al.
    2013). ``rates(x3, v_half, ṽ - v, rho, p, dt)`` returns the scheme's rates (with fields
    a3, ab3) at the new positions; velocity-dependent terms (viscosity, drag) see the half-step
    velocity, and a density (or pressure) integrated in time advances from ``rho`` (``p``)
    with the rate at the half-step velocity, ρ^{n+1} = ρ^n + dt ρ̇(x^{n+1}, v^{n+1/2}) (the
    staggered leapfrog of the acoustic system: v and ρ a half step apart). Returns those
    rates, whose a3 and ab3 the caller keeps as the state's (x3 and v3 are advanced in place;
    a3 and ab3 are not written: the rates' new arrays replace them, no copy).
    """
    if ab3 is None:
        dv3 = np.zeros((1, 3))      # ṽ - v: none (read by no loop)
        _kdk.kick_drift(x3, v3, a3, 0.5 * dt, dt)
    else:
        _kdk.add_scaled(v3, a3, 0.5 * dt)
        dv3 = 0.5 * dt * ab3
        _kdk.drift_transport(x3, v3, dv3, dt)
    wrap(x3)
    r = rates(x3, v3, dv3, rho, p, dt)
    _kdk.add_scaled(v3, r.a3, 0.5 * dt)
    return r
