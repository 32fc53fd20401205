"""Discretisation schemes, looked up by name. Each computes, for a particle state, the density,
pressure and internal (pressure + viscous) accelerations over shared neighbour lists, and its
time step.

The interface (what simulation.Simulation calls):
``rates(x3, v3, dv3, m, H, lists, rho_old=None, p_old=None, dt=0.0) -> (rho, p, a3,
ab3 | None, vsig | None)`` with H (N,) the support radii (updated in place by adaptive
schemes), ``lists.get(x3, radius)`` returning (neighbour lists, the radius they are complete
to), and rho_old, p_old, dt the density, pressure and step that a density or pressure
integrated in time advances from (None at the start);
``time_step(state, time_cfg, max_v=None) -> dt``, max_v the state's largest speed [m/s] where the
caller has it (the run's blow-up check takes it every step), else the scheme finds it.
"""

from __future__ import annotations

from .mfm import LIMITERS, MFM
from .wcsph import WCSPH

SCHEMES = {"wcsph": WCSPH, "mfm": MFM}
VISCOSITIES = ("morris", "mcg")
SMOOTHINGS = ("constant", "adaptive")
DENSITIES = ("summation", "continuity")
PRESSURES = ("eos", "edac")


def make(cfg):
    """The scheme object configured by ``cfg.scheme`` (names were checked by config.check)."""
    return SCHEMES[cfg.scheme.name](cfg)


__all__ = ["DENSITIES", "LIMITERS", "MFM", "PRESSURES", "SCHEMES", "SMOOTHINGS", "VISCOSITIES",
           "WCSPH", "make"]
