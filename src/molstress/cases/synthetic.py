"""Particle sets with prescribed velocity fields, for the demo, tests and benchmarks."""

from __future__ import annotations

import numpy as np

from .. import kernels
from ..core.box import Box
from ..io.gizmo import Snapshot


def lattice(n: int | tuple[int, ...], box: Box, jitter: float = 0.0,
            seed: int | None = 0) -> np.ndarray:
    """Cell-centred Cartesian lattice (N, dim) in ``box`` with ``n`` points per axis, each point
    displaced uniformly by up to ``jitter`` lattice spacings per axis (folded back into the box)."""
    dim = box.dim
    counts = np.broadcast_to(np.asarray(n, dtype=np.int64), (dim,))
    axes = [(np.arange(c) + 0.5) * (L / c) for c, L in zip(counts, box.lengths, strict=True)]
    x = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, dim)
    if jitter:
        rng = np.random.default_rng(seed)
        x = x + rng.uniform(-jitter, jitter, x.shape) * (box.lengths / counts)
        x = np.clip(box.wrap(x), 0.0, box.lengths)
    return x


def synthetic_flow(n: int = 128, length: float = 0.042, rho_ref: float = 1000.0,
                   amplitude: float = 0.1, n_ngb: float = 32.0, jitter: float = 0.1,
                   noise: float = 0.02, seed: int = 0) -> Snapshot:
    """A doubly periodic 2D snapshot with vortices and shear layers and particle noise.

    v = amplitude [(-cos k x sin k y, sin k x cos k y) + 0.5 sin(7 k0 y) e1] with k = 4 k0,
    k0 = 2π/L: a Taylor–Green vortex array (vortex cores) over a Kolmogorov shear mode (shear
    layers). Positions are jittered by ``jitter`` Δl and velocities carry ``noise`` × amplitude
    of white noise (the paper's "thermal noise"). rho is the kernel density (Eq. 2).
    """
    from ..analysis import kernel_fields

    box = Box([length, length])
    rng = np.random.default_rng(seed)
    x = lattice(n, box, jitter=jitter, seed=seed)
    k0 = 2 * np.pi / length
    k = 4 * k0
    X, Y = x[:, 0], x[:, 1]
    v = amplitude * np.column_stack([
        -np.cos(k * X) * np.sin(k * Y) + 0.5 * np.sin(7 * k0 * Y),
        np.sin(k * X) * np.cos(k * Y)])
    v += noise * amplitude * rng.standard_normal(v.shape)
    dl = length / n
    m = np.full(len(x), rho_ref * dl * dl)
    H = np.full(len(x), kernels.support_radius(n_ngb, dl, 2))
    rho = kernel_fields(x, v, m, H, box).rho
    config = {"case": "synthetic_flow", "n": n, "length": length, "amplitude": amplitude,
              "jitter": jitter, "noise": noise, "seed": seed,
              "kernel": {"name": "wendland_c4", "n_ngb": n_ngb}}
    return Snapshot(x=x, v=v, m=m, box=box, H=H, rho=rho, config=config)
