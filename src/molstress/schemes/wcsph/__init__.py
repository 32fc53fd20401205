"""Weakly compressible SPH (Monaghan 1994; Morris, Fox & Zhu 1997) with the Cole EOS (Eq. 17).

Summation density with constant H from N_NGB and Δl (the paper's choice) or GIZMO-style
adaptive H per particle (``kernel.smoothing = "adaptive"``: N_eff = N_NGB, forces with the
symmetrised gradient [∇W(H_i) + ∇W(H_j)]/2, Hernquist & Katz 1989), or a continuity density
integrated in time (``scheme.density = "continuity"``) with optional δ-SPH diffusion (Molteni &
Colagrossi 2009, ``scheme.delta``; Brookshaw's Laplacian, without Antuono's renormalised
gradient, which matters near free surfaces and under gravity, neither of which these periodic
flows have); symmetric,
momentum-conserving pressure force; laminar viscosity after Morris et al. (1997, default:
accurate for the shear flows studied here and the standard of PySPH's and DualSPHysics' laminar
schemes) or Monaghan–Cleary–Gingold (``mcg``: also conserves angular momentum).

With ``transport_velocity`` the scheme is the transport-velocity formulation of Adami, Hu &
Adams (JCP 241, 292, 2013): the momentum equation sees p - p_ref with the density-weighted pair
pressure and the extra stress ρ v (ṽ - v)^T, and the background pressure p_ref only pushes the
transport velocity ṽ that moves the particles, which keeps them evenly spread (Morris viscosity).

With ``pressure = "edac"`` on top (Ramachandran & Puri, Comput. Fluids 179, 579, 2019; PySPH's
EDAC scheme) the pressure is no longer the EOS of the density but integrated in time,
dp/dt = -ρ c_s² ∇·v + ν_e ∇²p with ν_e = α c_s h / 8, whose diffusion damps the acoustic noise
that a density-based pressure makes on disordered particles; each particle's pressure force
takes the pressures from its neighbourhood's mean (Basa, Quinlan & Lastiwka 2009), so that the
large uniform part does not push particles where they are unevenly spread. The summation
density then only gives the volumes and may stray far from ρ_ref where the flow leaves voids
(the run's blow-up check watches the pressure instead). The pair force is no longer exactly
antisymmetric: momentum is conserved to the truncation error, not to round-off.
"""

from __future__ import annotations

import numpy as np

from ... import kernels
from ...integrators import max_speed, time_step
from .. import _support
from ..smoothing import Support
from . import _loops


class WCSPH:
    """Rates of the WCSPH equations for a state held in padded (N, 3) arrays."""

    name = "wcsph"

    def __init__(self, cfg):
        self.support = Support(cfg)
        self.dim = cfg.domain.dim
        self.sigma, self.table = self.support.sigma, self.support.table
        self.H = kernels.support_radius(cfg.kernel.n_ngb, cfg.lattice.spacing, self.dim)
        f = cfg.fluid
        self.rho_ref, self.p_ref, self.c_s, self.nu = f.rho_ref, f.p_ref, f.c_s, f.nu
        self.viscosity = {"morris": _loops.MORRIS, "mcg": _loops.MCG}[cfg.scheme.viscosity]
        self.transport_velocity = cfg.scheme.transport_velocity
        self.continuity = cfg.scheme.density == "continuity"
        self.delta = cfg.scheme.delta
        self.edac = cfg.scheme.pressure == "edac"
        self.nu_e = cfg.scheme.edac_alpha * cfg.fluid.c_s * self.H / 2 / 8     # h = H/2
        self._pairs = None

    def time_step(self, state, t, max_v: float | None = None) -> float:
        """Δt = C min H / (c_s + max|v|), Δt <= C_ν (min H)² / ν   [s]; max_v = max|v| [m/s]
        when the caller has it. H is the common one unless adaptive (a pass over H for its
        minimum took ~20 µs of a 3 ms TGV 100² step)."""
        H = float(state.H.min()) if self.support.adaptive else self.H
        if max_v is None:
            max_v = max_speed(state.v3)
        return time_step(H / (self.c_s + max_v), H, self.nu, t.cfl, t.cfl_visc, t.dt)

    def rates(self, x3, v3, dv3, m, H, lists, rho_old=None, p_old=None, dt=0.0):
        """(rho (N,), p (N,), a3 (N, 3), ab3 (N, 3) or None, None): density, pressure,
        internal acceleration and, with the transport velocity, the background acceleration of
        ṽ (dv3 = ṽ - v at the half step). H (N,) [m]: constant, or solved in place (adaptive);
        lists.get(x3, R) gives neighbour lists that hold every pair closer than R. With
        ``density = "continuity"`` the density is rho_old + dt dρ/dt at (x3, v3), the δ-SPH
        term taken on rho_old (the summation density when rho_old is None, at the start).
        With ``pressure = "edac"`` the pressure is p_old + dt dp/dt at (x3, v3) (the Cole
        pressure of the density when p_old is None, at the start)."""
        n = x3.shape[0]
        adaptive = self.support.adaptive
        if adaptive:
            nl, _ = self.support.number_density(x3, H, lists)
        else:
            nl, _ = lists.get(x3, self.H)
        lengths3, periodic3 = lists.lengths3, lists.periodic3
        f, g, count, pair_j, pair_dWr = self._pair_buffers(n, nl.indices.size)
        rho, p = np.empty(n), np.empty(n)
        # the summation density comes with the pairs at next to no cost; the continuity
        # density uses it only to start
        if self.support.one_pass:
            _loops.density_pairs_one_piece(x3, m, H, nl.offsets, nl.indices, lengths3,
                                           periodic3, self.dim, self.sigma, self.table,
                                           self.rho_ref, self.p_ref, self.c_s, rho, p, count,
                                           pair_j, pair_dWr)
        else:
            _loops.pair_kernels(x3, H, adaptive, nl.offsets, nl.indices, lists.mirror(),
                                lengths3, periodic3, self.dim, self.sigma, self.table, f, g)
            _loops.pairs_density(m, H, nl.offsets, nl.indices, f, g, self.dim, self.sigma,
                                 self.table, self.rho_ref, self.p_ref, self.c_s, rho, p, count,
                                 pair_j, pair_dWr)
        pairs = (nl.offsets, count, pair_j, pair_dWr, lengths3, periodic3)
        if self.continuity and rho_old is not None:
            drho = np.empty(n)
            _loops.density_rate(x3, v3, m, rho_old, H, adaptive, *pairs, self.delta, self.c_s,
                                drho)
            rho = rho_old + dt * drho
            _support.pressure(rho, self.rho_ref, self.p_ref, self.c_s, p)
        a3 = np.empty((n, 3))
        if not self.transport_velocity:
            _loops.accelerations(x3, v3, m, rho, p, H, adaptive, *pairs, self.dim,
                                 self.nu, self.viscosity, a3)
            return rho, p, a3, None, None
        ab3 = np.empty((n, 3))
        if self.edac:
            if p_old is not None:
                dp = np.empty(n)
                _loops.pressure_rate(x3, v3, m, rho, p_old, self.H, *pairs, self.dim, self.c_s,
                                     self.nu_e, dp)
                p = p_old + dt * dp
            # pressures measured from the neighbourhood's mean: a uniform part pushes no
            # particle even where the particles are not evenly spread (Basa et al. 2009)
            p0 = np.empty(n)
            _loops.neighbour_mean(p, nl.offsets, count, pair_j, p0)
        else:
            p0 = np.full(n, self.p_ref)
        _loops.accelerations_tvf(x3, v3, dv3, m, rho, p, p0, self.H, *pairs, self.dim,
                                 self.nu, self.p_ref, a3, ab3)
        return rho, p, a3, ab3, None

    def _pair_buffers(self, n, size):
        """(f, g (size,) or None, count (n,), pair_j, pair_dWr (size,)): work arrays for the
        pairs (f and g for ``pair_kernels`` only), kept between calls (every slot that is read
        is written first) and grown with the lists."""
        if self._pairs is None or self._pairs[2].size != n or self._pairs[3].size < size:
            pair_pass = not self.support.one_pass
            self._pairs = (np.empty(size) if pair_pass else None,
                           np.empty(size) if pair_pass else None,
                           np.empty(n, dtype=np.int64), np.empty(size, dtype=np.int64),
                           np.empty(size))
        return self._pairs
