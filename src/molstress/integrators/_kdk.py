"""The kick and drift updates of kick–drift–kick on padded (N, 3) arrays (compiled; arrays and
scalars only): one pass each, no temporaries."""

import math

import numba as nb


@nb.njit(cache=True, parallel=True)
def add_scaled(y3, z3, h):
    """y3 += h z3 in place: a kick (v += (dt/2) a) or a drift (x += dt v)."""
    for i in nb.prange(y3.shape[0]):
        for a in range(3):
            y3[i, a] += h * z3[i, a]


@nb.njit(cache=True, parallel=True)
def kick_drift(x3, v3, a3, h, dt):
    """v3 += h a3, then x3 += dt v3: the first kick and the drift in one pass."""
    for i in nb.prange(x3.shape[0]):
        for a in range(3):
            v3[i, a] += h * a3[i, a]
            x3[i, a] += dt * v3[i, a]


@nb.njit(cache=True, parallel=True)
def kick_keep(v3, a3, a_new3, h):
    """v3 += h a_new3 and a3 = a_new3: the last kick, keeping the new accelerations."""
    for i in nb.prange(v3.shape[0]):
        for a in range(3):
            v3[i, a] += h * a_new3[i, a]
            a3[i, a] = a_new3[i, a]


@nb.njit(cache=True, parallel=True)
def drift_transport(x3, v3, dv3, dt):
    """x3 += dt (v3 + dv3): the drift with the transport velocity ṽ = v + dv [m]."""
    for i in nb.prange(x3.shape[0]):
        for a in range(3):
            x3[i, a] += dt * (v3[i, a] + dv3[i, a])


@nb.njit(cache=True, parallel=True)
def max_speed(v3):
    """max_i |v_i| [m/s] of padded (N, 3) velocities (a reduction over the threads: max does
    not depend on the order)."""
    out = 0.0
    for i in nb.prange(v3.shape[0]):
        out = max(out, v3[i, 0] * v3[i, 0] + v3[i, 1] * v3[i, 1] + v3[i, 2] * v3[i, 2])
    return math.sqrt(out)
