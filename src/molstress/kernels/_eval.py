"""The one kernel evaluator: piecewise polynomials in t = b_k - q (compiled; arrays and scalars only).

A kernel shape f(q), q = r/H, is stored per dimension as a table with one row per piece
k = 0..n-1 on [b_{k-1}, b_k): row = (b_k, L_k, n_k, c_0, ..., c_{n_k - 1}) meaning
f(q) = t^L_k sum_n c_n t^n with t = b_k - q. Expanding about the piece's upper break keeps W
accurate (and exactly >= 0 for the Wendland family) near the edge of the support, where the plain
power basis would cancel; factoring out the leading power t^L (6 for Wendland C4) shortens the
Horner chain, which is most of the cost of a pair.
"""

import numba as nb

BREAK, LEAD, NCOEF, COEF0 = 0, 1, 2, 3


@nb.njit(cache=True, inline="always")
def shape_and_slope(q, table):
    """(f(q), df/dq); both 0 for q >= the last break."""
    for k in range(table.shape[0]):
        if q < table[k, BREAK]:
            t = table[k, BREAK] - q
            lead = int(table[k, LEAD])
            acc = 0.0
            dacc = 0.0
            for n in range(int(table[k, NCOEF]) - 1, -1, -1):
                dacc = dacc * t + acc
                acc = acc * t + table[k, COEF0 + n]
            if lead == 0:
                return acc, -dacc
            u = t ** (lead - 1)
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
