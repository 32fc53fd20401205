"""Input checks run in Python before any compiled loop sees the data."""

from __future__ import annotations

import math

import numpy as np

from .box import Box


#: The smallest support radius [m] per dim whose 1/H^(dim+1) stays below 1e290.
SMALLEST_H = {dim: 10.0 ** (-290 / (dim + 1)) for dim in (1, 2, 3)}


def countable(what: str, counts) -> None:
    """ValueError, beginning with ``what``, where a lattice of counts[a] sites per axis (floats,
    L_a / Δl) holds more than an int64 can count: no array of it could be indexed (Python's
    int() of such a count raised OverflowError, and numpy 'Maximum allowed size exceeded')."""
    n = math.prod(counts)
    if not n < 2.0**62:
        shown = f"{n:.3g}" if math.isfinite(n) else "more than 1e308"
        raise ValueError(f"{what} makes {shown} particles, more than an int64 counts")


def check_box(box) -> Box:
    if not isinstance(box, Box):
        raise ValueError(f"box must be a molstress.Box, not {type(box).__name__}")
    return box


def real(name: str, a) -> np.ndarray:
    """``a`` as a float64 array, where it holds integers or floats: complex numbers lost their
    imaginary part (with a ComplexWarning), None became NaN ('contains NaN or inf'), and strings
    failed in numpy's words without the name."""
    arr = np.asarray(a)
    if arr.dtype.kind not in "iuf":
        what = type(a).__name__ if arr.dtype.kind == "O" else str(arr.dtype)
        raise ValueError(f"{name} must hold real numbers, not {what}")
    return arr.astype(np.float64, copy=False)


def vectors(name: str, a, dim: int, n: int | None = None) -> np.ndarray:
    """A finite float64 array of shape (n, dim); (n,) is accepted when dim == 1."""
    arr = real(name, a)
    if arr.ndim == 1 and dim == 1:
        arr = arr[:, None]
    if arr.ndim != 2 or arr.shape[1] != dim:
        raise ValueError(f"{name} must have shape (N, {dim}), got {arr.shape}")
    if n is not None and arr.shape[0] != n:
        raise ValueError(f"{name} must have shape ({n}, {dim}), got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        bad = int(np.argmax(~np.all(np.isfinite(arr), axis=1)))
        raise ValueError(f"{name} contains NaN or inf (first at row {bad})")
    return arr


def positive(name: str, a, n: int) -> np.ndarray:
    """A finite, strictly positive float64 array of shape (n,); a scalar is broadcast."""
    arr = real(name, a)
    if arr.ndim == 0:
        arr = np.full(n, float(arr))
    if arr.shape != (n,):
        raise ValueError(f"{name} must be a scalar or have shape ({n},), got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        first = int(np.argmax(~np.isfinite(arr)))
        raise ValueError(f"{name} contains NaN or inf (first at index {first})")
    if not np.all(arr > 0):
        i = int(np.argmax(~(arr > 0)))
        raise ValueError(f"{name} must be > 0 (index {i} is {arr[i]:g})")
    return arr


def inside(name: str, x: np.ndarray, box: Box) -> np.ndarray:
    """Check positions lie in the box on non-periodic axes; fold them in on periodic axes."""
    contained(name, x, box)
    return box.wrap(x)


def contained(name: str, x: np.ndarray, box: Box) -> None:
    """Check positions lie in the box on non-periodic axes."""
    ok = box.contains(x)
    if not np.all(ok):
        i = int(np.argmax(~ok))
        raise ValueError(f"{name}[{i}] = {x[i].tolist()} lies outside the non-periodic box {box}")


def support_fits(H: np.ndarray, box: Box) -> None:
    """H must not exceed half of any periodic box length (one image per neighbour), nor be so
    small that the kernel's normalisation of its gradient, 1/H^(dim+1), overflows float64
    (H below 2e-97 m in 2-D, 3e-73 m in 3-D): every sum would then be inf or NaN, and the
    stress of an element holding one particle a number of 1e272."""
    hmin = float(H.min(initial=np.inf))
    if hmin < SMALLEST_H[box.dim]:
        raise ValueError(f"H = {hmin:g} m is too small for float64: the kernel's 1/H^"
                         f"{box.dim + 1} overflows below {SMALLEST_H[box.dim]:.3g} m")
    hmax = float(H.max(initial=0.0))
    for a in range(box.dim):
        if box.periodic[a] and hmax > 0.5 * box.lengths[a]:
            raise ValueError(
                f"H = {hmax:g} m is larger than half the periodic box length "
                f"L_{a + 1} = {box.lengths[a]:g} m")
