"""Figure of the nozzle example (paper Sec. III)."""

from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt

from ..analysis.nozzle import NozzleResult
from ..io.atomic import atomic_path


def plot_nozzle(res: NozzleResult, path: str | Path) -> Path:
    """tau_mol,11(x1) and ∂1 tau_mol,11(x1): particles vs continuum, as a PNG."""
    fig, ax = plt.subplots(1, 2, figsize=(10, 4), constrained_layout=True)
    ax[0].plot(res.x1, res.tau11, "o", ms=3, label="particles (Eq. 15)")
    ax[0].plot(res.x1, res.tau11_continuum, "-", label="continuum")
    ax[0].set_ylabel(r"$\tau_{\mathrm{mol},11}$ [Pa m]")
    ax[1].plot(res.x1, res.dtau11, "o", ms=3, label="particles")
    ax[1].plot(res.x1, res.dtau11_continuum, "-", label="continuum")
    ax[1].set_ylabel(r"$\partial_1 \tau_{\mathrm{mol},11}$ [Pa]")
    for a in ax:
        a.set_xlabel(r"$x_1$ [m]")
        a.axhline(0.0, color="k", lw=0.5)
        a.legend()
    fig.suptitle(rf"Nozzle $v_1 = a x_1^2$, $a$ = {res.a:g} 1/(m s), "
                 rf"$\Delta l$ = {res.spacing:g} m, $N_{{NGB}}$ = {res.n_ngb:g}, {res.kernel}")
    path = Path(path)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=120, format="png")
    plt.close(fig)
    return path
