"""Snapshots: real GIZMO files (single and multi-file), round trips, yt, bad files, units, and
PySPH's output in both its formats."""

import os
import re
import stat
from dataclasses import replace

import h5py
import numpy as np
import pytest

from molstress import Box, config, kernels
from molstress.analysis import kernel_fields, principal_stresses
from molstress.cases import lattice as lattice_points
from molstress.cases import synthetic_flow
from molstress.cases.initial import initial_state, taylor_green_mode
from molstress.io import YT_UNIT_BASE, Snapshot, read_snapshot, write_snapshot
from molstress.io.checkpoint import Checkpoint, read_checkpoint, write_checkpoint
from molstress.io.timeseries import TimeSeriesWriter, columns, read_timeseries

from .conftest import PYSPH_DATA, attr, changed_copy, gizmo_snapshot, relink, unsealed

K2 = 1047.2


def mode_amplitude(s):
    return 2 * np.mean(s.v[:, 0] * np.sin(K2 * s.x[:, 1]))


@pytest.mark.nojit
def test_reads_real_gizmo_snapshots():
    s0 = read_snapshot(gizmo_snapshot("snapshot_000.hdf5"))
    s2 = read_snapshot(gizmo_snapshot("snapshot_002.hdf5"))
    assert s0.source == "gizmo" and s0.dim == 2 and s0.n == 10000
    assert s0.box == Box([0.042, 0.042], periodic=True)
    assert s0.time == 0.0 and s2.time == pytest.approx(0.01)
    assert (s0.kernel, s0.n_ngb) == ("wendland_c4", 32.0)      # Kernel_Function_ID 7
    assert s0.x.dtype == np.float64 and s0.x.shape == (10000, 2)
    np.testing.assert_allclose(s0.m, 1.764e-4, rtol=1e-6)
    np.testing.assert_allclose(s0.H, 3.19 * 420e-6, rtol=2e-3)
    # the data README: the mode amplitude falls from 0.7127 to 0.6330 m/s
    assert mode_amplitude(s0) == pytest.approx(0.7127, abs=5e-5)
    assert mode_amplitude(s2) == pytest.approx(0.6330, abs=5e-5)
    # Cole EOS of Table I: p = 400 + 4 (rho - 1000) Pa
    np.testing.assert_allclose(s0.p, 400 + 4 * (s0.rho - 1000), rtol=1e-5)


def test_our_kernel_density_is_gizmos():
    """With GIZMO's own H, Eq. (2) with Wendland C4 reproduces GIZMO's Density (float32 data)."""
    s = read_snapshot(gizmo_snapshot("snapshot_000.hdf5"))
    f = kernel_fields(s.x, s.v, s.m, s.H, s.box, kernel="wendland_c4")
    np.testing.assert_allclose(f.rho, s.rho, rtol=2e-7)
    np.testing.assert_allclose(f.n_eff, 32.0, atol=0.05)      # GIZMO's DesNumNgb tolerance
    # at t = 0.01 s GIZMO's Density dates from its last density pass, not quite the written
    # positions (kick-drift-kick), so the match is looser there
    s = read_snapshot(gizmo_snapshot("snapshot_002.hdf5"))
    f = kernel_fields(s.x, s.v, s.m, s.H, s.box, kernel="wendland_c4")
    np.testing.assert_allclose(f.rho, s.rho, rtol=2e-5)


def test_analysis_of_the_gizmo_mode():
    """tau_11 of the decaying mode follows the sinusoidal-field structure: largest where the
    shear |dv1/dx2| peaks (cos(k x2) = ±1), tau_22 ≈ 0, and tau <= 0 (negative semi-definite)."""
    s = read_snapshot(gizmo_snapshot("snapshot_000.hdf5"))
    H = kernels.support_radius(32, 420e-6, 2)
    f = kernel_fields(s.x, s.v, s.m, H, s.box)
    pr = principal_stresses(f.tau)
    assert np.all(pr.values <= 1e-12 * np.abs(pr.values).max())
    shear = np.abs(np.cos(K2 * s.x[:, 1])) > 0.95
    calm = np.abs(np.cos(K2 * s.x[:, 1])) < 0.2
    assert f.tau[shear, 0, 0].mean() < 3 * f.tau[calm, 0, 0].mean()
    assert np.abs(f.tau[:, 1, 1]).max() < 1e-3 * np.abs(f.tau[:, 0, 0]).max()


@pytest.fixture
def snap(rng):
    s = synthetic_flow(n=24, noise=0.05, seed=2)
    return Snapshot(x=s.x, v=s.v, m=s.m, box=s.box, time=1.25, H=s.H, rho=s.rho,
                    p=rng.normal(size=s.n), a=rng.normal(size=s.x.shape), config=s.config)


@pytest.mark.nojit
def test_round_trip(tmp_path, snap):
    path = write_snapshot(tmp_path / "snap.hdf5", snap)
    back = read_snapshot(path)
    assert back.source == "molstress" and back.box == snap.box and back.time == 1.25
    for name in ("x", "v", "m", "H", "rho", "p", "a"):
        np.testing.assert_array_equal(getattr(back, name), getattr(snap, name))
    np.testing.assert_array_equal(back.ids, np.arange(1, snap.n + 1))
    assert back.config == snap.config
    assert (back.kernel, back.n_ngb) == ("wendland_c4", 32.0)   # the config's
    with h5py.File(path) as f:
        h = f["Header"].attrs
        assert h["GIZMO_version"] == 2022 and h["NumFilesPerSnapshot"] == 1
        assert list(h["NumPart_ThisFile"]) == [snap.n, 0, 0, 0, 0, 0]
        assert list(h["NumPart_Total"]) == [snap.n, 0, 0, 0, 0, 0]
        assert np.ndim(h["BoxSize"]) == 0 and h["HubbleParam"] == 1.0
        assert h["Kernel_Function_ID"] == 7 and h["Effective_Kernel_NeighborNumber"] == 32
        assert f["PartType0/Coordinates"].shape == (snap.n, 3)
        assert np.all(f["PartType0/Coordinates"][:, 2] == 0)
        assert f["molstress"].attrs["dim"] == 2


@pytest.mark.nojit
def test_the_header_records_the_kernel_and_its_neighbour_number(tmp_path, snap):
    """A snapshot's kernel and N_NGB go into GIZMO's header (Kernel_Function_ID,
    Effective_Kernel_NeighborNumber) and come back from it, given as fields or by the config
    (which a kernel without a GIZMO ID comes back from); a kernel ID we do not have, an N_NGB
    that is no positive number, or none recorded (PySPH's output) read as None."""
    own = replace(snap, config={}, kernel="quintic_spline", n_ngb=28.0)
    path = write_snapshot(tmp_path / "own.hdf5", own)
    back = read_snapshot(path)
    assert (back.kernel, back.n_ngb) == ("quintic_spline", 28.0)
    with h5py.File(path) as f:
        assert f["Header"].attrs["Kernel_Function_ID"] == 4      # GIZMO's "quartic"
    with h5py.File(path, "a") as f:                 # as another code might write them
        f["Header"].attrs["Kernel_Function_ID"] = 99
        f["Header"].attrs["Effective_Kernel_NeighborNumber"] = 0.0
        del f["molstress"].attrs["checksum"]       # which refuses any change to our own
    assert (read_snapshot(path).kernel, read_snapshot(path).n_ngb) == (None, None)
    c6 = write_snapshot(tmp_path / "c6.hdf5", replace(
        snap, config={"kernel": {"name": "wendland_c6", "n_ngb": 40.0}}))
    with h5py.File(c6) as f:
        assert "Kernel_Function_ID" not in f["Header"].attrs      # GIZMO has no C6
    assert (read_snapshot(c6).kernel, read_snapshot(c6).n_ngb) == ("wendland_c6", 40.0)
    bare = write_snapshot(tmp_path / "bare.hdf5", replace(snap, config={}))
    assert (read_snapshot(bare).kernel, read_snapshot(bare).n_ngb) == (None, None)
    pysph = read_snapshot(PYSPH_DATA / "taylor_green_00027.npz", domain=UNIT_SQUARE)
    assert (pysph.kernel, pysph.n_ngb) == (None, None)
    with pytest.raises(ValueError, match="n_ngb must be finite and > 0, got -1"):
        write_snapshot(tmp_path / "bad.hdf5", replace(snap, n_ngb=-1))
    with pytest.raises(ValueError, match="did you mean 'wendland_c4'"):
        write_snapshot(tmp_path / "bad.hdf5", replace(snap, kernel="wendland_c44"))


@pytest.mark.nojit
@pytest.mark.parametrize("lengths,axis,why", [
    ([0.084, 0.042], 1, r"particles reach x1 = 0.08\d+ m, outside the periodic box \[0, 0.042\)"),
    ([0.042, 0.021], 2, "particles span 0.0205 m of the periodic box's 0.042 m along x2"),
], ids=["BOX_LONG_X=2", "BOX_LONG_Y=0.5"])
def test_a_gizmo_box_that_is_not_boxsize_on_every_axis_needs_its_domain(tmp_path, lengths,
                                                                          axis, why):
    """GIZMO's BOX_LONG_X/Y/Z stretch its box per axis at compile time and its header keeps
    only BoxSize (the base length), so such a snapshot read in the box BoxSize^dim would be
    folded onto itself (BOX_LONG > 1) or meet images that are not there (< 1): it is refused,
    naming the axis, and read right in the domain given, as our own file of it is, and by a
    run from it in the case's box."""
    box = Box(lengths)
    n = [int(round(L / 0.0005)) for L in lengths]
    x = lattice_points(n, box)
    ours = write_snapshot(tmp_path / "ours.hdf5", Snapshot(
        x=x, v=np.ones_like(x), m=2.5e-4, box=box, H=0.0016, rho=1000.0))
    theirs = tmp_path / "gizmo.hdf5"
    theirs.write_bytes(ours.read_bytes())
    with h5py.File(theirs, "a") as f:
        del f["molstress"]
        f["Header"].attrs["BoxSize"] = 0.042
    with pytest.raises(ValueError, match=why):
        read_snapshot(theirs)
    domain = [(0.0, L) for L in lengths]
    got, want = read_snapshot(theirs, domain=domain), read_snapshot(ours)
    assert got.box == want.box and got.source == "gizmo"
    np.testing.assert_array_equal(got.x, want.x)
    with pytest.raises(ValueError, match="a snapshot of ours records its own box"):
        read_snapshot(ours, domain=domain)
    shifted = [(-0.01, L - 0.01) for L in lengths]          # a domain that misses them
    with pytest.raises(ValueError, match="outside the periodic box"):
        read_snapshot(theirs, domain=shifted)
    # a run from it reads it in the case's box
    cfg = config.load("kolmogorov", [f"domain.lengths={lengths}", "lattice.spacing=0.0005",
                                     f'initial.snapshot="{theirs}"'])
    np.testing.assert_array_equal(initial_state(cfg)[0], want.x)


@pytest.mark.nojit
@pytest.mark.parametrize("dim", [1, 3])
def test_dimension_detection_without_our_group(tmp_path, dim, rng):
    box = Box([1.0] * dim)
    x = rng.uniform(0.1, 0.9, (30, dim))
    path = write_snapshot(tmp_path / "s.hdf5", Snapshot(x=x, v=x, m=1.0, box=box, H=0.2, rho=1.0))
    with h5py.File(path, "a") as f:
        del f["molstress"]
    # the particles fill the middle of the box only: GIZMO's open box, not a periodic one
    back = read_snapshot(path, periodic=False)
    assert back.dim == dim and back.source == "gizmo"
    np.testing.assert_array_equal(back.x, x)


def test_yt_opens_our_snapshot_as_gizmo(tmp_path, snap):
    import yt
    from yt.frontends.gizmo.api import GizmoDataset

    path = write_snapshot(tmp_path / "snap.hdf5", snap)
    ds = yt.load(str(path), unit_base=YT_UNIT_BASE)
    assert isinstance(ds, GizmoDataset)
    ad = ds.all_data()
    pos = ad["PartType0", "Coordinates"].to("m").value
    order = np.argsort(ad["PartType0", "ParticleIDs"].value)
    np.testing.assert_allclose(pos[order][:, :2], snap.x, rtol=1e-12)
    np.testing.assert_allclose(ad["PartType0", "Masses"].to("kg").value[order], snap.m, rtol=1e-12)
    assert float(ds.current_time.to("s")) == pytest.approx(1.25)


@pytest.mark.nojit
def test_code_units_are_converted_to_si(tmp_path, snap):
    """A file in cgs code units (cm, g, cm/s) reads back in SI."""
    path = write_snapshot(tmp_path / "cgs.hdf5", snap)
    with h5py.File(path, "a") as f:
        del f["molstress"]
        h = f["Header"].attrs
        h["UnitLength_In_CGS"], h["UnitMass_In_CGS"], h["UnitVelocity_In_CGS"] = 1.0, 1.0, 1.0
        h["BoxSize"] = h["BoxSize"] * 100
        h["Time"] = 1.25 * 1.0  # in code time units cm/(cm/s) = s
        g = f["PartType0"]
        for name, factor in (("Coordinates", 100), ("Velocities", 100), ("Masses", 1000),
                             ("SmoothingLength", 100), ("Density", 1000 / 100**2),
                             ("Acceleration", 100), ("Pressure", 1000)):
            data = g[name][()] * factor
            del g[name]
            g[name] = data
    back = read_snapshot(path)
    for name in ("x", "v", "m", "H", "rho", "a", "p"):
        np.testing.assert_allclose(getattr(back, name), getattr(snap, name), rtol=1e-12,
                                   err_msg=name)
    np.testing.assert_allclose(back.box.lengths, snap.box.lengths, rtol=1e-12)


@pytest.mark.nojit
def test_a_headers_time_is_in_its_code_units(tmp_path, snap, capsys):
    """A GIZMO header's Time is in code units of UnitLength_In_CGS / UnitVelocity_In_CGS, as
    read_snapshot converts it: snapshot_time, which info and report read (and the run's
    listing of its snapshots' times), does the same, where it gave the code value in s."""
    from molstress.cli import main
    from molstress.io.gizmo import snapshot_time

    path = write_snapshot(tmp_path / "snapshot_000.hdf5", snap)
    with h5py.File(path, "a") as f:
        del f["molstress"]
        h = f["Header"].attrs
        h["UnitVelocity_In_CGS"] = 1e4       # 100 m/s, with 1 m: a time unit of 0.01 s
        h["Time"] = 125.0
    assert read_snapshot(path).time == pytest.approx(1.25, rel=1e-14)
    assert snapshot_time(path) == pytest.approx(1.25, rel=1e-14)
    assert main(["info", str(tmp_path)]) == 0
    assert capsys.readouterr().out.splitlines()[1] == (
        "  snapshots: 1, snapshot_000.hdf5, t = 1.25 s")


@pytest.mark.nojit
def test_bad_files(tmp_path, snap):
    with pytest.raises(ValueError, match="no such file"):
        read_snapshot(tmp_path / "missing.hdf5")
    text = tmp_path / "notes.hdf5"
    text.write_text("not a snapshot")
    with pytest.raises(ValueError, match="not an HDF5 file"):
        read_snapshot(text)
    other = tmp_path / "other.hdf5"
    with h5py.File(other, "w") as f:
        f["data"] = np.zeros(3)
    with pytest.raises(ValueError, match="not a GIZMO snapshot"):
        read_snapshot(other)
    good = write_snapshot(tmp_path / "good.hdf5", snap)
    for victim, msg in (("PartType0/Velocities", "lacks the dataset Velocities"),
                        ("PartType0/Masses", "lacks Masses and MassTable")):
        broken = tmp_path / f"broken-{victim.split('/')[-1]}.hdf5"
        broken.write_bytes(good.read_bytes())
        with h5py.File(broken, "a") as f:
            del f[victim]
        with pytest.raises(ValueError, match=msg):
            read_snapshot(broken)
    nan = tmp_path / "nan.hdf5"
    nan.write_bytes(good.read_bytes())
    with h5py.File(nan, "a") as f:
        f["PartType0/Velocities"][3, 0] = np.nan
    with pytest.raises(ValueError, match="NaN"):
        read_snapshot(nan)
    with pytest.raises(ValueError, match="needs H"):
        write_snapshot(tmp_path / "x.hdf5", Snapshot(x=snap.x, v=snap.v, m=snap.m, box=snap.box))


@pytest.mark.nojit
def test_gizmos_header_as_gizmo_writes_it_and_what_it_must_hold(tmp_path, snap):
    """GIZMO's snapshot with one gas mass in its Header's MassTable instead of a Masses
    dataset (GIZMO writes that when all its masses are equal) reads as the same particles;
    so does one without Time (initial conditions written by hand), at t = 0, by every reader,
    where snapshot_time refused it (vtk, info of a run) and read_snapshot took it (analyze, a
    run's initial.snapshot). A header without BoxSize, a comoving one, no gas, a dataset of
    another count, and array given for a GIZMO file are each a line naming the file; so are
    the arrays of a Snapshot that write_snapshot would not write."""
    from molstress.io.gizmo import snapshot_time

    gizmo = gizmo_snapshot("snapshot_002.hdf5")
    whole = read_snapshot(gizmo)

    def changed(change):
        return changed_copy(gizmo, tmp_path / "changed.hdf5",
                            lambda f: change(f["Header"].attrs, f["PartType0"]))

    def mass_table(hdr, gas):
        hdr["MassTable"] = [gas["Masses"][0], 0, 0, 0, 0, 0]
        del gas["Masses"]

    one_mass = read_snapshot(changed(mass_table))
    np.testing.assert_array_equal(one_mass.m, whole.m)
    np.testing.assert_array_equal(one_mass.x, whole.x)
    assert whole.time == 0.01 and snapshot_time(gizmo) == 0.01
    timeless = changed(lambda hdr, gas: hdr.__delitem__("Time"))
    assert read_snapshot(timeless).time == snapshot_time(timeless) == 0.0
    for change, why in [
            (lambda hdr, gas: hdr.__delitem__("BoxSize"), "Header lacks the attribute BoxSize"),
            (lambda hdr, gas: hdr.modify("ComovingIntegrationOn", 1),
             r"cosmological \(comoving\) snapshots are not supported"),
            (lambda hdr, gas: hdr.modify("NumPart_ThisFile", [0, 10_000, 0, 0, 0, 0]),
             "PartType0 holds no particles"),
            (lambda hdr, gas: hdr.modify("NumPart_ThisFile", [9_999, 0, 0, 0, 0, 0]),
             r"PartType0/Coordinates has shape \(10000, 3\), expected \(9999, 3\)")]:
        path = changed(change)
        with pytest.raises(ValueError, match=f"^{re.escape(str(path))}: {why}"):
            read_snapshot(path)
    with pytest.raises(ValueError, match=f"^{re.escape(str(gizmo))}: a GIZMO snapshot holds "
                                         "one gas: array is for PySPH output"):
        read_snapshot(gizmo, array="fluid")
    n = snap.n
    for bad, why in [({"x": snap.x[:0], "v": snap.v[:0], "m": snap.m[:0]},
                      "snapshot holds no particles"),
                     ({"p": np.ones(n - 1)}, rf"p must be finite with shape \({n},\), got "
                                             rf"\({n - 1},\)"),
                     ({"p": np.full(n, np.inf)}, "p must be finite"),
                     ({"ids": np.arange(n) + 0.5}, rf"ids must be integers with shape \({n},\)"),
                     ({"time": np.nan}, "time must be finite")]:
        with pytest.raises(ValueError, match=f"^{why}"):
            write_snapshot(tmp_path / "x.hdf5", replace(snap, **bad))
    assert not (tmp_path / "x.hdf5").exists()


def split_snapshot(src, folder, sizes, time=None, stem="snapshot_000"):
    """GIZMO's own layout of a snapshot in len(sizes) files (NumFilesPerSnapshot):
    folder/STEM.K.hdf5, K = 0 …, each with the full Header but its own NumPart_ThisFile and
    its slice of every PartType0 dataset; a file of no gas has no PartType0 group, as GIZMO
    writes it."""
    folder.mkdir(parents=True)
    paths = []
    with h5py.File(src, "r") as f:
        start = 0
        for k, size in enumerate(sizes):
            path = folder / f"{stem}.{k}.hdf5"
            with h5py.File(path, "w") as g:
                h = g.create_group("Header")
                for key, val in f["Header"].attrs.items():
                    h.attrs[key] = val
                h.attrs["NumFilesPerSnapshot"] = len(sizes)
                own = np.zeros(6, dtype=np.int32)
                own[0] = size
                h.attrs["NumPart_ThisFile"] = own
                if time is not None and k == len(sizes) - 1:
                    h.attrs["Time"] = time
                if size:
                    gas = g.create_group("PartType0")
                    for name, data in f["PartType0"].items():
                        gas[name] = data[start:start + size]
            start += size
            paths.append(path)
    return paths


@pytest.mark.nojit
def test_reads_a_snapshot_gizmo_wrote_in_several_files(tmp_path):
    """GIZMO's real snapshot cut into four files (one without gas) reads back bit for bit
    from any of its files and from its snapdir folder, the particles in file order."""
    src = gizmo_snapshot("snapshot_002.hdf5")
    whole = read_snapshot(src)
    paths = split_snapshot(src, tmp_path / "snapdir_000", [3000, 0, 4999, 2001])
    for path in [*paths, tmp_path / "snapdir_000"]:
        s = read_snapshot(path)
        assert s.source == "gizmo" and s.n == 10000 and s.box == whole.box
        assert s.time == whole.time
        for name in ("x", "v", "m", "H", "rho", "p", "ids"):
            np.testing.assert_array_equal(getattr(s, name), getattr(whole, name), err_msg=name)
    assert mode_amplitude(read_snapshot(paths[2])) == pytest.approx(0.6330, abs=5e-5)
    # a run starts from the folder as from the single file
    starts = [initial_state(config.load("kolmogorov", [
        "lattice.spacing=420e-6", "kernel.smoothing=adaptive", f'initial.snapshot="{path}"']))
        for path in (src, tmp_path / "snapdir_000")]
    for a, b in zip(*starts, strict=True):
        np.testing.assert_array_equal(a.lengths if isinstance(a, Box) else a,
                                      b.lengths if isinstance(b, Box) else b)


@pytest.mark.nojit
def test_a_run_does_not_start_from_repeated_particle_ids(tmp_path):
    """IDs are how a run's particles are told apart after the engine re-sorts them (and how
    snapshots are compared with GIZMO's): a start from a snapshot that repeats one is refused
    with the ID, as GIZMO's own start refuses it. Reading such a snapshot for analysis, which
    does not use the IDs, is not."""
    path = tmp_path / "repeated.hdf5"
    path.write_bytes(gizmo_snapshot("snapshot_000.hdf5").read_bytes())
    sets = ["lattice.spacing=420e-6", f'initial.snapshot="{path}"']
    ids = initial_state(config.load("kolmogorov", sets), start=True)[5]
    assert np.unique(ids).size == ids.size == 10000             # GIZMO's own are unique
    with h5py.File(path, "a") as f:
        twice = int(f["PartType0/ParticleIDs"][4000])
        f["PartType0/ParticleIDs"][7] = twice
    with pytest.raises(ValueError, match=rf"repeated.hdf5: its ParticleIDs are not unique "
                                         rf"\(ID {twice} more than once\)"):
        initial_state(config.load("kolmogorov", sets), start=True)
    assert read_snapshot(path).ids[7] == twice
    with h5py.File(path, "a") as f:                             # two repeated: how many, and one
        again = int(f["PartType0/ParticleIDs"][9000])
        f["PartType0/ParticleIDs"][8] = again
    with pytest.raises(ValueError, match=rf"\(2 IDs, the smallest {min(twice, again)}, more than "
                                         rf"once\)"):
        initial_state(config.load("kolmogorov", sets), start=True)


@pytest.mark.nojit
def test_a_run_starts_only_from_a_snapshot_of_its_box(tmp_path):
    """The case's box is the run's: a snapshot of ours that records another box, or one of
    GIZMO's whose particles leave the case's box, is refused naming the snapshot and both
    boxes, before any particle is stepped."""
    ours = write_snapshot(tmp_path / "ours.hdf5", Snapshot(
        x=lattice_points(10, Box([0.5, 0.5])), v=np.zeros((100, 2)), m=np.full(100, 0.0025),
        box=Box([0.5, 0.5]), H=np.full(100, 0.1), rho=np.ones(100)))
    with pytest.raises(ValueError, match=rf"^{re.escape(str(ours))}: its box \[0.5, 0.5\] m "
                                         r"\(2D\) is not domain.lengths = \[1.0, 1.0\] m$"):
        initial_state(config.load("taylor-green", [f'initial.snapshot="{ours}"']), start=True)
    gizmo = gizmo_snapshot("snapshot_000.hdf5")
    sets = ["domain.lengths=[0.021, 0.042]", "lattice.spacing=420e-6",
            f'initial.snapshot="{gizmo}"']
    with pytest.raises(ValueError, match=rf"^{re.escape(str(gizmo))}: a snapshot of GIZMO's "
                                         r"\(BoxSize 0.042 m\) that does not fit "
                                         r"domain.lengths = \[0.021, 0.042\] m: particles reach "
                                         r"x1 = 0.04"):
        initial_state(config.load("kolmogorov", sets), start=True)


@pytest.mark.nojit
def test_a_run_from_a_snapshot_takes_h_from_a_spacing_that_fits_its_particles():
    """H comes from lattice.spacing: the kolmogorov case's 125 µm on GIZMO's 100² snapshot
    (420 µm) would hold 32 (125/420)² = 2.8 particles per kernel, and the run blew up at its
    first step with advice to halve the step. It is refused with the spacing to set; one
    within a factor 1.25 in neighbours (400 µm, 105 to the box: 0.91) starts, 350 µm (120 to
    the box: 0.69) does not."""
    start = f'initial.snapshot="{gizmo_snapshot("snapshot_000.hdf5")}"'
    with pytest.raises(ValueError, match=r"snapshot_000.hdf5: its 10000 particles lie 0.00042 m "
                                         r"apart on average, not lattice.spacing = 0.000125 m.*"
                                         r"H would hold 2.83 of them, not kernel.n_ngb = 32\); "
                                         r"set lattice.spacing = 0.00042$"):
        initial_state(config.load("kolmogorov", [start]), start=True)
    x = initial_state(config.load("kolmogorov", [start, "lattice.spacing=400e-6"]))[0]
    assert len(x) == 10000
    with pytest.raises(ValueError, match=r"would hold 22.2 of them"):
        initial_state(config.load("kolmogorov", [start, "lattice.spacing=350e-6"]))


@pytest.mark.nojit
def test_a_gizmo_output_of_snapshots_in_several_files_is_a_run(tmp_path, capsys):
    """GIZMO's output directory of snapshots in several files holds snapdir_NNN folders, not
    snapshot_NNN.hdf5: it is a run directory to info, analyze and vtk as ours is (they said it
    was neither a run directory nor a multi-file snapshot), its snapshots in the order of their
    numbers (snapdir_10 after snapdir_2), read as the whole files are. A new run there does not
    take the folders for a run of its own."""
    from molstress.cli import main
    from molstress.commands import snapshot_inputs
    from molstress.io import run_snapshots
    from molstress.simulation import run_files

    out = tmp_path / "output"
    for number, name in ((2, "snapshot_002.hdf5"), (10, "snapshot_000.hdf5")):
        split_snapshot(gizmo_snapshot(name), out / f"snapdir_{number:03d}", [6000, 4000],
                       stem=f"snapshot_{number:03d}")
    (out / "snapdir_xyz").mkdir()                    # not a snapshot's
    runs = [out / "snapdir_002", out / "snapdir_010"]
    assert run_snapshots(out) == snapshot_inputs([out]) == runs
    assert run_files(out) == []
    for folder, name in zip(runs, ("snapshot_002.hdf5", "snapshot_000.hdf5"), strict=True):
        whole = read_snapshot(gizmo_snapshot(name))
        np.testing.assert_array_equal(read_snapshot(folder).v, whole.v)
    assert main(["info", str(out)]) == 0
    assert capsys.readouterr().out.splitlines() == [
        f"{out}: the snapshots of a run (no checkpoint or config.toml)",
        "  snapshots: 2, snapdir_002 … snapdir_010, t = 0.01 … 0 s"]
    assert main(["vtk", str(out)]) == 0
    assert sorted(p.name for p in (out / "vtk").iterdir()) == [
        "snapdir_002.vtu", "snapdir_010.vtu", "snapshots.pvd"]


@pytest.mark.nojit
def test_a_multi_file_snapshot_with_a_part_wrong_says_which(tmp_path):
    src = gizmo_snapshot("snapshot_002.hdf5")
    paths = split_snapshot(src, tmp_path / "missing", [5000, 5000, 0])
    paths[1].unlink()
    with pytest.raises(ValueError, match=r"file 1 of the snapshot's 3 is missing"):
        read_snapshot(paths[0])
    # a file of another snapshot (another time) among the parts
    paths = split_snapshot(src, tmp_path / "mixed", [5000, 5000], time=0.02)
    with pytest.raises(ValueError, match=r"snapshot_000\.1\.hdf5: does not belong with .*Time"):
        read_snapshot(paths[0])
    # fewer particles in the files than the header's total
    paths = split_snapshot(src, tmp_path / "short", [5000, 4000])
    with pytest.raises(ValueError, match="hold 9000 gas particles, the header's NumPart_Total "
                                         "10000"):
        read_snapshot(paths[1])
    # a dataset in some of the files only
    paths = split_snapshot(src, tmp_path / "uneven", [5000, 5000])
    with h5py.File(paths[1], "a") as f:
        del f["PartType0/Pressure"]
    with pytest.raises(ValueError, match="lacks the dataset Pressure that the snapshot's other"):
        read_snapshot(paths[0])
    # a part renamed: its siblings cannot be found
    odd = tmp_path / "uneven" / "joined.hdf5"
    paths[0].rename(odd)
    with pytest.raises(ValueError, match="not named STEM.K.hdf5"):
        read_snapshot(odd)
    # a folder that is not one snapshot's
    with pytest.raises(ValueError, match="neither a run directory .* nor a multi-file snapshot"):
        read_snapshot(tmp_path / "uneven")
    for name in ("a.0.hdf5", "b.0.hdf5"):
        (tmp_path / "uneven" / name).write_bytes(b"")
    with pytest.raises(ValueError, match="exactly one file .*, and holds 2"):
        read_snapshot(tmp_path / "uneven")


@pytest.mark.nojit
def test_write_is_atomic(tmp_path, snap):
    """A failed write leaves the previous file intact and no temporary file behind."""
    path = write_snapshot(tmp_path / "snap.hdf5", snap)
    before = path.read_bytes()
    bad = Snapshot(x=snap.x, v=snap.v, m=-snap.m, box=snap.box, H=snap.H, rho=snap.rho)
    with pytest.raises(ValueError):
        write_snapshot(path, bad)
    assert path.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["snap.hdf5"]


@pytest.mark.nojit
@pytest.mark.parametrize("umask,mode", [(0o022, 0o644), (0o077, 0o600), (0o002, 0o664)],
                         ids=["022", "077", "002"])
def test_written_files_have_the_umask_permissions(tmp_path, snap, umask, mode):
    """Snapshots (and every atomic write) get 0666 less the umask, as any file the process
    creates, not the 0600 of a temporary file: the group that shares a run directory can read
    them when the umask lets it."""
    old = os.umask(umask)
    try:
        path = write_snapshot(tmp_path / "snap.hdf5", snap)
    finally:
        os.umask(old)
    assert stat.S_IMODE(path.stat().st_mode) == mode


@pytest.mark.nojit
def test_a_snapshot_another_process_has_open_to_write_is_named(tmp_path, snap):
    """HDF5 locks a file open to write (GIZMO writing its snapshot in place, an h5py session in
    mode 'a'); reading it meanwhile names the file and the cause, where it said 'unreadable
    HDF5 file ([Errno 11] ...)', and reads it once the writer has closed it."""
    import subprocess
    import sys

    path = write_snapshot(tmp_path / "snap.hdf5", snap)
    holds = "import sys, h5py; f = h5py.File(sys.argv[1], 'a'); print('open', flush=True); input()"
    with subprocess.Popen([sys.executable, "-c", holds, str(path)], stdin=subprocess.PIPE,
                          stdout=subprocess.PIPE, text=True) as writer:
        try:
            assert writer.stdout.readline() == "open\n"
            with pytest.raises(ValueError, match="snap.hdf5: another process has it open to "
                                                 "write .HDF5's file lock is taken."):
                read_snapshot(path)
        finally:
            writer.communicate("\n", timeout=60)
    np.testing.assert_array_equal(read_snapshot(path).x, snap.x)


UNIT_SQUARE = [(0.0, 1.0), (0.0, 1.0)]


@pytest.mark.nojit
def test_reads_pysph_output_in_both_its_formats(tmp_path):
    """PySPH's Taylor–Green vortex (12 x 12, EDAC, t = 0.05 s) from its HDF5 and its .npz
    output: the same particles bit for bit, masses ρ Δl², and the velocity of the vortex
    (u along x1, v along x2) decayed as e^{-2νk²t} (PySPH's error there is +0.16 %)."""
    h5 = read_snapshot(PYSPH_DATA / "taylor_green_00027.hdf5", domain=UNIT_SQUARE)
    npz = read_snapshot(PYSPH_DATA / "taylor_green_00027.npz", domain=UNIT_SQUARE)
    for s in (h5, npz):
        assert s.source == "pysph" and s.n == 144 and s.dim == 2 and s.time == 0.05
        assert s.box == Box([1.0, 1.0], periodic=True) and s.H is None and s.ids is None
        np.testing.assert_allclose(s.m, 1.0 / 144, rtol=1e-14)
    for name in ("x", "v", "m", "rho", "p"):
        np.testing.assert_array_equal(getattr(h5, name), getattr(npz, name), err_msg=name)
    # the detailed HDF5 output has the accelerations, the plain .npz none
    assert h5.a.shape == (144, 2) and np.abs(h5.a).max() > 0 and npz.a is None
    with h5py.File(PYSPH_DATA / "taylor_green_00027.hdf5") as f:
        np.testing.assert_array_equal(h5.a[:, 1], f["particles/fluid/arrays/av"][()])
    amp, off = taylor_green_mode(h5.x, h5.v, h5.m, h5.box)
    assert amp == pytest.approx(np.exp(-2 * 0.01 * (2 * np.pi) ** 2 * 0.05), rel=0.005)
    assert off < 0.03
    # PySPH's older .npz layout (format version 1: the arrays' properties under "arrays")
    with np.load(PYSPH_DATA / "taylor_green_00027.npz", allow_pickle=True) as d:
        fluid = d["particles"].item()["fluid"]["arrays"]
        old = tmp_path / "old.npz"
        np.savez(old, version=1, solver_data=d["solver_data"],
                 arrays=np.array({"fluid": fluid}, dtype=object))
    v1 = read_snapshot(old, domain=UNIT_SQUARE)
    for name in ("x", "v", "m", "rho", "p"):
        np.testing.assert_array_equal(getattr(v1, name), getattr(npz, name), err_msg=name)
    # positions are relative to the domain's corner: a domain shifted by half a period moves
    # them by half a period (mod 1) on the periodic square
    shifted = read_snapshot(PYSPH_DATA / "taylor_green_00027.npz",
                            domain=[(-0.5, 0.5), (0.0, 1.0)])
    np.testing.assert_allclose(shifted.x[:, 0], (npz.x[:, 0] + 0.5) % 1.0, atol=1e-15)
    np.testing.assert_array_equal(shifted.x[:, 1], npz.x[:, 1])


@pytest.mark.nojit
def test_a_run_starts_from_pysph_output():
    """initial.snapshot takes PySPH's output, read in the case's box (PySPH's own example's
    unit square): the particles as read_snapshot gives them in that domain."""
    npz = PYSPH_DATA / "taylor_green_00027.npz"
    cfg = config.load("taylor-green", ["lattice.spacing=0.08333333333333333",
                                       f'initial.snapshot="{npz}"'])
    x, v, m, H, box = initial_state(cfg)
    s = read_snapshot(npz, domain=UNIT_SQUARE)
    np.testing.assert_array_equal(x, s.x)
    np.testing.assert_array_equal(v, s.v)
    np.testing.assert_array_equal(m, s.m)
    np.testing.assert_allclose(H, kernels.support_radius(32, 1 / 12, 2), rtol=1e-12)
    # the box is not in the file: one that the fluid does not fill is refused
    big = config.load("taylor-green", ["domain.lengths=[2.0, 2.0]",
                                       "lattice.spacing=0.08333333333333333",
                                       f'initial.snapshot="{npz}"'])
    with pytest.raises(ValueError, match="mass fills 25 % of the box"):
        initial_state(big)


def test_pysph_kernel_density_is_pysphs():
    """Eq. (2) with PySPH's kernel (quintic spline, support 3h = 0.25 m) on its particles gives
    PySPH's density (summation density, taken at the step's predicted positions: 7e-5 off)."""
    s = read_snapshot(PYSPH_DATA / "taylor_green_00027.hdf5", domain=UNIT_SQUARE)
    f = kernel_fields(s.x, s.v, s.m, 0.25, s.box, kernel="quintic_spline")
    np.testing.assert_allclose(f.rho, s.rho, rtol=2e-4)
    # the same particles in a closed box lose the images across the seam (a corner's 40 %)
    closed = read_snapshot(PYSPH_DATA / "taylor_green_00027.hdf5", domain=UNIT_SQUARE,
                           periodic=False)
    g = kernel_fields(closed.x, closed.v, closed.m, 0.25, closed.box, kernel="quintic_spline")
    assert np.min(g.rho / s.rho) < 0.7


class _Runs:
    """An object whose pickle calls a function: what an unpickler must refuse."""

    def __reduce__(self):
        import os

        return (os.getpid, ())


@pytest.mark.nojit
def test_bad_pysph_files(tmp_path):
    npz = PYSPH_DATA / "taylor_green_00027.npz"
    with pytest.raises(ValueError, match="does not record its domain"):
        read_snapshot(npz)
    with pytest.raises(ValueError, match="did you mean 'fluid'"):
        read_snapshot(npz, domain=UNIT_SQUARE, array="fluids")
    with pytest.raises(ValueError, match="y is not 0 everywhere, but the domain has 1 axes"):
        read_snapshot(npz, domain=[(0.0, 1.0)])
    with pytest.raises(ValueError, match="finite min < max"):
        read_snapshot(npz, domain=[(0.0, 1.0), (1.0, 0.0)])
    with pytest.raises(ValueError, match="lies outside the non-periodic box"):
        read_snapshot(npz, domain=[(0.0, 0.5), (0.0, 1.0)], periodic=False)
    # GIZMO's own may take a domain (its header lacks BOX_LONG_*), but not one they leave
    with pytest.raises(ValueError, match=r"particles reach x1 = 0.0417\d+ m, outside the "
                                         r"periodic box \[0, 0.03\) m; GIZMO's header records"):
        read_snapshot(gizmo_snapshot("snapshot_000.hdf5"), domain=[(0, 0.03), (0, 0.042)])
    # a pickle that would run code is refused, not run
    evil = tmp_path / "evil.npz"
    np.savez(evil, version=2, solver_data=np.array({"t": 0.0}, dtype=object),
             particles=np.array({"fluid": {"arrays": {"x": _Runs()}}}, dtype=object))
    with pytest.raises(ValueError, match="holds more than arrays .*getpid"):
        read_snapshot(evil, domain=UNIT_SQUARE)
    other = tmp_path / "other.npz"
    np.savez(other, data=np.zeros(3))
    with pytest.raises(ValueError, match="a zip file, but not PySPH output"):
        read_snapshot(other, domain=UNIT_SQUARE)
    # PySPH's names holding other things: a ValueError without the path, an AttributeError,
    # or (an array for solver_data) 'without the time t'; now each says what it holds
    fluid = np.array({"fluid": {"arrays": {"x": np.zeros(2)}}}, dtype=object)
    for members, why in [
            ({"version": 2, "solver_data": np.array({"t": "soon"}, dtype=object)},
             "its solver_data's time t is 'soon', not a finite number"),
            ({"version": 2, "solver_data": np.array([0.5])},
             r"its solver_data is not what PySPH writes \(a dict\)"),
            ({"version": "two", "solver_data": np.array({"t": 0.5}, dtype=object)},
             "of unknown format version array\\('two'"),
            ({"version": 2, "solver_data": np.array({"t": 0.5}, dtype=object),
              "particles": np.array({"fluid": [1, 2]}, dtype=object)},
             r"its particles is not what PySPH writes \(a dict of dicts\)")]:
        odd = tmp_path / "odd.npz"
        np.savez(odd, **({"particles": fluid} | members))
        with pytest.raises(ValueError, match=f"^{re.escape(str(odd))}: .*{why}"):
            read_snapshot(odd, domain=UNIT_SQUARE)
    # an HDF5 file with PySPH's groups but without the time
    h5 = tmp_path / "no_time.hdf5"
    with h5py.File(h5, "w") as f:
        f.create_group("solver_data")
        f.create_group("particles/fluid/arrays")["x"] = np.zeros(3)
    with pytest.raises(ValueError, match="without the time t"):
        read_snapshot(h5, domain=UNIT_SQUARE)
    # its particle arrays: several (fluid is taken by default, as PySPH's schemes name it),
    # none, or one without a property the reader needs or with one of another length
    source = PYSPH_DATA / "taylor_green_00027.hdf5"
    fluid = read_snapshot(source, domain=UNIT_SQUARE)

    def changed(change):
        return changed_copy(source, tmp_path / "changed.hdf5", lambda f: change(f["particles"]))

    def solid(particles):                 # a second array, of walls, as a dam break has
        particles.copy("fluid", "solid")

    assert read_snapshot(changed(solid), domain=UNIT_SQUARE).x.tolist() == fluid.x.tolist()
    for change, why in [
            (lambda p: (solid(p), p.move("fluid", "water")),
             "holds the particle arrays solid, water; say which"),
            (lambda p: p.__delitem__("fluid"), "PySPH output without particle arrays"),
            (lambda p: p["fluid/arrays"].__delitem__("x"),
             "particle array 'fluid' lacks the property x"),
            (lambda p: p["fluid/arrays"].__delitem__("u"),
             "particle array 'fluid' lacks the property u"),
            (lambda p: (p["fluid/arrays"].__delitem__("m"),
                        p["fluid/arrays"].create_dataset("m", data=np.ones(143))),
             r"property m of 'fluid' has shape \(143,\), expected \(144,\)")]:
        path = changed(change)
        with pytest.raises(ValueError, match=f"^{re.escape(str(path))}: {why}"):
            read_snapshot(path, domain=UNIT_SQUARE)


@pytest.mark.nojit
def test_a_gizmo_output_under_another_snapshot_file_base_is_a_run(tmp_path, capsys):
    """GIZMO names its snapshots SNAPSHOTFILEBASE_NNN.hdf5 after its parameter file
    (snap_NNN.hdf5, say) and copies that file into its output directory as
    parameters-usedvalues: such a directory is a run to info, analyze, vtk and report as one of
    snapshot_NNN.hdf5 is (they said it was neither a run directory nor a multi-file snapshot).
    Without the parameter file (or where it names a base that no file has) the one base that
    the files share is taken, ours (snapshot) among several; of several others none can be
    chosen, and that is said. A new run there
    does not take GIZMO's files for a run of its own."""
    import shutil

    from molstress.cli import main
    from molstress.commands import snapshot_inputs
    from molstress.io import output_snapshots, run_snapshots
    from molstress.io.gizmo import snapshot_base
    from molstress.simulation import run_files

    out = tmp_path / "output"
    out.mkdir()
    for name in ("snapshot_000.hdf5", "snapshot_002.hdf5"):
        shutil.copy(gizmo_snapshot(name), out / name.replace("snapshot", "snap"))
    (out / "snap_002.0.hdf5").touch()                # a part's name, and not numbered ones:
    (out / "snap_final.hdf5").touch()                # neither is a snapshot of the run
    runs = [out / "snap_000.hdf5", out / "snap_002.hdf5"]
    assert output_snapshots(out) == snapshot_inputs([out]) == runs
    assert run_snapshots(out) == [] and run_files(out) == []
    assert main(["info", str(out)]) == 0
    assert capsys.readouterr().out.splitlines()[1] == (
        "  snapshots: 2, snap_000.hdf5 … snap_002.hdf5, t = 0 … 0.01 s")
    assert main(["vtk", str(out)]) == 0
    assert sorted(p.name for p in (out / "vtk").iterdir()) == [
        "snap_000.vtu", "snap_002.vtu", "snapshots.pvd"]
    shutil.copy(runs[0], out / "ic_000.hdf5")
    with pytest.raises(ValueError, match=r"several runs \(ic_NNN.hdf5, snap_NNN.hdf5\) and no "
                                         r"parameters-usedvalues"):
        output_snapshots(out)
    assert main(["info", str(out)]) == 1
    assert "several runs" in capsys.readouterr().err
    # GIZMO's copy of its parameter file: "Tag value" lines, % starting a comment
    (out / "parameters-usedvalues").write_text(
        "%  GIZMO's parameter file\nOutputDir    output\n"
        "SnapshotFileBase      snap    % the base\nTimeMax  0.01\n")
    assert snapshot_base(out) == "snap" and output_snapshots(out) == runs
    # one that names a base no file has (the files were renamed, say) is passed over
    (out / "parameters-usedvalues").write_text("SnapshotFileBase  snapshot\n")
    (out / "ic_000.hdf5").unlink()
    assert snapshot_base(out) == "snap"
    (out / "parameters-usedvalues").unlink()
    shutil.copy(runs[0], out / "snapshot_000.hdf5")
    assert snapshot_base(out) == "snapshot"


@pytest.mark.nojit
def test_info_of_gizmos_output_says_whether_it_reached_time_max(tmp_path, capsys):
    """info of GIZMO's output directory reads TimeMax from its parameters-usedvalues (in the
    code units that the file gives) and says whether the last snapshot, which GIZMO writes at
    TimeMax as its run ends, has reached it: it said only 'the snapshots of a run'. Without
    the units, or for a comoving run (whose TimeMax is a scale factor), it says what it did."""
    import shutil

    from molstress.cli import main
    from molstress.io.gizmo import time_max

    out = tmp_path / "output"
    out.mkdir()
    for name in ("snapshot_000.hdf5", "snapshot_002.hdf5"):
        shutil.copy(gizmo_snapshot(name), out / name)
    units = "UnitLength_in_cm   100\nUnitVelocity_in_cm_per_s 100   % m/s\n"

    def told(parameters):
        (out / "parameters-usedvalues").write_text(parameters)
        assert main(["info", str(out)]) == 0
        return capsys.readouterr().out.splitlines()

    snapshots = "  snapshots: 2, snapshot_000.hdf5 … snapshot_002.hdf5, t = 0 … 0.01 s"
    assert told(f"TimeMax 0.02\n{units}") == [
        f"{out}: GIZMO's output, TimeMax 0.02 s (its parameters-usedvalues)",
        f"{snapshots}; TimeMax not reached"]
    assert told(f"TimeMax 0.01\n{units}")[1] == f"{snapshots}; TimeMax reached"
    # 0.2 code units of time, each 5 cm / (100 cm/s) = 0.05 s: 0.01 s
    assert told("TimeMax 0.2\nUnitLength_in_cm 5\nUnitVelocity_in_cm_per_s 100\n")[0] == (
        f"{out}: GIZMO's output, TimeMax 0.01 s (its parameters-usedvalues)")
    for other in ("TimeMax 0.02\n", f"TimeMax 1.0\nComovingIntegrationOn 1\n{units}",
                  f"TimeMax soon\n{units}"):
        assert told(other) == [f"{out}: the snapshots of a run (no checkpoint or config.toml)",
                               snapshots]
        assert time_max(out) is None


@pytest.mark.nojit
def test_a_pysph_output_directory_is_a_run(tmp_path, capsys):
    """PySPH's output directory, NAME_NNNNN.hdf5 or .npz numbered by iteration, is a run to
    info (the times from solver_data), analyze and vtk (given the domain, which PySPH does not
    record), as GIZMO's is; report, which needs the fluid and the box, says it takes
    GIZMO-format runs. Before, info took the .hdf5 dumps for GIZMO snapshots without a Header
    (and the .npz for no run)."""
    import shutil

    from molstress.cli import main
    from molstress.io import output_snapshots

    out = tmp_path / "taylor_green_output"
    out.mkdir()
    for k in (27, 0):
        shutil.copy(PYSPH_DATA / "taylor_green_00027.npz", out / f"taylor_green_{k:05d}.npz")
    (out / "taylor_green.info").write_text('{"fname": "taylor_green"}')   # PySPH's, beside
    runs = [out / "taylor_green_00000.npz", out / "taylor_green_00027.npz"]
    assert output_snapshots(out) == runs
    assert main(["info", str(out)]) == 0
    assert capsys.readouterr().out.splitlines()[1] == (
        "  snapshots: 2, taylor_green_00000.npz … taylor_green_00027.npz, t = 0.05 … 0.05 s")
    assert main(["vtk", str(out), "--domain", "0", "1", "0", "1"]) == 0
    assert sorted(p.name for p in (out / "vtk").iterdir()) == [
        "snapshots.pvd", "taylor_green_00000.vtu", "taylor_green_00027.vtu"]
    assert main(["report", str(out)]) == 1
    assert "PySPH output, which records neither its domain nor its fluid" in \
        capsys.readouterr().err
    h5 = tmp_path / "h5"
    h5.mkdir()
    shutil.copy(PYSPH_DATA / "taylor_green_00027.hdf5", h5)
    assert main(["info", str(h5)]) == 0
    assert capsys.readouterr().out.splitlines()[1] == (
        "  snapshots: 1, taylor_green_00027.hdf5, t = 0.05 s")


@pytest.mark.nojit
def test_a_run_directory_lists_its_snapshots_by_number(tmp_path):
    """snapshot_1000 follows snapshot_999 (the names' order would put it first); a multi-file
    snapshot's part and other names are not a run's snapshots."""
    from molstress.io import run_snapshots
    from molstress.io.gizmo import run_snapshot

    for k in (1000, 2, 999, 0):
        run_snapshot(tmp_path, k).touch()
    for name in ("snapshot_002.0.hdf5", "snapshot_final.hdf5", "checkpoint.hdf5"):
        (tmp_path / name).touch()
    assert [p.name for p in run_snapshots(tmp_path)] == [
        "snapshot_000.hdf5", "snapshot_002.hdf5", "snapshot_999.hdf5", "snapshot_1000.hdf5"]


@pytest.mark.nojit
def test_a_time_series_is_read_as_written_and_a_broken_one_is_named(tmp_path):
    """Rows come back as written; a last line without its newline (a row being written, or
    cut off by a crash) is neither read nor kept when a resumed run truncates the file; a
    file that is not our time series is a ValueError that names it and the line."""
    path = tmp_path / "timeseries.csv"
    series = TimeSeriesWriter(path, dim=2)
    rows = [{c: (k if c == "step" else 0.1 * k + j) for j, c in enumerate(columns(2))}
            for k in range(4)]
    for r in rows:
        series.write(r)
    ts = read_timeseries(path)
    assert ts["step"].tolist() == [0, 1, 2, 3]
    np.testing.assert_array_equal(ts["momentum_y"], [r["momentum_y"] for r in rows])
    with open(path, "a") as f:
        f.write("12")                      # the start of step 12's row: no newline yet
    assert read_timeseries(path)["step"].tolist() == [0, 1, 2, 3]
    series.truncate(20)                    # 12 <= 20, but the row is incomplete: dropped
    series.write(rows[3] | {"step": 4})
    assert read_timeseries(path)["step"].tolist() == [0, 1, 2, 3, 4]
    series.truncate(2)
    assert read_timeseries(path)["step"].tolist() == [0, 1, 2]
    good = path.read_text().splitlines(keepends=True)
    for lines, msg in (([], "empty time-series file"),
                       (["garbage\n", "1,2\n"], "not a molstress time series .*'garbage'"),
                       ([good[0], "1,2,3\n"], "line 2 has 3 fields, the header 12"),
                       ([good[0], good[1].replace("0", "x", 1)], "line 2 is not all numbers")):
        bad = tmp_path / "bad.csv"
        bad.write_text("".join(lines))
        with pytest.raises(ValueError, match=f"bad.csv: {msg}"):
            read_timeseries(bad)
    with pytest.raises(ValueError, match="timeseries.csv: the time series of a 2D run"):
        TimeSeriesWriter(path, dim=3).truncate(2)
    assert read_timeseries(path)["step"].tolist() == [0, 1, 2]   # and left as it was


@pytest.mark.nojit
def test_a_truncated_checkpoint_is_named(tmp_path):
    n = 4
    ck = Checkpoint(x3=np.zeros((n, 3)), v3=np.zeros((n, 3)), a3=np.zeros((n, 3)),
                    ab3=np.zeros((n, 3)), rho=np.ones(n), p=np.ones(n), m=np.ones(n),
                    H=np.ones(n), vsig=None, ids=np.arange(n), t=0.5, step=7, counters={},
                    config={"case": "x"})
    path = write_checkpoint(tmp_path / "checkpoint.hdf5", ck)
    back = read_checkpoint(path)
    assert (back.t, back.step, back.config) == (0.5, 7, {"case": "x"})
    data = path.read_bytes()
    path.write_bytes(data[:len(data) // 2])       # a copy or a disk that ran out
    with pytest.raises(ValueError, match="checkpoint.hdf5: unreadable HDF5 file"):
        read_checkpoint(path)


@pytest.mark.nojit
def test_damaged_hdf5_is_an_error_naming_the_file(tmp_path):
    """HDF5 files whose parts cannot be read (a link to nothing, as h5py leaves when a byte of
    the metadata is changed, or to a missing file; a type where a dataset should be; a header's
    unit of 0) fail with a ValueError that names the file, which the CLI prints as one line.
    h5py raises KeyError ('Unable to synchronously open object (component not found)') and
    TypeError for them, and the unit divided by zero: each was a traceback. A KeyError of our
    own code in read_hdf5's block passes as it is. A dataset's fault (NaN in Density) names the
    file once, where it named it twice. A dataset of strings or records is said to be one, where
    numpy's conversion raised a ValueError without the path or a TypeError; so is a header's
    attribute that is not a number, our group's configuration that is not JSON, and a
    checkpoint's t, step or configuration of another type. A checkpoint's arrays of another
    shape or type than a run writes (float32, a scalar, a count that is not the masses'), or
    with values no run leaves (NaN, a mass or H <= 0), are named with the array; a resume from
    them blew up steps later or ran on."""
    from molstress.io.checkpoint import read_head
    from molstress.io.gizmo import snapshot_time
    from molstress.io.hdf5 import read_hdf5

    def damaged(source, change):
        return changed_copy(source, tmp_path / f"damaged{source.suffix}", change)

    gizmo = gizmo_snapshot("snapshot_000.hdf5")
    for change, why in [
            (relink("PartType0/Velocities", h5py.SoftLink("/nowhere")),
             r"unreadable HDF5 file \(Unable to synchronously open object \(component not "
             r"found\)\)"),
            (relink("PartType0/Velocities", h5py.ExternalLink("gone.hdf5", "/v")),
             r"unreadable HDF5 file \(.*can't open file"),
            (relink("PartType0/Density", np.dtype("f8")), "PartType0/Density is not a dataset"),
            (relink("PartType0/Density", np.full(10_000, np.nan)),  # its path was said twice
             "PartType0/Density contains NaN or inf"),
            (relink("PartType0/Masses", np.full(10_000, b"kg")),   # numpy's ValueError
             r"PartType0/Masses holds \|S2, not numbers"),
            (relink("PartType0/Velocities", np.zeros((10_000, 3), "f8, i4")),   # TypeError
             r"PartType0/Velocities holds \[\('f0', '<f8'\), \('f1', '<i4'\)\], not numbers"),
            (lambda f: f["Header"].attrs.modify("UnitLength_In_CGS", 0.0),
             "its Header's UnitLength_In_CGS is 0, not a positive size of a unit")]:
        path = damaged(gizmo, change)
        with pytest.raises(ValueError, match=f"^{re.escape(str(path))}: {why}"):
            read_snapshot(path)

    def header(key, value):
        def change(f):
            f["Header"].attrs[key] = value
        return change

    # a header's attribute that is not a number: ValueError without the path, IndexError
    for change, why, reads in [
            (header("Time", b"soon"), "its Header's Time is 'soon', not a finite number",
             (snapshot_time, read_snapshot)),
            (header("NumFilesPerSnapshot", 1.5), "its Header's NumFilesPerSnapshot is 1.5, not "
             "a whole number", (snapshot_time, read_snapshot)),
            (header("NumPart_ThisFile", np.zeros(0, int)), "its Header's NumPart_ThisFile is "
             r"\[\], not a whole number", (read_snapshot,)),
            (header("BoxSize", np.nan), "its Header's BoxSize is nan", (read_snapshot,))]:
        path = damaged(gizmo, change)
        for read in reads:
            with pytest.raises(ValueError, match=f"^{re.escape(str(path))}: {why}"):
                read(path)
    ours = write_snapshot(tmp_path / "ours.hdf5", Snapshot(
        x=np.array([[0.25, 0.25], [0.75, 0.75]]), v=np.zeros((2, 2)), m=np.ones(2),
        box=Box([1.0, 1.0]), time=0.5, H=np.full(2, 0.4), rho=np.ones(2)))
    path = damaged(ours, unsealed(lambda f: f["molstress"].attrs.modify("config", "{case"),
                                  "molstress"))
    with pytest.raises(ValueError, match=f"^{re.escape(str(path))}: its group molstress is "
                                         "damaged"):
        read_snapshot(path)
    n = 4
    ck = write_checkpoint(tmp_path / "checkpoint.hdf5", Checkpoint(
        x3=np.zeros((n, 3)), v3=np.zeros((n, 3)), a3=np.zeros((n, 3)), ab3=np.zeros((n, 3)),
        rho=np.ones(n), p=np.ones(n), m=np.ones(n), H=np.ones(n), vsig=None,
        ids=np.arange(n), t=0.5, step=7, counters={}, config={"case": "x"}))

    for change, why in [(relink("m", h5py.SoftLink("/nowhere")), "its dataset m is missing"),
                        (unsealed(lambda f: f.attrs.modify("config", "{case")),
                         "its config is not JSON"),
                        (attr("config", "[1]"), "its config is not a JSON object"),
                        (attr("t", b"soon"), "its t is 'soon'"),
                        (attr("step", 7.5), r"its step is 7.5\)")]:
        path = damaged(ck, change)
        for read in (read_head, read_checkpoint):
            with pytest.raises(ValueError, match=f"^{re.escape(str(path))}: a damaged "
                                                 f"checkpoint \\({why}"):
                read(path)

    # arrays of another shape or type than write_checkpoint's, or values no run leaves: a
    # resume from them failed steps later (a blow-up) or ran on (float32, a scalar rho)
    for change, why in [(relink("x3", np.zeros((n, 2))), r"its x3 has shape \(4, 2\), expected "
                         r"\(4, 3\)"),
                        (relink("rho", np.ones(n - 1)), r"its rho has shape \(3,\), expected"),
                        (relink("m", np.ones(n + 1)), r"its x3 has shape \(4, 3\), expected "
                         r"\(5, 3\)"),
                        (relink("p", 1.0), r"its p has shape \(\), expected \(4,\)"),
                        (relink("rho", np.ones(n, "f4")), "its rho holds float32, not float64"),
                        (relink("H", np.ones(n, "i8")), "its H holds int64, not float64"),
                        (relink("v3", np.full((n, 3), b"v")), r"its v3 holds \|S1, not float64"),
                        (relink("ids", np.arange(n) + 0.5), "its ids holds float64, not integers"),
                        (relink("m", np.array([1.0, 1.0, -1.0, 1.0])),
                         r"its m is not a finite number > 0 at particle 2: -1.0\)"),
                        (relink("H", np.zeros(n)),
                         "its H is not a finite number > 0 at particle 0"),
                        (relink("a3", np.array([[0, 0, 0], [0, np.inf, 0]] * 2)),
                         r"its a3 is not finite at particle 1: \[0.0, inf, 0.0\]"),
                        (relink("vsig", np.ones(n - 1)), r"its vsig has shape \(3,\)")]:
        path = damaged(ck, change)
        with pytest.raises(ValueError, match=f"^{re.escape(str(path))}: a damaged "
                                             f"checkpoint \\({why}"):
            read_checkpoint(path)
    for m in (1.0, np.ones((n, 1)), np.zeros(0)):
        path = damaged(ck, relink("m", m))
        with pytest.raises(ValueError, match=r"a damaged checkpoint \(its m has shape \(.*\), "
                                             r"not \(N,\) with N > 0\)"):
            read_head(path)
    path = damaged(ck, relink("rho", np.ones(n, ">f8")))        # another byte order is the same
    assert read_checkpoint(path).rho.dtype == np.float64
    path = damaged(PYSPH_DATA / "taylor_green_00027.hdf5",
                   relink("particles/fluid", h5py.SoftLink("/nowhere")))
    with pytest.raises(ValueError, match="particles/fluid has no group arrays"):
        read_snapshot(path, domain=UNIT_SQUARE)
    path = damaged(PYSPH_DATA / "taylor_green_00027.hdf5", relink(
        "particles/fluid/arrays/rho", np.full(144, b"dense")))
    with pytest.raises(ValueError, match=r"property rho of 'fluid' holds \|S5, not numbers"):
        read_snapshot(path, domain=UNIT_SQUARE)
    with pytest.raises(KeyError, match="ours"), read_hdf5(gizmo):
        raise KeyError("ours")


@pytest.mark.nojit
def test_a_changed_data_byte_fails_the_checksum(tmp_path):
    """Every dataset we write carries HDF5's Fletcher-32 checksum (``io.hdf5.put``), so a byte
    changed in its data, where the metadata stay whole and HDF5 read the changed number as
    written, is a ValueError naming the file and the dataset: a checkpoint (a resume went on
    from it) and a snapshot; so is a compressed chunk of PySPH's output that no longer
    decompresses. Each byte is changed inside a data chunk (HDF5's own offset of it), not in
    metadata, which can crash HDF5 (see the test above). The chunks are rows of equal length,
    so the last one pads the dataset by less than a row a chunk: chunks of 43,690 rows (1 MiB)
    padded the last of a 336² snapshot's vectors by 18,174 rows, the file by 10 %.
    A checkpoint's attributes (t, step, the config) carry a CRC-32 of their own
    (``io.hdf5.seal``): a changed digit of t or of the config's ν had been resumed from. Its
    strings are of fixed length, stored in the attribute, so their bytes are changed too. So
    do a snapshot's Header and molstress group: a changed digit of its Time was read as
    written. Files without the sums (older versions') read as before."""
    import json
    import shutil

    from molstress.io.checkpoint import read_head
    from molstress.io.gizmo import snapshot_time

    CONFIG = {"case": "x", "fluid": {"nu": 1e-6}}

    def flipped(source, offset, bit=0x01):
        """A copy of ``source`` with one bit of its byte at ``offset`` changed."""
        path = tmp_path / f"flipped{source.suffix}"
        data = bytearray(source.read_bytes())
        data[offset] ^= bit
        path.write_bytes(bytes(data))
        return path

    def in_chunk(source, name, chunk=0, at=17):
        """The offset of byte ``at`` of the dataset's ``chunk``, in its data."""
        with h5py.File(source) as f:
            return f[name].id.get_chunk_info(chunk).byte_offset + at

    def refused(source, offset, what, reads):
        """ν's 1e-06 becomes 5e-06, t 0.4321 becomes 0.4946: valid values, not the run's."""
        path = flipped(source, offset, bit=0x04)
        for read in reads:
            with pytest.raises(ValueError, match=f"^{re.escape(str(path))}: a damaged {what} "
                                                 r"\(its attributes do not match their "
                                                 "checksum"):
                read(path)
        return path

    n = 60_000                      # 1.4 MB vectors: two chunks
    rng = np.random.default_rng(3)
    ck = write_checkpoint(tmp_path / "checkpoint.hdf5", Checkpoint(
        x3=rng.random((n, 3)), v3=np.zeros((n, 3)), a3=np.zeros((n, 3)), ab3=np.zeros((n, 3)),
        rho=np.ones(n), p=np.ones(n), m=np.ones(n), H=np.ones(n), vsig=np.ones(n),
        ids=np.arange(n), t=0.4321, step=7, counters={}, config=CONFIG))
    snap = write_snapshot(tmp_path / "snapshot_000.hdf5", Snapshot(
        x=rng.random((n, 2)), v=np.zeros((n, 2)), m=np.ones(n), box=Box([1.0, 1.0]),
        time=0.4321, H=np.full(n, 0.01), rho=np.ones(n), p=np.ones(n), a=np.zeros((n, 2)),
        config=CONFIG))
    for path, group in ((ck, "/"), (snap, "PartType0")):
        with h5py.File(path) as f:
            for ds in f[group].values():
                chunks = ds.id.get_num_chunks()
                row = ds.dtype.itemsize * int(np.prod(ds.shape[1:]))
                assert ds.fletcher32 and chunks == (2 if ds.ndim == 2 else 1)
                assert ds.id.get_storage_size() < ds.nbytes + chunks * (4 + row)
    for name in ("x3", "ids", "vsig"):
        path = flipped(ck, in_chunk(ck, name))
        with pytest.raises(ValueError, match=f"^{re.escape(str(path))}: a damaged checkpoint "
                                             rf"\(its {name} fails HDF5's checksum"):
            read_checkpoint(path)
    with h5py.File(ck) as f:
        assert np.array_equal(read_checkpoint(ck).x3, f["x3"][()])     # the unchanged file
    # the attributes: a digit of the config's ν or of t, changed in the file's bytes (the
    # strings are stored at their fixed length, in the attribute itself), or t set by h5py
    data, t = ck.read_bytes(), np.float64(0.4321).tobytes()
    assert data.count(b'"nu": 1e-06') == data.count(t) == 1
    for offset in (data.find(b'"nu": 1e-06') + 6, data.find(t) + 6):
        path = refused(ck, offset, "checkpoint", (read_head, read_checkpoint))
    shutil.copy(ck, path)
    with h5py.File(path, "r+") as f:
        f.attrs["t"] = 0.25
    with pytest.raises(ValueError, match="do not match their checksum"):
        read_head(path)
    # an older version's checkpoint (variable-length strings, no checksum) reads as before
    with h5py.File(path, "r+") as f:
        for key in ("format", "counters", "config"):
            f.attrs[key] = f.attrs[key].decode()
        f.attrs["t"] = 0.4321
        del f.attrs["checksum"]
        assert h5py.check_string_dtype(f.attrs.get_id("config").dtype).length is None
    old, new = read_checkpoint(path), read_checkpoint(ck)
    assert (old.t, old.step, old.config, old.counters) == (new.t, new.step, new.config,
                                                           new.counters) == (0.4321, 7, CONFIG, {})
    path = flipped(snap, in_chunk(snap, "PartType0/Velocities", chunk=1))
    with pytest.raises(ValueError, match=f"^{re.escape(str(path))}: a damaged snapshot \\(its "
                                         "PartType0/Velocities fails HDF5's checksum"):
        read_snapshot(path)
    # a snapshot's Header and molstress group: the Time's bytes changed, the config by h5py
    data = snap.read_bytes()
    assert data.count(t) == 1
    path = refused(snap, data.find(t) + 6, "snapshot", (read_snapshot, snapshot_time))
    shutil.copy(snap, path)
    with h5py.File(path, "r+") as f:
        f["molstress"].attrs["config"] = json.dumps({"case": "x", "fluid": {"nu": 5e-6}})
    with pytest.raises(ValueError, match="do not match their checksum"):
        read_snapshot(path)
    with h5py.File(path, "r+") as f:         # an older version's snapshot, without the sum
        del f["molstress"].attrs["checksum"]
    assert read_snapshot(path).config["fluid"]["nu"] == 5e-6
    assert (read_snapshot(snap).time, read_snapshot(snap).config) == (0.4321, CONFIG)
    pysph = tmp_path / "taylor_green_00027.hdf5"
    shutil.copy(PYSPH_DATA / pysph.name, pysph)
    pysph.chmod(0o644)
    with h5py.File(pysph, "r+") as f:                # as PySPH's compress_output writes it
        u = f["particles/fluid/arrays/u"][()]
        del f["particles/fluid/arrays/u"]
        f.create_dataset("particles/fluid/arrays/u", data=u, compression="gzip")
    assert np.array_equal(read_snapshot(pysph, domain=UNIT_SQUARE).v[:, 0], u)
    path = flipped(pysph, in_chunk(pysph, "particles/fluid/arrays/u", at=8))
    with pytest.raises(ValueError, match=f"^{re.escape(str(path))}: a damaged PySPH output "
                                         r"\(its particles/fluid/arrays/u fails"):
        read_snapshot(path, domain=UNIT_SQUARE)


def test_a_byte_changed_anywhere_in_pysphs_npz_is_an_error_naming_it(tmp_path):
    """PySPH's .npz with one byte changed anywhere (a bad copy, a failing disk), every byte in
    turn, is read as it was or fails with a ValueError that names it. zipfile raised
    BadZipFile (the CRC, checked only at a member's end), NotImplementedError (the compression
    method) or an OSError without the path (an offset beyond the file), and the unpickler read
    the garbage before the CRC was checked. zipfile is Python, so no byte can crash the
    process, as HDF5's C library can (a byte of a variable-length string attribute, say):
    this is why the HDF5 files are damaged by hand above rather than byte by byte."""
    from molstress.io import pysph

    data = (PYSPH_DATA / "taylor_green_00027.npz").read_bytes()
    path = tmp_path / "damaged.npz"
    failed = 0
    for offset in range(len(data)):
        damaged = bytearray(data)
        damaged[offset] ^= 0xFF
        path.write_bytes(damaged)
        try:
            pysph.read_time(path)
            read_snapshot(path, domain=UNIT_SQUARE)
        except ValueError as exc:
            assert str(exc).startswith(f"{path}: "), (offset, str(exc))
            failed += 1
    assert failed > 0.9 * len(data)      # the CRC covers the members; the headers' dates not


@pytest.mark.nojit
def test_info_reads_a_checkpoints_head_not_its_particles(tmp_path, capsys):
    """info of a run takes t, step, N and the configuration from its checkpoint without its
    particles: one of 10¹² particles (datasets never written, which HDF5 stores as nothing)
    is described at once, where reading them failed (144 TB); the head is the whole read's."""
    from molstress.cli import main
    from molstress.io.checkpoint import ARRAYS, OPTIONAL, Head, read_head
    from molstress.simulation import CHECKPOINT

    cfg = config.load("taylor-green").as_dict()
    n = 4
    small = write_checkpoint(tmp_path / "small.hdf5", Checkpoint(
        x3=np.zeros((n, 3)), v3=np.zeros((n, 3)), a3=np.zeros((n, 3)), ab3=np.zeros((n, 3)),
        rho=np.ones(n), p=np.ones(n), m=np.ones(n), H=np.ones(n), vsig=None,
        ids=np.arange(n), t=0.5, step=7, counters={}, config=cfg))
    whole = read_checkpoint(small)
    assert read_head(small) == Head(whole.t, whole.step, n, whole.config)
    big, n = tmp_path / "run", 10**12
    big.mkdir()
    with h5py.File(small) as f, h5py.File(big / CHECKPOINT, "w") as g:
        g.attrs.update(f.attrs)
        for name in ARRAYS + OPTIONAL:
            g.create_dataset(name, shape=(n, 3) if name.endswith("3") else (n,), dtype="f8")
    assert (big / CHECKPOINT).stat().st_size < 100_000
    assert main(["info", str(big)]) == 0
    assert "checkpoint: t = 0.5 s, step 7, 1000000000000 particles" in capsys.readouterr().out


@pytest.mark.nojit
def test_info_of_a_run_with_damaged_files_describes_the_rest(tmp_path, snap, capsys):
    """A run whose checkpoint, time series or any snapshot is damaged (a copy cut short, a
    disk that ran out) is described from the files that are whole, where info used to stop at
    the first damaged one; each damaged file is an error line on stderr, with its fault, and
    the status is 1. A snapshot between the first and the last is read too (only those two
    were, and a damaged one between them was not found). Of several paths, each that cannot
    be described at all is an error line, the others are described."""
    from molstress.cli import main
    from molstress.simulation import CHECKPOINT, TIMESERIES

    run = tmp_path / "run"
    n = snap.n
    write_checkpoint(run / CHECKPOINT, Checkpoint(
        x3=np.zeros((n, 3)), v3=np.zeros((n, 3)), a3=np.zeros((n, 3)), ab3=np.zeros((n, 3)),
        rho=np.ones(n), p=np.ones(n), m=np.ones(n), H=np.ones(n), vsig=None,
        ids=np.arange(n), t=1.25, step=7, counters={}, config=config.load("taylor-green",
                                                                          new=False).as_dict()))
    series = TimeSeriesWriter(run / TIMESERIES, dim=2)
    series.write(dict.fromkeys(columns(2), 0) | {"step": 0})
    for k, t in enumerate((0.0, 0.5, 1.25)):
        write_snapshot(run / f"snapshot_00{k}.hdf5", replace(snap, time=t))

    def told(status):
        """info's lines (less the checkpoint's age) and error lines, with its status."""
        assert main(["info", str(run)]) == status
        out, err = capsys.readouterr()
        return [re.sub(r"written \S+ min ago", "written", line) for line in out.splitlines()], \
            err.splitlines()

    whole, err = told(0)
    assert len(whole) == 4 and err == []
    assert whole[-1] == "  snapshots: 3, snapshot_000.hdf5 … snapshot_002.hdf5, t = 0 … 1.25 s"

    def cut(path):
        data = path.read_bytes()
        path.write_bytes(data[:len(data) // 2])

    cut(run / "snapshot_001.hdf5")
    out, err = told(1)
    assert out == whole
    assert len(err) == 1
    assert err[0].startswith(f"molstress: error: {run / 'snapshot_001.hdf5'}: unreadable HDF5 "
                             f"file")
    cut(run / "snapshot_002.hdf5")
    out, err = told(1)
    assert out == whole[:-1] + [
        "  snapshots: 3, snapshot_000.hdf5 … snapshot_002.hdf5, t = 0 … ? s"]
    assert len(err) == 2
    assert err[1].startswith(f"molstress: error: {run / 'snapshot_002.hdf5'}: unreadable HDF5 "
                             f"file")
    cut(run / CHECKPOINT)
    (run / TIMESERIES).write_text("step,t\n0,0\n")
    out, err = told(1)
    assert out == [f"{run}: a run (no readable checkpoint or config.toml)",
                   whole[-1].replace("1.25 s", "? s")]
    assert len(err) == 4
    assert err[0].startswith(f"molstress: error: {run / CHECKPOINT}: unreadable HDF5 file")
    assert err[1].startswith(f"molstress: error: {run / TIMESERIES}: ")
    assert err[2].startswith(f"molstress: error: {run / 'snapshot_001.hdf5'}: ")
    assert err[3].startswith(f"molstress: error: {run / 'snapshot_002.hdf5'}: ")
    good = write_snapshot(tmp_path / "good.hdf5", snap)
    assert main(["info", str(tmp_path / "missing.hdf5"), str(good)]) == 1
    out, err = capsys.readouterr()
    assert out.splitlines()[0].startswith(f"{good}: molstress snapshot, t = 1.25 s")
    assert err.splitlines() == [f"molstress: error: {tmp_path / 'missing.hdf5'}: no such file"]
