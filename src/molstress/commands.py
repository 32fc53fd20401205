"""What the CLI's sub-commands do, as library functions (the CLI only parses and reports)."""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from . import kernels
from ._errors import describe
from .analysis import grid_points, kernel_fields, principal_stresses
from .analysis.nozzle import NozzleResult, nozzle_profile
from .io import (output_snapshots, pysph, read_fields, read_snapshot, write_fields,
                 write_fields_vtu, write_pvd, write_vtu)
from .io.fields import LAYOUT, OPTIONAL, PRINCIPAL, holds_fields
from .io.atomic import check_dir
from .io.gizmo import first_part
from .io.vtk import snapshot_point_data

#: Side of the figure grid is at most this many points.
MAX_GRID = 400


@dataclass(frozen=True)
class AnalysisOutput:
    fields_path: Path
    figure_paths: list[Path]
    H_description: str
    summary: list[str]
    vtu_path: Path | None = None
    #: advice on the analysis as set up (``few_neighbours``), for the CLI's stderr
    warnings: list[str] = field(default_factory=list)


#: What an analysis takes where neither the user nor the snapshot's header names a kernel or
#: N_NGB: the paper's (GIZMO's Wendland C4 with N_NGB = 32).
DEFAULT_KERNEL, DEFAULT_N_NGB = "wendland_c4", 32.0


def _kernel(snap, kernel: str | None) -> tuple[str, str]:
    """(kernel, where from): the one given, else the snapshot's, else DEFAULT_KERNEL."""
    if kernel is not None:
        return kernel, ""
    if snap.kernel is not None:
        return snap.kernel, " (the snapshot's)"
    return DEFAULT_KERNEL, ""


def _n_ngb(snap, n_ngb: float | None) -> tuple[float, str]:
    """(N_NGB, where from): the one given, else the snapshot's (its header's, as the code that
    wrote it used), else DEFAULT_N_NGB."""
    if n_ngb is not None:
        return float(n_ngb), ""
    if snap.n_ngb is not None:
        return snap.n_ngb, " (the snapshot's)"
    return DEFAULT_N_NGB, ""


def resolve_H(snap, n_ngb: float | None, H: float | str | None,
              path: str | Path = "the snapshot") -> tuple[np.ndarray | float, str]:
    """The support radius for an analysis of ``snap`` (read from ``path``): a constant from
    N_NGB and the mean spacing (the paper's choice), a given constant, ``"snapshot"`` (the
    file's per-particle H) or ``"adaptive"`` (per-particle H solved from N_NGB, as GIZMO
    does). N_NGB: the one given, else the snapshot's header's, else 32 (``_n_ngb``)."""
    if H is not None and n_ngb is not None:
        raise ValueError("give either --n-ngb or --H, not both")
    if isinstance(H, str):
        if H == "adaptive":
            from .analysis import adaptive_H

            n, whose = _n_ngb(snap, n_ngb)
            return (adaptive_H(snap.x, snap.box, n),
                    f"per-particle H from N_NGB = {n:g}{whose} (GIZMO's convention)")
        if H != "snapshot":
            try:
                H = float(H)
            except ValueError:
                raise ValueError(f"--H must be a number, 'snapshot' or 'adaptive', not {H!r}") \
                    from None
        elif snap.H is None:
            raise ValueError(f"{path}: has no SmoothingLength, so --H snapshot is impossible")
        else:
            return snap.H, "per-particle H from the snapshot's SmoothingLength"
    if H is not None:
        if not (np.isfinite(H) and H > 0):
            raise ValueError(f"--H must be finite and > 0, got {H!r}")
        return float(H), f"constant H = {H:.6g} m"
    n_ngb, whose = _n_ngb(snap, n_ngb)
    spacing = snap.box.mean_spacing(snap.n)
    h = kernels.support_radius(n_ngb, spacing, snap.dim)
    return h, (f"constant H = {h:.6g} m from N_NGB = {n_ngb:g}{whose} and mean spacing "
               f"{spacing:.6g} m")


#: the share of a kernel's mass (Eq. 2) that its own particle may carry, in the median over the
#: particles, before an analysis warns that H is too small (Wendland C4 with the paper's N_NGB
#: = 32 on a 2D lattice: 28 %; a kernel that holds its own particle alone: 100 %)
SELF_SHARE_LIMIT = 0.5


def few_neighbours(f, m, kernel: str, how: str) -> list[str]:
    """A warning when the particles' own mass makes more than SELF_SHARE_LIMIT of their kernel
    density, m_i W(0, H_i) / rho_i, in the median (f: ``kernel_fields`` at the particles, m
    (N,) kg): the kernel velocity U (Eq. 4) is then mostly the particle's own, and the
    molecular stress of Eq. (10), a kernel sum over the peculiar velocities v_j - U, is small
    because H is, not because the flow is ordered (a kernel that holds its own particle alone
    gives tau_mol = 0). On a lattice the share is C_d sigma_d f(0) / N_NGB: 9/32 for Wendland
    C4 in 2D at the paper's N_NGB = 32."""
    w = kernels.get(kernel).w
    share = float(np.median(m * w(0.0, f.H, f.dim) / f.rho))
    if share <= SELF_SHARE_LIMIT:
        return []
    lattice = kernels.NGB_FACTOR[f.dim] * float(w(0.0, 1.0, f.dim))      # C_d sigma_d f(0)
    return [f"{how}: a particle's own mass makes {100 * share:.3g} % of its kernel density "
            f"(the median), so its kernel velocity U (Eq. 4) is mostly its own and the kernel "
            f"element hardly more than the particle: tau_mol (Eq. 10) is small because H is, "
            f"not because the flow is ordered; give a larger N_NGB or H (on a lattice the "
            f"share is about {lattice:.3g}/N_NGB for {kernel} in {f.dim}D)"]


def analyze(snapshot: str | Path, out: str | Path, n_ngb: float | None = None,
            H: float | str | None = None, kernel: str | None = None,
            figures: bool = True, domain=None, array: str | None = None,
            periodic: bool | None = None, vtk: bool = False) -> AnalysisOutput:
    """Kernel-element analysis of a snapshot: ``fields.hdf5`` at the particles (with ``vtk``
    also ``fields.vtu``, the same for ParaView) and, in 2D, the Fig. 5 maps evaluated on a
    regular grid of kernel centres. kernel and n_ngb: by default those the snapshot's header
    records (the run's, ours or GIZMO's), else the paper's Wendland C4 and 32. domain, array
    and periodic are ``read_snapshot``'s (for PySPH output)."""
    if kernel is not None:
        kernels.get(kernel)  # unknown names fail before any work
    check_dir(out)           # and a file where the output directory would be
    snap = read_snapshot(snapshot, periodic=periodic, domain=domain, array=array)
    h, how = resolve_H(snap, n_ngb, H, snapshot)
    kernel, whose = _kernel(snap, kernel)
    out = Path(out)
    f = kernel_fields(snap.x, snap.v, snap.m, h, snap.box, kernel=kernel, a=snap.a)
    warnings = [f"{snapshot}: {line}" for line in few_neighbours(f, snap.m, kernel, how)]
    pr = principal_stresses(f.tau)
    fields_path = write_fields(out / "fields.hdf5", f, pr,
                               meta={"snapshot": str(snapshot), "time": snap.time, "H": how})
    vtu_path = write_fields_vtu(out / "fields.vtu", f, pr, time=snap.time) if vtk else None
    summary = [
        f"{snap.n} particles, dim {snap.dim}, t = {snap.time:g} s, kernel {kernel}{whose}, "
        f"{how}",
        f"kernel density: mean {f.rho.mean():.6g}, range [{f.rho.min():.6g}, {f.rho.max():.6g}]",
    ]
    for k, numeral in enumerate(PRINCIPAL[:snap.dim]):
        # + 0.0: a flow at rest has τ = -0.0, printed as 0
        tau_k = pr.values[:, k]
        summary.append(f"{'tau_' + numeral:7s} range [{tau_k.min() + 0.0:.4g}, "
                       f"{tau_k.max() + 0.0:.4g}]")
    figs: list[Path] = []
    if figures and snap.dim == 2:
        from .plots import plot_stress_maps

        spacing = snap.box.mean_spacing(snap.n)
        shape = [min(MAX_GRID, max(8, int(round(L / spacing)))) for L in snap.box.lengths]
        axes, pts = grid_points(snap.box, shape)
        X, Y = np.meshgrid(*axes, indexing="ij")
        hg = float(np.median(h)) if np.ndim(h) else h
        g = kernel_fields(snap.x, snap.v, snap.m, hg, snap.box, kernel=kernel, points=pts)
        if not np.all(g.rho > 0):
            raise ValueError(f"{snapshot}: {how}: {np.count_nonzero(g.rho <= 0)} of the "
                             f"figure's {len(pts)} grid points have no particle within H, so "
                             "no kernel element (Eq. 4 is undefined there); give a larger "
                             "N_NGB or H")
        gp = principal_stresses(g.tau)
        figs.append(plot_stress_maps(
            X, Y, gp.values.reshape(*shape, 2), gp.scaled.reshape(*shape, 2, 2),
            g.vorticity.reshape(shape), out / "molecular_stress.png",
            title=f"{Path(snapshot).name}, t = {snap.time:g} s: molecular stress (Fig. 5 style)"))
    elif figures:
        summary.append(f"figures are drawn for 2D snapshots only (this one is {snap.dim}D)")
    return AnalysisOutput(fields_path, figs, how, summary, vtu_path, warnings)


def snapshot_inputs(paths) -> list[Path]:
    """Snapshots in the order given, a run directory standing for its snapshots
    (``output_snapshots``: its snapshot_NNN.hdf5, or GIZMO's under its SnapshotFileBase, and
    GIZMO's snapdir_NNN folders, or PySPH's dumps, in the order of their numbers). Each one's
    header is read (``snapshot_time``), so that a damaged one (a copy cut short) is a
    ValueError before any is analysed or converted, not after those before it."""
    from .io.gizmo import snapshot_time

    out = []
    for p in map(Path, paths):
        run = output_snapshots(p) if p.is_dir() else []
        if p.is_dir() and not run:
            first_part(p)            # a multi-file snapshot's folder, or a ValueError
        out += run or [p]
    for p in out:
        snapshot_time(p)
    return out


def to_vtk(paths, out: str | Path | None = None, domain=None, array: str | None = None,
           periodic: bool | None = None, progress: bool = True) -> list[Path]:
    """Each snapshot (GIZMO format, ours or GIZMO's, a snapdir folder, or PySPH's output with
    ``read_snapshot``'s domain, array and periodic) as ``OUT/NAME.vtu`` with its particles' v,
    m, rho, p, H, a and IDs where it has them, and all of them in ``OUT/snapshots.pvd`` with
    their times, which ParaView opens as one time series. A run directory stands for its
    snapshots. out defaults to ``vtk/`` in that run directory or beside the first file or folder.
    A damaged snapshot is said before any is converted (``snapshot_inputs``), not after the
    others are written without their collection. ``progress``: a bar over the snapshots on a
    terminal. Returns the paths written, the collection last."""
    from tqdm import tqdm

    inputs = snapshot_inputs(paths)
    if not inputs:
        raise ValueError("no snapshot to convert")
    names = [p.stem + ".vtu" for p in inputs]
    twice = sorted({n for n in names if names.count(n) > 1})
    if twice:
        raise ValueError(f"two inputs would both be written as {twice[0]}: convert them to "
                         f"different --out folders")
    # beside the first snapshot: in a run directory, or beside a file or snapdir folder
    out = Path(out) if out is not None else inputs[0].parent / "vtk"
    check_dir(out)
    written, entries = [], []
    for p, name in tqdm(list(zip(inputs, names, strict=True)), desc="vtk", unit="snapshot",
                        leave=False, disable=None if progress else True):
        snap = read_snapshot(p, periodic=periodic, domain=domain, array=array)
        written.append(write_vtu(out / name, snap.x, snap.box, snapshot_point_data(snap),
                                 time=snap.time))
        entries.append((snap.time, written[-1]))
    written.append(write_pvd(out / "snapshots.pvd", entries))
    return written


def info(path: str | Path, domain=None, array: str | None = None,
         periodic: bool | None = None) -> tuple[list[str], list[str]]:
    """What ``molstress info`` prints: for a run directory (or any folder of snapshot_NNN.hdf5
    or snapdir_NNN, GIZMO's output under any SnapshotFileBase and PySPH's too) how far the
    run is (its configuration, checkpoint, time series and snapshots, read from the files
    alone, so while it runs too); for a snapshot (anything ``read_snapshot`` reads) what it
    holds; for a run's checkpoint.hdf5 its run's; for an analysis (``analyze``'s fields.hdf5
    or its output folder) its fields. Returns (lines, faults): a run's damaged
    files (a copy cut short, a disk that ran out) are faults, one message each, and the lines
    describe the files that are whole; a snapshot that cannot be read raises ValueError."""
    from .simulation import CHECKPOINT, run_files

    path = Path(path)
    if path.is_dir() and (run_files(path) or output_snapshots(path)):
        return _run_info(path)
    if path.name == CHECKPOINT and path.is_file() and run_files(path.parent):
        return _run_info(path.parent)
    if domain is None and path.is_file() and pysph.is_pysph(path):
        return _pysph_info(path, array), []
    if holds_fields(path):
        return _fields_info(path), []
    snap = read_snapshot(path, periodic, domain, array)
    return _snapshot_info(path, snap), []


def _pysph_info(path: Path, array: str | None = None) -> list[str]:
    """PySPH output without its domain, which it does not record: its time and arrays (or the
    one named ``array``), their particles, properties and the range of their positions (to
    choose the domain from)."""
    t, arrays = pysph.read_arrays(path)
    if array is not None:
        arrays = {array: pysph.named_array(path, arrays, array)}
    lines = [f"{path}: pysph output, t = {t:.6g} s; its domain is not recorded: --domain XMIN "
             f"XMAX [YMIN YMAX ...] reads it as a snapshot"]
    for name, props in sorted(arrays.items()):
        kept = {k: np.asarray(a) for k, a in props.items() if np.size(a)}  # empty: not kept
        n = kept["x"].shape[0] if "x" in kept else 0
        lines.append(f"  array {name}: {n} particles; properties {', '.join(sorted(kept))}")
        where = [_ranges(ax, kept[ax], "m") for ax in "xyz" if ax in kept and np.any(kept[ax])]
        if where:
            lines.append("  " + "; ".join(where))
    return lines


def _ranges(name: str, a, unit: str) -> str:
    return f"{name} {np.min(a):.4g} … {np.max(a):.4g} {unit}"


def _box_text(box) -> str:
    axes = "periodic" if all(box.periodic) else "open" if not any(box.periodic) else \
        f"periodic {box.periodic.tolist()}"
    return f"dim {box.dim}, box {' x '.join(f'{L:g}' for L in box.lengths)} m ({axes})"


def _snapshot_info(path: Path, snap) -> list[str]:
    lines = [f"{path}: {snap.source} snapshot, t = {snap.time:.6g} s, {snap.n} particles, "
             f"{_box_text(snap.box)}"]
    have = [name for name in ("H", "rho", "p", "a", "ids") if getattr(snap, name) is not None]
    lines.append(f"  fields: x, v, m{''.join(', ' + n for n in have)}")
    speed = np.sqrt(np.einsum("ij,ij->i", snap.v, snap.v))
    shown = [_ranges("m", snap.m, "kg"), _ranges("|v|", speed, "m/s")]
    for name, unit in (("rho", f"kg/m^{snap.dim}"), ("p", "Pa"), ("H", "m")):
        if getattr(snap, name) is not None:
            shown.append(_ranges(name, getattr(snap, name), unit))
    lines.append("  " + "; ".join(shown))
    if snap.kernel is not None or snap.n_ngb is not None:
        # what analyze takes by default
        lines.append(f"  kernel {snap.kernel or 'not recorded'}, N_NGB "
                     f"{'not recorded' if snap.n_ngb is None else f'{snap.n_ngb:g}'} "
                     f"(the header's)")
    cfg = snap.config
    if cfg:
        lines.append(f"  written by a run: case {cfg.get('case')}, scheme "
                     f"{cfg.get('scheme', {}).get('name')}")
    return lines


def _fields_info(path: Path) -> list[str]:
    """A kernel-element analysis (``read_fields``): what it analysed, at how many points and
    in which box, with which kernel and H, the fields it holds, and the ranges of rho, |U|,
    H, n_eff and the principal stresses (Eq. 22)."""
    if path.is_dir():
        path = path / "fields.hdf5"
    ff = read_fields(path)
    f, meta, dim = ff.fields, ff.meta, ff.fields.dim
    of = f" of {meta['snapshot']}" if isinstance(meta.get("snapshot"), str) else ""
    time = meta.get("time")
    at = f", t = {time:.6g} s" if isinstance(time, (int, float)) and \
        not isinstance(time, bool) else ""
    lines = [f"{path}: kernel-element fields{of}{at}, {len(f.points)} points, {_box_text(f.box)}"]
    how = f", {meta['H']}" if isinstance(meta.get("H"), str) else ""
    lines.append(f"  kernel {f.kernel}{how}")
    held = [name for name in LAYOUT if name != "points"] + \
        [name for name in OPTIONAL if getattr(f, name) is not None] + \
        ["vorticity"] * (dim >= 2)                       # grad_U's, KernelFields.vorticity
    lines.append(f"  fields: {', '.join(held)}")
    speed = np.sqrt(np.einsum("ij,ij->i", f.U, f.U))
    lines.append(f"  {_ranges('rho', f.rho, f'kg/m^{dim}')}; {_ranges('|U|', speed, 'm/s')}; "
                 f"{_ranges('H', f.H, 'm')}; {_ranges('n_eff', f.n_eff, '').rstrip()}")
    unit = "Pa" + ("" if dim == 3 else " m" if dim == 2 else " m^2")      # Pa m^(3 - dim)
    lines.append("  " + "; ".join(_ranges(f"tau_{PRINCIPAL[k]}", ff.principal.values[:, k], unit)
                                  for k in range(dim)))
    return lines


def _run_info(run: Path) -> tuple[list[str], list[str]]:
    import time

    from . import config
    from .io.checkpoint import read_head
    from .io.gizmo import GIZMO_PARAMETERS, snapshot_time, time_max
    from .io.timeseries import read_timeseries
    from .simulation import CHECKPOINT, FAILURE, TIMESERIES, reached, resume_command
    from .simulation.lock import holder

    faults = []

    def whole(read, path: Path):
        """read(path), or None where the file (or snapdir) is missing or damaged (a fault)."""
        if not path.exists():
            return None
        try:
            return read(path)
        except (ValueError, OSError) as exc:
            faults.append(describe(exc))
            return None

    lines, t_max = [], None
    ck = whole(read_head, run / CHECKPOINT)
    cfg = config.from_dict(ck.config, str(run / CHECKPOINT)) if ck is not None else \
        whole(lambda p: config.load(p, new=False), run / "config.toml")
    if cfg is not None:
        lines.append(f"{run}: a run, case {cfg.case}, scheme {cfg.scheme.name}, dim "
                     f"{cfg.domain.dim}, t_end {cfg.time.t_end:g} s")
    elif any((run / name).is_file() for name in (CHECKPOINT, "config.toml", TIMESERIES)):
        lines.append(f"{run}: a run (no readable checkpoint or config.toml)")
    elif (t_max := time_max(run)) is not None:
        lines.append(f"{run}: GIZMO's output, TimeMax {t_max:.6g} s (its {GIZMO_PARAMETERS})")
    else:
        lines.append(f"{run}: the snapshots of a run (no checkpoint or config.toml)")
    pid = holder(run)
    failure = (whole(lambda p: p.read_text(encoding="utf-8"), run / FAILURE) if pid is None
               else None)
    if ck is not None:
        age = time.time() - (run / CHECKPOINT).stat().st_mtime
        # a failure after a finished run's checkpoint is a resume's, to a later t_end
        state = (f"running now{f' (pid {pid})' if pid else ''}" if pid is not None else
                 "the run from it failed" if failure is not None else
                 "finished" if reached(ck.t, cfg.time.t_end) else
                 f"not finished: {resume_command(run)} continues it")
        lines.append(f"  checkpoint: t = {ck.t:.6g} s, step {ck.step}, {ck.n} particles, "
                     f"written {age / 60:.3g} min ago; {state}")
    if failure is not None:
        lines.append(f"  failure: {' '.join(failure.split())}")
    ts = whole(read_timeseries, run / TIMESERIES)
    if ts is not None:
        if ts["t"].size:
            lines.append(f"  time series: {ts['t'].size} rows, t = {ts['t'][0]:.6g} … "
                         f"{ts['t'][-1]:.6g} s (step {ts['step'][-1]}); there u_rms "
                         f"{ts['u_rms'][-1]:.4g} m/s, max|v| {ts['max_v'][-1]:.4g} m/s, "
                         f"max|rho/rho_ref - 1| {ts['max_drho'][-1]:.3g}")
        else:
            lines.append("  time series: no rows yet")
    snaps = output_snapshots(run)
    if snaps:
        # every header, so that a damaged snapshot anywhere is a fault (a copy cut short
        # fails HDF5's check of the file's length): one small read each
        times = [whole(snapshot_time, q) for q in snaps]
        ends = sorted({0, len(snaps) - 1})             # one index where there is one
        names = " … ".join(snaps[k].name for k in ends)
        when = " … ".join("?" if times[k] is None else f"{times[k]:.6g}" for k in ends)
        # GIZMO writes a last snapshot at TimeMax when its run ends
        end = "" if t_max is None or times[-1] is None else \
            "; TimeMax reached" if reached(times[-1], t_max) else "; TimeMax not reached"
        lines.append(f"  snapshots: {len(snaps)}, {names}, t = {when} s{end}")
    else:
        lines.append("  snapshots: none")
    return lines, faults


def nozzle(out: str | Path, a: float = 1.0, spacing: float = 0.01, n_ngb: float = 32.0,
           kernel: str = "wendland_c4") -> tuple[NozzleResult, Path]:
    """The nozzle example of Sec. III with its figure ``nozzle.png`` in ``out``."""
    from .plots import plot_nozzle

    res = nozzle_profile(a=a, spacing=spacing, n_ngb=n_ngb, kernel=kernel)
    return res, plot_nozzle(res, Path(out) / "nozzle.png")


def demo(out: str | Path = "demo-output", progress: bool | None = None) -> Iterator[str]:
    """What ``make demo`` runs: the nozzle example, then the reduced Kolmogorov flow
    ``kolmogorov-demo`` (Table I physics, 48 x 48 particles, 3 s) and its report, averaged over
    [1.5, 3] s (the paper's [3, 8.4] s is beyond this short run). Yields the lines to print,
    each part's as soon as it is done (the nozzle's before the run starts)."""
    from . import config
    from .report import build_report
    from .simulation import Simulation

    out = Path(out)
    res, fig = nozzle(out / "nozzle")
    yield "nozzle example (Sec. III):"
    yield from ("  " + c for c in res.conclusions())
    yield f"  figure: {fig}"
    run_dir = out / "kolmogorov-demo"
    cfg = config.load("kolmogorov-demo", [f"output.dir={config.toml_string(str(run_dir))}"])
    run = Simulation(cfg, run_dir, overwrite=True).run(progress=progress)   # the demo's own
    yield (f"kolmogorov-demo: {len(run.state.m)} particles, {run.state.step} steps to "
           f"t = {run.state.t:.3g} s in {run.wall_s:.0f} s")
    summary = build_report(run_dir, run_dir / "report", interval=(1.5, 3.0), t_star=2.5,
                           progress=progress is not False)
    if summary["reached_interval"]:
        yield (f"  u_rms = {summary['u_rms']:.3g} m/s, Omega = {summary['enstrophy']:.4g} "
               f"1/s^2 over [{summary['interval'][0]:.3g}, {summary['interval'][1]:.3g}] s")
    yield f"  report: {run_dir / 'report' / 'index.html'}"
