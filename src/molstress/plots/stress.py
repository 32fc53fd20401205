"""Maps of the molecular stress in the style of the paper's Fig. 5."""

from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.patches import Rectangle

from ..io.atomic import atomic_path


def _quiver(ax, X, Y, vec, step, vmax):
    """Headless segments (eigenvectors have no sign), centred on their points; a segment of
    magnitude vmax spans one arrow spacing, so t_I and t_II share one scale (as in Fig. 5)."""
    s = np.s_[::step, ::step]
    spacing = step * (X[1, 0] - X[0, 0]) if X.shape[0] > 1 else 1.0
    ax.quiver(X[s], Y[s], vec[..., 0][s], vec[..., 1][s], pivot="middle", headwidth=0,
              headlength=0, headaxislength=0, color="k", width=0.002, angles="xy",
              scale_units="xy", scale=vmax / spacing)


def plot_stress_maps(X, Y, tau_principal, scaled, vorticity, path: str | Path,
                     zoom_center=None, zoom_size=None, title: str = "") -> Path:
    """Six panels as the paper's Fig. 5: tau_I and tau_II maps (a, b); scaled principal
    directions t_I, t_II (Eq. 24) over the vorticity (c, d) and a zoomed region of each (e, f).

    X, Y: (nx, ny) grid coordinates [m]; tau_principal (nx, ny, 2); scaled (nx, ny, 2, 2) with
    scaled[..., :, k] the k-th scaled direction; vorticity (nx, ny) [1/s]. The zoom defaults to
    the square of side L/6 around the most negative tau_II.
    """
    extent = [X.min(), X.max(), Y.min(), Y.max()]
    Lx, Ly = extent[1] - extent[0], extent[3] - extent[2]
    if zoom_center is None:
        i = np.unravel_index(np.argmin(tau_principal[..., 1]), X.shape)
        zoom_center = (X[i], Y[i])
    # at least three grid steps, so that a coarse grid's zoom has an extent on both axes
    steps = [L / max(1, n - 1) for L, n in zip((Lx, Ly), X.shape, strict=True)]
    size = max(zoom_size or min(Lx, Ly) / 6, 3 * max(steps))
    x0 = min(max(zoom_center[0] - size / 2, extent[0]), extent[1] - size)
    y0 = min(max(zoom_center[1] - size / 2, extent[2]), extent[3] - size)

    fig, axes = plt.subplots(3, 2, figsize=(11, 15), constrained_layout=True)
    wmax = float(np.percentile(np.abs(vorticity), 99)) or 1.0
    names = [r"$\tau_I$", r"$\tau_{II}$"]
    for k in range(2):
        ax = axes[0, k]
        im = ax.imshow(tau_principal[..., k].T, origin="lower", extent=extent, cmap="viridis")
        fig.colorbar(im, ax=ax, label=f"{names[k]} [Pa m]")
        ax.set_title(f"({'ab'[k]}) {names[k]}")
    step = max(1, X.shape[0] // 48)
    zoom = (X >= x0) & (X <= x0 + size) & (Y >= y0) & (Y <= y0 + size)
    iz = np.nonzero(zoom.any(axis=1))[0]
    jz = np.nonzero(zoom.any(axis=0))[0]
    sub = np.s_[iz[0]: iz[-1] + 1, jz[0]: jz[-1] + 1]
    zstep = max(1, len(iz) // 28)
    vmax = float(np.max(np.abs(tau_principal))) or 1.0
    for k in range(2):
        vec = scaled[..., :, k]
        for row, (sl, st, lim) in enumerate([(np.s_[:, :], step, None), (sub, zstep, True)], 1):
            ax = axes[row, k]
            im = ax.imshow(vorticity[sl].T, origin="lower", cmap="RdBu_r", vmin=-wmax, vmax=wmax,
                           extent=[X[sl].min(), X[sl].max(), Y[sl].min(), Y[sl].max()])
            _quiver(ax, X[sl], Y[sl], vec[sl], st, vmax)
            if lim is None:
                ax.add_patch(Rectangle((x0, y0), size, size, fill=False, ec="k", lw=1.5))
                ax.set_title(f"({'cd'[k]}) scaled t_{'I' * (k + 1)} over vorticity")
            else:
                ax.set_title(f"({'ef'[k]}) detail of t_{'I' * (k + 1)}")
            fig.colorbar(im, ax=ax, label=r"$\omega$ [1/s]")
    for ax in axes.flat:
        ax.set_xlabel(r"$x_1$ [m]")
        ax.set_ylabel(r"$x_2$ [m]")
    if title:
        fig.suptitle(title)
    path = Path(path)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110, format="png")
    plt.close(fig)
    return path
