"""Discretisation schemes, looked up by name. Each computes, for a particle state, the density,
pressure and internal (pressure + viscous) accelerations over shared neighbour lists."""

from __future__ import annotations

from .wcsph import WCSPH

SCHEMES = {"wcsph": WCSPH}
VISCOSITIES = ("morris", "mcg")


def make(cfg):
    """The scheme object configured by ``cfg.scheme`` (names were checked by config.check)."""
    return SCHEMES[cfg.scheme.name](cfg)


__all__ = ["SCHEMES", "VISCOSITIES", "WCSPH", "make"]
