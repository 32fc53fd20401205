"""matplotlib figures (PNG), drawn without a display."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

from .nozzle import plot_nozzle  # noqa: E402
from .stress import plot_stress_maps  # noqa: E402

__all__ = ["plot_nozzle", "plot_stress_maps"]
