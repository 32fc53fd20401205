"""molstress: implicit molecular stresses of kernel-based fluid elements.

Implements Okraschevski, Buerkle, Koch & Bauer, "Implicit molecular stresses in weakly
compressible particle-based discretization methods for fluid flow", Phys. Rev. E 103, 033304
(2021). Nothing is compiled at import time; numba compiles each loop on first use and caches it.
"""

from . import _jit

_jit.configure()

from . import analysis, io, kernels  # noqa: E402
from .core import Box  # noqa: E402

__version__ = "0.1.0"
__all__ = ["Box", "analysis", "io", "kernels", "__version__"]
