"""Principal stresses and the spherical/deviatoric split of tau_mol (paper Eqs. 21–24, 26)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class PrincipalStresses:
    """Eigen-decomposition tau t_k = tau_k t_k (Eq. 21) of n symmetric (dim, dim) tensors.

    values (n, dim): tau_I >= tau_II (>= tau_III), Eq. (22) in 2D;
    directions (n, dim, dim): unit principal directions, directions[:, :, k] belongs to
    values[:, k] (Eq. 23, normalised; the sign of each direction is arbitrary);
    scaled (n, dim, dim): tau_k t_k / |t_k| (Eq. 24), the vectors drawn in the paper's Fig. 5.
    """

    values: np.ndarray
    directions: np.ndarray

    @property
    def scaled(self) -> np.ndarray:
        return self.directions * self.values[:, None, :]


def _symmetric(tau) -> np.ndarray:
    tau = np.asarray(tau, dtype=np.float64)
    if tau.ndim == 2:
        tau = tau[None]
    if tau.ndim != 3 or tau.shape[1] != tau.shape[2] or tau.shape[1] not in (1, 2, 3):
        raise ValueError(f"tau must have shape (n, dim, dim) with dim in 1..3, got {tau.shape}")
    if not np.all(np.isfinite(tau)):
        raise ValueError("tau contains NaN or inf")
    scale = np.max(np.abs(tau), axis=(1, 2), initial=0.0)
    if np.any(np.abs(tau - np.swapaxes(tau, 1, 2)).max(axis=(1, 2)) > 1e-12 * scale):
        raise ValueError("tau must be symmetric")
    return tau


def _principal_2d(tau: np.ndarray) -> PrincipalStresses:
    """Closed form, Eqs. (22)–(23)."""
    t11, t22, t12 = tau[:, 0, 0], tau[:, 1, 1], tau[:, 0, 1]
    mean = 0.5 * (t11 + t22)
    radius = np.hypot(0.5 * (t11 - t22), t12)
    values = np.stack([mean + radius, mean - radius], axis=1)
    directions = np.empty_like(tau)
    for k in range(2):
        lam = values[:, k]
        # Eq. (23), t = (1, (lam - t11)/t12), scaled by t12; of the two equivalent forms take the
        # longer one so that t12 -> 0 stays accurate.
        a = np.stack([t12, lam - t11], axis=1)
        b = np.stack([lam - t22, t12], axis=1)
        na, nb = np.linalg.norm(a, axis=1), np.linalg.norm(b, axis=1)
        vec = np.where((na >= nb)[:, None], a, b)
        norm = np.maximum(na, nb)
        # isotropic tensor: every direction is principal; take the axes
        iso = norm <= 1e-300
        vec[iso] = np.eye(2)[k]
        norm[iso] = 1.0
        directions[:, :, k] = vec / norm[:, None]
    return PrincipalStresses(values, directions)


def principal_stresses(tau) -> PrincipalStresses:
    """Principal stresses and directions of tau (n, dim, dim) or (dim, dim).

    2D uses the closed form of Eqs. (22)–(23); 1D is trivial; 3D uses ``numpy.linalg.eigh``.
    Eigenvalues are sorted in descending order (tau_I >= tau_II >= tau_III).
    """
    tau = _symmetric(tau)
    dim = tau.shape[1]
    if dim == 1:
        return PrincipalStresses(tau[:, :, 0].copy(), np.ones_like(tau))
    if dim == 2:
        return _principal_2d(tau)
    values, vectors = np.linalg.eigh(tau)
    return PrincipalStresses(values[:, ::-1].copy(), vectors[:, :, ::-1].copy())


def split_stress(tau) -> tuple[np.ndarray, np.ndarray]:
    """(spherical, deviatoric) parts of tau (Eq. 26): sp = tr(tau)/dim I, dev = tau - sp.

    The force of the spherical part, -div(sp) (Eq. 27), is ``KernelFields.spherical_force``.
    """
    tau = _symmetric(tau)
    dim = tau.shape[1]
    sp = (np.trace(tau, axis1=1, axis2=2) / dim)[:, None, None] * np.eye(dim)
    return sp, tau - sp
