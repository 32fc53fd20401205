"""Kinetic-energy spectra of doubly periodic grid data (Durran, Weyn & Menchaca 2017)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .grid import trapezoid_weights


@dataclass(frozen=True)
class Spectrum:
    """k (n,) 1/m bin centres p Δk; E (n,) m³/s² with Σ E Δk = ½⟨|v|²⟩ over all bins;
    dk = 2π/L; nyquist = π/Δx (bins beyond it are corners of the square wavenumber grid)."""

    k: np.ndarray
    E: np.ndarray
    dk: float
    nyquist: float

    def resolved(self) -> Spectrum:
        """Bins 1 .. Nyquist (the part to report and fit)."""
        keep = (self.k > 0) & (self.k <= self.nyquist * (1 + 1e-12))
        return Spectrum(self.k[keep], self.E[keep], self.dk, self.nyquist)

    def compensated(self, exponent: float) -> np.ndarray:
        """E(k) k^-exponent (flat for E ∝ k^exponent)."""
        return self.E * self.k ** (-exponent)


def energy_spectrum(u, v, L: float) -> Spectrum:
    """Isotropic spectrum of the velocity field (u, v) on an n x n grid of side L [m].

    Mean removed; û = FFT; Δk = 2π/L; bin p holds p Δk - Δk/2 <= |k| < p Δk + Δk/2;
    E(k_p) = Σ_bin (|û|² + |v̂|²) / (2 N⁴ Δk) (methods.md), so that Σ_p E(k_p) Δk = ½⟨|u|²⟩.
    """
    u, v = np.asarray(u, dtype=np.float64), np.asarray(v, dtype=np.float64)
    if u.ndim != 2 or u.shape != v.shape or u.shape[0] != u.shape[1]:
        raise ValueError(f"u and v must be square 2D arrays of one shape, got {u.shape}, {v.shape}")
    if not (np.all(np.isfinite(u)) and np.all(np.isfinite(v))):
        raise ValueError("u and v must be finite")
    if not (np.isfinite(L) and L > 0):
        raise ValueError(f"L must be a finite box side > 0 [m], got {L!r}")
    n = u.shape[0]
    uh = np.fft.fft2(u - u.mean())
    vh = np.fft.fft2(v - v.mean())
    dk = 2 * np.pi / L
    kk = np.fft.fftfreq(n, d=1.0 / n)          # integer wavenumbers
    kmag = np.hypot(kk[:, None], kk[None, :])
    p = np.floor(kmag + 0.5).astype(np.int64)
    power = (np.abs(uh) ** 2 + np.abs(vh) ** 2) / (2.0 * n**4 * dk)
    E = np.bincount(p.ravel(), weights=power.ravel())
    return Spectrum(np.arange(E.size) * dk, E, dk, np.pi * n / L)


def mean_spectrum(spectra: list[Spectrum], t=None) -> Spectrum:
    """Average of spectra of one grid: with their times t [s] (increasing, two or more) the
    trapezoidal time average over [t_0, t_n], as ``time_average`` takes u_rms and Ω, so that
    unevenly spaced snapshots (a run's off-schedule last one) weigh by the time they stand
    for; without, the plain mean."""
    if not spectra:
        raise ValueError("no spectra to average")
    E = np.array([s.E for s in spectra])
    if t is None:
        w = np.full(len(spectra), 1.0 / len(spectra))
    else:
        t = np.asarray(t, dtype=np.float64)
        if t.shape != (len(spectra),) or t.size < 2 or not np.all(np.diff(t) > 0):
            raise ValueError(f"t must be {len(spectra)} increasing times, two or more")
        w = trapezoid_weights(t)
    return Spectrum(spectra[0].k, w @ E, spectra[0].dk, spectra[0].nyquist)


def fit_power_law(k, E, kmin: float, kmax: float) -> tuple[float, float]:
    """Least-squares fit of log E = a log k + b over kmin <= k <= kmax: (a, standard error of a)."""
    k, E = np.asarray(k, dtype=np.float64), np.asarray(E, dtype=np.float64)
    if k.ndim != 1 or k.shape != E.shape:
        raise ValueError(f"k and E must be 1D arrays of one length, got {k.shape} and {E.shape}")
    sel = (k >= kmin) & (k <= kmax) & (E > 0)
    # distinct k: a line through one k has no slope (a singular matrix's LinAlgError)
    if np.unique(k[sel]).size < 3:
        raise ValueError(f"fewer than 3 positive bins between {kmin:g} and {kmax:g} 1/m")
    X, Y = np.log(k[sel]), np.log(E[sel])
    A = np.column_stack([X, np.ones_like(X)])
    coef = np.linalg.lstsq(A, Y, rcond=None)[0]
    dof = X.size - 2
    resid = Y - A @ coef
    s2 = float(resid @ resid) / dof if dof > 0 else 0.0
    cov = s2 * np.linalg.inv(A.T @ A)
    return float(coef[0]), float(np.sqrt(cov[0, 0]))
