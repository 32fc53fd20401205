"""WCSPH particle loops over CSR neighbour lists (compiled; arrays and scalars only).

Gather form: each particle sums over its own list, so results do not depend on the thread
count. Lists may hold particles beyond H (a skin); they are skipped on r² >= H² before any
square root.
"""

import math

import numba as nb

from ...kernels._eval import shape, shape_and_slope
from ...neighbors._cells import separation
from ...physics._terms import (background_pair, cole_pressure, continuity_pair, delta_pair,
                               mcg_pair, morris_pair, pressure_pair, tvf_pressure_pair)

MORRIS = 0
MCG = 1


@nb.njit(cache=True, inline="always")
def _grad_factor(r2, inv_h, gnorm, table):
    """(dW/dr)/r at 0 < r < H, so that ∇_i W_ij = factor · x_ij."""
    r = math.sqrt(r2)
    return gnorm * shape_and_slope(r * inv_h, table)[1] / r


@nb.njit(cache=True, inline="always")
def _pair(r2, j, H, Hi, inv_hi, gnorm_i, adaptive, dim, sigma, table):
    """(inside, dWr, H_ij²) of a pair: with ``adaptive`` the symmetrised kernel gradient
    ∇W̄_ij = [∇W(r, H_i) + ∇W(r, H_j)]/2 (nonzero for r < max(H_i, H_j)) and H_ij = (H_i + H_j)/2;
    otherwise the common H = H_i. Particle i's 1/H_i and σ/H_i^(dim+1) come precomputed."""
    if not adaptive:
        if r2 >= Hi * Hi:
            return False, 0.0, 0.0
        return True, _grad_factor(r2, inv_hi, gnorm_i, table), Hi * Hi
    Hj = H[j]
    if r2 >= Hi * Hi and r2 >= Hj * Hj:
        return False, 0.0, 0.0
    g = 0.0
    if r2 < Hi * Hi:
        g += _grad_factor(r2, inv_hi, gnorm_i, table)
    if r2 < Hj * Hj:
        g += _grad_factor(r2, 1.0 / Hj, sigma / Hj ** (dim + 1), table)
    Hm = 0.5 * (Hi + Hj)
    return True, 0.5 * g, Hm * Hm


@nb.njit(cache=True, parallel=True)
def density_pressure(x3, m, H, offsets, idx, lengths3, periodic3, dim, sigma, table,
                     rho_ref, p_ref, c_s, rho, p):
    """Summation density ρ_i = Σ_j m_j W(r_ij, H_i) (Eq. 1/2, self included) and Cole p
    (Eq. 17); H (N,) [m]."""
    n = x3.shape[0]
    for i in nb.prange(n):
        H2 = H[i] * H[i]
        inv_h = 1.0 / H[i]
        wnorm = sigma / H[i] ** dim
        acc = 0.0
        for q in range(offsets[i], offsets[i + 1]):
            j = idx[q]
            d0, d1, d2, r2 = separation(x3, i, x3, j, lengths3, periodic3)
            if r2 < H2:
                acc += m[j] * shape(math.sqrt(r2) * inv_h, table)
        rho[i] = wnorm * acc
        p[i] = cole_pressure(rho[i], rho_ref, p_ref, c_s)


@nb.njit(cache=True, parallel=True)
def density_rate(x3, v3, m, rho, H, adaptive, offsets, idx, lengths3, periodic3, dim, sigma,
                 table, delta, c_s, drho):
    """dρ_i/dt [kg/m^dim/s] of the continuity equation, Σ_j m_j v_ij · ∇_i W_ij, plus δ-SPH
    diffusion δ (H/2) c_s ∇²ρ (delta = δ; 0 switches it off)."""
    n = x3.shape[0]
    for i in nb.prange(n):
        acc = 0.0
        ri = rho[i]
        Hi = H[i]
        inv_hi = 1.0 / Hi
        gnorm_i = sigma / Hi ** (dim + 1)
        for q in range(offsets[i], offsets[i + 1]):
            j = idx[q]
            if j == i:
                continue
            d0, d1, d2, r2 = separation(x3, i, x3, j, lengths3, periodic3)
            inside, dWr, H2 = _pair(r2, j, H, Hi, inv_hi, gnorm_i, adaptive, dim, sigma, table)
            if not inside:
                continue
            vx = ((v3[i, 0] - v3[j, 0]) * d0 + (v3[i, 1] - v3[j, 1]) * d1
                  + (v3[i, 2] - v3[j, 2]) * d2)
            acc += continuity_pair(m[j], dWr, vx)
            if delta > 0.0:
                acc += delta_pair(ri, rho[j], m[j] / rho[j], dWr, delta * math.sqrt(H2) * c_s)
        drho[i] = acc


@nb.njit(cache=True, parallel=True)
def accelerations(x3, v3, m, rho, P, H, adaptive, offsets, idx, lengths3, periodic3, dim, sigma,
                  table, nu, viscosity, a3):
    """Pressure and viscous accelerations a3 (N, 3) [m/s²] (pair terms in physics._terms);
    P = p/ρ² per particle; H (N,) [m], per particle with ``adaptive`` (symmetrised gradient)."""
    n = x3.shape[0]
    for i in nb.prange(n):
        a0 = 0.0; a1 = 0.0; a2 = 0.0
        Pi = P[i]; ri = rho[i]
        Hi = H[i]
        inv_hi = 1.0 / Hi
        gnorm_i = sigma / Hi ** (dim + 1)
        for q in range(offsets[i], offsets[i + 1]):
            j = idx[q]
            if j == i:
                continue
            d0, d1, d2, r2 = separation(x3, i, x3, j, lengths3, periodic3)
            inside, dWr, H2 = _pair(r2, j, H, Hi, inv_hi, gnorm_i, adaptive, dim, sigma, table)
            if not inside:
                continue
            eta2 = 0.01 * H2 / 4.0      # 0.01 h² with h = H/2 (Morris 1997)
            s = pressure_pair(Pi, P[j], m[j], dWr)
            a0 += s * d0; a1 += s * d1; a2 += s * d2
            w0 = v3[i, 0] - v3[j, 0]; w1 = v3[i, 1] - v3[j, 1]; w2 = v3[i, 2] - v3[j, 2]
            if viscosity == MORRIS:
                c = morris_pair(ri, rho[j], m[j], nu, dWr, r2, eta2)
                a0 += c * w0; a1 += c * w1; a2 += c * w2
            else:
                c = mcg_pair(ri, rho[j], m[j], nu, dWr, w0 * d0 + w1 * d1 + w2 * d2, r2, eta2, dim)
                a0 += c * d0; a1 += c * d1; a2 += c * d2
        a3[i, 0] = a0; a3[i, 1] = a1; a3[i, 2] = a2


@nb.njit(cache=True, parallel=True)
def accelerations_tvf(x3, v3, dv3, m, rho, p, H, offsets, idx, lengths3, periodic3, dim, sigma,
                      table, nu, p_b, a3, ab3):
    """Transport-velocity formulation (Adami, Hu & Adams 2013): momentum a3 with the pair
    pressure, the extra stress A = ρ v (ṽ - v)^T (dv3 = ṽ - v) and Morris viscosity; ab3 is
    the background-pressure acceleration of the transport velocity ṽ. p excludes p_b; H is the
    common support radius [m]."""
    n = x3.shape[0]
    H2 = H * H
    inv_h = 1.0 / H
    gnorm = sigma / H ** (dim + 1)
    eta2 = 0.01 * H2 / 4.0
    for i in nb.prange(n):
        a0 = 0.0; a1 = 0.0; a2 = 0.0
        b0 = 0.0; b1 = 0.0; b2 = 0.0
        ri = rho[i]; Vi = m[i] / ri
        for q in range(offsets[i], offsets[i + 1]):
            j = idx[q]
            if j == i:
                continue
            d0, d1, d2, r2 = separation(x3, i, x3, j, lengths3, periodic3)
            if r2 >= H2:
                continue
            dWr = _grad_factor(r2, inv_h, gnorm, table)
            rj = rho[j]; Vj = m[j] / rj
            s = tvf_pressure_pair(p[i], ri, Vi, p[j], rj, Vj, m[i], dWr)
            a0 += s * d0; a1 += s * d1; a2 += s * d2
            # ½ (A_i + A_j) · ∇W with A_ab = ρ v_a (ṽ - v)_b
            g = 0.5 * (Vi * Vi + Vj * Vj) / m[i] * dWr
            ei = ri * (dv3[i, 0] * d0 + dv3[i, 1] * d1 + dv3[i, 2] * d2)
            ej = rj * (dv3[j, 0] * d0 + dv3[j, 1] * d1 + dv3[j, 2] * d2)
            a0 += g * (ei * v3[i, 0] + ej * v3[j, 0])
            a1 += g * (ei * v3[i, 1] + ej * v3[j, 1])
            a2 += g * (ei * v3[i, 2] + ej * v3[j, 2])
            cv = morris_pair(ri, rj, m[j], nu, dWr, r2, eta2)
            a0 += cv * (v3[i, 0] - v3[j, 0])
            a1 += cv * (v3[i, 1] - v3[j, 1])
            a2 += cv * (v3[i, 2] - v3[j, 2])
            sb = background_pair(p_b, Vi, Vj, m[i], dWr)
            b0 += sb * d0; b1 += sb * d1; b2 += sb * d2
        a3[i, 0] = a0; a3[i, 1] = a1; a3[i, 2] = a2
        ab3[i, 0] = b0; ab3[i, 1] = b1; ab3[i, 2] = b2
