"""The simulation domain: an axis-aligned box [0, L_a) per axis, periodic or not per axis."""

from __future__ import annotations

import numpy as np


class Box:
    """Box(lengths, periodic=True): the domain [0, L_1) x ... x [0, L_dim)  [m].

    ``periodic`` is one bool for all axes or one per axis. Non-periodic axes are closed,
    [0, L_a]: particles and evaluation points must lie inside them.
    """

    __slots__ = ("lengths", "periodic")

    def __init__(self, lengths, periodic=True):
        lengths = np.atleast_1d(np.asarray(lengths, dtype=np.float64)).copy()
        if lengths.ndim != 1 or not 1 <= lengths.size <= 3:
            raise ValueError(f"Box: lengths must have 1, 2 or 3 entries, got shape {lengths.shape}")
        if not (np.all(np.isfinite(lengths)) and np.all(lengths > 0)):
            raise ValueError(f"Box: lengths must be finite and > 0, got {lengths.tolist()}")
        per = np.broadcast_to(np.asarray(periodic, dtype=bool), lengths.shape).copy()
        lengths.setflags(write=False)
        per.setflags(write=False)
        self.lengths = lengths
        self.periodic = per

    @property
    def dim(self) -> int:
        return int(self.lengths.size)

    @property
    def volume(self) -> float:
        """Length, area or volume of the box [m^dim]."""
        return float(np.prod(self.lengths))

    def mean_spacing(self, n: int) -> float:
        """(V / n)^(1/dim) [m]: the spacing of n particles in the box were they on a lattice."""
        return (self.volume / n) ** (1.0 / self.dim)

    def minimum_image(self, dx: np.ndarray) -> np.ndarray:
        """Displacements (..., dim) mapped to the nearest periodic image on periodic axes."""
        dx = np.array(dx, dtype=np.float64)
        L = self.lengths
        shift = np.where(self.periodic, L * np.round(dx / L), 0.0)
        return dx - shift

    def wrap(self, x: np.ndarray) -> np.ndarray:
        """Positions (..., dim) folded into [0, L) on periodic axes (others unchanged)."""
        x = np.array(x, dtype=np.float64)
        folded = np.mod(x, self.lengths)
        # mod can return L itself for tiny negative inputs
        folded = np.where(folded >= self.lengths, 0.0, folded)
        return np.where(self.periodic, folded, x)

    def contains(self, x: np.ndarray) -> np.ndarray:
        """Bool (...,): whether each position lies in the closed box on its non-periodic axes."""
        x = np.asarray(x, dtype=np.float64)
        inside = (x >= 0.0) & (x <= self.lengths)
        return np.all(inside | self.periodic, axis=-1)

    def __eq__(self, other) -> bool:
        return (isinstance(other, Box) and np.array_equal(self.lengths, other.lengths)
                and np.array_equal(self.periodic, other.periodic))

    def __repr__(self) -> str:
        per = self.periodic.tolist()
        per = per[0] if len(set(per)) == 1 else per
        return f"Box(lengths={self.lengths.tolist()}, periodic={per})"


def from_domain(domain, periodic=True) -> tuple[np.ndarray, Box]:
    """(lo, box): a domain given as ((min, max), ...) per axis (1 to 3) [m] as the lower corner
    lo (dim,) and the Box of its side lengths, positions x then mapping to x - lo."""
    d = np.asarray(domain, dtype=np.float64)
    if d.ndim != 2 or d.shape[1] != 2 or not 1 <= d.shape[0] <= 3:
        raise ValueError(f"domain must be 1 to 3 pairs (min, max), got {np.shape(domain)}")
    if not np.all(np.isfinite(d)) or np.any(d[:, 1] <= d[:, 0]):
        raise ValueError(f"domain: each axis needs finite min < max, got {d.tolist()}")
    return d[:, 0], Box(d[:, 1] - d[:, 0], periodic)


def pad3(a: np.ndarray) -> np.ndarray:
    """(N, dim) -> C-contiguous (N, 3) float64 with zeros in the absent columns (the layout of
    GIZMO's Coordinates and of the compiled loops)."""
    out = np.zeros((a.shape[0], 3))
    out[:, : a.shape[1]] = a
    return out


def padded_box(box: Box) -> tuple[np.ndarray, np.ndarray]:
    """(lengths3, periodic3): the box padded to three axes for the compiled loops (absent axes
    have length 1 and are not periodic)."""
    lengths3 = np.ones(3)
    lengths3[: box.dim] = box.lengths
    periodic3 = np.zeros(3, dtype=np.bool_)
    periodic3[: box.dim] = box.periodic
    return lengths3, periodic3
