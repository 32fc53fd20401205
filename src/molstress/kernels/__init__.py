"""Smoothing kernels on the support radius H (W = 0 for r >= H), in 1, 2 and 3 D.

A kernel is data: per dimension, a normalisation sigma_d and a piecewise-polynomial shape f(q),
q = r/H, so that W(r, H) = sigma_d / H^d f(r/H). One compiled evaluator (``_eval``) serves every
kernel, both here (vectorised ``w`` and ``dwdr``) and inside the particle loops (``tables``).

>>> from molstress import kernels
>>> k = kernels.get("wendland_c4")
>>> H = kernels.support_radius(32, 125e-6, dim=2)   # the paper's H for N_NGB = 32
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numpy.polynomial import Polynomial

from .._errors import unknown
from . import _eval

#: C_d in N_NGB = C_d H^d n (GIZMO's effective neighbour number): the measure of the unit ball.
NGB_FACTOR = {1: 2.0, 2: math.pi, 3: 4.0 * math.pi / 3.0}
#: Surface of the unit sphere S_d (for radial integrals).
SPHERE_AREA = {1: 2.0, 2: 2.0 * math.pi, 3: 4.0 * math.pi}

Piece = tuple[float, Callable[[Polynomial], Polynomial]]


def _table(pieces: list[Piece]) -> np.ndarray:
    """The evaluator's table (see ``_eval``) for pieces given as (b_k, f as a function of q)."""
    rows = []
    for b, f in pieces:
        c = f(Polynomial([b, -1.0])).coef          # q = b - t: a polynomial in t
        nz = np.flatnonzero(c)
        lead = int(nz[0]) if nz.size else 0         # exact zeros: t^lead factors out
        rows.append((b, lead, c[lead: nz[-1] + 1] if nz.size else c[:1]))
    width = max(len(c) for _, _, c in rows)
    table = np.zeros((len(rows), _eval.COEF0 + width))
    for k, (b, lead, c) in enumerate(rows):
        table[k, _eval.BREAK], table[k, _eval.LEAD], table[k, _eval.NCOEF] = b, lead, len(c)
        table[k, _eval.COEF0: _eval.COEF0 + len(c)] = c
    return table


@dataclass(frozen=True, eq=False)
class Kernel:
    """A registered kernel: ``sigma[dim]`` and ``table[dim]`` (one row per piece, see ``_eval``).

    ``w(r, H, dim)`` and ``dwdr(r, H, dim)`` broadcast ``r`` [m] against ``H`` [m] and return
    W [1/m^dim] and dW/dr [1/m^(dim+1)].
    """

    name: str
    reference: str
    sigma: dict[int, float]
    table: dict[int, np.ndarray] = field(repr=False)
    gizmo_id: int | None = None  # GIZMO's KERNEL_FUNCTION for the same kernel (kernel.h)

    @classmethod
    def from_pieces(cls, name: str, reference: str, sigma: dict[int, float],
                    pieces: dict[int, list[Piece]], gizmo_id: int | None = None) -> Kernel:
        return cls(name, reference, sigma, {d: _table(p) for d, p in pieces.items()}, gizmo_id)

    def tables(self, dim: int) -> tuple[float, np.ndarray]:
        """(sigma_d, table) for the compiled loops."""
        _check_dim(dim)
        return self.sigma[dim], self.table[dim]

    @property
    def breaks(self) -> dict[int, np.ndarray]:
        """Upper break b_k of each piece, per dimension (the last one is 1: W = 0 for r >= H)."""
        return {d: t[:, _eval.BREAK].copy() for d, t in self.table.items()}

    def _evaluate(self, fn, r, H, dim: int) -> np.ndarray:
        sigma, table = self.tables(dim)
        r, H = np.broadcast_arrays(np.asarray(r, dtype=np.float64), np.asarray(H, dtype=np.float64))
        if not (np.all(np.isfinite(r)) and np.all(r >= 0)):
            raise ValueError("kernel: r must be finite and >= 0")
        if not (np.all(np.isfinite(H)) and np.all(H > 0)):
            raise ValueError("kernel: H must be finite and > 0")
        out = np.empty(r.size)
        fn(np.ascontiguousarray(r).ravel(), np.ascontiguousarray(H).ravel(), dim, sigma, table, out)
        return out.reshape(r.shape)

    def w(self, r, H, dim: int) -> np.ndarray:
        """W(r, H) in ``dim`` dimensions [1/m^dim]."""
        return self._evaluate(_eval.w_array, r, H, dim)

    def dwdr(self, r, H, dim: int) -> np.ndarray:
        """dW/dr (r, H) in ``dim`` dimensions [1/m^(dim+1)]."""
        return self._evaluate(_eval.dwdr_array, r, H, dim)

    def radial_moment(self, dim: int, power: int) -> float:
        """S_d ∫_0^1 q^(d-1+power) sigma_d f(q) dq, exact by Gauss–Legendre on each piece.

        power = 0 is the normalisation (1); power = 2 gives dim * sigma^2 / H^2, the trace of the
        second moment ∫ s s^T W ds (per axis: ``second_moment``).
        """
        sigma, table = self.tables(dim)
        nodes, weights = np.polynomial.legendre.leggauss(16)
        total, lo = 0.0, 0.0
        for row in table:
            hi, lead, n = row[_eval.BREAK], int(row[_eval.LEAD]), int(row[_eval.NCOEF])
            q = 0.5 * (hi - lo) * nodes + 0.5 * (hi + lo)
            t = hi - q
            f = t**lead * np.polynomial.polynomial.polyval(t, row[_eval.COEF0: _eval.COEF0 + n])
            total += 0.5 * (hi - lo) * np.sum(weights * q ** (dim - 1 + power) * f)
            lo = hi
        return SPHERE_AREA[dim] * sigma * total

    def second_moment(self, H: float, dim: int) -> float:
        """sigma^2 with ∫ s s^T W(|s|, H) d^d s = sigma^2 I   [m^2] (7/132 H^2 for Wendland C4,
        2D)."""
        return self.radial_moment(dim, 2) / dim * H * H

    def fourth_moment(self, H: float, dim: int) -> float:
        """∫ s_1^4 W(|s|, H) d^d s = 3 / (d (d + 2)) ∫ |s|^4 W d^d s   [m^4]."""
        return 3.0 / (dim * (dim + 2)) * self.radial_moment(dim, 4) * H**4


def _check_dim(dim: int) -> None:
    if dim not in (1, 2, 3):
        raise ValueError(f"dim must be 1, 2 or 3, not {dim!r}")


def _wendland(name: str, ref: str, sigma: dict[int, float], n1: int, p1, n23: int, p23,
              gizmo_id: int | None = None) -> Kernel:
    """Wendland function (1 - q)^n p(q): p1/n1 in 1D, p23/n23 in 2D and 3D."""
    def piece(n, p):
        return [(1.0, lambda q: (1.0 - q) ** n * p(q))]
    return Kernel.from_pieces(name, ref, sigma,
                              {1: piece(n1, p1), 2: piece(n23, p23), 3: piece(n23, p23)},
                              gizmo_id)


_DEHNEN_ALY = "Dehnen & Aly, MNRAS 425, 1068 (2012), Table 1; Wendland, Adv. Comput. Math. 4 (1995)"

_KERNELS = [
    _wendland("wendland_c2", _DEHNEN_ALY,
              {1: 5 / 4, 2: 7 / math.pi, 3: 21 / (2 * math.pi)},
              3, lambda q: 1 + 3 * q, 4, lambda q: 1 + 4 * q, gizmo_id=6),
    _wendland("wendland_c4", _DEHNEN_ALY,
              {1: 3 / 2, 2: 9 / math.pi, 3: 495 / (32 * math.pi)},
              5, lambda q: 1 + 5 * q + 8 * q**2, 6, lambda q: 1 + 6 * q + 35 / 3 * q**2,
              gizmo_id=7),
    _wendland("wendland_c6", _DEHNEN_ALY,
              {1: 55 / 32, 2: 78 / (7 * math.pi), 3: 1365 / (64 * math.pi)},
              7, lambda q: 1 + 7 * q + 19 * q**2 + 21 * q**3,
              8, lambda q: 1 + 8 * q + 25 * q**2 + 32 * q**3),
    # M4 cubic B-spline (Monaghan & Lattanzio 1985) written on its support H = 2h.
    Kernel.from_pieces(
        "cubic_spline", "Monaghan & Lattanzio, A&A 149, 135 (1985); Price, JCP 231, 759 (2012)",
        {1: 4 / 3, 2: 40 / (7 * math.pi), 3: 8 / math.pi},
        {d: [(0.5, lambda q: 1 - 6 * q**2 + 6 * q**3), (1.0, lambda q: 2 * (1 - q) ** 3)]
         for d in (1, 2, 3)}, gizmo_id=3),
    # M6 quintic B-spline (Morris 1996) written on its support H = 3h, s = 3q.
    Kernel.from_pieces(
        "quintic_spline", "Morris, PhD thesis, Monash (1996); Price, JCP 231, 759 (2012)",
        {1: 3 / 120, 2: 63 / (478 * math.pi), 3: 27 / (120 * math.pi)},
        {d: [(1 / 3, lambda q: (3 - 3 * q) ** 5 - 6 * (2 - 3 * q) ** 5 + 15 * (1 - 3 * q) ** 5),
             (2 / 3, lambda q: (3 - 3 * q) ** 5 - 6 * (2 - 3 * q) ** 5),
             (1.0, lambda q: (3 - 3 * q) ** 5)]
         for d in (1, 2, 3)}, gizmo_id=4),  # GIZMO calls this one its "quartic" (ID 4)
]

KERNELS: dict[str, Kernel] = {k.name: k for k in _KERNELS}


def get(name: str | Kernel) -> Kernel:
    """The registered kernel called ``name`` (a ``Kernel`` is passed through)."""
    if isinstance(name, Kernel):
        return name
    try:
        return KERNELS[name]
    except (KeyError, TypeError):
        raise unknown("kernel", str(name), KERNELS) from None


def from_gizmo_id(gizmo_id: int) -> Kernel | None:
    """The kernel GIZMO builds with ``KERNEL_FUNCTION == gizmo_id``, or None if we have none."""
    return next((k for k in _KERNELS if k.gizmo_id == gizmo_id), None)


def names() -> list[str]:
    """Names of all registered kernels."""
    return sorted(KERNELS)


def support_radius(n_ngb: float, spacing: float, dim: int) -> float:
    """H from N_NGB = C_d H^d n with n = spacing^-d (C_d = 2, π, 4π/3)   [m].

    For N_NGB = 32 on a square lattice this is H = 3.19 Δl (GIZMO's convention, paper Sec. IV.A).
    """
    _check_dim(dim)
    if not (math.isfinite(n_ngb) and n_ngb > 0):
        raise ValueError(f"n_ngb must be finite and > 0, not {n_ngb!r}")
    if not (math.isfinite(spacing) and spacing > 0):
        raise ValueError(f"spacing must be finite and > 0, not {spacing!r}")
    return spacing * (n_ngb / NGB_FACTOR[dim]) ** (1.0 / dim)


__all__ = ["Kernel", "KERNELS", "NGB_FACTOR", "from_gizmo_id", "get", "names", "support_radius"]
