"""Kernel-element analysis (paper Secs. II–III, IV.C, Apps. A–B)."""

from .fields import KernelFields, kernel_fields
from .stress import PrincipalStresses, principal_stresses, split_stress

__all__ = ["KernelFields", "PrincipalStresses", "kernel_fields", "principal_stresses",
           "split_stress"]
