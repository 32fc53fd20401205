"""The paper-style report of a run (Sec. IV.B–C, Figs. 3–6): ``molstress report RUN_DIR``.

For every 2D snapshot of the run: nearest-particle sampling on a grid twice as fine as the
particle spacing, vorticity, u_rms (Eq. 18), enstrophy (Eq. 20) and the spectrum (Durran et al.
2017); time averages over I_T (default [3, 8.4] s, clipped to the run), the energy balance
(Eq. 19) with ε_inj from the time series, fitted cascade slopes, and the molecular-stress maps of
Figs. 5–6 at t* (default 4.1 s, or the snapshot nearest to it). A Taylor–Green run (unforced,
from the lattice) also gets its decay against the analytic amplitude: the errors of max|v|, of
the projected amplitude and of the largest kernel velocity (Eq. 4). Writes ``index.html``,
``summary.json`` and PNG figures.
"""

from __future__ import annotations

import html
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from tqdm import tqdm

from . import kernels
from .analysis import (energy_balance, energy_spectrum, enstrophy, fit_power_law, grid_points,
                       kernel_fields, mean_spectrum, principal_stresses, sample_grid,
                       time_average, u_rms, vorticity)
from .cases.initial import taylor_green_amplitude, taylor_green_errors, taylor_green_rate
from .config.schema import Config
from .io import output_snapshots, pysph, read_snapshot
from .io.atomic import write_text
from .io.gizmo import snapshot_time
from .io.timeseries import read_timeseries

#: The schema's defaults, for settings a run's stored configuration lacks.
_DEFAULTS = Config()

#: The paper's MFM run at Δl = 125 µm (Sec. IV.B) and the experiment of Rivera & Wu (2000).
PAPER = {"u_rms": 0.11, "enstrophy": 8200.0, "enstrophy_ratio": 2.7, "slope_inverse": -1.2,
         "slope_direct": -5.7, "saturation_k": 6000.0}
EXPERIMENT = {"u_rms": 0.11, "enstrophy": 3000.0, "enstrophy_ratio": 1.0}


@dataclass(frozen=True)
class GridState:
    """One snapshot on its grid: t s; X, Y (n, n) m; u, v, omega (n, n); snapshot."""

    t: float
    X: np.ndarray
    Y: np.ndarray
    u: np.ndarray
    v: np.ndarray
    omega: np.ndarray
    snap: object


def grid_state(snap, refine: int = 2) -> GridState:
    """Nearest-particle sampling on a grid ``refine`` times as fine as the mean spacing."""
    if snap.dim != 2:
        raise ValueError(f"the report needs 2D snapshots, this one is {snap.dim}D")
    if snap.box.lengths[0] != snap.box.lengths[1]:
        raise ValueError("the report needs a square box (isotropic spectrum)")
    spacing = snap.box.mean_spacing(snap.n)
    n = refine * int(round(snap.box.lengths[0] / spacing))
    axes, _ = grid_points(snap.box, (n, n))
    X, Y = np.meshgrid(*axes, indexing="ij")
    g = sample_grid(snap.x, snap.v, snap.box, (n, n))
    w = vorticity(g[..., 0], g[..., 1], snap.box.lengths)
    return GridState(snap.time, X, Y, g[..., 0], g[..., 1], w, snap)


def _fits(spec, k2: float, k_kernel: float) -> dict:
    r = spec.resolved()
    fits = {}
    for name, lo, hi in (("inverse cascade", 2 * spec.dk, 0.8 * k2),
                         ("direct cascade", 1.2 * k2, min(k_kernel, spec.nyquist))):
        try:
            slope, err = fit_power_law(r.k, r.E, lo, hi)
            fits[name] = (slope, err, lo, hi)
        except ValueError:
            pass
    return fits


def _saturation_k(spec, k2: float) -> float | None:
    """Where the spectrum stops falling: the wavenumber of its minimum beyond the forcing."""
    r = spec.resolved()
    sel = r.k > k2
    if np.count_nonzero(sel) < 3:
        return None
    return float(r.k[sel][np.argmin(r.E[sel])])


def _taylor_green_exact(cfg: dict, nu: float, mu: float, L: float):
    """The analytic amplitude U e^{bt}, b = -(2νk² + μ), as a function of t [s], for an unforced
    run (the caller checks χ = 0) that started as the Taylor–Green vortex on the lattice
    (``initial.velocity = "taylor_green"``); None for any other run. ν [m²/s], μ [1/s], the box
    side L [m]."""
    init = cfg.get("initial", {})
    if init.get("velocity") != "taylor_green" or init.get("snapshot"):
        return None
    U = float(init["amplitude"])
    return lambda t: taylor_green_amplitude(U, nu, L, t, mu)


def _taylor_green(t, errors: list[dict], exact, series, nu: float, mu: float, L: float):
    """(summary, curves) of a Taylor–Green run's decay against ``exact`` (U e^{bt}, so U is
    exact(0)): per snapshot (times t [s]) the errors of ``taylor_green_errors``, and from the
    time series (every row) the largest max|v| error on the way, PySPH's L∞ metric. curves are
    (t, analytic, max|v|) of the time series for the figure."""
    summary = {"U": float(exact(0.0)),
               "decay_rate": taylor_green_rate(nu, L, mu), "t": t.tolist(),
               "exact": exact(t).tolist(), **{k: [e[k] for e in errors] for k in errors[0]}}
    if series is not None:
        ts, vmax = series["t"], series["max_v"]
    else:
        ts, vmax = t, exact(t) * (1 + np.array(summary["max_v"]))
    analytic = exact(ts)
    err = vmax / analytic - 1
    i = int(np.argmax(np.abs(err)))
    summary["largest_max_v"] = {"error": float(err[i]), "t": float(ts[i])}
    return summary, (ts, analytic, vmax)


def _setting(cfg: dict, section: str, key: str):
    """cfg[section][key] of the run's stored configuration, or the schema's default where the
    snapshots carry none (GIZMO's own)."""
    return cfg.get(section, {}).get(key, getattr(getattr(_DEFAULTS, section), key))


def build_report(run_dir: str | Path, out: str | Path | None = None,
                 interval=(3.0, 8.4), t_star: float = 4.1, progress: bool = True) -> dict:
    """Build the report of ``run_dir`` in ``out`` (default RUN_DIR/report); returns the summary.

    The snapshots are read one at a time, each reduced to its u_rms, Ω, spectrum (and
    Taylor–Green errors) before the next, so memory does not grow with their number; the one
    nearest t* is read again for the maps. ``progress``: a bar over the snapshots on a
    terminal."""
    from .plots import plot_stress_maps
    from .plots.turbulence import (plot_fields, plot_juxtaposition, plot_spectrum,
                                   plot_taylor_green, plot_timeseries)

    t0, t1 = (float(v) for v in interval)
    if not (np.isfinite(t0) and np.isfinite(t1) and 0 <= t0 < t1):
        raise ValueError(f"the averaging interval must be 0 <= T0 < T1 [s], got {t0:g} {t1:g}")
    if not (np.isfinite(t_star) and t_star >= 0):
        raise ValueError(f"t* must be a finite time >= 0 [s], got {t_star:g}")
    run_dir = Path(run_dir)
    if not run_dir.is_dir():
        raise ValueError(f"{run_dir}: no such run directory")
    paths = output_snapshots(run_dir)
    if not paths:
        raise ValueError(f"{run_dir}: no snapshot_NNN.hdf5 (nor another code's snapshots) in "
                         f"the run directory")
    if paths[0].is_file() and pysph.is_pysph(paths[0]):
        raise ValueError(f"{run_dir}: PySPH output, which records neither its domain nor its "
                         f"fluid: report takes runs of GIZMO-format snapshots (analyze and vtk "
                         f"read PySPH's, given --domain)")
    for path in paths[1:]:
        # each header before any snapshot is reduced, so that a damaged one (a copy cut
        # short fails HDF5's check of the file's length) is said at once, not after the
        # snapshots before it, seconds each at 336²
        snapshot_time(path)
    out = Path(out) if out is not None else run_dir / "report"
    first = read_snapshot(paths[0])
    cfg = first.config or {}
    nu, mu = float(_setting(cfg, "fluid", "nu")), float(_setting(cfg, "forcing", "mu"))
    k2 = float(_setting(cfg, "forcing", "k2"))
    # the header's, as analyze takes them (GIZMO's own snapshots record them too)
    n_ngb = first.n_ngb if first.n_ngb is not None else float(_setting(cfg, "kernel", "n_ngb"))
    kernel = first.kernel if first.kernel is not None else _setting(cfg, "kernel", "name")
    L = float(first.box.lengths[0])
    # the saturated state, its averages and the table against the paper are the forced flow's:
    # an unforced run (a decaying Taylor–Green vortex or Kolmogorov mode) has none of them, and
    # neither cascades nor a saturation past the forcing wavenumber
    forced = float(_setting(cfg, "forcing", "chi")) != 0.0
    exact = None if forced else _taylor_green_exact(cfg, nu, mu, L)

    t, urms, omega2, spectra, errors = [], [], [], [], []
    for k, path in enumerate(tqdm(paths, desc="report", unit="snapshot", leave=False,
                                  disable=None if progress else True)):
        snap = first if k == 0 else read_snapshot(path)
        try:
            s = grid_state(snap)
        except ValueError as exc:        # a 3D run, or a box that is not square
            raise ValueError(f"{path}: {exc}") from None
        t.append(s.t)
        urms.append(u_rms(s.u, s.v))
        omega2.append(enstrophy(s.omega))
        spectra.append(energy_spectrum(s.u, s.v, L))
        if exact is not None:
            errors.append(taylor_green_errors(snap.x, snap.v, snap.m, snap.box, exact(s.t),
                                              n_ngb, kernel))
    del first, snap, s
    t, urms, omega2 = np.array(t), np.array(urms), np.array(omega2)
    series = read_timeseries(run_dir / "timeseries.csv") \
        if (run_dir / "timeseries.csv").exists() else None

    u_avg = time_average(t, urms, interval) if forced else None
    o_avg = time_average(t, omega2, interval) if forced else None
    reached = u_avg is not None and o_avg is not None
    summary: dict = {"run": str(run_dir), "snapshots": len(paths), "t_last": float(t[-1]),
                     "forced": forced, "interval_requested": list(interval),
                     "reached_interval": reached,
                     "per_snapshot": {"t": t.tolist(), "u_rms": urms.tolist(),
                                      "enstrophy": omega2.tolist()}}
    spec = None
    if reached:
        span = u_avg[1]
        inside = (t >= span[0]) & (t <= span[1])
        spec = mean_spectrum([s for s, keep in zip(spectra, inside, strict=True) if keep],
                             t[inside])
        summary.update({"interval": list(span), "u_rms": u_avg[0], "enstrophy": o_avg[0],
                        "enstrophy_ratio": o_avg[0] / EXPERIMENT["enstrophy"]})
        if series is not None:
            e = time_average(series["t"], series["injected_power"], span)
            if e is not None:
                summary["energy_balance"] = energy_balance(e[0], nu, o_avg[0], mu, u_avg[0])
    elif forced:
        summary["not_reached"] = (f"the run ends at t = {t[-1]:.4g} s and has not reached the "
                                  f"averaging interval [{interval[0]:g}, {interval[1]:g}] s")

    # t*: the snapshot nearest to it
    i_star = int(np.argmin(np.abs(t - t_star)))
    st = grid_state(read_snapshot(paths[i_star]))
    summary["t_star"] = float(st.t)
    H = kernels.support_radius(n_ngb, st.snap.box.mean_spacing(st.snap.n), 2)
    k_kernel = 2 * np.pi / (2 * H)
    shown = spec if spec is not None else spectra[i_star]
    fits = _fits(shown, k2, k_kernel) if forced else {}
    summary["spectrum"] = {"averaged": spec is not None, "k_kernel": k_kernel,
                           "fits": {n: {"slope": f[0], "error": f[1], "kmin": f[2], "kmax": f[3]}
                                    for n, f in fits.items()},
                           "saturation_k": _saturation_k(shown, k2) if forced else None}
    if reached:
        summary["slope_inverse"] = fits.get("inverse cascade", (None,))[0]
        summary["slope_direct"] = fits.get("direct cascade", (None,))[0]
        summary["saturation_k"] = summary["spectrum"]["saturation_k"]

    figs = {}
    interval_shade = tuple(summary["interval"]) if reached else None
    figs["timeseries"] = plot_timeseries(
        series["t"] if series is not None else t, series["u_rms"] if series is not None else urms,
        t, urms, omega2, interval_shade, out / "timeseries.png")
    figs["fields"] = plot_fields(st.X, st.Y, np.hypot(st.u, st.v), st.omega, st.t,
                                 out / "fig3_fields.png")
    r = shown.resolved()
    figs["spectrum"] = plot_spectrum(r.k, r.E, fits, k2 if forced else None, k_kernel,
                                     out / "fig4_spectrum.png",
                                     title="time-averaged" if spec is not None
                                     else f"t = {st.t:.3g} s")
    # Figs. 5–6: kernel fields at grid points (twice as fine as the particles)
    pts = np.column_stack([st.X.ravel(), st.Y.ravel()])
    f = kernel_fields(st.snap.x, st.snap.v, st.snap.m, H, st.snap.box,
                      kernel=kernel, points=pts)
    pr = principal_stresses(f.tau)
    shape = st.X.shape
    vals, scaled = pr.values.reshape(*shape, 2), pr.scaled.reshape(*shape, 2, 2)
    figs["stress"] = plot_stress_maps(st.X, st.Y, vals, scaled, st.omega,
                                      out / "fig5_molecular_stress.png",
                                      title=f"molecular stress, t = {st.t:.3g} s")
    i = np.unravel_index(np.argmin(vals[..., 1]), shape)
    half = max(4, shape[0] // 12)
    sub = np.s_[max(0, i[0] - half): i[0] + half, max(0, i[1] - half): i[1] + half]
    figs["juxtaposition"] = plot_juxtaposition(st.X, st.Y, scaled[..., :, 1],
                                               np.stack([st.u, st.v], -1), st.omega, sub,
                                               out / "fig6_tII_vs_velocity.png")
    summary["tau_II_min"] = float(vals[..., 1].min())
    tg = None if exact is None else _taylor_green(t, errors, exact, series, nu, mu, L)
    if tg is not None:
        summary["taylor_green"], (ts, analytic, vmax) = tg
        figs["taylor_green"] = plot_taylor_green(ts, analytic, vmax, summary["taylor_green"],
                                                 out / "taylor_green_decay.png")
    summary["figures"] = {k: str(v.name) for k, v in figs.items()}
    write_text(out / "summary.json", json.dumps(summary, indent=2, default=float) + "\n")
    write_text(out / "index.html", _html(summary))
    return summary


def _row(name, key, fmt, summary):
    ours = summary.get(key)
    cell = (fmt.format(ours) if ours is not None else "–") if summary["reached_interval"] \
        else "not reached"
    paper = fmt.format(PAPER[key]) if key in PAPER else "–"
    exp = fmt.format(EXPERIMENT[key]) if key in EXPERIMENT else "–"
    return f"<tr><td>{name}</td><td>{cell}</td><td>{paper}</td><td>{exp}</td></tr>"


def _taylor_green_html(tg: dict) -> str:
    """The Taylor–Green section: the errors per snapshot and the largest on the way."""
    rows = "".join(
        f"<tr><td>{t:.4g}</td><td>{a:.4g}</td><td>{100 * mv:+.2f} %</td>"
        f"<td>{100 * pr:+.2f} %</td><td>{100 * ke:+.2f} %</td><td>{100 * no:.2f} %</td></tr>"
        for t, a, mv, pr, ke, no in zip(tg["t"], tg["exact"], tg["max_v"], tg["projected"],
                                        tg["kernel"], tg["noise"], strict=True))
    big = tg["largest_max_v"]
    return ("<h2>Taylor–Green decay</h2>"
            f"<p>Against the analytic amplitude U e<sup>bt</sup>, U = {tg['U']:.4g} m/s, "
            f"b = {tg['decay_rate']:.4g} 1/s. Largest max|v| error on the way (time series): "
            f"{100 * big['error']:+.2f} % at t = {big['t']:.4g} s.</p>"
            "<table><tr><th>t [s]</th><th>U e<sup>bt</sup> [m/s]</th><th>max|v|</th>"
            "<th>projected amplitude</th><th>max|U| (kernel velocity, Eq. 4)</th>"
            f"<th>velocity off the mode</th></tr>{rows}</table>")


def _html(s: dict) -> str:
    if not s["forced"]:
        note = ("<p>An unforced run (χ = 0): it decays, so it has no saturated state to average "
                "and nothing to set beside the paper's forced Kolmogorov flow; u<sub>rms</sub> "
                "and Ω per snapshot are in the time-series figure.</p>")
        table = ""
    else:
        note = f"<p><b>{html.escape(s['not_reached'])}</b>: no averaged numbers.</p>" \
            if not s["reached_interval"] else \
            f"<p>Averages over [{s['interval'][0]:.3g}, {s['interval'][1]:.3g}] s.</p>"
        rows = "".join([
            _row("u<sub>rms</sub> [m/s] (Eq. 18)", "u_rms", "{:.3g}", s),
            _row("Ω [1/s²] (Eq. 20)", "enstrophy", "{:.4g}", s),
            _row("Ω / Ω<sub>exp</sub>", "enstrophy_ratio", "{:.3g}", s),
            _row("inverse-cascade slope", "slope_inverse", "{:.2f}", s),
            _row("direct-cascade slope", "slope_direct", "{:.2f}", s),
            _row("spectrum saturation k [1/m]", "saturation_k", "{:.0f}", s),
        ])
        table = ("<table><tr><th>quantity</th><th>this run</th><th>paper (MFM, Δl = 125 µm)"
                 f"</th><th>experiment</th></tr>{rows}</table>")
    bal = ""
    if "energy_balance" in s:
        b = s["energy_balance"]
        bal = ("<h2>Energy balance (Eq. 19)</h2><table><tr><th>ε<sub>inj</sub></th>"
               "<th>ν Ω</th><th>μ u<sub>rms</sub>²</th><th>residual</th></tr>"
               f"<tr><td>{b['eps_inj']:.4g}</td><td>{b['eps_nu']:.4g}</td>"
               f"<td>{b['eps_rayleigh']:.4g}</td><td>{b['residual']:.3g} "
               f"({100 * b['relative_residual']:.1f} %)</td></tr></table>")
    tg = _taylor_green_html(s["taylor_green"]) if "taylor_green" in s else ""
    figs = "".join(f'<figure><img src="{html.escape(v)}" style="max-width:100%">'
                   f"<figcaption>{html.escape(k)}</figcaption></figure>"
                   for k, v in s["figures"].items())
    return (f"<!doctype html><html><head><meta charset='utf-8'><title>molstress report</title>"
            f"<style>body{{font-family:sans-serif;max-width:1100px;margin:auto}}"
            f"td,th{{border:1px solid #aaa;padding:4px 8px}}table{{border-collapse:collapse}}"
            f"</style></head><body><h1>molstress report: {html.escape(s['run'])}</h1>"
            f"<p>{s['snapshots']} snapshots up to t = {s['t_last']:.4g} s; t* = "
            f"{s['t_star']:.4g} s.</p>{note}{table}{bal}{tg}"
            f"{figs}</body></html>\n")
