"""Face terms of the meshless finite-mass scheme (Hopkins 2015; compiled, inlined into the
scheme's loops): the slope limiters and the Riemann problem for a barotropic EOS.

Each function sees one particle or one face and returns numbers; traversal lives in
schemes/mfm/_loops.py.
"""

import math

import numba as nb


@nb.njit(cache=True, inline="always")
def cell_limiter(gnorm, dmax, dmin, alim, H, overshoot):
    """Factor (<= 1) that scales a particle's gradient so that reconstruction out to alim H
    does not leave the range of its neighbours' values (Hopkins 2015, Sec. 2.5; GIZMO's
    ``local_slopelimiter``). gnorm = |∇f|; dmax >= 0 and dmin <= 0 are the largest and smallest
    f_j - f_i over the neighbours; ``overshoot`` lets the smaller excursion grow by that
    fraction of the larger one."""
    if gnorm <= 0.0:
        return 1.0
    lo = min(dmax, -dmin)
    hi = max(dmax, -dmin)
    c = min(lo + overshoot * hi, hi) / (alim * H * gnorm)
    return c if c < 1.0 else 1.0


@nb.njit(cache=True, inline="always")
def pair_limiter(q_face, q_i, q_j, frac, psi1, psi2):
    """The pairwise limiter of Hopkins (2015, App. B): the value q_face reconstructed on i's
    side of the face, at fraction ``frac`` of the way from i to j, may leave [q_i, q_j] by at most
    psi1 |q_i - q_j| and pass the linear interpolant by at most psi2 |q_i - q_j|, so that no new
    extremum appears at the face; a value of one sign is not pushed through zero. GIZMO's
    (psi1, psi2): (1/2, 3/8) by default, (3/4, 0.4) with its aggressive limiters, (0, 0) with
    the conservative ones (schemes.mfm.LIMITERS)."""
    if q_i == q_j:
        return q_i
    dq = abs(q_i - q_j)
    d1 = psi1 * dq
    d2 = psi2 * dq
    qbar = q_i + frac * (q_j - q_i)
    if q_i < q_j:
        q_lo = q_i
        q_minus = q_lo - d1
        if q_lo != 0.0 and (q_minus > 0.0) != (q_lo > 0.0):
            q_minus = q_lo / (1.0 + d1 / abs(q_lo))
        elif q_lo == 0.0:
            q_minus = 0.0
        return max(q_minus, min(qbar + d2, q_face))
    q_hi = q_i
    q_plus = q_hi + d1
    if q_hi != 0.0 and (q_plus > 0.0) != (q_hi > 0.0):
        q_plus = q_hi / (1.0 + d1 / abs(q_hi))
    elif q_hi == 0.0:
        q_plus = 0.0
    return min(q_plus, max(qbar - d2, q_face))


@nb.njit(cache=True, inline="always")
def hllc_pressure(rho_L, p_L, u_L, rho_R, p_R, u_R, c, z):
    """Star pressure P* of the HLLC Riemann solver (Toro 2009, Eqs. 10.37 and 10.42) for a
    barotropic EOS with constant sound speed c (the Cole EOS of Eq. 17, γ = 1). u_L, u_R are the
    velocities along the face normal (from L to R) [m/s]; wave speeds after Davis:
    S_L = min(u_L, u_R) - c, S_R = max(u_L, u_R) + c. Galilean invariant, so the states need no
    boost to the face frame. Equal states give P* = p exactly.

    z in (0, 1] is the low-Mach correction (Thornber et al. 2008, J. Comput. Phys. 227, 4873;
    Rieper 2011, J. Comput. Phys. 230, 5263): the velocity jump is scaled by z about its mean
    before the solve, so that the upwind term of P* ≈ (p_L + p_R)/2 - ρ c (u_R - u_L)/2 becomes
    z ρ c (u_R - u_L)/2. In a weakly compressible flow c is a numerical choice (c = U/M), and
    with z = M the dissipation is ρ U Δu/2, whatever c is. z = 1: GIZMO's solver, unchanged.

    Robust fallback: a non-positive reconstructed density or a non-finite result falls back to
    the linearised (acoustic) solver P* = (p_L + p_R)/2 - ρ̄ c (u_R - u_L)/2.
    """
    if z < 1.0:
        u_bar = 0.5 * (u_L + u_R)
        u_L = u_bar + z * (u_L - u_bar)
        u_R = u_bar + z * (u_R - u_bar)
    if rho_L > 0.0 and rho_R > 0.0:
        S_L = min(u_L, u_R) - c
        S_R = max(u_L, u_R) + c
        a_L = rho_L * (S_L - u_L)          # < 0
        a_R = rho_R * (S_R - u_R)          # > 0
        S_star = (p_R - p_L + a_L * u_L - a_R * u_R) / (a_L - a_R)
        P = p_L + a_L * (S_star - u_L)
        if math.isfinite(P):
            return P
    rho_bar = 0.5 * (abs(rho_L) + abs(rho_R))
    return 0.5 * (p_L + p_R) - 0.5 * rho_bar * c * (u_R - u_L)
