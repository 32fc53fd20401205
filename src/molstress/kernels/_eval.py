"""The one kernel evaluator: piecewise polynomials in t = b_k - q (compiled; arrays and scalars
only).

A kernel shape f(q), q = r/H, is stored per dimension as a table with one row per piece
k = 0..n-1 on [b_{k-1}, b_k): row = (b_k, L_k, n_k, c_0, ..., c_{n_k - 1}) meaning
f(q) = t^L_k sum_n c_n t^n with t = b_k - q. Expanding about the piece's upper break keeps W
accurate (and exactly >= 0 for the Wendland family) near the edge of the support, where the plain
power basis would cancel; factoring out the leading power t^L (6 for Wendland C4) shortens the
Horner chain, which is most of the cost of a pair.
"""

import numba as nb
import numpy as np

BREAK, LEAD, NCOEF, COEF0 = 0, 1, 2, 3


@nb.njit(cache=True, inline="always")
def _horner(t, table, k, n):
    """(P(t), P'(t)) of row k's n >= 1 coefficients by Horner's rule, from the leading one (a
    chain started at 0 would spend a multiply and two adds on 0 · t, which LLVM may not drop
    while t could be inf or NaN)."""
    acc = table[k, COEF0 + n - 1]
    dacc = 0.0
    for c in range(1, n):
        dacc = dacc * t + acc if c > 1 else acc
        acc = acc * t + table[k, COEF0 + n - 1 - c]
    return acc, dacc


@nb.njit(cache=True, inline="always")
def _power(t, e):
    """t^e, e >= 0, by repeated products (cheaper than the general power for small e)."""
    u = 1.0
    for _ in range(e):
        u *= t
    return u


# The tables' lengths and powers get code with constant trip counts, which LLVM unrolls: a loop
# whose count is read from the table cost about a sixth of WCSPH's kernel pass (same
# operations, same results).

@nb.njit(cache=True, inline="always")
def _horner_unrolled(t, table, k, n):
    """_horner, unrolled for the lengths of the registered tables (1-4 and 6)."""
    if n == 3:
        return _horner(t, table, k, 3)
    if n == 4:
        return _horner(t, table, k, 4)
    if n == 2:
        return _horner(t, table, k, 2)
    if n == 6:
        return _horner(t, table, k, 6)
    if n == 1:
        return _horner(t, table, k, 1)
    return _horner(t, table, k, n)


@nb.njit(cache=True, inline="always")
def _power_unrolled(t, e):
    """_power, unrolled for the lead powers t^(L-1) of the registered tables (L = 3-8)."""
    if e == 5:
        return _power(t, 5)
    if e == 3:
        return _power(t, 3)
    if e == 7:
        return _power(t, 7)
    if e == 4:
        return _power(t, 4)
    if e == 6:
        return _power(t, 6)
    if e == 2:
        return _power(t, 2)
    return _power(t, e)


@nb.njit(cache=True, inline="always")
def piece_coefs(table, k):
    """Piece k's first four coefficients as scalars (0 past its count), read once ahead of a
    loop over pairs: coefficients loaded inside it could alias the loop's stores, which keeps
    LLVM from vectorising it."""
    n = int(table[k, NCOEF])
    return (table[k, COEF0] if n > 0 else 0.0, table[k, COEF0 + 1] if n > 1 else 0.0,
            table[k, COEF0 + 2] if n > 2 else 0.0, table[k, COEF0 + 3] if n > 3 else 0.0)


@nb.njit(cache=True, inline="always")
def slope_over_q_coefs(table, k):
    """Piece k's (df/dq)/q = -t^(L-1) R(t) as R's first three coefficients (0 past its
    n - 1), for a piece on [0, b) whose slope vanishes at q = 0 (the Wendland functions):
    df/dq = -t^(L-1) Q(t) with Q = Σ_n (L + n) c_n t^n, and Q(b) = 0 makes Q = (b - t) R =
    q R, R by synthetic division. Refused (ValueError) where Q(b) is not 0, that is where
    the slope at q = 0 is not."""
    b = table[k, BREAK]
    lead = int(table[k, LEAD])
    n = int(table[k, NCOEF])
    if n < 2:       # Q = L c_0 is a constant, 0 nowhere (or everywhere, f = 0)
        raise ValueError("slope_over_q_coefs: the piece's slope does not vanish at q = 0")
    r = np.zeros(4)
    r[n - 2] = -(lead + n - 1) * table[k, COEF0 + n - 1]
    for c in range(n - 2, 0, -1):
        r[c - 1] = b * r[c] - (lead + c) * table[k, COEF0 + c]
    q0 = lead * table[k, COEF0]                    # Q(0) = b R(0) when Q(b) = 0
    if abs(q0 - b * r[0]) > 1e-12 * abs(q0):
        raise ValueError("slope_over_q_coefs: the piece's slope does not vanish at q = 0")
    return r[0], r[1], r[2]


@nb.njit(cache=True, inline="always")
def piece_and_gradient(t, coefs, rcoefs, n, lead):
    """(f, (df/dq)/q) at t = b_k - q >= 0 of a piece with n <= 4 coefficients ``coefs``
    (``piece_coefs``), n - 1 coefficients of R ``rcoefs`` (``slope_over_q_coefs``) and
    leading power ``lead`` >= 2: the kernel-gradient factor without a division by r (the
    pair loops' dWr = σ/H^(d+2) (df/dq)/q). Both are 0 at t = 0, so t = max(b_k - q, 0)
    evaluates a one-piece kernel beyond its support without a branch. Called with literal n
    and lead, the Horner chains and the power unroll and a loop over pairs vectorises; f is
    computed with the operations, in the order, of ``shape_and_slope``."""
    acc = coefs[n - 1]
    for c in range(1, n):
        acc = acc * t + coefs[n - 1 - c]
    racc = rcoefs[n - 2]
    for c in range(1, n - 1):
        racc = racc * t + rcoefs[n - 2 - c]
    u = _power(t, lead - 1)
    return u * t * acc, -u * racc


@nb.njit(cache=True, inline="always")
def shape_and_slope(q, table):
    """(f(q), df/dq); both 0 for q >= the last break."""
    for k in range(table.shape[0]):
        if q < table[k, BREAK]:
            t = table[k, BREAK] - q
            lead = int(table[k, LEAD])
            acc, dacc = _horner_unrolled(t, table, k, int(table[k, NCOEF]))
            if lead == 0:
                return acc, -dacc
            u = _power_unrolled(t, lead - 1)
            # d/dq = -d/dt of t^L P(t) = -(L t^(L-1) P + t^L P')
            return u * t * acc, -u * (lead * acc + t * dacc)
    return 0.0, 0.0


@nb.njit(cache=True, inline="always")
def shape(q, table):
    """f(q) (dimensionless, unnormalised); 0 for q >= the last break."""
    return shape_and_slope(q, table)[0]   # the unused slope is dead code once inlined


@nb.njit(cache=True)
def w_array(r, H, dim, sigma, table, out):
    """out[i] = sigma / H[i]^dim * f(r[i]/H[i])   [1/m^dim]."""
    for i in range(r.shape[0]):
        out[i] = sigma / H[i] ** dim * shape(r[i] / H[i], table)


@nb.njit(cache=True)
def dwdr_array(r, H, dim, sigma, table, out):
    """out[i] = dW/dr = sigma / H[i]^(dim+1) * f'(r[i]/H[i])   [1/m^(dim+1)]."""
    for i in range(r.shape[0]):
        f, df = shape_and_slope(r[i] / H[i], table)
        out[i] = sigma / H[i] ** (dim + 1) * df


@nb.njit(cache=True, inline="always")
def solve_support(r, k, H, hi, Cd_sigma, table, n_ngb, rtol, max_iter):
    """(H, N_eff): the support radius with N_eff = C_d σ_d Σ_q f(r[q]/H) = n_ngb over the
    distances r[:k] (GIZMO's ``density.c`` rule), by Newton steps from the guess H kept inside a
    bisection bracket (0, hi). N_eff grows monotonically with H; when N_eff(hi) < n_ngb the
    steps pile up below hi and the returned N_eff misses n_ngb: callers check it.
    """
    lo = 0.0
    H = min(H, hi)
    N = 0.0
    for _ in range(max_iter):
        N = 0.0
        dN = 0.0
        for q in range(k):
            f, df = shape_and_slope(r[q] / H, table)
            N += f
            dN -= df * r[q] / (H * H)      # d f(r/H) / dH
        N *= Cd_sigma
        dN *= Cd_sigma
        g = N - n_ngb
        if abs(g) <= rtol * n_ngb:
            break
        if g > 0:
            hi = H
        else:
            lo = H
        step = H - g / dN if dN > 0 else 0.5 * (lo + hi)
        H = step if lo < step < hi else 0.5 * (lo + hi)
    return H, N
