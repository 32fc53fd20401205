"""The one kernel evaluator: piecewise polynomials in t = b_k - q (compiled; arrays and scalars only).

A kernel shape f(q), q = r/H, is stored per dimension as pieces k = 0..n-1 on [b_{k-1}, b_k)
with f(q) = sum_n c[k, n] (b_k - q)^n. Expanding about the piece's upper break keeps W accurate
(and exactly >= 0 for the Wendland family) near the edge of the support, where the plain power
basis would cancel catastrophically.
"""

import numba as nb


@nb.njit(cache=True, inline="always")
def shape(q, breaks, coef):
    """f(q) (dimensionless, unnormalised); 0 for q >= the last break."""
    return shape_and_slope(q, breaks, coef)[0]   # the unused slope is dead code once inlined


@nb.njit(cache=True, inline="always")
def shape_and_slope(q, breaks, coef):
    """(f(q), df/dq); both 0 for q >= the last break."""
    for k in range(breaks.shape[0]):
        if q < breaks[k]:
            t = breaks[k] - q
            acc = 0.0
            dacc = 0.0
            for n in range(coef.shape[1] - 1, -1, -1):
                dacc = dacc * t + acc
                acc = acc * t + coef[k, n]
            # d/dq = -d/dt
            return acc, -dacc
    return 0.0, 0.0


@nb.njit(cache=True)
def w_array(r, H, dim, sigma, breaks, coef, out):
    """out[i] = sigma / H[i]^dim * f(r[i]/H[i])   [1/m^dim]."""
    for i in range(r.shape[0]):
        out[i] = sigma / H[i] ** dim * shape(r[i] / H[i], breaks, coef)


@nb.njit(cache=True)
def dwdr_array(r, H, dim, sigma, breaks, coef, out):
    """out[i] = dW/dr = sigma / H[i]^(dim+1) * f'(r[i]/H[i])   [1/m^(dim+1)]."""
    for i in range(r.shape[0]):
        f, df = shape_and_slope(r[i] / H[i], breaks, coef)
        out[i] = sigma / H[i] ** (dim + 1) * df

