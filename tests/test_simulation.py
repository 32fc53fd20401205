"""The engine with WCSPH (and MFM where the engine is under test): analytic laminar flow,
conservation, restart, threads, blow-up."""

import math
import os
import re
import signal
import subprocess
import sys
import time
from dataclasses import replace

import h5py
import numpy as np
import pytest

from molstress import _jit, config
from molstress.cases.initial import kolmogorov_mode, taylor_green_mode
from molstress.core.box import Box
from molstress.io import read_snapshot, run_snapshots
from molstress.io.checkpoint import read_checkpoint
from molstress.io.timeseries import read_timeseries
from molstress.neighbors import grid_shape
from molstress.simulation import (CHECKPOINT, FAILURE, PER_PARTICLE, STOP_FILE, WARM_STEPS,
                                  Interrupted, Simulation, SimulationError)

from .conftest import compile_fresh, needs_jit

pytestmark = needs_jit


def small_tgv(tmp_path, *sets, name="run"):
    """20 x 20 Taylor–Green, jittered so that every pair term is exercised."""
    return config.load("taylor-green", ["lattice.spacing=0.05", "lattice.jitter=0.2",
                                        f"output.dir={str(tmp_path / name)!r}".replace("'", '"'),
                                        "output.progress=false", "time.t_end=0.05", *sets])


def assert_same_outputs(a, b):
    """Two run directories hold the same time series (to the letter) and snapshots (by name,
    with the same positions, velocities and accelerations)."""
    assert (a / "timeseries.csv").read_text() == (b / "timeseries.csv").read_text()
    names = [p.name for p in run_snapshots(a)]
    assert names == [p.name for p in run_snapshots(b)]
    for name in names:
        sa, sb = read_snapshot(a / name), read_snapshot(b / name)
        for field in ("x", "v", "a"):
            np.testing.assert_array_equal(getattr(sa, field), getattr(sb, field))


SCHEMES = {"wcsph": [], "wcsph-adaptive": ["kernel.smoothing=adaptive"],
           "wcsph-delta": ["scheme.density=continuity", "scheme.delta=0.1"],
           "mfm": ["scheme.name=mfm", "kernel.smoothing=adaptive"]}
#: ... and variants: WCSPH's transport velocity and EDAC (whose neighbourhood-mean pressure
#: does not conserve momentum to round-off: 1.8e-3 of Σ m|v| drifted in the conservation test's
#: 72 steps), MFM's low-Mach correction (with constant H)
VARIANTS = {**SCHEMES, "wcsph-tvf": ["scheme.transport_velocity=true"],
            "wcsph-edac": ["scheme.transport_velocity=true", "scheme.pressure=edac"],
            "mfm-low-mach": ["scheme.name=mfm", "scheme.low_mach=0.1"]}


@pytest.mark.parametrize("variant", ["plain", "tvf", "delta", "edac"])
def test_laminar_kolmogorov_follows_the_analytic_spin_up(tmp_path, variant):
    """From rest, u1 = χ/(νk²+μ)(1 - e^{-(νk²+μ)t}) sin(k x2). Table I fluid, forcing and k2 in a
    box of one wavelength on a 24 x 24 lattice; μ = 8 1/s so that spin-up takes 0.5 s (with the
    drag of Table I it would take 2 s). The square lattice turns unstable under the background
    pressure after about 0.6 s (see the closing note of this commit), hence t_end = 0.5 s."""
    cfg = config.load("kolmogorov-laminar", [
        "forcing.chi=1.75", "forcing.mu=8", "lattice.spacing=250e-6", "time.t_end=0.5",
        f'output.dir="{tmp_path}"', "output.progress=false", "output.snapshot_interval=0.25",
        *{"plain": [], "tvf": ["scheme.transport_velocity=true"],
          "delta": ["scheme.density=continuity", "scheme.delta=0.1"],
          "edac": ["scheme.transport_velocity=true", "scheme.pressure=edac"]}[variant]])
    sim = Simulation(cfg, tmp_path)
    k, chi = cfg.forcing.k2, cfg.forcing.chi
    lam = cfg.fluid.nu * k * k + cfg.forcing.mu
    for t in (0.1, 0.2, 0.3, 0.4, 0.5):
        while sim.state.t < t * (1 - 1e-12):
            sim.run(max_steps=50, progress=False)
        s = sim.state
        A = kolmogorov_mode(s.x3, s.v3, s.m, k)[0]
        assert A == pytest.approx(chi / lam * (1 - np.exp(-lam * s.t)), rel=0.01), s.t
    assert A == pytest.approx(chi / lam, rel=0.02)
    # a fitted profile, not just a projection: residual of the sine fit and no cross flow.
    # WCSPH flattens the crests by about 4 % (where the shear vanishes the lattice rows stop
    # sliding and move as a plug): the rms residual is about 2 % of A at this resolution.
    fit = A * np.sin(k * s.x3[:, 1])
    assert np.sqrt(np.mean((s.v3[:, 0] - fit) ** 2)) < 0.03 * abs(A)
    assert np.sqrt(np.mean(s.v3[:, 1] ** 2)) < 0.01 * abs(A)


@pytest.mark.parametrize("scheme", [*SCHEMES, "wcsph-tvf", "mfm-low-mach"])
def test_mass_and_momentum_are_conserved_without_forcing(tmp_path, scheme):
    cfg = small_tgv(tmp_path, "time.t_end=0.1", *VARIANTS[scheme])
    sim = Simulation(cfg, cfg.output.dir)
    rng = np.random.default_rng(3)
    sim.state.v3[:, :2] += 0.3 * rng.normal(size=(len(sim.state.m), 2))
    p0 = (sim.state.m[:, None] * sim.state.v3).sum(0)
    M0 = math.fsum(sim.state.m)      # as the time series sums: exactly, in any order
    res = sim.run()
    assert res.finished and res.steps > 20
    ts = read_timeseries(tmp_path / "run" / "timeseries.csv")
    np.testing.assert_array_equal(ts["total_mass"], M0)
    scale = float((sim.state.m[:, None] * np.abs(sim.state.v3)).sum())
    np.testing.assert_allclose((sim.state.m[:, None] * sim.state.v3).sum(0), p0, atol=1e-14 * scale)


@pytest.mark.parametrize("variant", VARIANTS)
def test_resume_is_bit_identical(tmp_path, variant):
    # re-sorted every 5 steps: the stop at step 17 falls between two sortings
    sets = ["output.snapshot_interval=0.02", "output.checkpoint_interval=0.01",
            "output.timeseries_interval=0.005", "scheme.sort_interval=5"]
    sets += VARIANTS[variant]
    a = Simulation(small_tgv(tmp_path, *sets, name="a"), tmp_path / "a").run()
    part = Simulation(small_tgv(tmp_path, *sets, name="b"), tmp_path / "b").run(max_steps=17)
    assert not part.finished
    b = Simulation.resume(tmp_path / "b").run()
    assert b.finished and b.state.step == a.state.step
    for name in ("x3", "v3", "a3", "rho", "p", "H", "ids"):
        np.testing.assert_array_equal(getattr(b.state, name), getattr(a.state, name))
    if variant.startswith("mfm"):
        np.testing.assert_array_equal(b.state.vsig, a.state.vsig)
    if "adaptive" in " ".join(sets):
        assert np.ptp(a.state.H) > 0
    assert_same_outputs(tmp_path / "a", tmp_path / "b")
    # from the checkpoint of step 0 too, whose time-series row the resume writes anew
    Simulation(small_tgv(tmp_path, *sets, name="c"), tmp_path / "c").run(max_steps=0)
    Simulation.resume(tmp_path / "c").run()
    assert_same_outputs(tmp_path / "a", tmp_path / "c")


def test_a_finished_run_writes_its_final_state_once(tmp_path):
    """As GIZMO does, a run that reaches t_end writes a snapshot there when its schedule did
    not (t_end = 0.05 s, every 0.02 s: 0, 0.02, 0.04, then 0.05 as snapshot_003, the state of
    the checkpoint, whose schedule still has 003 next); on the schedule (t_end = 0.04 s) it
    writes no second one; resuming a finished run writes nothing more; resumed to a later
    t_end, the run writes 003 again at 0.06, where the schedule puts it; snapshot_interval = 0
    still writes none."""
    def snapshots(run):
        return [(p.name, read_snapshot(p).time) for p in run_snapshots(run)]

    sets = ["output.snapshot_interval=0.02"]
    res = Simulation(small_tgv(tmp_path, *sets, name="off"), tmp_path / "off").run()
    got = snapshots(tmp_path / "off")
    assert [n for n, _ in got] == [f"snapshot_00{k}.hdf5" for k in range(4)]
    assert [t for _, t in got[:3]] == pytest.approx([0, 0.02, 0.04], abs=2e-3)  # a step late
    assert got[3][1] == res.state.t == 0.05
    last, ck = read_snapshot(tmp_path / "off" / "snapshot_003.hdf5"), read_checkpoint(
        tmp_path / "off" / CHECKPOINT)
    np.testing.assert_array_equal(last.x, ck.x3[:, :2])
    np.testing.assert_array_equal(last.v, ck.v3[:, :2])
    assert ck.counters["snapshot"] == 3
    Simulation.resume(tmp_path / "off").run()
    assert snapshots(tmp_path / "off") == got

    on = Simulation.resume(tmp_path / "off", ["time.t_end=0.09"]).run()
    assert on.finished and on.state.t == 0.09
    later = snapshots(tmp_path / "off")
    assert later[:3] == got[:3] and [n for n, _ in later[3:]] == [
        "snapshot_003.hdf5", "snapshot_004.hdf5", "snapshot_005.hdf5"]
    assert [t for _, t in later[3:5]] == pytest.approx([0.06, 0.08], abs=2e-3)
    assert later[5][1] == 0.09
    ts = read_timeseries(tmp_path / "off" / "timeseries.csv")
    assert np.all(np.diff(ts["t"]) > 0) and ts["t"][-1] == 0.09
    assert read_checkpoint(tmp_path / "off" / CHECKPOINT).config["time"]["t_end"] == 0.09
    with pytest.raises(ValueError, match="time.t_end = 0.07 s is before the checkpoint's"):
        Simulation.resume(tmp_path / "off", ["time.t_end=0.07"])

    Simulation(small_tgv(tmp_path, *sets, "time.t_end=0.04", name="on"), tmp_path / "on").run()
    got = snapshots(tmp_path / "on")
    assert [n for n, _ in got] == [f"snapshot_00{k}.hdf5" for k in range(3)]
    assert got[2][1] == pytest.approx(0.04, abs=1e-12)

    Simulation(small_tgv(tmp_path, "output.snapshot_interval=0", name="none"),
               tmp_path / "none").run()
    assert snapshots(tmp_path / "none") == []


def test_a_run_from_a_snapshot_does_not_need_it_again(tmp_path, monkeypatch):
    """initial.snapshot, given relative to the working directory, is recorded as an absolute
    path; the run is resumed and described (info) after the snapshot has gone, and from
    another working directory, where both stopped with 'initial.snapshot: no such file'."""
    from molstress.cli import main

    monkeypatch.chdir(tmp_path)
    Simulation(small_tgv(tmp_path, name="src"), tmp_path / "src").run()
    source = tmp_path / "src" / "snapshot_001.hdf5"
    source.rename(tmp_path / "start.hdf5")
    cfg = small_tgv(tmp_path, 'initial.snapshot="start.hdf5"', "time.t_end=0.08", name="run")
    assert cfg.initial.snapshot == str(tmp_path / "start.hdf5")
    Simulation(cfg, tmp_path / "run").run(max_steps=3)
    (tmp_path / "start.hdf5").unlink()
    (tmp_path / "elsewhere").mkdir()
    monkeypatch.chdir(tmp_path / "elsewhere")
    assert main(["info", "../run"]) == 0
    assert Simulation.resume("../run").run().finished
    with pytest.raises(ValueError, match="initial.snapshot: no such file"):
        config.load("taylor-green", [f'initial.snapshot="{tmp_path / "start.hdf5"}"'])


def test_a_resume_from_positions_outside_the_box_is_refused(tmp_path):
    """A checkpoint whose particle lies outside the run's box (a run folds its positions into
    [0, L] every step), or that has a position or velocity on the third axis of a 2-D run, is
    a damaged one, named with the particle: one at x = 5.3 in the periodic 1 m box ran on
    without an error, the compiled loops taking it for one inside."""
    Simulation(small_tgv(tmp_path), tmp_path / "run").run()
    path = tmp_path / "run" / CHECKPOINT
    with h5py.File(path) as f:
        x3, v3 = f["x3"][()], f["v3"][()]
    for name, i, axis, value, why in [
            ("x3", 7, 0, 5.3, r"its x3 at particle 7, \[5.3, .*\] m, lies outside the run's "
             r"Box\(lengths=\[1.0, 1.0\], periodic=True\)\)"),
            ("x3", 0, 1, -1e-9, r"its x3 at particle 0, \[.*, -1e-09\] m, lies outside"),
            ("x3", 3, 2, 0.1, r"its x3 at particle 3, \[.*, 0.1\], is not 0 beyond the "
             r"run's 2 dimensions\)"),
            ("v3", 5, 2, 0.1, r"its v3 at particle 5, \[.*, 0.1\], is not 0 beyond")]:
        a = (x3 if name == "x3" else v3).copy()
        a[i, axis] = value
        with h5py.File(path, "r+") as f:
            f[name][...] = a
        with pytest.raises(ValueError, match=f"^{re.escape(str(path))}: a damaged checkpoint "
                                             f"\\({why}"):
            Simulation.resume(tmp_path / "run", ["time.t_end=0.1"])
        with h5py.File(path, "r+") as f:
            f["x3"][...], f["v3"][...] = x3, v3
    with h5py.File(path, "r+") as f:         # L itself is where a fold can leave a particle
        a = x3.copy()
        a[0, 0] = 1.0
        f["x3"][...] = a
    assert Simulation.resume(tmp_path / "run", ["time.t_end=0.06"]).run().finished


def test_a_lattice_the_kernel_sees_badly_is_warned_of_and_goes_unstable(tmp_path):
    """N_NGB = 32, the paper's 2D choice, is few for Wendland C4 in 3D: the kernel density of
    the lattice is 7.7 % off (kernels' own lattice sum) and the run says so. It is not a
    cosmetic error: the laminar Kolmogorov flow started at rest (12³, 12 particles a
    wavelength, Table I fluid, weak forcing) sets itself in motion off the forced mode, ten
    times the mode's velocity after 0.03 s, where N_NGB = 128 (0.19 % off, not warned of)
    keeps the flow in the mode, its amplitude 21 % above the analytic one at this coarse
    resolution."""
    sets = ["domain.dim=3", "domain.lengths=[0.006, 0.006, 0.006]", "lattice.spacing=0.0005",
            "output.progress=false", "time.t_end=0.03", "output.snapshot_interval=0"]
    runs = {}
    for n_ngb in (32, 128):
        cfg = config.load("kolmogorov-laminar", [*sets, f"kernel.n_ngb={n_ngb}"])
        runs[n_ngb] = sim = Simulation(cfg, tmp_path / f"n{n_ngb}")
        sim.run()
    assert len(runs[32].warnings) == 1 and runs[128].warnings == []
    assert runs[32].warnings[0].startswith("the kernel density of the initial lattice is 7.7 % "
                                           "off its mass per volume: N_NGB = 32 is few "
                                           "neighbours for wendland_c4 in 3D")
    k, lam = cfg.forcing.k2, cfg.fluid.nu * cfg.forcing.k2**2 + cfg.forcing.mu
    exact = cfg.forcing.chi / lam * (1 - math.exp(-lam * 0.03))
    modes = {n: kolmogorov_mode(r.state.x3, r.state.v3, r.state.m, k) for n, r in runs.items()}
    assert modes[32][1] > 1 and modes[128][1] < 1e-3          # the velocity off the mode
    assert modes[128][0] == pytest.approx(exact, rel=0.25)


def test_a_full_disk_stops_the_run_with_its_step_and_keeps_the_checkpoint(tmp_path,
                                                                          monkeypatch):
    """An output that cannot be written (ENOSPC: a full disk or a quota, at the third
    snapshot) stops the run with its step, time and cause, and names the last good
    checkpoint; resumed from it once there is room, the run ends with the outputs of one that
    never failed."""
    import errno

    import molstress.simulation as simulation

    sets = ["output.snapshot_interval=0.01", "output.checkpoint_interval=0.015"]
    Simulation(small_tgv(tmp_path, *sets, name="whole"), tmp_path / "whole").run()
    write, calls = simulation.write_snapshot, []

    def full(path, snap):
        calls.append(path)
        if len(calls) == 3:
            raise OSError(errno.ENOSPC, "No space left on device", str(path))
        return write(path, snap)

    monkeypatch.setattr(simulation, "write_snapshot", full)
    sim = Simulation(small_tgv(tmp_path, *sets, name="full"), tmp_path / "full")
    with pytest.raises(SimulationError) as err:
        sim.run()
    s, ck = sim.state, read_checkpoint(tmp_path / "full" / CHECKPOINT)
    assert str(err.value) == (
        f"output failed at step {s.step}, t = {s.t:.6g} s: {calls[2]}: No space left on device; "
        f"the last good checkpoint is {tmp_path / 'full' / CHECKPOINT} "
        f"(t = {ck.t:.6g} s)")
    assert 0.015 <= ck.t < s.t and calls[2].name == "snapshot_002.hdf5"
    monkeypatch.setattr(simulation, "write_snapshot", write)
    assert Simulation.resume(tmp_path / "full").run().finished
    assert_same_outputs(tmp_path / "whole", tmp_path / "full")


def test_outputs_due_more_often_than_the_steps_are_warned_of(tmp_path):
    """A snapshot or checkpoint interval below the first time step writes that file every
    step, and the run says so, with the step; at the step itself, or a resumed run, not."""
    dt = Simulation(small_tgv(tmp_path), tmp_path / "probe").dt0
    sim = Simulation(small_tgv(tmp_path, f"output.snapshot_interval={dt / 2!r}",
                               f"output.checkpoint_interval={dt / 3!r}", name="often"),
                     tmp_path / "often")
    assert sim.warnings == [
        f"output.snapshot_interval = {dt / 2:g} s is below the time step, {dt:.3g} s: a "
        "snapshot every step",
        f"output.checkpoint_interval = {dt / 3:g} s is below the time step, {dt:.3g} s: a "
        "checkpoint every step"]
    sim.run(max_steps=3)
    assert len(run_snapshots(tmp_path / "often")) == 4            # t = 0 and each step
    assert Simulation.resume(tmp_path / "often").warnings == []
    assert Simulation(small_tgv(tmp_path, f"output.snapshot_interval={dt!r}", name="once"),
                      tmp_path / "once").warnings == []


def test_a_run_from_a_snapshot_starts_at_its_time(tmp_path):
    """As GIZMO starts from a snapshot at its header's time: a run from snapshot_002 of
    another (t = 0.04 s and a step, every 0.02 s) starts there, writes it again as
    snapshot_002 with its first time-series row, goes on to snapshot_003 at the step on or
    after 0.06 s and ends at t_end with the state of the run it came from (not bit for bit:
    see below). A t_end not after the
    snapshot's time is refused before anything compiles or is written."""
    sets = ["output.snapshot_interval=0.02", "time.t_end=0.09"]
    whole = Simulation(small_tgv(tmp_path, *sets, name="whole"), tmp_path / "whole").run()
    first = tmp_path / "whole" / "snapshot_002.hdf5"
    start = read_snapshot(first)
    assert 0.04 < start.time < 0.045
    sets.append(f"initial.snapshot={config.toml_string(str(first))}")
    part = Simulation(small_tgv(tmp_path, *sets, name="part"), tmp_path / "part").run()
    assert part.finished and part.state.t == 0.09 and part.state.step < whole.state.step
    names = [p.name for p in run_snapshots(tmp_path / "part")]
    assert names == ["snapshot_002.hdf5", "snapshot_003.hdf5", "snapshot_004.hdf5",
                     "snapshot_005.hdf5"]
    again = read_snapshot(tmp_path / "part" / "snapshot_002.hdf5")
    assert again.time == start.time
    np.testing.assert_array_equal(again.x, start.x)
    ts = read_timeseries(tmp_path / "part" / "timeseries.csv")
    assert ts["step"][0] == 0 and ts["t"][0] == start.time and ts["t"][-1] == 0.09
    assert read_snapshot(tmp_path / "part" / "snapshot_003.hdf5").time == pytest.approx(
        0.06, abs=2e-3)
    a, b = read_snapshot(tmp_path / "whole" / "snapshot_005.hdf5"), read_snapshot(
        tmp_path / "part" / "snapshot_005.hdf5")
    assert a.time == b.time == 0.09
    ia, ib = np.argsort(a.ids), np.argsort(b.ids)
    np.testing.assert_array_equal(a.ids[ia], b.ids[ib])
    # 2e-4 apart (|v| up to 1.5 m/s): the run from the snapshot computes its first
    # accelerations from x and v, as GIZMO does, where the other had them from its last step's
    # predicted velocities; a run from t = 0 would have decayed 0.04 s more, by 0.047 m/s
    np.testing.assert_allclose(b.v[ib], a.v[ia], rtol=0, atol=1e-3)
    late = small_tgv(tmp_path, *sets, "time.t_end=0.04", name="late")
    with pytest.raises(ValueError, match=r"time.t_end = 0.04 s is not after the time of "
                                         r"initial.snapshot, 0.04\d+ s"):
        Simulation(late, tmp_path / "late")
    assert not (tmp_path / "late").exists()


def test_info_tells_how_far_a_run_is(tmp_path, capsys):
    """molstress info on a run directory, from its files: stopped after 5 steps it is not
    finished and names the command that continues it, with the checkpoint's t and step, the
    time series' rows and the snapshots; finished, it says so, also given the checkpoint."""
    from molstress.cli import main

    sim = Simulation(small_tgv(tmp_path, "output.snapshot_interval=0.02"), tmp_path / "run")
    sim.run(max_steps=5)
    assert main(["info", str(tmp_path / "run")]) == 0
    out = capsys.readouterr().out.splitlines()
    ck = read_checkpoint(tmp_path / "run" / CHECKPOINT)
    rows = read_timeseries(tmp_path / "run" / "timeseries.csv")["t"].size
    assert out[0].endswith("run: a run, case taylor-green, scheme wcsph, dim 2, t_end 0.05 s")
    assert out[1].startswith(f"  checkpoint: t = {ck.t:.6g} s, step 5, 400 particles, written ")
    assert out[1].endswith(f"not finished: molstress run --resume {tmp_path / 'run'} continues it")
    assert out[2].startswith(f"  time series: {rows} rows, t = 0 … ")
    assert out[3] == "  snapshots: 1, snapshot_000.hdf5, t = 0 s"
    sim.run()
    assert main(["info", str(tmp_path / "run")]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[1].endswith("; finished")
    assert out[3] == "  snapshots: 4, snapshot_000.hdf5 … snapshot_003.hdf5, t = 0 … 0.05 s"
    assert main(["info", str(tmp_path / "run" / CHECKPOINT)]) == 0   # the checkpoint: its run
    again = capsys.readouterr().out.splitlines()
    assert again[0] == out[0] and again[2:] == out[2:]       # line 1 says how long ago
    step = read_checkpoint(tmp_path / "run" / CHECKPOINT).step
    assert again[1].startswith(f"  checkpoint: t = 0.05 s, step {step}, ")
    assert again[1].endswith("; finished")


def test_a_new_run_does_not_mix_with_an_old_one(tmp_path):
    """A new run in the directory of another refuses it, before anything is computed or
    written (it would append to the old time series and leave the old run's later snapshots
    among its own); with overwrite it replaces the old run's files and no others."""
    sets = ["output.snapshot_interval=0.01"]
    Simulation(small_tgv(tmp_path, *sets), tmp_path / "run").run()
    before = {p.name: p.read_bytes() for p in (tmp_path / "run").iterdir()}
    (tmp_path / "run" / "notes.txt").write_text("mine")
    short = small_tgv(tmp_path, *sets, "time.t_end=0.02")
    with pytest.raises(ValueError, match=r"already holds a run \(timeseries.csv, "
                                         r"checkpoint.hdf5, 6 snapshots\): continue it with "
                                         r"molstress run --resume .*--overwrite"):
        Simulation(short, tmp_path / "run")
    assert {p.name: p.read_bytes() for p in (tmp_path / "run").iterdir()
            if p.name != "notes.txt"} == before

    sim = Simulation(short, tmp_path / "run", overwrite=True)
    assert len(run_snapshots(tmp_path / "run")) == 6     # deleted when it runs, not before
    sim.run()
    assert [p.name for p in run_snapshots(tmp_path / "run")] == [
        "snapshot_000.hdf5", "snapshot_001.hdf5", "snapshot_002.hdf5"]
    ts = read_timeseries(tmp_path / "run" / "timeseries.csv")
    assert np.all(np.diff(ts["t"]) > 0) and ts["t"][0] == 0 and ts["t"][-1] == 0.02
    assert (tmp_path / "run" / "notes.txt").read_text() == "mine"
    # a case file kept as config.toml in the output directory is no earlier run
    (tmp_path / "case").mkdir()
    (tmp_path / "case" / "config.toml").write_text((tmp_path / "run" / "config.toml").read_text())
    case = config.load(tmp_path / "case" / "config.toml")
    assert Simulation(case, tmp_path / "case").run().finished
    # calling run again continues the run that the first call started: the same files
    Simulation(small_tgv(tmp_path, *sets, name="whole"), tmp_path / "whole").run()
    parts = Simulation(small_tgv(tmp_path, *sets, name="parts"), tmp_path / "parts")
    assert not parts.run(max_steps=9).finished and parts.run().finished
    assert_same_outputs(tmp_path / "whole", tmp_path / "parts")


def test_one_process_at_a_time_runs_a_run(tmp_path, capsys):
    """While a process runs a run (holds its directory's lock), a resume of it and an
    overwrite of it are refused before they write or delete anything, and info says it is
    running, with the pid; a holder killed with SIGKILL leaves no stale lock."""
    from molstress.cli import main
    from molstress.simulation.lock import RunLock, holder

    run = tmp_path / "run"
    Simulation(small_tgv(tmp_path), run).run(max_steps=5)

    def files():                                    # the run's, not the lock's pid
        return {p.name: p.read_bytes() for p in run.iterdir() if p.name != ".lock"}

    before = files()
    holding = subprocess.Popen(
        [sys.executable, "-c", "import sys, time; from molstress.simulation.lock import "
         "RunLock\nwith RunLock(sys.argv[1]):\n    print('held', flush=True)\n    time.sleep(60)",
         str(run)], stdout=subprocess.PIPE, text=True)
    try:
        assert holding.stdout.readline() == "held\n"
        assert holder(run) == holding.pid
        busy = rf"{run}: another process \(pid {holding.pid}\) is running this run"
        with pytest.raises(ValueError, match=busy):
            Simulation.resume(run).run()
        with pytest.raises(ValueError, match=busy):
            Simulation(small_tgv(tmp_path), run, overwrite=True).run()
        assert files() == before
        assert main(["info", str(run)]) == 0
        assert capsys.readouterr().out.splitlines()[1].endswith(
            f"; running now (pid {holding.pid})")
    finally:
        holding.kill()
        holding.wait()
    assert holder(run) is None
    assert Simulation.resume(run).run().finished
    assert holder(run) is None                      # released when the run returns
    with RunLock(run), pytest.raises(ValueError, match=rf"pid {os.getpid()}\) is running"):
        Simulation.resume(run).run()                # within one process too


def test_a_file_system_without_locks_still_runs(tmp_path, monkeypatch, capsys):
    """Where flock fails with ENOLCK (some network mounts) the run goes on unguarded, and
    info does not call it running; nor where the lock file may not be read. HDF5's own lock
    fails there too: the run's files are then opened without it (where the run stopped at
    its first snapshot), and hold what they would with locks."""
    import errno

    import h5py

    from molstress.cli import main
    from molstress.simulation import lock

    def no_locks(fd, op):
        raise OSError(errno.ENOLCK, "No locks available")

    opens = h5py.File

    def hdf5_without_locks(name, mode="r", *args, locking=None, **kw):
        # HDF5's message, as a real mount gives it; a file in memory locks nothing
        if locking is not False and kw.get("driver") != "core":
            raise OSError(errno.ENOLCK, "Unable to synchronously open file (unable to lock "
                                        "file, errno = 37, error message = 'No locks "
                                        "available')")
        return opens(name, mode, *args, locking=locking, **kw)

    Simulation(small_tgv(tmp_path, name="locked"), tmp_path / "locked").run()
    monkeypatch.setattr(lock.fcntl, "flock", no_locks)
    monkeypatch.setattr(h5py, "File", hdf5_without_locks)
    run = tmp_path / "run"
    assert Simulation(small_tgv(tmp_path), run).run().finished
    assert lock.holder(run) is None
    assert main(["info", str(run)]) == 0
    assert capsys.readouterr().out.splitlines()[1].endswith("; finished")
    assert_same_outputs(run, tmp_path / "locked")
    assert Simulation.resume(run, ["time.t_end=0.06"]).run().finished
    # another user's run, whose lock file we may not open: info cannot tell, and says nothing
    monkeypatch.undo()
    opener = os.open

    def denied(path, *args, **kw):
        if str(path).endswith(lock.LOCK):
            raise PermissionError(errno.EACCES, "Permission denied", str(path))
        return opener(path, *args, **kw)

    monkeypatch.setattr(lock.os, "open", denied)
    assert lock.holder(run) is None


@pytest.mark.parametrize("scheme", VARIANTS)
def test_results_do_not_depend_on_thread_count(tmp_path, scheme):
    import numba

    before = numba.get_num_threads()
    try:
        sets = [*VARIANTS[scheme], "scheme.sort_interval=7"]
        numba.set_num_threads(1)
        one = Simulation(small_tgv(tmp_path, *sets, name="one"), tmp_path / "one").run()
        numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
        many = Simulation(small_tgv(tmp_path, *sets, name="many"), tmp_path / "many").run()
    finally:
        numba.set_num_threads(before)
    np.testing.assert_array_equal(one.state.x3, many.state.x3)
    np.testing.assert_array_equal(one.state.v3, many.state.v3)


def _cells_of(sim):
    """Flat cell index of each particle on the grid the sorting bins into (numpy, not the
    compiled binning)."""
    box = sim.box
    n3 = grid_shape(box, sim.sort_cell, max(8, 2 * len(sim.state.m)))[:box.dim]
    k = np.minimum((sim.state.x3[:, :box.dim] / box.lengths * n3).astype(np.int64), n3 - 1)
    return np.ravel_multi_index(k.T, n3)


@pytest.mark.parametrize("scheme", ["wcsph", "mfm"])
def test_sorting_renumbers_whole_particles_and_keeps_the_flow(tmp_path, scheme):
    """A run from a shuffled numbering, re-sorted into cell order every 4 steps, against one
    that never sorts: matched by ID the states agree to round-off (the sums only run in
    another order); a sorting leaves the particles in cell order with each particle's data
    together, and a second one changes nothing."""
    sets = SCHEMES[scheme]
    ref = Simulation(small_tgv(tmp_path, *sets, "scheme.sort_interval=0", name="ref"),
                     tmp_path / "ref")
    sim = Simulation(small_tgv(tmp_path, *sets, "scheme.sort_interval=4", name="sorted"),
                     tmp_path / "sorted")
    s = sim.state
    perm = np.random.default_rng(5).permutation(len(s.m))
    for name in PER_PARTICLE:
        if getattr(s, name) is not None:
            setattr(s, name, np.ascontiguousarray(getattr(s, name)[perm]))
    sim.m, sim.H_now = s.m, s.H
    sim.lists.renumber(perm)
    assert np.any(np.diff(_cells_of(sim)) < 0)
    assert np.all(np.diff(_cells_of(ref)) >= 0)      # the jittered lattice: one point per cell
    a, b = ref.run(), sim.run()
    assert a.finished and b.finished and a.steps == b.steps > 8
    ia, ib = np.argsort(a.state.ids), np.argsort(b.state.ids)
    for name in ("x3", "v3", "rho"):      # all of order 1 (L = U = ρ = 1)
        np.testing.assert_allclose(getattr(b.state, name)[ib], getattr(a.state, name)[ia],
                                   rtol=0, atol=1e-11)
    before = {name: getattr(s, name)[np.argsort(s.ids)].copy() for name in PER_PARTICLE
              if getattr(s, name) is not None}
    sim._sort()
    assert np.all(np.diff(_cells_of(sim)) >= 0)
    after = np.argsort(s.ids)
    for name, values in before.items():
        np.testing.assert_array_equal(getattr(s, name)[after], values)
    again = s.x3.copy()
    sim._sort()
    np.testing.assert_array_equal(s.x3, again)


def test_snapshots_carry_accelerations_and_analyse(tmp_path):
    cfg = small_tgv(tmp_path, "output.snapshot_interval=0.025")
    Simulation(cfg, cfg.output.dir).run()
    snaps = sorted((tmp_path / "run").glob("snapshot_*.hdf5"))
    assert [p.name for p in snaps] == ["snapshot_000.hdf5", "snapshot_001.hdf5",
                                      "snapshot_002.hdf5"]
    s = read_snapshot(snaps[-1])
    assert s.a is not None and s.a.shape == s.x.shape and s.time == pytest.approx(0.05)
    assert s.config["case"] == "taylor-green"
    with h5py.File(snaps[-1]) as f:
        np.testing.assert_allclose(f["PartType0/SmoothingLength"][()],
                                   0.05 * np.sqrt(32 / np.pi))
    from molstress.commands import analyze
    out = analyze(snaps[-1], tmp_path / "ana", figures=False)
    with h5py.File(out.fields_path) as f:
        assert "a_avg" in f and np.all(np.isfinite(f["tau"][()]))


def test_blow_up_stops_with_step_time_and_cause(tmp_path):
    """A fixed time step far above the CFL limit blows up; the error names step, time and
    cause, and the last good checkpoint is kept. The run warned of it as it was set up: 0.1 s
    is 68 times the 20² vortex's first CFL step, 1.46 ms."""
    cfg = small_tgv(tmp_path, "time.dt=0.1", "time.t_end=50", "output.checkpoint_interval=0.2")
    sim = Simulation(cfg, cfg.output.dir)
    limit = sim.scheme.time_step(sim.state, replace(cfg.time, dt=0.0))
    assert limit == pytest.approx(1.46e-3, rel=0.01)
    assert sim.warnings == [
        f"time.dt = 0.1 s is {0.1 / limit:.3g} times the step that time.cfl and time.cfl_visc "
        f"allow at the start, {limit:.3g} s; far above it the run blows up"]
    with pytest.raises(SimulationError) as err:
        sim.run()
    msg = str(err.value)
    assert "blow-up at step" in msg and "t = " in msg and "checkpoint" in msg
    ck = read_checkpoint(tmp_path / "run" / CHECKPOINT)
    assert ck.t < sim.state.t
    assert np.all(np.isfinite(ck.v3)) and np.all(ck.rho > 0)


def test_a_blow_up_to_positions_past_float32_is_quiet(tmp_path):
    """A background pressure of 1e100 Pa throws the particles 1e95 m in the first step: the
    lists' float32 copies of those positions overflow, which numpy warned of ('overflow
    encountered in cast', twice) on stderr before the run's one line of the blow-up."""
    r = subprocess.run([sys.executable, "-m", "molstress", "run", "taylor-green", "--set",
                        "lattice.spacing=0.05", "--set", "fluid.p_ref=1e100", "--set",
                        "time.t_end=0.05", "--out", str(tmp_path / "run"), "--quiet"],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 1
    assert r.stderr.startswith("molstress: error: blow-up at step 1, t = ") and \
        r.stderr.count("\n") == 1, r.stderr


def test_a_blown_up_run_goes_on_from_its_checkpoint_with_a_smaller_step(
        tmp_path, capsys):
    """As GIZMO takes a smaller CourantFac on a restart, a resume may change the time step
    (time.cfl, time.cfl_visc, time.dt). A run resumed past its end with time.cfl = 1.5 blows
    up and says how to go on, on stderr and in the run directory's failure.txt, which info
    shows and the next run there removes; resumed from its last good checkpoint with the old
    cfl, it ends with the outputs of the run that never blew up: the blown-up steps'
    time-series rows and snapshots are dropped, so that the directory holds one run's history
    also while the resume has not come to them. A resume to a fixed step above the CFL step
    warns as a new run does."""
    from molstress.cli import main

    runs = {}
    for name in ("a", "b"):
        cfg = small_tgv(tmp_path, "time.t_end=0.1", "output.checkpoint_interval=0.05",
                        "output.snapshot_interval=0.01", name=name)
        runs[name] = Simulation(cfg, cfg.output.dir).run().out
    a, b = runs["a"], runs["b"]

    def times(run):
        return [read_snapshot(p).time for p in run_snapshots(run)]
    with pytest.raises(SimulationError) as err:
        Simulation.resume(a, ["time.t_end=0.3", "time.cfl=1.5"]).run()
    assert str(err.value).endswith(
        f"the last good checkpoint is {a / CHECKPOINT} (t = 0.1 s); molstress run --resume {a} "
        f"--set time.cfl=0.75 goes on from it with half the step")
    assert read_timeseries(a / "timeseries.csv")["t"][-1] > 0.1      # rows of the blow-up
    # the run directory keeps the message, for info to tell once the terminal is gone
    assert (a / FAILURE).read_text() == str(err.value) + "\n"
    assert main(["info", str(a)]) == 0
    told = capsys.readouterr().out.splitlines()
    assert told[1].endswith("; the run from it failed")
    assert told[2] == f"  failure: {err.value}"
    # the blown-up run's snapshots after the checkpoint go with its rows, when a resume starts
    assert max(times(a)) > 0.12
    assert not Simulation.resume(a, ["time.t_end=0.3", "time.cfl=0.1"]).run(max_steps=2).finished
    t_ck = read_checkpoint(a / CHECKPOINT).t
    assert 0.1 < t_ck < 0.11 and max(times(a)) == 0.1
    assert Simulation.resume(a).run().finished
    assert not (a / FAILURE).exists()
    assert Simulation.resume(b, ["time.t_end=0.3"]).run().finished
    assert_same_outputs(a, b)
    assert read_checkpoint(a / CHECKPOINT).config["time"]["cfl"] == 0.1
    warned = Simulation.resume(a, ["time.t_end=0.4", "time.dt=0.1"]).warnings
    assert len(warned) == 1 and warned[0].startswith("time.dt = 0.1 s is ")
    assert Simulation.resume(a, ["time.t_end=0.4", "time.dt=1e-4"]).warnings == []


def test_a_resume_from_the_first_checkpoint_gives_the_first_row_its_own_step(tmp_path):
    """A fixed step of 0.1 s (68 CFL steps) blows up before the second checkpoint; resumed from
    the first, at step 0, with the CFL step, the run is the one that had the CFL step from
    the start, down to the time-series row of step 0, whose dt is the step planned there (the
    blown-up run planned 0.1 s)."""
    bad = small_tgv(tmp_path, "time.dt=0.1", "time.t_end=50", "output.checkpoint_interval=1",
                    name="bad")
    with pytest.raises(SimulationError, match="at step [1-9], .*t = 0 s"):
        Simulation(bad, bad.output.dir).run()
    assert read_timeseries(tmp_path / "bad" / "timeseries.csv")["dt"][0] == 0.1
    assert Simulation.resume(tmp_path / "bad", ["time.t_end=0.05", "time.dt=0"]).run().finished
    good = small_tgv(tmp_path, name="good")
    Simulation(good, good.output.dir).run()
    assert_same_outputs(tmp_path / "bad", tmp_path / "good")


@pytest.mark.parametrize("cause, spoil", [
    ("NaN or inf in positions", lambda s: s.x3.__setitem__((3, 1), np.nan)),
    ("NaN or inf in positions or velocities", lambda s: s.v3.__setitem__((5, 0), np.inf)),
    ("non-positive or non-finite density", lambda s: s.rho.__setitem__(7, -1.0)),
    ("non-positive or non-finite density", lambda s: s.rho.__setitem__(7, np.nan)),
    ("runaway velocity 60 m/s", lambda s: s.v3.__setitem__((2, 1), -60.0)),
    ("density deviation 0.6 of rho_ref", lambda s: s.rho.__setitem__(9, 0.4)),
])
def test_each_blow_up_cause_is_named(tmp_path, cause, spoil):
    """The one-pass check finds each kind of blown-up state and names it (c_s = 10 on the TGV:
    60 m/s is Mach 6)."""
    sim = Simulation(small_tgv(tmp_path), tmp_path / "run")
    sim._check(sim.dt0)                                      # a good state passes
    spoil(sim.state)
    with pytest.raises(SimulationError, match=cause):
        sim._check(sim.dt0)


@pytest.mark.parametrize("sets, hint", [
    ([], "time.cfl=0.05 goes on from it with half the step"),
    (["time.dt=0.001"], "time.dt=0.0005 goes on from it with half the step"),
    (["time.dt=0.01"], "time.dt=0 goes on from it with the CFL step")])
def test_a_blow_up_says_how_to_go_on_from_the_checkpoint(tmp_path, sets, hint):
    """After its first checkpoint, a blow-up's message names the resume that goes on from it
    with a smaller step: half the CFL factor, half a fixed step within the CFL step (1.46 ms
    here), or the CFL step for a fixed step above it, which halving would keep far too
    large. Before any checkpoint there is nothing to go on from, and no such command."""
    sim = Simulation(small_tgv(tmp_path, *sets), tmp_path / "run")
    sim.state.v3[2, 1] = -60.0
    with pytest.raises(SimulationError) as err:
        sim._check(sim.dt0)
    assert str(err.value).endswith("; no checkpoint was written")
    sim.checkpoint()
    with pytest.raises(SimulationError) as err:
        sim._check(sim.dt0)
    assert str(err.value).endswith(
        f"the last good checkpoint is {tmp_path / 'run' / CHECKPOINT} (t = 0 s); molstress "
        f"run --resume {tmp_path / 'run'} --set {hint}")


def test_edac_blow_up_reads_the_pressure_not_the_volumes(tmp_path):
    """With an EDAC pressure the summation density only gives volumes (it strays far in the
    voids a flow opens): the check reads the density the pressure stands for,
    ρ_ref + (p - p_ref)/c_s², instead."""
    sim = Simulation(small_tgv(tmp_path, *VARIANTS["wcsph-edac"]), tmp_path / "run")
    s, f = sim.state, sim.cfg.fluid
    s.rho[9] = 0.4 * f.rho_ref                   # a void: not a blow-up
    sim._check(sim.dt0)
    s.p[4] = f.p_ref - 0.6 * f.rho_ref * f.c_s**2
    with pytest.raises(SimulationError, match="density deviation 0.6 of rho_ref"):
        sim._check(sim.dt0)


def test_wcsph_time_step_takes_the_fastest_particle_and_the_viscous_limit(tmp_path):
    """Δt = C H / (c_s + max|v|), capped by C_ν H² / ν: the fastest particle found wherever it
    sits (first, middle or last chunk of the threads' reduction), its speed the norm over
    all axes."""
    for nu, where in [(0.01, 0), (0.01, 200), (10.0, 399)]:
        cfg = small_tgv(tmp_path, f"fluid.nu={nu}")
        sim = Simulation(cfg, cfg.output.dir)
        s, t, f = sim.state, cfg.time, cfg.fluid
        s.v3[:] = 0.1
        s.v3[where] = [3.0, -4.0, 0.0]                   # |v| = 5 from two components
        H = float(s.H.min())
        want = min(t.cfl * H / (f.c_s + 5.0), t.cfl_visc * H * H / nu)
        assert sim.scheme.time_step(s, t) == pytest.approx(want, rel=1e-14)


def test_the_time_step_takes_the_largest_speed_from_the_blow_up_check(tmp_path):
    """The run's blow-up check hands the largest speed |v| of the state it checked to the next
    time step, which then equals the scheme's own (same bits); once the state has moved on
    (another step), the stale speed is not used."""
    cfg = small_tgv(tmp_path)
    sim = Simulation(cfg, cfg.output.dir)
    sim.run(max_steps=3, progress=False)
    s = sim.state
    s.v3[7] = [3.0, -4.0, 0.0]                       # |v| = 5, the largest, in two components
    sim._check(sim.dt0)
    assert sim._max_v == (s.step, 5.0)
    assert sim.time_step() == sim.scheme.time_step(s, cfg.time)
    assert sim.time_step() != sim.scheme.time_step(s, cfg.time, 0.0)
    s.step += 1                                       # a state the check has not seen
    s.v3[7] = [30.0, -40.0, 0.0]
    assert sim.time_step() == sim.scheme.time_step(s, cfg.time) < sim.scheme.time_step(s, cfg.time,
                                                                                  5.0)


def test_a_short_last_step_is_not_a_blow_up(tmp_path):
    """The last step is shortened to land on t_end; that must not read as a collapsed Δt."""
    cfg = small_tgv(tmp_path, "time.dt=0.001", "time.t_end=0.005000000001")
    sim = Simulation(cfg, cfg.output.dir)
    assert sim.warnings == []          # 1 ms is within the CFL limit (1.46 ms)
    res = sim.run()
    assert res.finished and res.state.step == 6
    assert res.state.t == pytest.approx(0.005000000001, rel=1e-12)


def test_a_signal_in_the_last_allowed_step_still_stops_the_run(tmp_path):
    """SIGTERM arriving during the step that uses up ``max_steps`` is not dropped: the run
    writes its checkpoint and raises Interrupted instead of returning as if nothing happened."""
    cfg = small_tgv(tmp_path)
    sim = Simulation(cfg, cfg.output.dir)
    rates = sim._rates

    def rates_then_signal(*args, **kwargs):
        os.kill(os.getpid(), signal.SIGTERM)
        return rates(*args, **kwargs)

    sim._rates = rates_then_signal
    with pytest.raises(Interrupted, match="checkpoint written"):
        sim.run(max_steps=1, progress=False)
    assert read_checkpoint(tmp_path / "run" / CHECKPOINT).step == 1


def test_a_crash_loses_at_most_the_wall_clock_checkpoint_interval(tmp_path):
    """output.checkpoint_wall (GIZMO's CpuTimeBetRestartFile) checkpoints by wall-clock time
    besides the simulated-time schedule. With a clock that reads 10 s per step and an
    interval of 25 s it checkpoints every third step; a crash in step 8 (an exception the run
    does not catch, as a kill would give none) leaves the checkpoint of step 6, where the
    simulated-time schedule (every 1 s) left only step 0, and the resumed run ends with the
    same bits as an uninterrupted one."""
    sets = ["output.checkpoint_interval=1", "output.checkpoint_wall=25", "time.t_end=0.02"]
    whole = Simulation(small_tgv(tmp_path, *sets, name="whole"), tmp_path / "whole").run()
    sim = Simulation(small_tgv(tmp_path, *sets), tmp_path / "run")
    sim.checkpoint_wall.clock = lambda: 10.0 * sim.state.step
    sim.checkpoint_wall.reset()
    rates = sim._rates

    def crash_in_step_8(*args, **kwargs):
        if sim.state.step == 7:
            raise RuntimeError("node lost")
        return rates(*args, **kwargs)

    sim._rates = crash_in_step_8
    with pytest.raises(RuntimeError, match="node lost"):
        sim.run(progress=False)
    assert read_checkpoint(tmp_path / "run" / CHECKPOINT).step == 6
    res = Simulation.resume(tmp_path / "run").run(progress=False)
    assert res.finished and res.state.step == whole.state.step > 8
    np.testing.assert_array_equal(res.state.x3, whole.state.x3)
    np.testing.assert_array_equal(res.state.v3, whole.state.v3)
    assert_same_outputs(tmp_path / "whole", tmp_path / "run")


def test_a_stop_file_ends_the_run_as_sigint_does(tmp_path):
    """GIZMO's stop file: created during step 3, it ends the run after that step with a
    checkpoint there, and is deleted, so that the resumed run goes on to t_end."""
    cfg = small_tgv(tmp_path)
    sim = Simulation(cfg, cfg.output.dir)
    rates = sim._rates

    def rates_then_stop(*args, **kwargs):
        if sim.state.step == 2:
            (tmp_path / "run" / STOP_FILE).touch()
        return rates(*args, **kwargs)

    sim._rates = rates_then_stop
    with pytest.raises(Interrupted, match="stopped by its stop file at step 3"):
        sim.run(progress=False)
    assert read_checkpoint(tmp_path / "run" / CHECKPOINT).step == 3
    assert not (tmp_path / "run" / STOP_FILE).exists()
    assert Simulation.resume(tmp_path / "run").run(progress=False).finished
    # one left in a directory before a new run starts there is not for it
    (tmp_path / "new").mkdir()
    (tmp_path / "new" / STOP_FILE).touch()
    assert Simulation(small_tgv(tmp_path, name="new"), tmp_path / "new").run().finished


def wait_for_rows(out, poll, rows=5, timeout=120):
    """Wait until a run in another process has written more than ``rows`` rows of its time
    series in ``out`` (it is running, past its start), polling every ``poll`` s."""
    series = out / "timeseries.csv"
    deadline = time.time() + timeout
    while time.time() < deadline:
        if series.exists() and len(series.read_text().splitlines()) > rows:
            return
        time.sleep(poll)


@pytest.mark.parametrize("sig", ["SIGINT", "SIGHUP"])
def test_sigint_writes_a_checkpoint_and_resume_finishes(tmp_path, sig):
    """Ctrl-C, or SIGHUP of a closed terminal, checkpoints and stops the run, which a resume
    continues. The run starts with SIGHUP at its default: the tests may themselves run under
    nohup, whose ignored SIGHUP the run keeps (the test below)."""
    out = tmp_path / "run"
    cmd = [sys.executable, "-m", "molstress", "run", "taylor-green", "--out", str(out),
           "--set", "lattice.spacing=0.05", "--set", "time.t_end=50", "--quiet"]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGHUP, signal.SIG_DFL))
    sig = getattr(signal, sig)
    wait_for_rows(out, poll=0.2)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130
    assert len(err.strip().splitlines()) == 1 and "checkpoint written" in err
    ck = read_checkpoint(out / CHECKPOINT)
    assert 0 < ck.t < 50
    # the resumed run continues from there (stop it early by shortening nothing: just a few
    # steps through the library)
    sim = Simulation.resume(out)
    assert sim.state.step == ck.step
    res = sim.run(max_steps=3, progress=False)
    assert res.state.step == ck.step + 3


def test_a_terminal_that_goes_away_does_not_stop_the_run(tmp_path, monkeypatch):
    """The progress bar's terminal closing mid-run (writes fail with EIO, as after a hangup)
    switches the display off; the run finishes with the outputs of a run without one."""
    import errno

    class Closing:
        """A terminal that takes three writes, then is gone."""

        writes = 0

        def isatty(self):
            return True

        def write(self, text):
            Closing.writes += 1
            if Closing.writes > 3:
                raise OSError(errno.EIO, "Input/output error")

        def flush(self):
            pass

    Simulation(small_tgv(tmp_path, name="quiet"), tmp_path / "quiet").run(progress=False)
    monkeypatch.setattr(sys, "stderr", Closing())
    assert Simulation(small_tgv(tmp_path, name="shown"), tmp_path / "shown").run(
        progress=True).finished
    assert Closing.writes > 3
    assert_same_outputs(tmp_path / "quiet", tmp_path / "shown")


def test_under_nohup_a_hangup_does_not_stop_the_run(tmp_path):
    """A run started with SIGHUP ignored (nohup) keeps it ignored: the hangup of its terminal
    does not stop it, where a handler of ours would have."""
    out = tmp_path / "run"
    code = ("import signal, sys; signal.signal(signal.SIGHUP, signal.SIG_IGN); "
            "from molstress.cli import main; sys.exit(main(sys.argv[1:]))")
    cmd = [sys.executable, "-c", code, "run", "taylor-green", "--out", str(out), "--set",
           "lattice.spacing=0.05", "--set", "time.t_end=0.3", "--set",
           "output.timeseries_interval=0.001", "--quiet"]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    wait_for_rows(out, poll=0.01)
    proc.send_signal(signal.SIGHUP)
    out_text, err = proc.communicate(timeout=120)
    assert proc.returncode == 0, err
    assert out_text.startswith("done: t = 0.3 s")
    assert read_checkpoint(out / CHECKPOINT).t == pytest.approx(0.3)


def test_edac_taylor_green_decays_at_the_viscous_rate(tmp_path):
    """Taylor–Green at Re = 100 on 32 x 32 to t = 1 with the EDAC pressure (background
    pressure ρ c_s², as PySPH's example): the amplitude of the velocities projected onto the
    vortex (mass-weighted least squares) and max|v| follow U e^{-2νk²t}. Measured +2.2 % and
    +0.4 %; the EOS pressure with the same transport velocity loses 27 % and 24 % here."""
    cfg = config.load("taylor-green", [
        "lattice.spacing=0.03125", "scheme.transport_velocity=true", "scheme.pressure=edac",
        "fluid.p_ref=100", "time.t_end=1", f'output.dir="{tmp_path}"', "output.progress=false",
        "output.snapshot_interval=0"])
    res = Simulation(cfg, tmp_path).run(progress=False)
    s = res.state
    decay = cfg.initial.amplitude * np.exp(-2 * cfg.fluid.nu * (2 * np.pi) ** 2 * s.t)
    amp, _ = taylor_green_mode(s.x3, s.v3, s.m, Box(cfg.domain.lengths))
    assert amp == pytest.approx(decay, rel=0.04)
    assert np.sqrt(np.max(np.sum(s.v3**2, axis=1))) == pytest.approx(decay, rel=0.03)


_FRESH_RUN = """
import sys
import numpy as np
from molstress import config
from molstress.simulation import Simulation
cfg = config.load("taylor-green", sys.argv[2:])
res = Simulation(cfg, cfg.output.dir).run(max_steps=20, progress=False)
np.save(sys.argv[1], np.concatenate([res.state.x3, res.state.v3, res.state.a3]))
"""


@pytest.mark.slow
@pytest.mark.parametrize("variant", ["plain", "wcsph-edac", "mfm"])
def test_a_run_on_cached_code_repeats_a_freshly_compiled_one(tmp_path, variant):
    """Two processes on one empty numba cache, the first compiling everything, the second
    loading it: the same run gives the same bits (a run resumed from the cache continues one
    compiled in its process). Under reordered floating point (RATE_MATH) numba's cached
    code of a parallel pass differed at round-off from the code compiled in the process."""
    sets = ["lattice.spacing=0.05", "lattice.jitter=0.2", "output.progress=false",
            "output.snapshot_interval=0", *VARIANTS.get(variant, [])]
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "numba"))
    states = []
    for k in range(2):
        out = tmp_path / f"state{k}.npy"
        subprocess.run([sys.executable, "-c", _FRESH_RUN, str(out), *sets,
                        f'output.dir="{tmp_path / f"run{k}"}"'], env=env, check=True)
        states.append(np.load(out))
    np.testing.assert_array_equal(states[0], states[1])


@pytest.mark.slow
def test_laminar_kolmogorov_at_the_paper_resolution(tmp_path):
    """The same check at Δl = 125 µm (48 x 48, the kolmogorov-laminar lattice): make validate.
    The lattice instability comes sooner at this resolution (about 0.45 s with μ = 8), so the
    drag is raised to μ = 12 1/s to finish spinning up (e^{-λt} = 0.4 % at t = 0.4 s) before it."""
    cfg = config.load("kolmogorov-laminar", [
        "forcing.chi=1.75", "forcing.mu=12", "time.t_end=0.4", f'output.dir="{tmp_path}"',
        "output.progress=false", "output.snapshot_interval=0"])
    res = Simulation(cfg, tmp_path).run(progress=False)
    k, lam = cfg.forcing.k2, cfg.fluid.nu * cfg.forcing.k2**2 + cfg.forcing.mu
    A = kolmogorov_mode(res.state.x3, res.state.v3, res.state.m, k)[0]
    assert A == pytest.approx(cfg.forcing.chi / lam * (1 - np.exp(-lam * 0.4)), rel=0.015)
    assert A == pytest.approx(cfg.forcing.chi / lam, rel=0.02)
    assert np.sqrt(np.mean(res.state.v3[:, 1] ** 2)) < 0.01 * abs(A)


@pytest.mark.parametrize("delta", [0.0, 0.1])
def test_delta_sph_damps_a_sound_wave_at_its_diffusion_rate(tmp_path, delta):
    """A standing sound wave ρ' = ε ρ0 sin(kx) at rest, continuity density, no viscosity: its
    acoustic energy E = ½ρ0⟨v²⟩ + ½(c²/ρ0)⟨ρ'²⟩ is conserved without δ-SPH and decays as
    exp(-D k² t), D = δ (H/2) c_s, with it (the diffusion acts on ρ' only, which holds half the
    energy on average)."""
    cfg = small_tgv(tmp_path, "lattice.jitter=0", "initial.velocity=rest", "fluid.nu=0",
                    "scheme.density=continuity", f"scheme.delta={delta}", "time.t_end=0.2",
                    "output.snapshot_interval=0", name=f"d{delta}")
    sim = Simulation(cfg, cfg.output.dir)
    s = sim.state
    k, rho0, c = 2 * np.pi, cfg.fluid.rho_ref, cfg.fluid.c_s
    s.rho[:] = rho0 * (1 + 1e-3 * np.sin(k * s.x3[:, 0]))
    r = sim._rates(s.x3, s.v3, None, s.rho.copy(), dt=0.0)
    s.p, s.a3[...] = r.p, r.a3

    def energy():
        return (0.5 * rho0 * np.mean(np.sum(s.v3**2, axis=1))
                + 0.5 * c**2 / rho0 * np.mean((s.rho - rho0) ** 2))

    E0 = energy()
    sim.run(progress=False)
    ratio = energy() / E0
    if delta == 0:
        assert ratio == pytest.approx(1.0, abs=0.02)
    else:
        D = delta * 0.5 * sim.H * c
        assert np.log(ratio) / (-D * k**2 * s.t) == pytest.approx(1.0, abs=0.25)


def test_the_wall_time_estimate_leaves_out_what_numba_compiles_meanwhile(tmp_path, capsys):
    """A cold run compiled ~8 s of loops (a neighbour list's first rebuild among them) within
    the 20 steps that its estimate times, so a 20² Taylor–Green run that makes ~900 steps/s
    was estimated at 6.5. Here 1 s of compiling falls in those steps: the estimated rate must
    beat what they would make with half of it in their wall time (with all of it, under
    20 / (1 s + their own) steps/s). Their own wall time is clocked here: a fixed bound of
    40 steps/s failed on a loaded machine (pytest-xdist beside CI's no-JIT pass), where the
    estimate read 18 steps/s, 1.1 s for the 20 steps without compiling."""
    sim = Simulation(small_tgv(tmp_path, "time.t_end=1"), tmp_path / "run")
    sim.run(max_steps=30, progress=False)           # whatever the first steps compile
    calls, walls, compiled = [], [], []
    time_step, clock = sim.time_step, _jit.compiling()

    def compiling_at_the_tenth():                   # called at the start of each step
        walls.append(time.perf_counter())
        compiled.append(clock.seconds())
        calls.append(compile_fresh(1.0) if len(calls) == 10 else 0.0)
        return time_step()

    sim.time_step = compiling_at_the_tenth
    sim.run(max_steps=40, progress=True)
    assert sum(calls) >= 1.0
    timed = slice(WARM_STEPS, WARM_STEPS + 20)      # steps 6 to 25, as the estimate
    spent = compiled[timed.stop] - compiled[timed.start]
    steps_alone = walls[timed.stop] - walls[timed.start] - spent
    rate = re.search(r"estimate: .* at ([0-9.e+]+) steps/s", capsys.readouterr().err)
    assert spent >= 1.0
    assert float(rate.group(1)) > 20 / (steps_alone + 0.5 * spent)
