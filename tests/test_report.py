"""The report of a short run: it builds, and its numbers are those of the API functions."""

import json
import re
import subprocess
import sys

import numpy as np
import pytest

from molstress import Box, config, report
from molstress.analysis import (energy_spectrum, enstrophy, sample_grid, time_average, u_rms,
                                vorticity)
from molstress.io import Snapshot, read_snapshot, write_snapshot
from molstress.io.timeseries import read_timeseries
from molstress.report import build_report
from molstress.simulation import Simulation

from .conftest import gizmo_snapshot, needs_jit


@pytest.fixture(scope="module")
def short_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("run")
    cfg = config.load("kolmogorov-demo", [f'output.dir="{out}"', "time.t_end=0.06",
                                          "output.snapshot_interval=0.02",
                                          "output.timeseries_interval=0.005",
                                          "output.progress=false"])
    Simulation(cfg, out).run(progress=False)
    return out


@needs_jit
def test_numbers_equal_the_api(short_run, tmp_path):
    s = build_report(short_run, tmp_path, interval=(0.02, 0.06), t_star=0.04)
    assert s["reached_interval"] and s["snapshots"] == 4
    assert "taylor_green" not in s            # a forced Kolmogorov run has no analytic decay
    assert s["spectrum"]["fits"] and s["spectrum"]["saturation_k"] is not None
    t, ur, om = [], [], []
    for p in sorted(short_run.glob("snapshot_*.hdf5")):
        snap = read_snapshot(p)
        n = 2 * 48
        g = sample_grid(snap.x, snap.v, snap.box, (n, n))
        w = vorticity(g[..., 0], g[..., 1], snap.box.lengths)
        t.append(snap.time)
        ur.append(u_rms(g[..., 0], g[..., 1]))
        om.append(enstrophy(w))
    np.testing.assert_allclose(s["per_snapshot"]["u_rms"], ur, rtol=1e-12)
    np.testing.assert_allclose(s["per_snapshot"]["enstrophy"], om, rtol=1e-12)
    assert s["u_rms"] == pytest.approx(time_average(t, ur, (0.02, 0.06))[0], rel=1e-12)
    assert s["enstrophy"] == pytest.approx(time_average(t, om, (0.02, 0.06))[0], rel=1e-12)
    ts = read_timeseries(short_run / "timeseries.csv")
    eps = time_average(ts["t"], ts["injected_power"], s["interval"])[0]
    b = s["energy_balance"]
    assert b["eps_inj"] == pytest.approx(eps, rel=1e-12)
    assert b["eps_nu"] == pytest.approx(1.6e-6 * s["enstrophy"], rel=1e-12)
    assert b["eps_rayleigh"] == pytest.approx(0.7 * s["u_rms"] ** 2, rel=1e-12)
    on_disk = json.loads((tmp_path / "summary.json").read_text())
    assert on_disk["u_rms"] == s["u_rms"] and on_disk["enstrophy"] == s["enstrophy"]
    for name in s["figures"].values():
        assert (tmp_path / name).read_bytes()[:4] == b"\x89PNG"
    page = (tmp_path / "index.html").read_text()
    assert f"{s['u_rms']:.3g}" in page and "fig4_spectrum.png" in page
    # the spectrum the report fits is the API's spectrum of the same grid
    snap = read_snapshot(sorted(short_run.glob("snapshot_*.hdf5"))[-1])
    g = sample_grid(snap.x, snap.v, snap.box, (96, 96))
    spec = energy_spectrum(g[..., 0], g[..., 1], snap.box.lengths[0])
    assert np.sum(spec.E) * spec.dk == pytest.approx(0.5 * np.mean(
        (g[..., 0] - g[..., 0].mean()) ** 2 + (g[..., 1] - g[..., 1].mean()) ** 2), rel=1e-12)


@needs_jit
def test_a_run_short_of_the_interval_says_so(short_run, tmp_path):
    r = subprocess.run([sys.executable, "-m", "molstress", "report", str(short_run), "--out",
                        str(tmp_path)], capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    assert "has not reached the averaging interval [3, 8.4] s" in r.stdout
    last = json.loads((tmp_path / "summary.json").read_text())["t_last"]
    assert f"snapshot figures at t = {last:.4g} s, the snapshot nearest t* = 4.1 s\n" in r.stdout
    s = json.loads((tmp_path / "summary.json").read_text())
    assert s["forced"] and s["reached_interval"] is False
    assert "u_rms" not in s and "enstrophy" not in s
    assert "not reached" in (tmp_path / "index.html").read_text()


@needs_jit
@pytest.mark.parametrize("mu", [0.0, 5.0])
def test_taylor_green_run_reports_its_decay(tmp_path, mu):
    """A Taylor–Green run (MFM, Re = 10, 32 x 32, to t = 0.06 s, before the lattice breaks up;
    with and without Rayleigh drag μ) reports its decay against U e^{-(2νk²+μ)t}: on the
    lattice at t = 0 the projected amplitude and the kernel velocity are exact, and max|v|
    misses the vortex's maximum between the lattice points; by 0.06 s both measures are
    within 2 % of the analytic decay (measured +1.17 % and +1.31 % with μ = 0, +0.87 % and
    +1.00 % with μ = 5 1/s; a viscosity off by a factor of two, or the drag left out of the
    analytic rate, would put them more than 20 % off)."""
    run = tmp_path / "run"
    cfg = config.load("taylor-green", [
        "scheme.name=mfm", "lattice.spacing=0.03125", "fluid.nu=0.1", f"forcing.mu={mu}",
        "time.t_end=0.06", "output.snapshot_interval=0.02", "output.timeseries_interval=0.005",
        f'output.dir="{run}"', "output.progress=false"])
    Simulation(cfg, run).run(progress=False)
    summary = build_report(run, tmp_path / "report")
    tg = summary["taylor_green"]
    # no forcing, so no cascades to fit and no saturation past the forcing wavenumber, and no
    # saturated state to average or to set beside the paper's forced flow
    assert summary["spectrum"]["fits"] == {} and summary["spectrum"]["saturation_k"] is None
    assert summary["forced"] is False and not summary["reached_interval"]
    assert "not_reached" not in summary and "u_rms" not in summary
    snaps = [read_snapshot(p) for p in sorted(run.glob("snapshot_*.hdf5"))]
    t = np.array([snap.time for snap in snaps])
    b = -2 * 0.1 * (2 * np.pi) ** 2 - mu
    np.testing.assert_allclose(tg["t"], t, rtol=1e-15)
    np.testing.assert_allclose(tg["exact"], np.exp(b * t), rtol=1e-12)
    vmax = [np.sqrt((snap.v**2).sum(axis=1)).max() for snap in snaps]
    np.testing.assert_allclose(tg["max_v"], vmax / np.exp(b * t) - 1, rtol=1e-12)
    assert -0.02 < tg["max_v"][0] < 0
    assert abs(tg["projected"][0]) < 1e-12 and abs(tg["kernel"][0]) < 1e-12
    assert tg["noise"][0] < 1e-12
    assert abs(tg["projected"][-1]) < 0.02 and abs(tg["kernel"][-1]) < 0.02
    ts = read_timeseries(run / "timeseries.csv")
    err = ts["max_v"] / np.exp(b * ts["t"]) - 1
    assert abs(tg["largest_max_v"]["error"]) == pytest.approx(np.abs(err).max(), rel=1e-12)
    assert (tmp_path / "report" / "taylor_green_decay.png").read_bytes()[:4] == b"\x89PNG"
    page = (tmp_path / "report" / "index.html").read_text()
    assert "Taylor–Green decay" in page and "An unforced run" in page
    assert "paper (MFM" not in page and "not reached" not in page
    r = subprocess.run([sys.executable, "-m", "molstress", "report", str(run), "--out",
                        str(tmp_path / "cli")], capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    assert f"projected {100 * tg['projected'][-1]:+.2f} %" in r.stdout
    assert "averaging interval" not in r.stdout


@pytest.mark.nojit
def test_report_errors(tmp_path, monkeypatch):
    r = subprocess.run([sys.executable, "-m", "molstress", "report", str(tmp_path)],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 1 and "no snapshot_" in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1
    # the averaging interval and t* are checked before any snapshot is read
    for args, msg in ((["--interval", "8.4", "3"], "0 <= T0 < T1 [s], got 8.4 3"),
                      (["--interval", "nan", "3"], "0 <= T0 < T1 [s], got nan 3"),
                      (["--t-star", "-1"], "t* must be a finite time >= 0 [s], got -1")):
        r = subprocess.run([sys.executable, "-m", "molstress", "report", str(tmp_path), *args],
                           capture_output=True, text=True, timeout=60)
        assert r.returncode == 1 and r.stderr.strip().splitlines() == [
            f"molstress: error: the averaging interval must be {msg}" if "T0" in msg
            else f"molstress: error: {msg}"], r.stderr
    # a damaged snapshot (a copy cut short) is said before any snapshot is reduced, where it
    # was said after those before it, seconds each at 336²
    for name in ("snapshot_000.hdf5", "snapshot_001.hdf5", "snapshot_002.hdf5"):
        data = gizmo_snapshot("snapshot_000.hdf5").read_bytes()
        (tmp_path / name).write_bytes(data[:len(data) // 2] if name.endswith("1.hdf5") else data)

    def reduced(snap):
        raise AssertionError("a snapshot was reduced before the damaged one was found")

    # runs whose grids the report does not take, named by their first snapshot
    for lengths, why in (([1.0, 1.0, 1.0], "the report needs 2D snapshots, this one is 3D"),
                         ([1.0, 0.5], r"the report needs a square box \(isotropic spectrum\)")):
        run = tmp_path / f"run{len(lengths)}"
        run.mkdir()
        x = np.random.default_rng(1).uniform(size=(64, len(lengths))) * lengths
        write_snapshot(run / "snapshot_000.hdf5", Snapshot(
            x=x, v=np.zeros_like(x), m=np.ones(64), box=Box(lengths), H=np.full(64, 0.3),
            rho=np.ones(64)))
        with pytest.raises(ValueError, match=f"^{re.escape(str(run / 'snapshot_000.hdf5'))}: "
                                             f"{why}$"):
            build_report(run, progress=False)
    monkeypatch.setattr(report, "grid_state", reduced)
    with pytest.raises(ValueError, match=re.escape(f"{tmp_path / 'snapshot_001.hdf5'}: "
                                                   f"unreadable HDF5 file")):
        build_report(tmp_path, progress=False)
