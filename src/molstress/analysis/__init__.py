"""Kernel-element analysis (paper Secs. II–III, IV.C, Apps. A–B) and turbulence diagnostics
(Sec. IV.B: grids, vorticity, u_rms, enstrophy, energy balance, spectra)."""

from .fields import KernelFields, kernel_fields
from .smoothing import adaptive_H
from .grid import (energy_balance, enstrophy, grid_points, sample_grid, time_average, u_rms,
                   vorticity)
from .spectrum import Spectrum, energy_spectrum, fit_power_law, mean_spectrum
from .stress import PrincipalStresses, principal_stresses, split_stress

__all__ = ["KernelFields", "PrincipalStresses", "Spectrum", "adaptive_H", "energy_balance",
           "energy_spectrum", "enstrophy", "fit_power_law", "grid_points", "kernel_fields",
           "mean_spectrum", "principal_stresses", "sample_grid", "split_stress", "time_average",
           "u_rms", "vorticity"]
