"""The command line: real runs, and one-line errors with a non-zero exit (no traceback)."""

import errno
import io
import os
import shutil
import subprocess
import sys
import time
import tomllib
from pathlib import Path

import h5py
import numpy as np
import pytest

from molstress import Box, config
from molstress.cases import lattice
from molstress.cli import main
from molstress.io import Snapshot, read_snapshot, run_snapshots, write_snapshot
from molstress.io.checkpoint import MAGIC

from .conftest import (GIZMO_DATA, PYSPH_DATA, changed_copy, compile_fresh, gizmo_snapshot,
                       needs_jit, relink)


def run(*args, **kw):
    """``molstress ARGS`` in a subprocess; kw go to subprocess.run (env, preexec_fn)."""
    return subprocess.run([sys.executable, "-m", "molstress", *args], capture_output=True,
                          text=True, timeout=600, **kw)


@pytest.mark.nojit
def test_a_stdout_without_those_characters_gets_escapes_not_an_error():
    """On a stdout that cannot encode Δ, µ or … (an ASCII or Latin-1 locale; here
    PYTHONIOENCODING), they are escaped, where check and info failed with the codec's error;
    check's output is still the case's TOML, in its comments and its string values alike
    (TOML's escapes, where Python's \\xb5 would not read back)."""
    env = {**os.environ, "PYTHONIOENCODING": "ascii"}
    args = ("check", "taylor-green", "--set", 'output.dir="µ-run💧"')
    r = run(*args, env=env)
    assert (r.returncode, r.stderr) == (0, "")
    assert "spacing \\u0394l [m] (Table I: 125 \\u00b5m)" in r.stdout
    assert 'dir = "\\u00b5-run\\U0001f4a7"' in r.stdout
    assert tomllib.loads(r.stdout) == tomllib.loads(run(*args).stdout)
    assert tomllib.loads(r.stdout)["output"]["dir"] == "µ-run💧"
    r = run("info", str(GIZMO_DATA), env=env)
    assert (r.returncode, r.stderr) == (0, "")
    assert "snapshot_000.hdf5 \\u2026 snapshot_002.hdf5" in r.stdout


@pytest.mark.nojit
def test_a_name_that_is_not_utf_8_is_written_as_its_bytes(tmp_path):
    """A file's name with a byte that is not UTF-8 (0xff) is written back as that byte, on
    stdout (info) and stderr (an error naming it), as ls and cat write it, under a UTF-8 and
    an ASCII stdout alike: it was shown as Python's \\udcff, a name that is not the file's."""
    name = os.fsencode(tmp_path) + b"/snap\xff.hdf5"
    shutil.copy(gizmo_snapshot("snapshot_000.hdf5"), name)
    gone = os.fsencode(tmp_path) + b"/gone\xfe.hdf5"
    for env in ({}, {"PYTHONIOENCODING": "ascii"}):
        r = subprocess.run([sys.executable, "-m", "molstress", "info", name, gone],
                           capture_output=True, timeout=600, env={**os.environ, **env})
        assert r.returncode == 1
        assert r.stdout.startswith(name + b": gizmo snapshot, t = 0 s, 10000 particles")
        assert r.stderr == b"molstress: error: " + gone + b": no such file\n"


def test_an_ascii_locale_reads_and_writes_utf_8(tmp_path):
    """Under an ASCII locale without Python's UTF-8 mode, where open() and read_text() default
    to ASCII, the built-in cases are read and our text files written as UTF-8, as anywhere
    else: check failed there reading a built-in case (its "—"), run writing config.toml (Δl)
    and report writing index.html (χ); info, analyze and vtk go through it too."""
    env = {**os.environ, "LC_ALL": "C", "PYTHONUTF8": "0", "PYTHONCOERCECLOCALE": "0"}
    case = tmp_path / "tg.toml"
    r = run("check", "taylor-green", "--set", "lattice.spacing=0.1", "--set", "time.t_end=0.02",
            "--set", f'output.dir="{tmp_path / "tg"}"', env=env, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    case.write_text(r.stdout, encoding="ascii")         # the ASCII escapes of Δ and µ
    steps = [("run", str(case), "--quiet"), ("info", "tg"), ("report", "tg"),
             ("analyze", "tg/snapshot_000.hdf5", "--vtk", "--no-figures"), ("vtk", "tg")]
    for args in steps:
        r = run(*args, env=env, cwd=tmp_path)
        assert r.returncode == 0, (args, r.stderr)
    config = (tmp_path / "tg" / "config.toml").read_bytes().decode("utf-8")
    assert "spacing Δl [m]" in config
    assert "Taylor–Green decay" in (tmp_path / "tg" / "report" / "index.html").read_text(
        encoding="utf-8")


def test_analyze_a_gizmo_snapshot(tmp_path):
    out = tmp_path / "ana"
    r = run("analyze", str(gizmo_snapshot("snapshot_002.hdf5")), "--out", str(out))
    assert r.returncode == 0, r.stderr
    assert "10000 particles, dim 2" in r.stdout
    with h5py.File(out / "fields.hdf5") as f:
        assert f["tau"].shape == (10000, 2, 2) and f["tau_principal"].shape == (10000, 2)
        assert np.all(f["tau_principal"][:, 0] >= f["tau_principal"][:, 1])
        assert f.attrs["kernel"] == "wendland_c4"
        assert all(ds.fletcher32 for ds in f.values())       # io.hdf5.put's checksums
    png = (out / "molecular_stress.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 50_000


@pytest.mark.nojit
def test_analyze_several_snapshots(tmp_path, capsys):
    """Several snapshots in one call: each analysed into OUT/STEM, its summary under its name,
    as one call each would (the same fields)."""
    snaps = [str(gizmo_snapshot(f"snapshot_00{k}.hdf5")) for k in (0, 2)]
    assert main(["analyze", *snaps, "--out", str(tmp_path / "both"), "--no-figures"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0] == f"{snaps[0]}:" and f"{snaps[1]}:" in out
    assert main(["analyze", snaps[1], "--out", str(tmp_path / "one"), "--no-figures"]) == 0
    with h5py.File(tmp_path / "both" / "snapshot_002" / "fields.hdf5") as a, \
            h5py.File(tmp_path / "one" / "fields.hdf5") as b:
        np.testing.assert_array_equal(a["tau"][()], b["tau"][()])
    assert (tmp_path / "both" / "snapshot_000" / "fields.hdf5").is_file()


@pytest.mark.nojit
def test_analyze_a_run_directory_as_its_snapshots(tmp_path, capsys):
    """A run directory (GIZMO's output folder here) stands for its snapshots, in the order of
    their numbers, as vtk takes it and as the shell's RUN/snapshot_*.hdf5 would: each into
    OUT/STEM. It was refused ('give one of them')."""
    snaps = run_snapshots(GIZMO_DATA)
    assert len(snaps) > 1
    assert main(["analyze", str(GIZMO_DATA), "--out", str(tmp_path), "--no-figures"]) == 0
    heads = [line for line in capsys.readouterr().out.splitlines() if line.endswith(".hdf5:")]
    assert heads == [f"{p}:" for p in snaps]
    assert sorted(p.name for p in tmp_path.iterdir()) == [p.stem for p in snaps]
    assert all((tmp_path / p.stem / "fields.hdf5").is_file() for p in snaps)


def test_analyze_refuses_a_figure_of_empty_kernel_elements(tmp_path):
    """With N_NGB = 1 (H = 0.56 Δl) the figure's grid points, set half a spacing off the
    particles' lattice, hold no particle within H: one line that says so, not
    principal_stresses' 'tau contains NaN'."""
    box = Box([1.0, 1.0])
    x = lattice(16, box) + 0.5 / 16
    path = write_snapshot(tmp_path / "snap.hdf5", Snapshot(
        x=box.wrap(x), v=np.zeros_like(x), m=np.full(len(x), 1 / 256), box=box,
        H=np.full(len(x), 0.1), rho=np.ones(len(x))))
    r = run("analyze", str(path), "--n-ngb", "1", "--out", str(tmp_path / "a"))
    assert r.returncode != 0 and "Traceback" not in r.stderr
    assert r.stderr.count("\n") == 1 and "grid points have no particle within H" in r.stderr
    assert r.stderr.startswith(f"molstress: error: {path}: constant H = ")     # which snapshot


@pytest.mark.nojit
def test_analyze_warns_of_kernels_that_hold_little_but_their_own_particle(tmp_path, capsys):
    """On a lattice a particle's own share of its kernel density is C_d sigma_d f(0) / N_NGB
    (Wendland C4 in 2D: 9 / N_NGB): above one half, at N_NGB = 16 (9/16), the analysis warns
    with the share it measured; at the paper's 32 (9/32) it does not. With H below the spacing
    the kernel holds its own particle alone (100 %) and tau_mol is zero to round-off: the
    warning is what tells the user that this is H's doing, not the flow's."""
    box = Box([1.0, 1.0])
    x = lattice(32, box)
    rng = np.random.default_rng(3)
    path = write_snapshot(tmp_path / "snap.hdf5", Snapshot(
        x=x, v=rng.normal(size=x.shape), m=np.full(len(x), 1 / 1024), box=box,
        H=np.full(len(x), 0.1), rho=np.ones(len(x))))

    def warned(*opts):
        assert main(["analyze", str(path), *opts, "--out", str(tmp_path / "a"),
                     "--no-figures", "--kernel", "wendland_c4"]) == 0
        err = capsys.readouterr().err.splitlines()
        assert len(err) <= 1
        return err[0] if err else None

    assert warned("--n-ngb", "32") is None
    line = warned("--n-ngb", "16")
    assert line.startswith(f"molstress: warning: {path}: constant H = ")
    share = float(line.split("own mass makes ")[1].split(" %")[0])
    # (the lattice's kernel density at N_NGB = 16 lies ~2 % above m / dl^2, its share below)
    assert share == pytest.approx(100 * 9 / 16, rel=0.03)
    assert line.endswith("about 9/N_NGB for wendland_c4 in 2D)")
    assert "100 %" in warned("--H", str(0.9 / 32))
    with h5py.File(tmp_path / "a" / "fields.hdf5") as f:
        assert np.max(np.abs(f["tau"][()])) < 1e-12


def test_analyze_with_the_snapshot_H(tmp_path, capsys):
    out = tmp_path / "a"
    assert main(["analyze", str(gizmo_snapshot("snapshot_000.hdf5")), "--out", str(out),
                 "--H", "snapshot", "--no-figures"]) == 0
    assert "SmoothingLength" in capsys.readouterr().out
    with h5py.File(out / "fields.hdf5") as f, \
            h5py.File(gizmo_snapshot("snapshot_000.hdf5")) as g:
        np.testing.assert_allclose(f["rho"][()], g["PartType0/Density"][()], rtol=2e-7)


@pytest.mark.nojit
def test_analyze_refuses_an_H_it_cannot_take(tmp_path, capsys):
    """--H snapshot of a file without SmoothingLength, and (from the library, which no
    argparse group guards) both an N_NGB and an H, are one line each, before any work."""
    from molstress import commands

    path = changed_copy(gizmo_snapshot("snapshot_000.hdf5"), tmp_path / "no_h.hdf5",
                        relink("PartType0/SmoothingLength", None))
    assert main(["analyze", str(path), "--H", "snapshot", "--out", str(tmp_path / "a")]) == 1
    assert capsys.readouterr().err == (f"molstress: error: {path}: has no SmoothingLength, "
                                       "so --H snapshot is impossible\n")
    with pytest.raises(ValueError, match="^give either --n-ngb or --H, not both$"):
        commands.analyze(path, tmp_path / "b", n_ngb=32, H=0.002)
    assert not (tmp_path / "a").exists() and not (tmp_path / "b").exists()


def test_analyze_with_adaptive_H(tmp_path, capsys):
    out = tmp_path / "a"
    assert main(["analyze", str(gizmo_snapshot("snapshot_002.hdf5")), "--out", str(out),
                 "--H", "adaptive", "--no-figures"]) == 0
    assert "GIZMO's convention" in capsys.readouterr().out
    with h5py.File(out / "fields.hdf5") as f:
        np.testing.assert_allclose(f["n_eff"][()], 32.0, rtol=1e-9)


def test_analyze_pysph_output(tmp_path, capsys):
    """PySPH's own output, with its domain from the command line: the kernel density of Eq. 2
    with PySPH's kernel (quintic spline, support 3h = 0.25 m) is PySPH's density."""
    out = tmp_path / "a"
    assert main(["analyze", str(PYSPH_DATA / "taylor_green_00027.hdf5"), "--domain", "0", "1",
                 "0", "1", "--H", "0.25", "--kernel", "quintic_spline", "--out", str(out)]) == 0
    assert "144 particles, dim 2, t = 0.05 s" in capsys.readouterr().out
    with h5py.File(out / "fields.hdf5") as f, \
            h5py.File(PYSPH_DATA / "taylor_green_00027.hdf5") as g:
        np.testing.assert_allclose(f["rho"][()], g["particles/fluid/arrays/rho"][()], rtol=2e-4)
    assert (out / "molecular_stress.png").read_bytes()[:4] == b"\x89PNG"


@pytest.mark.nojit
def test_analyze_takes_the_snapshots_kernel_and_neighbour_number(tmp_path):
    """By default an analysis takes the kernel and N_NGB that the snapshot's header records,
    those of the run that wrote it. It matters in 3D: on a 12³ lattice of a run with N_NGB =
    128 the kernel density is m/Δl³ to 0.2 %, where the paper's 2D choice, N_NGB = 32, would
    put it 7.7 % off (Wendland C4). --n-ngb given wins."""
    from molstress import commands

    box = Box([0.006] * 3)
    x = lattice([12] * 3, box)
    path = write_snapshot(tmp_path / "lattice.hdf5", Snapshot(
        x=x, v=np.zeros_like(x), m=1000 * 0.0005**3, box=box, H=0.0016, rho=1000.0,
        kernel="wendland_c4", n_ngb=128.0))
    rho = {}
    for n_ngb in (None, 32):
        res = commands.analyze(path, tmp_path / f"ana{n_ngb}", n_ngb=n_ngb, figures=False)
        with h5py.File(res.fields_path) as f:
            rho[n_ngb] = f["rho"][()] / 1000 - 1
        assert "kernel wendland_c4 (the snapshot's)" in res.summary[0]
        # at rest; 3D has three principal stresses
        assert res.summary[2:] == ["tau_I   range [0, 0]", "tau_II  range [0, 0]",
                                   "tau_III range [0, 0]"]
        assert ("from N_NGB = 128 (the snapshot's) and mean spacing" in res.summary[0]) == (
            n_ngb is None)
    assert np.abs(rho[None]).max() < 2e-3 and rho[32].min() > 0.07


@pytest.mark.nojit
def test_analyze_names_each_principal_stress(tmp_path):
    """The summary's ranges are tau_I >= tau_II (>= tau_III), one per dimension. A shear
    v1(x2) gives peculiar velocities along x1 only, so tau_mol = -Σ m w1² W e1 e1^T: in 3D
    tau_I = tau_II = 0 and tau_III < 0 (a summary that took the last for tau_II misnamed it);
    in 2D tau_I = 0 > tau_II; in 1D there is tau_I alone, the one component."""
    from molstress import commands

    for dim, n_ngb in ((1, 4), (2, 32), (3, 128)):
        box = Box([0.006] * dim)
        x = lattice([12] * dim, box)
        v = np.zeros_like(x)
        v[:, 0] = np.sin(2 * np.pi * x[:, -1] / 0.006)
        path = write_snapshot(tmp_path / f"shear{dim}.hdf5", Snapshot(
            x=x, v=v, m=1000 * 0.0005**dim, box=box, H=0.0016, rho=1000.0,
            kernel="wendland_c4", n_ngb=float(n_ngb)))
        res = commands.analyze(path, tmp_path / f"ana{dim}", figures=False)
        names = [line.split()[0] for line in res.summary[2:]]
        assert names == ["tau_I", "tau_II", "tau_III"][:dim]
        ranges = [[float(s) for s in line.split("[")[1].rstrip("]").split(",")]
                  for line in res.summary[2:]]
        if dim == 1:
            # v varies along x1 (the only axis): w1 != 0 at most particles
            assert ranges[0][0] < 0
            continue
        assert all(abs(b) < 1e-12 for r in ranges[:-1] for b in r)
        assert ranges[-1][0] < -1e-3 and ranges[-1][1] < 0


def test_info_on_gizmo_data(capsys):
    """GIZMO's folder reads as a run's snapshots (their number and times, from the files),
    its snapshot_002 as what it holds: GIZMO's, at t = 0.01 s, without accelerations."""
    folder = gizmo_snapshot("snapshot_002.hdf5").parent
    assert main(["info", str(folder), str(folder / "snapshot_002.hdf5")]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0].endswith("the snapshots of a run (no checkpoint or config.toml)")
    assert out[1] == "  snapshots: 2, snapshot_000.hdf5 … snapshot_002.hdf5, t = 0 … 0.01 s"
    s = read_snapshot(folder / "snapshot_002.hdf5")
    assert out[2].endswith(f"gizmo snapshot, t = 0.01 s, {s.n} particles, dim 2, box 0.042 x "
                           "0.042 m (periodic)")
    assert out[3] == "  fields: x, v, m, H, rho, p, ids"
    assert f"m {s.m.min():.4g} … {s.m.max():.4g} kg" in out[4]


@pytest.mark.nojit
def test_info_on_pysph_output_without_its_domain(tmp_path, capsys):
    """PySPH output records no domain, so it cannot be read as a snapshot without one, but
    info describes what it holds (it said only that the domain was missing): its time, each
    particle array with its particles and the properties PySPH kept, and where they lie, to
    choose --domain from; with --domain, as a snapshot. --array NAME describes that array
    alone (it was ignored), and a name the file lacks is an error with a did-you-mean."""
    npz, h5 = PYSPH_DATA / "taylor_green_00027.npz", PYSPH_DATA / "taylor_green_00027.hdf5"
    assert main(["info", str(npz), str(h5)]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0] == (f"{npz}: pysph output, t = 0.05 s; its domain is not recorded: --domain "
                      f"XMIN XMAX [YMIN YMAX ...] reads it as a snapshot")
    assert out[1] == "  array fluid: 144 particles; properties V, h, m, p, pavg, rho, u, v, w, " \
                     "x, y, z"          # the .npz of the run without --detailed-output
    s = read_snapshot(npz, domain=[(0, 1), (0, 1)])
    assert out[2] == f"  x {s.x[:, 0].min():.4g} … {s.x[:, 0].max():.4g} m; y " \
                     f"{s.x[:, 1].min():.4g} … {s.x[:, 1].max():.4g} m"
    assert out[3].startswith(f"{h5}: pysph output") and "au, auhat, av" in out[4]
    assert main(["info", str(npz), "--domain", "0", "1", "0", "1"]) == 0
    assert capsys.readouterr().out.startswith(f"{npz}: pysph snapshot, t = 0.05 s, 144 "
                                              f"particles, dim 2, box 1 x 1 m (periodic)")
    two = tmp_path / "dam_break_00010.hdf5"         # PySPH's layout, a fluid and a wall
    with h5py.File(two, "w") as f:
        f.create_group("solver_data").attrs["t"] = 0.5
        for name, x in (("fluid", [0.1, 0.2]), ("wall", [-0.1, 1.1, 1.2])):
            f.create_group(f"particles/{name}/arrays")["x"] = np.array(x)
    assert main(["info", str(two), "--array", "wall"]) == 0
    assert capsys.readouterr().out.splitlines()[1:] == ["  array wall: 3 particles; "
                                                        "properties x", "  x -0.1 … 1.2 m"]
    assert main(["info", str(two), "--array", "walls"]) == 1
    assert capsys.readouterr().err == (f"molstress: error: {two}: no particle array 'walls' "
                                       "(did you mean 'wall'?); it holds fluid, wall\n")


def test_nozzle_command(tmp_path, capsys):
    assert main(["nozzle", "--out", str(tmp_path)]) == 0
    out, err = capsys.readouterr()
    assert "tau_mol,11 < 0 everywhere on the centre line: yes" in out
    assert "d1 tau_mol,11 < 0 downstream: yes" in out
    assert err == ""                           # 0.34 % off the continuum curve at N_NGB = 32
    assert (tmp_path / "nozzle.png").stat().st_size > 10_000


def test_nozzle_warns_when_the_kernel_spans_too_few_sites(tmp_path, capsys):
    """At N_NGB = 8 the kernel sums are 58 % off the integrals of Eq. (15): still a result (the
    signs hold), with one warning line that says why it is off."""
    assert main(["nozzle", "--out", str(tmp_path), "--n-ngb", "8"]) == 0
    out, err = capsys.readouterr()
    assert "largest deviation of tau_mol,11 from the continuum curve: 57.74 %" in out
    assert err.startswith("molstress: warning: nozzle: tau_mol,11 lies 57.7 % off its "
                          "continuum curve (more than 5 %): H = 0.016 m from N_NGB = 8")
    assert err.endswith("give a larger --n-ngb\n") and err.count("\n") == 1


def test_demo_tells_the_nozzle_result_before_its_run_starts(tmp_path, monkeypatch):
    """The demo's lines come as each part is done: the nozzle's before the Kolmogorov run,
    which takes half a minute (they were all printed at the end)."""
    from molstress import commands, simulation

    class Started(Exception):
        pass

    def run_starts(*args, **kwargs):
        raise Started

    monkeypatch.setattr(simulation, "Simulation", run_starts)
    lines = commands.demo(tmp_path)
    nozzle = [next(lines) for _ in range(6)]
    assert nozzle[0] == "nozzle example (Sec. III):"
    assert nozzle[3] == "  largest deviation of tau_mol,11 from the continuum curve: 0.34 %"
    assert nozzle[5] == f"  figure: {tmp_path / 'nozzle' / 'nozzle.png'}"
    with pytest.raises(Started):
        next(lines)


@pytest.mark.nojit
@pytest.mark.parametrize("args,msg", [
    (["analyze", "/no/such/file.hdf5"], "no such file"),
    (["info", "/dev/null"], "/dev/null: not a regular file"),     # it said 'no such file'
    (["analyze", "TEXT"], "not an HDF5 file"),
    (["analyze", "CKPT"], "a molstress checkpoint, not a snapshot"),
    (["run", "taylor-green", "--set", "initial.snapshot=RUN"],
     "a run directory, which holds 1 snapshot: give one of them, e.g."),
    (["analyze", "SNAP", "--kernel", "wendland_c5"], "did you mean 'wendland_c6'"),
    (["analyze", "SNAP", "--H", "-1"], "--H must be finite and > 0"),
    (["analyze", "SNAP", "--H", "big"], "--H must be a number, 'snapshot' or 'adaptive'"),
    (["analyze", "SNAP", "--H", "1.0"], "larger than half the periodic box"),
    (["analyze", "SNAP", "--n-ngb", "32", "--H", "0.001"], "not allowed with argument"),
    (["analyze", "PYSPH"], "PySPH output does not record its domain"),
    (["analyze", "PYSPH", "--domain", "0", "1", "0"], "--domain takes 2, 4 or 6 numbers"),
    (["analyze", "PYSPH", "--domain", "0", "1", "0", "1", "--array", "flud"],
     "did you mean 'fluid'"),
    (["analyze", "OURS", "--domain", "0", "1", "0", "1"],
     "a snapshot of ours records its own box"),
    (["analyze", "SNAP", "--domain", "0", "0.03", "0", "0.042"], "particles reach x1 = "
     "0.0417"),
    (["analyze", "SNAP", "--open"], "--open goes with --domain"),
    (["vtk", "PYSPH"], "PySPH output does not record its domain"),
    (["vtk", "TEXT"], "not an HDF5 file"),
    (["vtk", "EMPTY"], "neither a run directory (no SNAPSHOTFILEBASE_NNN.hdf5, as "
     "snapshot_000.hdf5) nor a multi-file"),
    (["info", "EMPTY"], "neither a run directory (no SNAPSHOTFILEBASE_NNN.hdf5, as "
     "snapshot_000.hdf5) nor a multi-file"),
    (["analyze", "EMPTY"], "neither a run directory (no SNAPSHOTFILEBASE_NNN.hdf5, as "
     "snapshot_000.hdf5) nor a multi-file"),
    (["analyze", "SNAP", "SNAP"], "two snapshots would both be analysed into"),
    (["vtk", "SNAP", "SNAP"], "two inputs would both be written as snapshot_000.vtu"),
    (["vtk", "SNAP", "--open"], "--open goes with --domain"),
    (["info", "TEXT"], "not an HDF5 file"),
    (["info", "BADRUN"], "snapshot_000.hdf5: not an HDF5 file"),
    (["analyze", "TRUNC"], "half.hdf5: unreadable HDF5 file (Unable to"),
    (["vtk", "TRUNC"], "half.hdf5: unreadable HDF5 file (Unable to"),
    (["analyze", "NEGM"], "negative.hdf5: m must be > 0 (index 3 is -1)"),
    (["nozzle", "--spacing", "0"], "spacing must be finite and > 0"),
    # a² beyond float64: an OverflowError's traceback, and a deviation of '100 %' or 'nan %'
    (["nozzle", "--a", "1e200"], "a = 1e+200 1/(m s) and H = 0.0319 m put tau_mol,11 (about "
     "rho_ref a² sigma² x1², Eq. 15) outside the range of float64"),
    (["nozzle", "--a", "1e-160"], "outside the range of float64"),
    # an H of 5.6e-153 m (its cells past int64: the binning crashed or hung)
    (["nozzle", "--n-ngb", "1e-300"], "H = 5.6419e-153 m is too small for float64"),
    (["nozzle", "--n-ngb", "3"], "nozzle: H = 0.00977 m from N_NGB = 3 is not larger than the "
     "spacing 0.01 m, so each kernel element holds its own particle alone"),
    (["analyze", "SNAP", "--H", "1e-120"], "H = 1e-120 m is too small for float64"),
    # a count past int64: OverflowError's traceback, numpy's 'Maximum allowed size exceeded'
    (["nozzle", "--spacing", "1e-30"], "nozzle: spacing 1e-30 m along length 1 m makes 8e+30 "
     "particles, more than an int64 counts"),
    (["nozzle", "--spacing", "5e-324"], "makes more than 1e308 particles"),
    (["run", "taylor-green", "--set", "lattice.spacing=1e-30"], "lattice.spacing = 1e-30 m in "
     "domain.lengths = [1.0, 1.0] m makes 1e+60 particles"),
    (["run", "taylor-green", "--set", "fluid.c_s=1e300"], "fluid.c_s = 1e+300 is beyond the "
     "magnitudes molstress takes"),
    (["check", "taylor-green", "--set", "lattice.spacing=1e-10"], "makes 1e+20 particles"),
    (["run", "taylor-green", "--out", "TEXT"], "TEXT: a file, not a directory"),
    (["nozzle", "--out", "INTEXT"], "TEXT: a file, not a directory"),
    (["analyze", "SNAP", "--out", "INTEXT"], "TEXT: a file, not a directory"),
    (["vtk", "SNAP", "--out", "INTEXT"], "TEXT: a file, not a directory"),
    (["frobnicate"], "invalid choice"),
])
def test_errors_are_one_line(args, msg, tmp_path):
    snap = str(gizmo_snapshot("snapshot_000.hdf5"))
    text = tmp_path / "notes.hdf5"
    text.write_text("plain text")
    (tmp_path / "empty").mkdir()
    with h5py.File(tmp_path / "checkpoint.hdf5", "w") as f:
        f.attrs["format"] = MAGIC
    (tmp_path / "run").mkdir()
    shutil.copy(snap, tmp_path / "run" / "snapshot_000.hdf5")
    (tmp_path / "bad").mkdir()
    (tmp_path / "bad" / "snapshot_000.hdf5").write_text("plain text")
    data = Path(snap).read_bytes()
    (tmp_path / "half.hdf5").write_bytes(data[:len(data) // 2])  # an interrupted copy
    shutil.copy(snap, tmp_path / "negative.hdf5")
    with h5py.File(tmp_path / "negative.hdf5", "r+") as f:
        f["PartType0/Masses"][3] = -1.0
    ours = write_snapshot(tmp_path / "ours.hdf5", read_snapshot(snap))
    stand_in = {"SNAP": snap, "OURS": str(ours), "TEXT": str(text),
                "EMPTY": str(tmp_path / "empty"),
                "PYSPH": str(PYSPH_DATA / "taylor_green_00027.npz"),
                "CKPT": str(tmp_path / "checkpoint.hdf5"), "RUN": str(tmp_path / "run"),
                "BADRUN": str(tmp_path / "bad"), "TRUNC": str(tmp_path / "half.hdf5"),
                "NEGM": str(tmp_path / "negative.hdf5"),
                "initial.snapshot=RUN": f"initial.snapshot={str(tmp_path / 'run')!r}"}
    stand_in["INTEXT"] = str(text / "sub")
    args = [stand_in.get(a, a) for a in args]
    msg = msg.replace("TEXT", str(text))
    if args[0] == "analyze" and "--out" not in args:
        args += ["--out", str(tmp_path / "o"), "--no-figures"]
    if args[0] in ("vtk", "nozzle") and "--out" not in args:
        args += ["--out", str(tmp_path / "o")]
    r = run(*args)
    assert r.returncode != 0
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1, r.stderr
    assert msg in lines[0] and "Traceback" not in r.stderr


@pytest.mark.nojit
def test_a_file_error_reads_path_then_reason():
    """As cp's and cat's: 'PATH: reason', where Python's str() gives "[Errno 28] reason:
    'PATH'"; a rename names both files; an error that names no file, or is no OSError, is its
    str() on one line."""
    from molstress._errors import describe

    assert describe(OSError(errno.ENOSPC, "No space left on device", "run/snap.hdf5")) == \
        "run/snap.hdf5: No space left on device"
    assert describe(PermissionError(errno.EACCES, "Permission denied", b"a", None, "b")) == \
        "a -> b: Permission denied"
    assert describe(OSError(errno.EIO, "Input/output error")) == "[Errno 5] Input/output error"
    assert describe(OSError("disk gone")) == "disk gone"
    assert describe(ValueError("two\n  lines")) == "two lines"


@pytest.mark.nojit
def test_out_of_memory_is_one_line(monkeypatch, capsys):
    """A MemoryError (a lattice of 10^12 particles: numpy's 'Unable to allocate 7.28 TiB for an
    array …') is one line with numpy's words, where it was a traceback; one without words
    says 'out of memory' alone."""
    from molstress import commands

    def greedy(*args, **kwargs):
        return np.empty((10**7, 10**7))

    monkeypatch.setattr(commands, "nozzle", greedy)
    assert main(["nozzle"]) == 1
    assert capsys.readouterr().err == ("molstress: error: out of memory (Unable to allocate "
                                       "728. TiB for an array with shape (10000000, 10000000) "
                                       "and data type float64)\n")

    def bare(*args, **kwargs):
        raise MemoryError

    monkeypatch.setattr(commands, "nozzle", bare)
    assert main(["nozzle"]) == 1
    assert capsys.readouterr().err == "molstress: error: out of memory\n"


@pytest.mark.nojit
def test_version_is_the_installed_one(capsys):
    """--version prints the package's version, which is the one installed (pyproject.toml)."""
    from importlib.metadata import version

    import molstress

    with pytest.raises(SystemExit) as exc:
        main(["--version"])
    assert exc.value.code == 0
    assert capsys.readouterr().out == f"molstress {version('molstress')}\n"
    assert molstress.__version__ == version("molstress")


@pytest.mark.nojit
def test_a_reader_that_stops_reading_is_no_error():
    """molstress info … | head: once the pipe's reader has gone, the command stops quietly
    with the status of a process that SIGPIPE ended (141), as cat does, not with an error
    line on stderr."""
    snap = str(gizmo_snapshot("snapshot_000.hdf5"))
    p = subprocess.Popen([sys.executable, "-m", "molstress", "info", *[snap] * 300],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    p.stdout.readline()              # it has started writing
    p.stdout.close()
    err = p.stderr.read()
    assert p.wait(timeout=600) == 141 and err == ""


@pytest.mark.skipif(shutil.which("cc") is None, reason="needs a C compiler for the flock shim")
def test_a_run_on_a_file_system_without_locks(tmp_path):
    """On NFS without its lock daemon every flock fails with ENOLCK, HDF5's too, and a run
    stopped at its first snapshot ('unable to lock file'). With flock made to fail so for
    real (a preloaded shim, which stops h5py opening the file: checked first), run, info and
    analyze work, and the run writes what it writes with locks."""
    src = tmp_path / "nolocks.c"
    src.write_text("#include <errno.h>\nint flock(int fd, int op) { errno = ENOLCK; return -1; }\n")
    subprocess.run(["cc", "-shared", "-fPIC", "-o", str(tmp_path / "nolocks.so"), str(src)],
                   check=True)
    env = {**os.environ, "LD_PRELOAD": str(tmp_path / "nolocks.so")}
    case = ["taylor-green", "--set", "lattice.spacing=0.1", "--set", "time.t_end=0.05"]

    def cli(*args, env=None):
        r = run(*args, env=env)
        assert r.returncode == 0, r.stderr
        return r.stdout

    cli("run", *case, "--out", str(tmp_path / "locked"))
    snap = tmp_path / "locked" / "snapshot_000.hdf5"
    probe = subprocess.run([sys.executable, "-c", "import sys, h5py; h5py.File(sys.argv[1])",
                            str(snap)], capture_output=True, text=True, env=env)
    assert probe.returncode != 0 and "unable to lock file, errno = 37" in probe.stderr
    run_dir = tmp_path / "run"
    cli("run", *case, "--out", str(run_dir), env=env)
    assert "; finished" in cli("info", str(run_dir), env=env)
    assert (run_dir / "timeseries.csv").read_text() == \
        (tmp_path / "locked" / "timeseries.csv").read_text()
    cli("analyze", str(run_dir / "snapshot_000.hdf5"), "--no-figures", env=env)


def test_a_full_disk_is_one_line_and_the_run_resumes_from_its_checkpoint(tmp_path):
    """A file that may not grow (the process's file-size limit here, as a full disk or a
    quota): the run stops with one line that names the file, the step and the last good
    checkpoint, leaves no temporary file, and resumed once there is room ends as a run that
    never failed. HDF5 writing to such a disk raised a RuntimeError from close (a traceback),
    printed screens of 'Exception ignored', named the temporary file in messages of several
    lines, and at times died of a bus error."""
    import resource
    import signal

    # long enough that the time series outgrows the HDF5 files (each chunked dataset's index
    # adds 2.3 kB to files of 100 particles), so that it is the last to fail
    case = ["taylor-green", "--set", "lattice.spacing=0.1", "--set", "time.t_end=3",
            "--set", "output.snapshot_interval=10", "--set", "output.checkpoint_interval=0.1",
            "--quiet"]

    def limited(limit, out):
        def preexec():
            signal.signal(signal.SIGXFSZ, signal.SIG_IGN)     # EFBIG instead of a kill
            resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))
        return run("run", *case, "--out", str(out), preexec_fn=preexec)

    whole = tmp_path / "whole"
    assert run("run", *case, "--out", str(whole)).returncode == 0
    size = {p.name: p.stat().st_size for p in whole.iterdir()}
    files = max(size["snapshot_000.hdf5"], size["checkpoint.hdf5"])
    assert size["timeseries.csv"] > files + 2000

    first = limited(size["snapshot_000.hdf5"] // 2, tmp_path / "at0")
    assert (first.returncode, first.stderr) == (1, (
        f"molstress: error: output failed at step 0, t = 0 s: "
        f"{tmp_path / 'at0' / 'snapshot_000.hdf5'}: File too large; no checkpoint was written\n"))
    later = limited((files + size["timeseries.csv"]) // 2, tmp_path / "full")
    assert later.returncode == 1 and later.stderr.count("\n") == 1, later.stderr
    assert later.stderr.startswith("molstress: error: output failed at step ")
    assert (f"{tmp_path / 'full' / 'timeseries.csv'}: File too large; the last good "
            f"checkpoint is {tmp_path / 'full' / 'checkpoint.hdf5'}") in later.stderr
    assert not [p for p in (tmp_path / "full").iterdir() if p.suffix == ".tmp"]
    assert run("run", "--resume", str(tmp_path / "full")).returncode == 0
    assert (tmp_path / "full" / "timeseries.csv").read_text() == \
        (whole / "timeseries.csv").read_text()


def test_a_stop_told_to_a_closed_terminal_keeps_its_status(tmp_path, monkeypatch):
    """A run stopped (its stop file here; SIGHUP of its closed terminal alike) whose stderr is
    gone still exits with 130 after its checkpoint, where printing its line raised OSError
    out of main: a traceback to nowhere and status 1."""
    import errno

    from molstress.io.checkpoint import read_checkpoint
    from molstress.simulation import CHECKPOINT, STOP_FILE

    class Gone:
        def write(self, text):
            raise OSError(errno.EIO, "Input/output error")

        def flush(self):
            pass

    run_dir = tmp_path / "run"
    assert main(["run", "taylor-green", "--set", "lattice.spacing=0.1", "--set",
                 "time.t_end=0.05", "--quiet", "--out", str(run_dir)]) == 0
    (run_dir / STOP_FILE).touch()
    monkeypatch.setattr(sys, "stderr", Gone())
    assert main(["run", "--resume", str(run_dir), "--set", "time.t_end=0.1", "--quiet"]) == 130
    assert read_checkpoint(run_dir / CHECKPOINT).t == pytest.approx(0.05)
    assert not (run_dir / STOP_FILE).exists()


@pytest.mark.parametrize("stdout", ["closed terminal", "full device"])
def test_a_finished_run_is_done_when_its_line_cannot_be_printed(tmp_path, stdout):
    """A run that reaches t_end exits 0 with its files whole when its closing 'done:' line
    cannot be written: stdout on a terminal that has closed (a pty whose other end is gone
    fails with EIO) or on a full disk (/dev/full: ENOSPC). That OSError used to reach main
    as the command's error: status 1 for a run that had finished."""
    import pty

    if stdout == "closed terminal":
        master, slave = pty.openpty()
        os.close(master)
    else:
        if not os.path.exists("/dev/full"):
            pytest.skip("no /dev/full here")
        slave = os.open("/dev/full", os.O_WRONLY)
    run_dir = tmp_path / "run"
    try:
        r = subprocess.run([sys.executable, "-m", "molstress", "run", "taylor-green", "--set",
                            "lattice.spacing=0.1", "--set", "time.t_end=0.05", "--quiet",
                            "--out", str(run_dir)], stdout=slave, stderr=subprocess.PIPE,
                           text=True, timeout=600)
    finally:
        os.close(slave)
    assert r.returncode == 0 and "error" not in r.stderr, r.stderr
    assert run("info", str(run_dir)).stdout.splitlines()[1].endswith("; finished")


@pytest.mark.nojit
def test_the_commands_a_run_prints_survive_a_shell(tmp_path, monkeypatch):
    """The commands that messages give (resume this run, start one from that snapshot) are
    quoted for a shell: a run directory with a space in its name was printed bare, and the
    command copied from the message named two paths."""
    import shlex
    import shutil

    from molstress.simulation import Simulation, resume_command

    run = tmp_path / "my runs" / "tg 1"
    assert shlex.split(resume_command(run)) == ["molstress", "run", "--resume", str(run)]
    run.mkdir(parents=True)
    shutil.copy(gizmo_snapshot("snapshot_002.hdf5"), run / "snap_002.hdf5")   # GIZMO's output
    with pytest.raises(ValueError, match="no checkpoint.hdf5 to resume from") as err:
        Simulation.resume(run)
    command = str(err.value).split("start a run from it: ")[1]
    assert shlex.split(command) == ["molstress", "run", "CASE", "--set",
                                    f"initial.snapshot={run / 'snap_002.hdf5'}"]
    # a value that opens as TOML's strings and arrays do must be TOML: such a path is quoted
    monkeypatch.chdir(tmp_path)
    shutil.copytree(run, "[old]")
    with pytest.raises(ValueError, match="no checkpoint.hdf5 to resume from") as err:
        Simulation.resume("[old]")
    *_, item = shlex.split(str(err.value).split("start a run from it: ")[1])
    assert item == 'initial.snapshot="[old]/snap_002.hdf5"'
    assert config._parse_set(item) == {"initial": {"snapshot": "[old]/snap_002.hdf5"}}


@needs_jit
def test_a_command_that_compiles_long_says_so_on_a_terminal_unless_run_is_quiet(monkeypatch):
    """A first run after an install said nothing for 147 s on 2 cores (MFM Taylor–Green)
    while numba compiled. Now a line on stderr says what it does, where a person watches
    (a terminal) and the run is not --quiet; a pipe or a log gets nothing."""
    from molstress import _jit, cli, kernels

    class Terminal(io.StringIO):
        def isatty(self):
            return True

    def compiling(*args):
        compile_fresh(0.2)
        time.sleep(0.6)                 # the notice's watcher looks four times a second
        return []

    monkeypatch.setattr(_jit, "NOTICE_AFTER_S", 0.05)
    monkeypatch.setattr(kernels, "names", compiling)
    monkeypatch.setattr(cli, "_run_case", compiling)
    for argv, terminal, told in [(["kernels"], True, True), (["kernels"], False, False),
                                 (["run", "taylor-green"], True, True),
                                 (["run", "taylor-green", "--quiet"], True, False)]:
        err = Terminal() if terminal else io.StringIO()
        monkeypatch.setattr(sys, "stderr", err)
        assert main(argv) == 0
        assert ("molstress: compiling numba loops" in err.getvalue()) == told, argv
