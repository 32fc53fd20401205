"""Meshless finite mass (MFM; Hopkins 2015, MNRAS 450, 53), the scheme the paper ran in GIZMO,
here for the barotropic Cole EOS (Eq. 17) with physical Navier–Stokes viscosity.

Per step: kernel number density and volume V_i = 1/Σ_j W_ij(H_i) with GIZMO's per-particle H
from N_NGB (``kernel.smoothing = "adaptive"``) or the constant H of the lattice; least-squares
gradients of ρ, p and v with GIZMO's cell slope limiter; for each pair the effective face A_ij,
the states reconstructed at the midpoint with the pairwise limiter (both limiters as GIZMO's
``scheme.slope_limiter`` setting selects, LIMITERS), the HLLC star pressure P* along A_ij and
the mean viscous stress of the two particles; m_i dv_i/dt = -Σ_j (P* I - Π) A_ij.
``scheme.low_mach = M < 1`` scales the velocity jump of each Riemann problem by M (a low-Mach
correction, not in GIZMO): its upwind dissipation ρ c_s Δu/2 becomes ρ M c_s Δu/2.
The faces move with the contact, so no mass crosses them: particle masses never change.
"""

from __future__ import annotations

import numpy as np

from ...integrators import time_step
from .. import _support
from ..smoothing import Support
from . import _loops

#: GIZMO's slope limiters by SLOPE_LIMITER_TOLERANCE (``gradients.c``, ``reimann.h``, with its
#: physical viscosity on): (cell-limiter factor c, overshoot of p, overshoot of v, pair limiter
#: ψ1, ψ2). The cell limiter lets a gradient reconstruct to alim H with alim = c/4 (c/2 where
#: the gradient matrix is ill-conditioned). "standard" is GIZMO's default (1); "aggressive" (2)
#: the limiters of the original GIZMO paper, which GIZMO recommends for smooth problems;
#: "conservative" (0) for sharp contrasts on poor particle arrangements.
LIMITERS = {
    "conservative": (2.0, 0.0, 0.1, 0.0, 0.0),
    "standard": (1.0, 0.1, 0.1, 0.5, 0.375),
    "aggressive": (0.5, 0.125, 0.125, 0.75, 0.4),
}


class MFM:
    """Rates of the MFM equations for a state held in padded (N, 3) arrays."""

    name = "mfm"

    def __init__(self, cfg):
        self.support = Support(cfg)
        self.dim = cfg.domain.dim
        self.sigma, self.table = self.support.sigma, self.support.table
        f = cfg.fluid
        self.rho_ref, self.p_ref, self.c_s, self.nu = f.rho_ref, f.p_ref, f.c_s, f.nu
        # GIZMO's viscosity coefficient is dynamic and constant: η = ρ_ref ν.
        self.eta = f.rho_ref * f.nu
        c, s_p, s_v, self.psi1, self.psi2 = LIMITERS[cfg.scheme.slope_limiter]
        self.cell_limiter = np.array([c, s_p, s_v])
        self.low_mach = cfg.scheme.low_mach
        self._work = None
        self._faces = None

    def time_step(self, state, t, max_v: float | None = None) -> float:
        """Δt = C min_i H_i / (v_sig,i / 2) with GIZMO's pair signal speed v_sig (2 c_s at rest,
        so C means what it means for WCSPH's C H / c_s; GIZMO's CourantFac, on Δx = V^(1/d),
        is C H/Δx = 0.32 for C = 0.1, N_NGB = 32) and Δt <= C_ν H² / ν   [s]; max_v is not
        needed (v_sig holds the speeds)."""
        return time_step(float(np.min(2.0 * state.H / state.vsig)), float(state.H.min()),
                         self.nu, t.cfl, t.cfl_visc, t.dt)

    def rates(self, x3, v3, dv3, m, H, lists, rho_old=None, p_old=None, dt=0.0):
        """Rates at (x3, v3): H (N,) is updated in place when adaptive. Returns
        (rho, p, a3, None, vsig); the density is the kernel one (rho_old, p_old, dt unused)."""
        n = x3.shape[0]
        lengths3, periodic3 = lists.lengths3, lists.periodic3
        nl, nd = self.support.number_density(x3, H, lists)
        V = 1.0 / nd
        rho = m * nd
        p = np.empty(n)
        _support.pressure(rho, self.rho_ref, self.p_ref, self.c_s, p)
        if self._work is None or self._work[0].shape[0] != n:
            # per-particle work arrays, reused from step to step (every entry is rewritten)
            self._work = (np.empty((n, 3, 3)), np.empty((n, 3, 3)), np.empty((n, 3, 3)),
                          np.empty((n, 3)), np.empty((n, 3)), np.empty(n))
        B, g_v, Pi, g_rho, g_p, cond = self._work
        _loops.gradients(x3, v3, rho, p, H, nl.offsets, nl.indices, lengths3, periodic3,
                         self.dim, self.sigma, self.table, self.cell_limiter, self.eta, B, g_rho,
                         g_p, g_v, Pi, cond)
        size = nl.indices.size
        if self._faces is None or self._faces[1].size < size:
            # per-slot work arrays, grown with the lists (every slot read is written first)
            self._faces = (np.empty((size, 3)), np.empty(size))
        F, S = self._faces
        _loops.faces(x3, v3, rho, p, V, H, B, g_rho, g_p, g_v, Pi, nl.offsets, nl.indices,
                     lists.mirror(), lengths3, periodic3, self.dim, self.sigma, self.table,
                     self.c_s, self.psi1, self.psi2, self.low_mach, F, S)
        a3, vsig = np.empty((n, 3)), np.empty(n)
        _loops.face_sums(m, nl.offsets, nl.indices, F, S, self.c_s, a3, vsig)
        return rho, p, a3, None, vsig
