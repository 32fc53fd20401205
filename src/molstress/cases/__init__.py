"""Initial conditions and synthetic particle sets."""

from .synthetic import lattice, synthetic_flow

__all__ = ["lattice", "synthetic_flow"]
