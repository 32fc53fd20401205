"""The per-step blow-up check in one pass over the state (compiled; arrays and scalars only)."""

import math

import numba as nb

from ..integrators._kdk import speed2


@nb.njit(cache=True, parallel=True)
def extremes(x3, v3, rho, rho_ref):
    """(finite, rho_ok, max_v, max_drho): whether every position and velocity is finite,
    whether every density is positive and finite, max_i |v_i| [m/s] (the largest speed, by
    ``integrators._kdk.speed2`` as ``max_speed`` takes it, so that the next time step can take
    it from here) and max_i |ρ_i/ρ_ref - 1| (the last two meaningful when the first two
    hold). The failures are counted and the extremes taken as reductions over the threads
    (max does not depend on the order)."""
    bad_x = 0
    bad_rho = 0
    max_v2 = 0.0
    max_drho = 0.0
    for i in nb.prange(x3.shape[0]):
        for a in range(3):
            bad_x += 0 if math.isfinite(x3[i, a]) and math.isfinite(v3[i, a]) else 1
        max_v2 = max(max_v2, speed2(v3, i))
        bad_rho += 0 if rho[i] > 0.0 and math.isfinite(rho[i]) else 1
        max_drho = max(max_drho, abs(rho[i] / rho_ref - 1.0))
    return bad_x == 0, bad_rho == 0, math.sqrt(max_v2), max_drho
