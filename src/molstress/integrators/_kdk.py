"""The kick and drift updates of kick–drift–kick on padded (N, 3) arrays (compiled; arrays and
scalars only): one pass each, no temporaries."""

import numba as nb


@nb.njit(cache=True, parallel=True)
def kick(v3, a3, h):
    """v3 += h a3 (h = dt/2) [m/s]."""
    for i in nb.prange(v3.shape[0]):
        for a in range(3):
            v3[i, a] += h * a3[i, a]


@nb.njit(cache=True, parallel=True)
def kick_and_keep(v3, a3, a3_new, h):
    """v3 += h a3_new, then a3 = a3_new: the closing kick, keeping the new rates."""
    for i in nb.prange(v3.shape[0]):
        for a in range(3):
            v3[i, a] += h * a3_new[i, a]
            a3[i, a] = a3_new[i, a]


@nb.njit(cache=True, parallel=True)
def drift(x3, v3, dt):
    """x3 += dt v3 [m]."""
    for i in nb.prange(x3.shape[0]):
        for a in range(3):
            x3[i, a] += dt * v3[i, a]


@nb.njit(cache=True, parallel=True)
def drift_transport(x3, v3, dv3, dt):
    """x3 += dt (v3 + dv3): the drift with the transport velocity ṽ = v + dv [m]."""
    for i in nb.prange(x3.shape[0]):
        for a in range(3):
            x3[i, a] += dt * (v3[i, a] + dv3[i, a])
