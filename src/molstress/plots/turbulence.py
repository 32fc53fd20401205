"""Figures of the turbulence report: time series, Fig. 3 (|v|, ω), Fig. 4 (spectrum), Fig. 6,
and the decay of a Taylor–Green run."""

from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from ..io.atomic import atomic_path


def _save(fig, path) -> Path:
    path = Path(path)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110, format="png")
    plt.close(fig)
    return path


def plot_timeseries(t_series, urms_series, t_snap, urms_snap, omega_snap, interval, path) -> Path:
    """u_rms(t) (particles and grid) and Ω(t) (grid), with the averaging interval shaded."""
    fig, ax = plt.subplots(1, 2, figsize=(11, 4), constrained_layout=True)
    ax[0].plot(t_series, urms_series, lw=1, label="particles (mass-weighted)")
    ax[0].plot(t_snap, urms_snap, "o", ms=3, label="grid (Eq. 18)")
    ax[0].set_ylabel(r"$u_\mathrm{rms}$ [m/s]")
    ax[1].plot(t_snap, omega_snap, "o-", ms=3)
    ax[1].set_ylabel(r"$\Omega$ [1/s$^2$] (Eq. 20)")
    for a in ax:
        a.set_xlabel("t [s]")
        if interval is not None:
            a.axvspan(*interval, color="0.9", zorder=0)
    ax[0].legend()
    return _save(fig, path)


def plot_fields(X, Y, speed, omega, t, path) -> Path:
    """Fig. 3: velocity magnitude and vorticity."""
    fig, ax = plt.subplots(1, 2, figsize=(12, 5.2), constrained_layout=True)
    ext = [X.min(), X.max(), Y.min(), Y.max()]
    im = ax[0].imshow(speed.T, origin="lower", extent=ext, cmap="viridis")
    fig.colorbar(im, ax=ax[0], label="|v| [m/s]")
    w = float(np.percentile(np.abs(omega), 99)) or 1.0
    im = ax[1].imshow(omega.T, origin="lower", extent=ext, cmap="RdBu_r", vmin=-w, vmax=w)
    fig.colorbar(im, ax=ax[1], label=r"$\omega$ [1/s]")
    ax[0].set_title(f"(a) velocity magnitude, t = {t:.3g} s")
    ax[1].set_title(f"(b) vorticity, t = {t:.3g} s")
    for a in ax:
        a.set_xlabel(r"$x_1$ [m]")
        a.set_ylabel(r"$x_2$ [m]")
    return _save(fig, path)


def plot_spectrum(k, E, fits, k_forcing, k_kernel, path, title="") -> Path:
    """Fig. 4: E(k) with fitted power laws; forcing (unless None) and kernel-diameter
    wavenumbers marked."""
    fig, ax = plt.subplots(figsize=(6.5, 5), constrained_layout=True)
    ax.loglog(k, E, "k.-", lw=1, label="E(k)")
    for name, (slope, err, kmin, kmax) in fits.items():
        sel = (k >= kmin) & (k <= kmax)
        if np.count_nonzero(sel) >= 2:
            k0 = k[sel][0]
            ax.loglog(k[sel], E[sel][0] * (k[sel] / k0) ** slope, "--",
                      label=f"{name}: $k^{{{slope:.2f} \\pm {err:.2f}}}$")
    if k_forcing is not None:
        ax.axvline(k_forcing, color="tab:green", lw=1,
                   label=f"forcing $k_2$ = {k_forcing:.0f} 1/m")
    ax.axvline(k_kernel, color="tab:red", lw=1,
               label=f"kernel diameter $2\\pi/(2H)$ = {k_kernel:.0f} 1/m")
    ax.set_xlabel("k [1/m]")
    ax.set_ylabel(r"E(k) [m$^3$/s$^2$]")
    ax.legend(fontsize=8)
    ax.set_title(title)
    return _save(fig, path)


def plot_juxtaposition(X, Y, t2, v, omega, sub, path) -> Path:
    """Fig. 6: detail of the scaled t_II (left) beside the velocity field (right), over ω."""
    fig, ax = plt.subplots(1, 2, figsize=(12, 5.5), constrained_layout=True)
    Xs, Ys, ws = X[sub], Y[sub], omega[sub]
    ext = [Xs.min(), Xs.max(), Ys.min(), Ys.max()]
    w = float(np.percentile(np.abs(ws), 99)) or 1.0
    step = max(1, Xs.shape[0] // 24)
    s = np.s_[::step, ::step]
    for a, vec, name, head in ((ax[0], t2[sub], r"(a) scaled $t_{II}$", False),
                               (ax[1], v[sub], "(b) velocity", True)):
        im = a.imshow(ws.T, origin="lower", extent=ext, cmap="RdBu_r", vmin=-w, vmax=w)
        kw = {} if head else dict(headwidth=0, headlength=0, headaxislength=0, pivot="middle")
        a.quiver(Xs[s], Ys[s], vec[..., 0][s], vec[..., 1][s], color="k", width=0.003, **kw)
        a.set_title(name)
        a.set_xlabel(r"$x_1$ [m]")
        a.set_ylabel(r"$x_2$ [m]")
        fig.colorbar(im, ax=a, label=r"$\omega$ [1/s]")
    return _save(fig, path)


def plot_taylor_green(t_series, exact_series, max_v_series, tg, path) -> Path:
    """The decay of a Taylor–Green run: (a) the particles' max|v| (time series), the projected
    amplitude and the largest kernel velocity (snapshots, both scaled to the analytic amplitude
    they are measured against) beside U e^{bt}; (b) the errors and the particle noise in per
    cent. tg: the report's Taylor–Green summary (per snapshot: ``t``, the analytic ``exact``
    and ``taylor_green_errors``' keys)."""
    fig, ax = plt.subplots(1, 2, figsize=(11, 4), constrained_layout=True)
    t_snap, ex = tg["t"], np.asarray(tg["exact"])
    ax[0].semilogy(t_series, exact_series, "k-", lw=1, label=r"analytic $U e^{bt}$")
    ax[0].semilogy(t_series, max_v_series, lw=1, label="max|v| (particles)")
    ax[0].semilogy(t_snap, ex * (1 + np.asarray(tg["projected"])), "o", ms=4,
                   label="projected amplitude")
    ax[0].semilogy(t_snap, ex * (1 + np.asarray(tg["kernel"])), "s", ms=4, mfc="none",
                   label="max|U| (kernel velocity, Eq. 4)")
    ax[0].set_ylabel("amplitude [m/s]")
    ax[0].set_title("(a) decay")
    err_series = 100 * (np.asarray(max_v_series) / np.asarray(exact_series) - 1)
    ax[1].plot(t_series, err_series, lw=1, label="max|v|")
    ax[1].plot(t_snap, 100 * np.asarray(tg["projected"]), "o-", ms=4, label="projected")
    ax[1].plot(t_snap, 100 * np.asarray(tg["kernel"]), "s-", ms=4, mfc="none",
               label="max|U|")
    ax[1].plot(t_snap, 100 * np.asarray(tg["noise"]), "k^:", ms=3, lw=1,
               label="velocity off the mode")
    ax[1].axhline(0, color="0.6", lw=0.8)
    ax[1].set_ylabel("error [%]")
    ax[1].set_title("(b) errors against the analytic amplitude")
    for a in ax:
        a.set_xlabel("t [s]")
        a.legend(fontsize=8)
    return _save(fig, path)
