"""Pair and point terms of the WCSPH equations (compiled, inlined into the scheme loops).

Each function sees one particle or one pair and returns its contribution; traversal lives in
the scheme's loop. Notation: x_ij = x_i - x_j, v_ij = v_i - v_j, dWr = (dW/dr)/r so that
∇_i W_ij = dWr x_ij.
"""

import numba as nb


@nb.njit(cache=True, inline="always")
def cole_pressure(rho, rho_ref, p_ref, c_s):
    """Cole EOS with γ = 1 (Eq. 17): p = p_ref + ρ_ref c_s² (ρ/ρ_ref - 1)."""
    return p_ref + c_s * c_s * (rho - rho_ref)


@nb.njit(cache=True, inline="always")
def pressure_pair(P_i, P_j, m_j, dWr):
    """Symmetric pressure term: dv_i/dt = -Σ_j m_j (p_i/ρ_i² + p_j/ρ_j²) ∇_i W_ij, with
    P = p/ρ² computed once per particle; returns the scalar s with dv_i/dt += s x_ij
    (antisymmetric in i, j: momentum is conserved)."""
    return -m_j * (P_i + P_j) * dWr


@nb.njit(cache=True, inline="always")
def morris_pair(rho_i, rho_j, m_j, nu, dWr, r2, eta2):
    """Morris, Fox & Zhu (1997) laminar viscosity, constant ν:
    dv_i/dt += Σ_j m_j 4ν/(ρ_i + ρ_j) (x_ij · ∇_i W_ij)/(r² + η²) v_ij; returns the scalar
    multiplying v_ij."""
    return m_j * 4.0 * nu * dWr * r2 / ((rho_i + rho_j) * (r2 + eta2))   # one division


@nb.njit(cache=True, inline="always")
def mcg_pair(rho_i, rho_j, m_j, nu, dWr, vx, r2, eta2, dim):
    """Monaghan–Cleary–Gingold viscosity (Monaghan 2005, Eq. 6.23, constant ν) with the pair
    density (ρ_i + ρ_j)/2: dv_i/dt += 2(d+2) ν Σ_j m_j 2/(ρ_i + ρ_j) (v_ij·x_ij)/(r² + η²)
    ∇_i W_ij; returns the scalar multiplying x_ij (vx = v_ij · x_ij)."""
    return 2.0 * (dim + 2) * nu * m_j * 2.0 / (rho_i + rho_j) * vx / (r2 + eta2) * dWr


@nb.njit(cache=True, inline="always")
def tvf_pressure_pair(p_i, rho_i, V_i, p_j, rho_j, V_j, m_i, dWr):
    """Transport-velocity pressure term (Adami, Hu & Adams 2013, Eq. 7) with the density-
    weighted pair pressure p̃_ij = (ρ_j p_i + ρ_i p_j)/(ρ_i + ρ_j):
    dv_i/dt = -(1/m_i) Σ_j (V_i² + V_j²) p̃_ij ∇_i W_ij; returns the scalar s, dv_i/dt += s x_ij."""
    pt = (rho_j * p_i + rho_i * p_j) / (rho_i + rho_j)
    return -(V_i * V_i + V_j * V_j) * pt * dWr / m_i


@nb.njit(cache=True, inline="always")
def background_pair(p_b, V_i, V_j, m_i, dWr):
    """Background-pressure acceleration of the transport velocity (Adami et al. 2013, Eq. 13):
    -(p_b/m_i) Σ_j (V_i² + V_j²) ∇_i W_ij; returns the scalar multiplying x_ij."""
    return -p_b * (V_i * V_i + V_j * V_j) * dWr / m_i


@nb.njit(cache=True, inline="always")
def continuity_pair(m_j, dWr, vx):
    """Continuity equation: dρ_i/dt = Σ_j m_j v_ij · ∇_i W_ij (vx = v_ij · x_ij)."""
    return m_j * dWr * vx


@nb.njit(cache=True, inline="always")
def delta_pair(rho_i, rho_j, V_j, dWr, coeff):
    """δ-SPH density diffusion (Molteni & Colagrossi 2009): dρ_i/dt += δ h c_s ∇²ρ with
    Brookshaw's Laplacian 2 Σ_j V_j (ρ_i - ρ_j)(x_ij · ∇_i W_ij)/r² = 2 Σ_j V_j (ρ_i - ρ_j) dWr;
    coeff = 2 δ h c_s, h = H/2."""
    return coeff * V_j * (rho_i - rho_j) * dWr


@nb.njit(cache=True, inline="always")
def edac_pair(rho_i, rho_j, p_i, p_j, V_i, V_j, m_i, m_j, c_s, nu_e, dWr, vx, r2, eps2):
    """EDAC pressure rate (Ramachandran & Puri 2019), dp_i/dt = -ρ c_s² ∇·v + ν_e ∇²p:
    dp_i/dt += c_s² (ρ_i/ρ_j) m_j v_ij · ∇_i W_ij + (V_i² + V_j²)/m_i η_ij (p_i - p_j)
    (x_ij · ∇_i W_ij)/(r² + ε²) with η_ij = 2 ν_e ρ_i ρ_j/(ρ_i + ρ_j), x_ij · ∇_i W_ij = dWr r²
    (vx = v_ij · x_ij); the first term is c_s² ρ_i/ρ_j times the continuity pair's."""
    eta = 2.0 * nu_e * rho_i * rho_j / (rho_i + rho_j)
    return (c_s * c_s * rho_i / rho_j * continuity_pair(m_j, dWr, vx)
            + (V_i * V_i + V_j * V_j) / m_i * eta * (p_i - p_j) * dWr * r2 / (r2 + eps2))
