"""Support radius H per particle, as GIZMO sets it, or constant; shared by the schemes."""

from __future__ import annotations

import numpy as np

from .. import kernels
from . import _support

#: Convergence of the adaptive H: |N_eff - N_NGB| <= RTOL N_NGB (GIZMO stops at 0.05 / 32;
#: a tight tolerance keeps the volumes, and so the forces, smooth in time).
RTOL = 1e-9
#: Per step an adaptive H may grow by this factor before the lists are extended (and the
#: step's solve repeated); the lists are built to GROW max H.
GROW = 1.1


class Support:
    """Kernel number densities with H constant (from N_NGB and Δl) or adaptive (N_eff = N_NGB
    per particle, kernel.smoothing = "adaptive")."""

    def __init__(self, cfg):
        self.dim = cfg.domain.dim
        self.sigma, self.table = kernels.get(cfg.kernel.name).tables(self.dim)
        self.Cd_sigma = kernels.NGB_FACTOR[self.dim] * self.sigma
        self.n_ngb = float(cfg.kernel.n_ngb)
        self.adaptive = cfg.kernel.smoothing == "adaptive"
        # the Wendland kernels at common H take the vectorised passes (``_support.row_kernels``)
        self.one_pass = not self.adaptive and bool(_support.is_one_piece(self.table))

    def number_density(self, x3, H, lists):
        """(lists, nd): neighbour lists complete to max H and nd_i = Σ_j W(r_ij, H_i) (N,)
        [1/m^dim]; adaptive H (N,) is updated in place, the lists grown until every particle
        finds its N_NGB."""
        n = x3.shape[0]
        lengths3, periodic3 = lists.lengths3, lists.periodic3
        nd, n_eff = np.empty(n), np.empty(n)
        grow = GROW
        while True:
            nl, _ = lists.get(x3, grow * float(H.max()) if self.adaptive else float(H.max()))
            if self.one_pass:
                _support.number_density_one_piece(x3, H, nl.offsets, nl.indices, lengths3,
                                                  periodic3, self.dim, self.sigma,
                                                  self.Cd_sigma, self.table, nd, n_eff)
                return nl, nd
            max_row = int(np.max(np.diff(nl.offsets)))
            _support.number_density(x3, H, grow, self.adaptive, nl.offsets, nl.indices,
                                    lengths3, periodic3, self.dim, self.sigma, self.Cd_sigma,
                                    self.table, self.n_ngb, RTOL, max_row, nd, n_eff)
            if not self.adaptive or n_eff.min() >= (1.0 - 1e3 * RTOL) * self.n_ngb:
                return nl, nd
            grow *= 1.5                # some particle needs H beyond grow times its last one
