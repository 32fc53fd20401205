"""The kick and drift updates of kick–drift–kick on padded (N, 3) arrays (compiled; arrays and
scalars only): one pass each, no temporaries."""

import numba as nb


@nb.njit(cache=True, parallel=True)
def add_scaled(y3, z3, h):
    """y3 += h z3 in place: a kick (v += (dt/2) a) or a drift (x += dt v)."""
    for i in nb.prange(y3.shape[0]):
        for a in range(3):
            y3[i, a] += h * z3[i, a]


@nb.njit(cache=True, parallel=True)
def drift_transport(x3, v3, dv3, dt):
    """x3 += dt (v3 + dv3): the drift with the transport velocity ṽ = v + dv [m]."""
    for i in nb.prange(x3.shape[0]):
        for a in range(3):
            x3[i, a] += dt * (v3[i, a] + dv3[i, a])
