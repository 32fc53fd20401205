"""Domain and particle containers."""

from .box import Box

__all__ = ["Box"]
