"""The kick and drift updates of kick–drift–kick on padded (N, 3) arrays (compiled; arrays and
scalars only): one pass each, no temporaries. The arrays are C-contiguous (the state's), so
each update is one loop over their 3N entries, which LLVM vectorises (a loop over rows with
three components was not: 18-21 against 10-12 µs at TGV 100², 1 thread)."""

import math

import numba as nb


@nb.njit(cache=True, parallel=True)
def add_scaled(y3, z3, h):
    """y3 += h z3 in place: a kick (v += (dt/2) a) or a drift (x += dt v)."""
    y = y3.reshape(-1)
    z = z3.reshape(-1)
    for q in nb.prange(y.shape[0]):
        y[q] += h * z[q]


@nb.njit(cache=True, parallel=True)
def kick_drift(x3, v3, a3, h, dt):
    """v3 += h a3, then x3 += dt v3: the first kick and the drift in one pass."""
    x = x3.reshape(-1)
    v = v3.reshape(-1)
    a = a3.reshape(-1)
    for q in nb.prange(x.shape[0]):
        vq = v[q] + h * a[q]
        v[q] = vq
        x[q] += dt * vq


@nb.njit(cache=True, parallel=True)
def drift_transport(x3, v3, dv3, dt):
    """x3 += dt (v3 + dv3): the drift with the transport velocity ṽ = v + dv [m]."""
    x = x3.reshape(-1)
    v = v3.reshape(-1)
    dv = dv3.reshape(-1)
    for q in nb.prange(x.shape[0]):
        x[q] += dt * (v[q] + dv[q])


@nb.njit(cache=True, inline="always")
def speed2(v3, i):
    """|v_i|² [m²/s²] of padded velocities, summed in one fixed order: the run's blow-up check
    takes the largest speed with it too, and hands it to the time step in place of
    ``max_speed``, which must then be the same bits."""
    return v3[i, 0] * v3[i, 0] + v3[i, 1] * v3[i, 1] + v3[i, 2] * v3[i, 2]


@nb.njit(cache=True, parallel=True)
def max_speed(v3):
    """max_i |v_i| [m/s] of padded (N, 3) velocities (a reduction over the threads: max does
    not depend on the order)."""
    out = 0.0
    for i in nb.prange(v3.shape[0]):
        out = max(out, speed2(v3, i))
    return math.sqrt(out)
