"""The per-step blow-up check in one pass over the state (compiled; arrays and scalars only)."""

import math

import numba as nb


@nb.njit(cache=True)
def extremes(x3, v3, rho, rho_ref):
    """(finite, rho_ok, max_v, max_drho): whether every position and velocity is finite,
    whether every density is positive and finite, max_i,a |v_ia| [m/s] and
    max_i |ρ_i/ρ_ref - 1| (the last two meaningful when the first two hold)."""
    finite = True
    rho_ok = True
    max_v = 0.0
    max_drho = 0.0
    for i in range(x3.shape[0]):
        for a in range(3):
            if not (math.isfinite(x3[i, a]) and math.isfinite(v3[i, a])):
                finite = False
            max_v = max(max_v, abs(v3[i, a]))
        if not (rho[i] > 0.0 and math.isfinite(rho[i])):
            rho_ok = False
        max_drho = max(max_drho, abs(rho[i] / rho_ref - 1.0))
    return finite, rho_ok, max_v, max_drho
