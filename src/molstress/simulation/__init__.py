"""The run loop: state (re-sorted into cell order on a schedule), neighbour lists with a skin,
outputs on schedules, checkpoints, restart, signals and blow-up detection. The scheme computes
rates, the integrator advances, writers write; this module only decides when."""

from __future__ import annotations

import math
import shlex
import signal
import time
from dataclasses import dataclass, replace
from pathlib import Path
from typing import NamedTuple

import numpy as np

from .. import _jit
from .. import config as _config
from .. import schemes
from .._errors import describe
from ..cases.initial import domain, initial_state
from ..core import validate
from ..core.box import Box, pad3, padded_box
from ..integrators import kick_drift_kick
from ..io.atomic import check_dir, make_dir, write_text
from ..io.checkpoint import Checkpoint, check_in_box, read_checkpoint, write_checkpoint
from ..io.gizmo import (Snapshot, output_snapshots, run_snapshot, run_snapshots, snapshot_number,
                        snapshot_time, write_snapshot)
from ..io.timeseries import TimeSeriesWriter
from ..neighbors import CellList, MotionBound, Staging, _cells, lists_within
from ..physics.forcing import add_body_acceleration, forcing
from . import _checks
from .lock import RunLock
from .progress import Progress, _hms
from .schedules import TimeInterval, WallTimeInterval

CHECKPOINT = "checkpoint.hdf5"
#: A run has blown up when a particle moves faster than this many sound speeds ...
RUNAWAY_MACH = 5.0
#: ... or a density departs from rho_ref by more than this fraction (a weakly compressible
#: scheme is meant to stay within about 1 %); with an EDAC pressure, the density that the
#: pressure stands for, rho_ref + (p - p_ref)/c_s² (the summation density only gives volumes).
RUNAWAY_DENSITY = 0.5
TIMESERIES = "timeseries.csv"
STOP_FILE = "stop"
#: the message of the failure (blow-up, output) that stopped the run, kept in its directory
#: for ``molstress info`` until the next run there starts
FAILURE = "failure.txt"


def resume_command(out: str | Path) -> str:
    """The command line that resumes the run in ``out``, quoted for a shell where it must be
    (a directory with a space)."""
    return f"molstress run --resume {shlex.quote(str(out))}"


class SimulationError(RuntimeError):
    """A run that cannot go on (blow-up); the message names step, time and cause."""


class Interrupted(RuntimeError):
    """SIGINT, SIGTERM, SIGHUP or the stop file: a checkpoint was written and the run
    stopped."""


def reached(t: float, t_end: float) -> bool:
    """Whether a run at time t [s] has reached t_end (accumulated steps may fall a few ulps
    short of it)."""
    return t >= t_end * (1 - 1e-12)


def run_files(out: str | Path) -> list[Path]:
    """The results of a run in ``out`` (time series, checkpoint, snapshots), if any. Not its
    config.toml, which every run writes anew: a case file kept there (``molstress run
    DIR/config.toml --out DIR``) is no earlier run."""
    out = Path(out)
    if not out.is_dir():
        return []
    own = [out / name for name in (TIMESERIES, CHECKPOINT)]
    # not GIZMO's snapdir folders, which no run of ours writes (or deletes with --overwrite)
    return [p for p in own + run_snapshots(out) if p.is_file()]


@dataclass
class State:
    """x3, v3, a3 (N, 3) padded; ab3 (N, 3) transport-velocity acceleration or None;
    m, rho, p, H (N,); vsig (N,) the scheme's signal speeds or None; t s; step; ids (N,)
    particle IDs (1..N unless the run started from a snapshot)."""

    x3: np.ndarray
    v3: np.ndarray
    a3: np.ndarray
    ab3: np.ndarray | None
    m: np.ndarray
    rho: np.ndarray
    p: np.ndarray
    H: np.ndarray
    vsig: np.ndarray | None = None
    t: float = 0.0
    step: int = 0
    ids: np.ndarray | None = None


#: The State fields that hold one entry per particle (renumbered together by sorting).
PER_PARTICLE = ("x3", "v3", "a3", "ab3", "m", "rho", "p", "H", "vsig", "ids")


class Rates(NamedTuple):
    """What a scheme returns for a state (see molstress.schemes)."""

    rho: np.ndarray
    p: np.ndarray
    a3: np.ndarray
    ab3: np.ndarray | None
    vsig: np.ndarray | None


@dataclass(frozen=True)
class RunResult:
    state: State
    out: Path
    finished: bool
    wall_s: float
    steps: int


class _Lists:
    """Neighbour lists built to radius R = need (1 + skin) and reused while they still hold every
    pair closer than need: R - 2 max|x - x_built| >= need (each particle of a pair may have
    moved), or, once the fastest particle has used up that margin, while the cell bound of
    ``neighbors.MotionBound`` (particles that move alike stay apart) still allows it. The
    particles are binned in cells of ``cell_size`` [m] (default the list radius): the cells
    the run keeps them in order by, so that the rows come out nearly sorted."""

    def __init__(self, skin: float, box: Box, cell_size: float | None = None):
        self.skin = skin
        self.box = box
        self.cell_size = cell_size
        self.lengths3, self.periodic3 = padded_box(box)
        self.nl = None
        self._mirror = None
        self.motion = None
        self.radius = 0.0
        self.builds = 0
        self.staging = Staging()       # the builds' staging array, kept between them

    def get(self, x3: np.ndarray, need: float):
        """(lists, cover): CSR lists complete to the radius ``cover`` >= need [m]."""
        if self.nl is not None:
            cover = self.motion.cover(x3, need)
            if cover >= need:
                return self.nl, cover
        self.radius = need * (1.0 + self.skin)
        x, H = x3[:, :self.box.dim], np.full(len(x3), self.radius)
        # the checks of neighbor_lists but the fold (the periodic axes are folded every step)
        if not all(self.box.periodic):
            validate.contained("x", x, self.box)
        validate.support_fits(H, self.box)
        self.nl = lists_within(x3, x, H, self.box, sort=True, cell_size=self.cell_size,
                               staging=self.staging)
        self._mirror = None
        self.motion = MotionBound(x3.copy(), self.box, self.radius)
        self.builds += 1
        return self.nl, self.radius

    def renumber(self, order: np.ndarray) -> None:
        """Follow a renumbering of the particles (new particle r is old order[r]): the same
        pairs, so the reuse rule and the results are as they would have been."""
        if self.nl is None:
            return
        self.nl = self.nl.renumbered(order)
        self._mirror = None
        self.motion = MotionBound(np.ascontiguousarray(self.motion.x_ref3[order]), self.box,
                                  self.radius)

    def mirror(self) -> np.ndarray:
        """The current lists' mirror slots (``NeighborLists.mirror``), made once per build."""
        if self._mirror is None:
            self._mirror = self.nl.mirror()
        return self._mirror


#: how far the kernel density of an unjittered initial lattice may lie off its mass per volume
#: before the run warns that the kernel has too few neighbours (the built-in cases: <= 0.2 %)
LATTICE_DENSITY_TOLERANCE = 0.01


def _lattice_warnings(cfg: _config.Config, m: np.ndarray, rho: np.ndarray) -> list[str]:
    """A warning when the kernel density (Eq. 2) of the initial lattice, unjittered, lies more
    than LATTICE_DENSITY_TOLERANCE off m / Δl^dim: then N_NGB is few for the kernel in this
    dimension (Wendland C4 with N_NGB = 32, the paper's 2D choice, is 7.7 % off in 3D, and a
    3D lattice at rest then sets itself in motion)."""
    if cfg.initial.snapshot or cfg.lattice.jitter:
        return []
    dev = float(np.max(np.abs(rho * cfg.lattice.spacing**cfg.domain.dim / m - 1)))
    if dev <= LATTICE_DENSITY_TOLERANCE:
        return []
    k = cfg.kernel
    return [f"the kernel density of the initial lattice is {100 * dev:.2g} % off its mass per "
            f"volume: N_NGB = {k.n_ngb:g} is few neighbours for {k.name} in "
            f"{cfg.domain.dim}D; raise kernel.n_ngb until this is under "
            f"{100 * LATTICE_DENSITY_TOLERANCE:g} %"]


def _output_warnings(cfg: _config.Config, dt: float) -> list[str]:
    """A warning for each file output due more often than the run steps (its interval below
    the first time step dt [s]): it is then written every step, which for a snapshot of the
    336² kolmogorov case is 10 MB a step."""
    o = cfg.output
    return [f"output.{key} = {interval:g} s is below the time step, {dt:.3g} s: a {what} "
            f"every step"
            for key, interval, what in (("snapshot_interval", o.snapshot_interval, "snapshot"),
                                        ("checkpoint_interval", o.checkpoint_interval,
                                         "checkpoint"))
            if 0 < interval < dt]


def _stopping_signals() -> list[int]:
    """The signals on which a run checkpoints and stops: SIGINT (Ctrl-C), SIGTERM (kill, a
    batch system's time limit) and SIGHUP (the terminal or ssh session closed, which would
    otherwise end the run without a checkpoint), but not SIGHUP where it is ignored: under
    nohup the run is meant to outlive its terminal."""
    sigs = [signal.SIGINT, signal.SIGTERM]
    if hasattr(signal, "SIGHUP") and signal.getsignal(signal.SIGHUP) is not signal.SIG_IGN:
        sigs.append(signal.SIGHUP)
    return sigs


#: steps a run takes before it times itself for the estimate of its wall time
WARM_STEPS = 5


class Simulation:
    """A configured run writing into ``out``. ``Simulation.resume(out)`` continues one.

    A new run refuses a directory that holds another run's files (its time series would be
    appended to, and its later snapshots mixed with the new ones) unless ``overwrite``, which
    deletes them when the run starts (``run_files``: nothing else in the directory)."""

    def __init__(self, cfg: _config.Config, out: str | Path, state: State | None = None,
                 counters: dict | None = None, overwrite: bool = False):
        self.cfg = cfg
        self.out = Path(out)
        self.overwrite = overwrite
        check_dir(self.out)          # before anything is computed
        if state is None and not overwrite:
            old = run_files(self.out)
            if old:
                snaps = sum(p.name.startswith("snapshot_") for p in old)
                held = [p.name for p in old if not p.name.startswith("snapshot_")]
                held += [f"{snaps} snapshot{'s' * (snaps != 1)}"] if snaps else []
                raise ValueError(
                    f"{self.out} already holds a run ({', '.join(held)}): continue it with "
                    f"{resume_command(self.out)}, or replace it with --overwrite "
                    f"(overwrite=True in Python)")
        self.scheme = schemes.make(cfg)
        self.box, self.H = domain(cfg)
        self.fresh = state is None
        if state is None:
            x, v, m, H, _, ids, t0 = initial_state(cfg, start=True)
            if reached(t0, cfg.time.t_end):
                raise ValueError(f"time.t_end = {cfg.time.t_end:g} s is not after the time of "
                                 f"initial.snapshot, {t0:g} s, where a run from it starts")
        else:
            t0 = state.t
        o = cfg.output
        intervals = {"snapshot": o.snapshot_interval, "checkpoint": o.checkpoint_interval,
                     "timeseries": o.timeseries_interval}
        # a run goes on with its own counters; a new one from a snapshot starts at its time
        self.schedules = {k: TimeInterval(dt, counters.get(k, 0)) if counters is not None else
                          TimeInterval.starting_at(dt, t0) for k, dt in intervals.items()}
        self.checkpoint_wall = WallTimeInterval(o.checkpoint_wall)
        # Cells of the mean spacing, a hair under it so that a lattice of that spacing has one
        # point per cell: its numbering (axis by axis, the last fastest) is then already in
        # cell order and stays as it is, with the regular pattern of pairs along each row that
        # the pair loops' branches predict well (coarser cells cost 10 % on a TGV lattice).
        # The lists bin the particles in the same cells, so that their rows come out nearly
        # sorted.
        n = len(m) if state is None else len(state.m)
        self.sort_cell = (1 - 1e-9) * (float(np.prod(self.box.lengths)) / n) ** (
            1.0 / self.box.dim)
        self.lists = _Lists(cfg.scheme.skin, self.box, self.sort_cell)
        #: lines of advice on the configuration, found as the run was set up (the CLI prints
        #: them): what works but is likely not what was meant
        self.warnings: list[str] = []
        if state is None:
            self.m = m
            x3, v3 = pad3(x), pad3(v)
            self.H_now = np.array(np.broadcast_to(H, m.shape), dtype=float)
            r = self._rates(x3, v3)
            self.warnings += _lattice_warnings(cfg, m, r.rho)
            ids = np.arange(1, len(m) + 1, dtype=np.uint64) if ids is None else ids
            state = State(x3, v3, r.a3, r.ab3, m, r.rho, r.p, self.H_now, r.vsig, t=t0,
                          ids=ids)
        self.m = state.m
        self.H_now = state.H      # adaptive schemes update it in place
        self.state = state
        self._series_step = None       # the steps of the last time-series row and snapshot
        self._snapshot_step = None
        self._max_v = (-1, None)            # (step, max|v|) of the last blow-up check
        self._checkpoint_t = None if self.fresh else state.t   # t of the last checkpoint
        self.dt0 = self.time_step()
        # the step the CFL and viscous limits allow where this run starts, beside a fixed one
        self._dt_cfl0 = (self.scheme.time_step(state, replace(cfg.time, dt=0.0))
                        if cfg.time.dt > 0 else self.dt0)
        if self.fresh:
            self.warnings += _output_warnings(cfg, self.dt0)
            self.warnings += self._step_warnings()

    def _step_warnings(self) -> list[str]:
        """A warning when the fixed step time.dt exceeds the step that the CFL and viscous
        limits (time.cfl, time.cfl_visc) allow the state it starts from: a fixed step is taken
        whatever they say, and an explicit step far beyond them blows up within a few steps."""
        dt, limit = self.cfg.time.dt, self._dt_cfl0
        if not dt > limit:
            return []
        return [f"time.dt = {dt:g} s is {dt / limit:.3g} times the step that time.cfl and "
                f"time.cfl_visc allow at the start, {limit:.3g} s; far above it the run blows "
                f"up"]

    # -- physics -------------------------------------------------------------------------------
    def _rates(self, x3, v3, dv3=None, rho_old=None, p_old=None, dt=0.0):
        r = Rates(*self.scheme.rates(x3, v3, dv3 if dv3 is not None else np.zeros_like(x3),
                                     self.m, self.H_now, self.lists, rho_old, p_old, dt))
        f = self.cfg.forcing
        add_body_acceleration(x3, v3, r.a3, f.chi, f.k2, f.mu, self.box.dim)
        return r

    def _sort(self) -> None:
        """Renumber the particles in cell order (cells of ``sort_cell``), in place so that every
        view of the state stays valid; IDs go with the particles. Neighbours then lie near each
        other in memory, which the pair loops need once a flow has mixed them: on a shuffled
        order a 336² WCSPH step took 2.5 times as long. The lists are renumbered, not rebuilt
        (the same pairs, so the results and the rebuilds are those of a run that never sorts,
        up to the order of the sums). The counting sort is stable, so a sorted state stays as
        it is, and the order depends on the state alone: a resumed run sorts as the
        uninterrupted one did."""
        s = self.state
        order = CellList.build(s.x3[:, :self.box.dim], self.box, self.sort_cell).order
        if np.array_equal(order, np.arange(order.size)):
            return                       # in order still: keep the lists
        for name in PER_PARTICLE:
            a = getattr(s, name)
            if a is not None:
                a[...] = a[order]
        self.lists.renumber(order)

    def _wrap(self, x3):
        _cells.fold(x3, self.lists.lengths3, self.lists.periodic3)

    def time_step(self) -> float:
        """The step [s] the scheme's criterion allows the current state (before the last step
        of a run is shortened to land on t_end): what the next ``run`` step takes, for callers
        that run to a given time in pieces."""
        # the largest speed as the blow-up check of this step's state found it, if it ran
        step, max_v = self._max_v
        return self.scheme.time_step(self.state, self.cfg.time,
                                     max_v if step == self.state.step else None)

    # -- outputs -------------------------------------------------------------------------------
    def diagnostics(self, dt: float) -> dict:
        s, d = self.state, self.box.dim
        v = s.v3[:, :d]
        v2 = np.einsum("ij,ij->i", v, v)
        M = math.fsum(s.m)      # exactly rounded: the same whatever the particle order
        f = self.cfg.forcing
        mom = (s.m[:, None] * v).sum(axis=0)
        row = {"step": s.step, "t": s.t, "dt": dt, "kinetic_energy": 0.5 * float(s.m @ v2),
               "u_rms": math.sqrt(float(s.m @ v2) / M), "max_v": math.sqrt(float(v2.max())),
               "max_drho": float(np.max(np.abs(s.rho / self.cfg.fluid.rho_ref - 1))),
               "total_mass": M,
               "injected_power": float(s.m @ np.einsum(
                   "ij,ij->i", forcing(s.x3[:, :d], f.chi, f.k2), v)) / M,
               "drag_power": f.mu * float(s.m @ v2) / M}
        for k, c in enumerate("xyz"[:d]):
            row[f"momentum_{c}"] = float(mom[k])
        return row

    def _snapshot(self) -> Path:
        s, d = self.state, self.box.dim
        k = self.schedules["snapshot"].count
        snap = Snapshot(x=s.x3[:, :d], v=s.v3[:, :d], m=s.m, box=self.box, time=s.t,
                        H=s.H, rho=s.rho, p=s.p, a=s.a3[:, :d], ids=s.ids,
                        config=self.cfg.as_dict())
        self._snapshot_step = s.step
        return write_snapshot(run_snapshot(self.out, k), snap)

    def checkpoint(self) -> Path:
        s = self.state
        self.checkpoint_wall.reset()        # the wall-clock interval counts from the last one
        counters = {k: v.count for k, v in self.schedules.items()}
        ab3 = s.ab3 if s.ab3 is not None else np.zeros_like(s.a3)
        path = write_checkpoint(self.out / CHECKPOINT, Checkpoint(
            s.x3, s.v3, s.a3, ab3, s.rho, s.p, s.m, s.H, s.vsig, s.ids, s.t, s.step, counters,
            self.cfg.as_dict()))
        self._checkpoint_t = s.t
        return path

    def _outputs(self, dt: float, series: TimeSeriesWriter, final: bool = False,
                 finished: bool = False) -> None:
        """Write what is due at the current time; at the end of a run (final) always a
        checkpoint and, when t_end was reached, the last time-series row and a snapshot of the
        final state (a run stopped early leaves the series and the snapshots as an
        uninterrupted run would have them at that step)."""
        t = self.state.t
        due = self.schedules["timeseries"].due(t)
        if due or (finished and self._series_step != self.state.step):
            series.write(self.diagnostics(dt))
            self._series_step = self.state.step
            if due:
                self.schedules["timeseries"].advance(t)
        snapshots = self.schedules["snapshot"]
        # A run that reaches t_end also writes its state there, unless a snapshot has just been
        # written, as GIZMO does (run.c: "make a snapshot at the final time in case none has
        # produced at this time"); snapshot_interval = 0 still means none. As GIZMO's, it has
        # the next number without taking it from the schedule, so that a run resumed to a
        # later t_end writes its next snapshot under that number, at the time it stands for.
        if snapshots.due(t):
            self._snapshot()
            snapshots.advance(t)
        elif finished and snapshots.interval > 0 and self._snapshot_step != self.state.step:
            self._snapshot()
        checkpoints = self.schedules["checkpoint"]
        if checkpoints.due(t) or final or self.checkpoint_wall.due():
            if checkpoints.due(t):
                checkpoints.advance(t)
            self.checkpoint()

    # -- the loop ------------------------------------------------------------------------------
    @classmethod
    def resume(cls, out: str | Path, overrides: list[str] | tuple[str, ...] = ()) -> Simulation:
        """The run in ``out`` from its checkpoint; ``overrides`` ('section.key=value') may
        change what ``config.RESUMABLE`` lists, e.g. a later time.t_end to go on past the
        run's end (from the state there: a run to the new t_end from the start would differ
        from the step before the old t_end on, shortened to land on it), or a smaller time.cfl
        to go on past a blow-up from the last good checkpoint. A fixed time.dt set anew is
        checked against the CFL step there (``warnings``)."""
        _config.resumable(overrides)
        if not Path(out).is_dir():
            raise ValueError(f"{out}: no such run directory")
        snaps = [] if (Path(out) / CHECKPOINT).exists() else output_snapshots(out)
        if snaps:
            # GIZMO's output (its restart files are its own), or a run whose checkpoint is
            # gone: a run from a snapshot starts at its time, as GIZMO's RestartFlag 2 does
            item = _config.set_option("initial.snapshot", str(snaps[-1]))
            raise ValueError(f"{out}: no {CHECKPOINT} to resume from; to go on from its last "
                             f"snapshot, start a run from it: molstress run CASE --set "
                             f"{shlex.quote(item)}")
        ck = read_checkpoint(Path(out) / CHECKPOINT)
        was = _config.from_dict(ck.config, f"{out}/{CHECKPOINT}")
        check_in_box(ck, domain(was)[0], Path(out) / CHECKPOINT)
        cfg = _config.resumed(was, overrides)
        if cfg.time.t_end < ck.t:
            raise ValueError(f"time.t_end = {cfg.time.t_end:g} s is before the checkpoint's "
                             f"t = {ck.t:.6g} s")
        ab3 = ck.ab3 if cfg.scheme.transport_velocity else None
        state = State(ck.x3, ck.v3, ck.a3, ab3, ck.m, ck.rho, ck.p, ck.H, ck.vsig, ck.t, ck.step,
                      ck.ids)
        sim = cls(cfg, out, state=state, counters=ck.counters)
        if cfg.time.dt != was.time.dt:
            sim.warnings += sim._step_warnings()
        return sim

    def _drop_later_snapshots(self) -> None:
        """Delete the snapshots that a run from this checkpoint wrote after it without a
        checkpoint since (it blew up, or was killed), as the time series drops their rows:
        they are of a state this run has not reached, and, where the resume changed the time
        step, of another run. This run writes them again, under the same numbers, as its
        schedule comes to them; until then the directory holds one run's history, which a
        report of it would otherwise mix with another's. A finished run's snapshot at t_end
        has the checkpoint's time and stays."""
        first = self.schedules["snapshot"].count      # the next number the checkpoint writes
        for p in run_snapshots(self.out):
            if p.is_file() and snapshot_number(p) >= first:
                try:
                    later = snapshot_time(p) > self.state.t
                except ValueError:
                    later = False                     # not ours to judge: left as it is
                if later:
                    p.unlink()

    def _check(self, dt: float) -> None:
        """Raise SimulationError on a blown-up state; dt is the step the limits allowed."""
        s = self.state
        cause = None
        fl = self.cfg.fluid
        finite, rho_ok, max_v, max_drho = _checks.extremes(s.x3, s.v3, s.rho, fl.rho_ref)
        self._max_v = (s.step, max_v if finite else None)
        if self.cfg.scheme.pressure == "edac":
            max_drho = float(np.max(np.abs(s.p - fl.p_ref))) / (fl.rho_ref * fl.c_s**2)
        if not finite:
            cause = "NaN or inf in positions or velocities"
        elif not rho_ok:
            cause = "non-positive or non-finite density"
        elif max_v > RUNAWAY_MACH * fl.c_s:
            cause = f"runaway velocity {max_v:.3g} m/s, more than {RUNAWAY_MACH:g} c_s"
        elif max_drho > RUNAWAY_DENSITY:
            cause = f"density deviation {max_drho:.3g} of rho_ref, far from weakly compressible"
        elif dt < 1e-3 * self.dt0:
            cause = f"time step collapsed to {dt:.3g} s (started at {self.dt0:.3g} s)"
        if cause:
            msg = f"blow-up at step {s.step}, t = {s.t:.6g} s: {cause}; {self._last_good()}"
            if self._checkpoint_t is not None:
                t = self.cfg.time
                if t.dt > self._dt_cfl0:
                    smaller = "time.dt=0 goes on from it with the CFL step"
                elif t.dt:
                    smaller = f"time.dt={t.dt / 2:g} goes on from it with half the step"
                else:
                    smaller = f"time.cfl={t.cfl / 2:g} goes on from it with half the step"
                msg += f"; {resume_command(self.out)} --set {smaller}"
            raise SimulationError(msg)

    def _last_good(self) -> str:
        """What a run stopped by a failure goes on from: its last good checkpoint, if any."""
        t_ck = self._checkpoint_t
        if t_ck is None:
            return "no checkpoint was written"
        return f"the last good checkpoint is {self.out / CHECKPOINT} (t = {t_ck:.6g} s)"

    def run(self, max_steps: int | None = None, progress: bool | None = None,
            estimate_after: int = 20) -> RunResult:
        """Advance to time.t_end (or ``max_steps`` more steps, then checkpoint and stop),
        holding the directory's lock (``simulation.lock``): a second run there is refused. A
        SimulationError's message is also kept in ``out/FAILURE`` until the next run there."""
        make_dir(self.out)
        with RunLock(self.out):
            try:
                return self._run(max_steps, progress, estimate_after)
            except SimulationError as exc:
                self._record(exc)
                raise

    def _record(self, failure: SimulationError) -> None:
        """Keep the failure's message (with the resume that goes on) in FAILURE, for when the
        terminal it was told to is gone; on the full disk it may tell of, it is lost."""
        try:
            write_text(self.out / FAILURE, f"{failure}\n")
        except OSError:
            pass

    def _run(self, max_steps, progress, estimate_after) -> RunResult:
        (self.out / FAILURE).unlink(missing_ok=True)      # an earlier run's, told already
        if self.fresh:
            # a stop file older than the run is not meant for it (one left by a run that
            # reached t_end before it looked, say)
            (self.out / STOP_FILE).unlink(missing_ok=True)
            if self.overwrite:
                for old in run_files(self.out):
                    old.unlink()
        cfg_path = self.out / "config.toml"
        write_text(cfg_path, _config.format_config(self.cfg) + "\n")
        series = TimeSeriesWriter(self.out / TIMESERIES, self.box.dim)
        s = self.state
        t_end = self.cfg.time.t_end
        show = self.cfg.output.progress if progress is None else progress
        prog = Progress(s.t, t_end, enabled=show)
        prog.message(f"{self.cfg.case}: {len(s.m)} particles, scheme {self.scheme.name}, "
                     f"H = {self.H:.4g} m, dt = {self.dt0:.3g} s, t = {s.t:.4g} -> {t_end:g} s, "
                     f"output in {self.out}")
        stop = {"sig": None}
        # GIZMO's stop file: `touch RUN/stop` ends a run that cannot be signalled (under a
        # batch system's launcher, say) as SIGINT does; it is deleted once obeyed
        stop_file = self.out / STOP_FILE

        def handler(signum, frame):
            stop["sig"] = signum

        old = {sig: signal.signal(sig, handler) for sig in _stopping_signals()}
        start = time.perf_counter()
        steps = 0
        finished = False
        try:
            if self.fresh:
                self._outputs(self.dt0, series)
                self.fresh = False           # a later call continues this run
            else:
                if series.truncate(s.step) and s.step == 0:
                    # row 0 gives the step planned at the start, which a resume may have changed
                    # (after a blow-up, say): this run's, as a run with it from the start has
                    series.truncate(-1)
                    series.write(self.diagnostics(self.dt0))
                self._drop_later_snapshots()
                # what was due at the checkpoint's step was written before it
                self._series_step = self._snapshot_step = s.step
            while True:
                if reached(s.t, t_end):
                    finished = True
                    break
                # before the step budget: a signal during the last allowed step still stops
                if stop["sig"] is not None or stop_file.exists():
                    self.checkpoint()
                    how = "interrupted" if stop["sig"] is not None else "stopped by its stop file"
                    stop_file.unlink(missing_ok=True)
                    raise Interrupted(
                        f"{how} at step {s.step}, t = {s.t:.6g} s; checkpoint written: "
                        f"continue with {resume_command(self.out)}")
                if max_steps is not None and steps >= max_steps:
                    break
                every = self.cfg.scheme.sort_interval
                if every and s.step % every == 0:
                    self._sort()
                dt_limit = self.time_step()
                dt = min(dt_limit, t_end - s.t)      # the last step lands on t_end
                r = kick_drift_kick(s.x3, s.v3, s.a3, s.ab3, dt, self._wrap, self._rates, s.rho,
                                    s.p)
                # the rates give ab3 exactly when the state has one (the transport velocity)
                s.rho, s.p, s.vsig, s.a3, s.ab3 = r.rho, r.p, r.vsig, r.a3, r.ab3
                s.t += dt
                s.step += 1
                steps += 1
                self._check(dt_limit)                # a short last step is not a collapse
                self._outputs(dt, series)
                prog.update(s.t, s.step, dt)
                # timed from the fifth step on, less what numba compiles meanwhile: the first
                # steps compile what the set-up did not reach (the demo's estimate read 30 min
                # to 1.6 h for a 35 s run), and so does a neighbour list's first rebuild
                if steps == WARM_STEPS:
                    warm = time.perf_counter() - _jit.compiling().seconds()
                if steps == estimate_after + WARM_STEPS:
                    rate = estimate_after / (time.perf_counter() - _jit.compiling().seconds()
                                             - warm)
                    left = (t_end - s.t) / dt
                    prog.message(f"estimate: about {left:.3g} more steps "
                                 f"({left * len(s.m):.2g} particle-updates) at {rate:.3g} steps/s"
                                 f" ({rate * len(s.m):.3g} particle-updates/s): "
                                 f"{_hms(left / rate)} of wall time")
            self._outputs(dt if steps else self.dt0, series, final=True, finished=finished)
        except OSError as exc:
            # a full disk or a quota: the outputs are written atomically, so those before this
            # one, the last good checkpoint among them, are whole
            raise SimulationError(f"output failed at step {s.step}, t = {s.t:.6g} s: "
                                  f"{describe(exc)}; {self._last_good()}") from exc
        finally:
            for sig, h in old.items():
                signal.signal(sig, h)
            prog.close()
        return RunResult(s, self.out, finished, time.perf_counter() - start, steps)
