"""Kernel-based fluid element quantities at arbitrary points (paper Sec. II, App. A)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import kernels as _kernels
from ..core import validate
from ..core.box import Box, pad3
from ..neighbors import CellList
from . import _fields


@dataclass(frozen=True)
class KernelFields:
    """Kernel-element fields at n points in ``dim`` dimensions (SI units).

    points (n, dim) m; H (n,) m; rho (n,) kg/m^dim (Eq. 2); momentum (n, dim) (Eq. 3);
    U (n, dim) m/s (Eq. 4, mass-weighted); grad_U (n, dim, dim), grad_U[:, a, b] = ∂_b U_a;
    tau (n, dim, dim) Pa·m^(3-dim) (Eq. 10); div_tau (n, dim) (exact divergence of the tau field);
    spherical_force (n, dim) = -div(tr(tau)/dim I) (Eq. 27); a_avg (n, dim) m/s^2 or None,
    the mass-weighted kernel average of the particle accelerations, so that Eq. (9) reads
    rho dU/dt = div_tau + rho a_avg; n_eff (n,) = C_d H^d Σ W (effective neighbour number).
    Points without any particle inside their support have rho = 0 and NaN elsewhere.
    """

    points: np.ndarray
    H: np.ndarray
    rho: np.ndarray
    momentum: np.ndarray
    U: np.ndarray
    grad_U: np.ndarray
    tau: np.ndarray
    div_tau: np.ndarray
    spherical_force: np.ndarray
    a_avg: np.ndarray | None
    n_eff: np.ndarray
    kernel: str
    box: Box

    @property
    def dim(self) -> int:
        return self.box.dim

    @property
    def vorticity(self) -> np.ndarray:
        """ω = ∂_1 U_2 - ∂_2 U_1 of the kernel velocity (n,) 1/s (2D and 3D: the x3 component)."""
        if self.dim < 2:
            raise ValueError("vorticity needs dim >= 2")
        return self.grad_U[:, 1, 0] - self.grad_U[:, 0, 1]

    def peculiar_momentum_sum(self, x, v, m) -> np.ndarray:
        """Σ_j m_j w_j W(x - x_j) at every point (n, dim): zero by App. A (brute force, for
        checks)."""
        k = _kernels.get(self.kernel)
        x = np.asarray(x, dtype=np.float64).reshape(-1, self.dim)
        v = np.asarray(v, dtype=np.float64).reshape(-1, self.dim)
        m = np.broadcast_to(np.asarray(m, dtype=np.float64), (x.shape[0],))
        d = self.box.minimum_image(self.points[:, None, :] - self.box.wrap(x)[None, :, :])
        W = k.w(np.linalg.norm(d, axis=-1), self.H[:, None], self.dim)
        w = v[None, :, :] - self.U[:, None, :]
        return np.einsum("j,ij,ija->ia", m, W, w)


def kernel_fields(x, v, m, H, box: Box, kernel: str = "wendland_c4", points=None,
                  a=None) -> KernelFields:
    """Kernel density, momentum, velocity and molecular stress at ``points``.

    x: (N, dim) particle positions [m]; v: (N, dim) velocities [m/s]; m: scalar or (N,) masses
    [kg]; H: scalar or (n,) kernel support radius per point [m] (W = 0 for r >= H);
    box: ``molstress.Box``; kernel: a registered kernel name; points: (n, dim) evaluation points
    [m], default the particle positions; a: optional (N, dim) particle accelerations [m/s^2].

    Implements Eqs. (2)–(5), (9), (10) and (27) of Okraschevski et al., PRE 103, 033304 (2021),
    with per-particle masses: rho = Σ m_j W, U = Σ m_j v_j W / rho, w_j = v_j - U,
    tau = -Σ m_j w_j w_j^T W. Results do not depend on the thread count (gather loops).
    A point with no particle within H holds an empty kernel element: rho = 0, momentum 0, and
    U, grad_U, tau, div_tau NaN (Eq. 4 divides by rho).
    """
    validate.check_box(box)
    dim = box.dim
    k = _kernels.get(kernel)
    x = validate.vectors("x", x, dim)
    n_part = x.shape[0]
    if n_part == 0:
        raise ValueError("x holds no particles")
    v = validate.vectors("v", v, dim, n_part)
    m = validate.positive("m", m, n_part)
    acc = None if a is None else validate.vectors("a", a, dim, n_part)
    x = validate.inside("x", x, box)
    pts = x if points is None else validate.inside(
        "points", validate.vectors("points", points, dim), box)
    n = pts.shape[0]
    if n == 0:                  # numpy's 'zero-size array to reduction operation maximum'
        raise ValueError("points holds no evaluation points")
    H = validate.positive("H", H, n)
    validate.support_fits(H, box)

    cells = CellList.build(x, box, float(H.max()))
    order = cells.order
    vs3 = pad3(v)[order]
    as3 = pad3(acc)[order] if acc is not None else np.zeros((1, 3))
    rho = np.empty(n)
    sumW = np.empty(n)
    U, div_tau, f_sph, a_avg = (np.empty((n, 3)) for _ in range(4))
    gradU, tau = np.empty((n, 3, 3)), np.empty((n, 3, 3))
    sigma, table = k.tables(dim)
    _fields.kernel_fields(pad3(pts), H, cells.x3, vs3, np.ascontiguousarray(m[order]), as3,
                          acc is not None, cells.start, cells.lengths3, cells.periodic3,
                          cells.ncell3, cells.capacity(float(H.max())), dim, sigma, table,
                          rho, sumW, U, gradU, tau, div_tau, f_sph, a_avg)
    s, t = np.s_[:, :dim], np.s_[:, :dim, :dim]
    U = np.ascontiguousarray(U[s])
    return KernelFields(
        points=pts, H=H, rho=rho, momentum=np.where(rho[:, None] > 0, rho[:, None] * U, 0.0), U=U,
        grad_U=np.ascontiguousarray(gradU[t]), tau=np.ascontiguousarray(tau[t]),
        div_tau=np.ascontiguousarray(div_tau[s]),
        spherical_force=np.ascontiguousarray(f_sph[s]),
        a_avg=np.ascontiguousarray(a_avg[s]) if acc is not None else None,
        n_eff=_kernels.NGB_FACTOR[dim] * H**dim * sumW, kernel=k.name, box=box)
