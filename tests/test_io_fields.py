"""The analysis' fields.hdf5 (io.fields): read back as written, in 1-3 D; described by info;
refused, naming the file and the part, where it is not what write_fields writes."""

import dataclasses
import re

import h5py
import numpy as np
import pytest

from molstress import Box
from molstress.analysis import kernel_fields, principal_stresses
from molstress.cli import main
from molstress.io import (FieldsFile, Snapshot, read_fields, read_snapshot, write_fields,
                          write_snapshot)
from molstress.io.checkpoint import Checkpoint, write_checkpoint

from .conftest import attr, changed_copy, random_set, relink

pytestmark = pytest.mark.nojit

META = {"snapshot": "runs/x/snapshot_003.hdf5", "time": 0.75, "H": "constant H = 0.3 m"}


def analysed(rng, dim, accelerations=True, n=60):
    """Fields and principal stresses of a random set in a periodic box (unequal masses, with
    particle accelerations, so that a_avg is written too)."""
    x, v, m, box = random_set(rng, n, dim)
    a = rng.normal(size=x.shape) if accelerations else None
    f = kernel_fields(x, v, m, 0.3, box, a=a)
    return f, principal_stresses(f.tau)


def assert_same(read: FieldsFile, f, pr, meta):
    for field in dataclasses.fields(f):
        got, want = getattr(read.fields, field.name), getattr(f, field.name)
        if isinstance(want, np.ndarray):
            assert got.dtype == np.float64
            np.testing.assert_array_equal(got, want, err_msg=field.name)   # bit for bit
        else:
            assert got == want, field.name            # kernel, box (lengths and periodic)
    np.testing.assert_array_equal(read.principal.values, pr.values)
    np.testing.assert_array_equal(read.principal.directions, pr.directions)
    assert read.meta == meta


@pytest.mark.parametrize("dim", [1, 2, 3])
def test_fields_read_back_as_written(tmp_path, rng, dim):
    """Every array bit for bit, in every dimension, with a_avg and without; the box (an open
    axis too), the kernel and the record; and of its folder, the same. A file written before
    the format and checksum attributes (the first version's) reads the same."""
    f, pr = analysed(rng, dim)
    path = write_fields(tmp_path / "fields.hdf5", f, pr, meta=META)
    assert_same(read_fields(path), f, pr, META)
    assert_same(read_fields(tmp_path), f, pr, META)
    g, gp = analysed(rng, dim, accelerations=False)
    g = dataclasses.replace(g, box=Box(g.box.lengths, periodic=[True] * (dim - 1) + [False]))
    assert_same(read_fields(write_fields(tmp_path / "g.hdf5", g, gp)), g, gp, {})
    with h5py.File(path, "r+") as h:
        del h.attrs["format"], h.attrs["checksum"]
    assert_same(read_fields(path), f, pr, META)


def damaged(source, tmp_path, change):
    return changed_copy(source, tmp_path / "damaged.hdf5", change)


def test_a_file_that_is_not_as_written_is_named_with_its_part(tmp_path, rng):
    """Another file given for fields (none, a folder, not HDF5, a snapshot, a checkpoint, a
    later format) and a fields file whose attributes changed after they were written (the
    CRC-32), whose data changed (Fletcher-32), or, without the checksum, whose parts are not
    write_fields': the box, kernel and record, an array missing, of another shape or type,
    not finite, an H or rho <= 0, a point outside the box. Each is a ValueError that names
    the file and what is wrong, where reading them gave a KeyError, arrays of another shape
    than the fields' (which fail in the user's code) or NaN passed on."""
    n, dim = 60, 2
    f, pr = analysed(rng, dim, n=n)
    good = write_fields(tmp_path / "fields.hdf5", f, pr, meta=META)
    snap = write_snapshot(tmp_path / "snap.hdf5", Snapshot(
        x=f.points, v=f.U, m=np.ones(n), box=f.box, H=f.H, rho=f.rho))
    ck = write_checkpoint(tmp_path / "checkpoint.hdf5", Checkpoint(
        x3=np.zeros((n, 3)), v3=np.zeros((n, 3)), a3=np.zeros((n, 3)), ab3=np.zeros((n, 3)),
        rho=np.ones(n), p=np.ones(n), m=np.ones(n), H=np.ones(n), vsig=None,
        ids=np.arange(n), t=0.5, step=7, counters={}, config={"case": "x"}))
    text = tmp_path / "notes.hdf5"
    text.write_text("fields\n")
    (tmp_path / "empty").mkdir()
    for path, why in [(tmp_path / "none.hdf5", "no fields file there"),
                      (tmp_path / "empty", "no fields file there"),
                      (text, "not an HDF5 file, so not a fields file"),
                      (snap, "not a molstress fields file"),
                      (ck, "not a molstress fields file")]:
        with pytest.raises(ValueError, match=f"^{re.escape(str(path))}: {why}"):
            read_fields(path)

    def refused(change, why):
        path = damaged(good, tmp_path, change)
        with pytest.raises(ValueError, match=f"^{re.escape(str(path))}: {why}"):
            read_fields(path)

    refused(lambda h: h.attrs.modify("format", "molstress-fields-9"),
            "a damaged fields file \\(its attributes do not match their checksum")
    refused(attr("format", "molstress-fields-9"), "fields file format 'molstress-fields-9' of "
            "another molstress version; this one reads 'molstress-fields-1'")
    for key, value in [("box_lengths", [0.5, 0.5]), ("kernel", "cubic_spline"),
                       ("meta", '{"time": 0.5}')]:       # valid values, not the analysis'
        refused(lambda h, key=key, value=value: h.attrs.modify(key, value),
                "a damaged fields file \\(its attributes do not match their checksum")
    # a byte of tau's data (its first chunk's 17th): HDF5 reads the changed number as written
    with h5py.File(good) as h:
        offset = h["tau"].id.get_chunk_info(0).byte_offset + 17
    data = bytearray(good.read_bytes())
    data[offset] ^= 0x01
    flipped = tmp_path / "flipped.hdf5"
    flipped.write_bytes(bytes(data))
    with pytest.raises(ValueError, match=f"^{re.escape(str(flipped))}: a damaged fields file "
                                         r"\(its tau fails HDF5's checksum"):
        read_fields(flipped)
    for change, why in [
            (attr("dim", 4), "its dim is 4, not 1, 2 or 3"),
            (attr("dim", None), "its dim is None"),
            (attr("box_lengths", [0.5]), r"its box_lengths are \[0.5\], not 2 lengths > 0"),
            (attr("box_lengths", [0.5, -1.0]), r"its box_lengths are \[0.5, -1.0\]"),
            (attr("periodic", np.array([1, 2], np.int8)), r"its periodic is \[1, 2\], not 2 flags"),
            (attr("kernel", None), "its kernel is not a name"),
            (attr("meta", "{time"), "its meta is not a JSON object"),
            (attr("meta", "[1]"), "its meta is not a JSON object"),
            (relink("points", None), r"its points are missing, or not \(n, dim\)"),
            (relink("points", np.zeros(n)), r"its points are missing, or not \(n, dim\)"),
            (relink("tau", None), "its dataset tau is missing"),
            (relink("tau", np.zeros((n, 3, 3))), r"its tau has shape \(60, 3, 3\), expected "
             r"\(60, 2, 2\)"),
            (relink("rho", np.ones(n - 1)), r"its rho has shape \(59,\), expected \(60,\)"),
            (relink("a_avg", np.zeros((n, 3))), r"its a_avg has shape \(60, 3\)"),
            (relink("U", f.U.astype("f4")), "its U holds float32, not float64"),
            (relink("n_eff", np.full(n, b"x")), r"its n_eff holds \|S1, not float64"),
            (relink("div_tau", np.where(np.arange(2 * n).reshape(n, 2) == 9, np.nan, 0.0)),
             r"its div_tau is not finite at point 4: \[0.0, nan\]"),
            (relink("H", np.where(np.arange(n) == 3, 0.0, 0.3)),
             "its H is not a finite number > 0 at point 3: 0.0"),
            (relink("rho", -f.rho), "its rho is not a finite number > 0 at point 0"),
            (relink("points", np.where(np.arange(2 * n).reshape(n, 2) == 5, 9.0, f.points)),
             r"its point 2, \[.*, 9.0\] m, lies outside its Box\(lengths=\[1.0, 1.1\]")]:
        refused(change, f"a damaged fields file \\({why}")
    # another byte order is the same numbers
    path = damaged(good, tmp_path, relink("tau", f.tau.astype(">f8")))
    np.testing.assert_array_equal(read_fields(path).fields.tau, f.tau)


def test_info_describes_an_analysis_and_a_snapshot_reader_names_it(tmp_path, rng, capsys):
    """info of a fields file, or of analyze's output folder, gives what was analysed, its box,
    kernel and H, the fields it holds and their ranges (those of the principal stresses are
    the arrays' own); where it said 'not a GIZMO snapshot (needs the groups Header and
    PartType0)'. Given where a snapshot should be (analyze, vtk), it is named as what it is,
    where the message said only what it is not; a damaged one is an error line of info."""
    f, pr = analysed(rng, 2)
    out = tmp_path / "snap_analysis"
    out.mkdir()
    path = write_fields(out / "fields.hdf5", f, pr, meta=META)
    for given in (path, out):
        assert main(["info", str(given)]) == 0
        lines = capsys.readouterr().out.splitlines()
        assert lines[0] == (f"{path}: kernel-element fields of runs/x/snapshot_003.hdf5, "
                            "t = 0.75 s, 60 points, dim 2, box 1 x 1.1 m (periodic)")
        assert lines[1] == "  kernel wendland_c4, constant H = 0.3 m"
        assert lines[2] == ("  fields: H, rho, momentum, U, grad_U, tau, div_tau, "
                            "spherical_force, n_eff, tau_principal, tau_directions, a_avg, "
                            "vorticity")
        assert lines[3].startswith(f"  rho {f.rho.min():.4g} … {f.rho.max():.4g} kg/m^2; |U| ")
        assert lines[4] == (f"  tau_I {pr.values[:, 0].min():.4g} … {pr.values[:, 0].max():.4g}"
                            f" Pa m; tau_II {pr.values[:, 1].min():.4g} … "
                            f"{pr.values[:, 1].max():.4g} Pa m")
    for command in (["analyze", str(path), "--out", str(tmp_path / "a")],
                    ["vtk", str(path)], ["vtk", str(out)]):
        assert main(command) == 1
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and "a kernel-element analysis (molstress analyze's " \
            "fields), not a snapshot: molstress info describes it" in err
    with pytest.raises(ValueError, match="not a snapshot: molstress info describes it"):
        read_snapshot(path)
    bad = damaged(path, tmp_path, relink("tau", None))
    assert main(["info", str(bad), str(path)]) == 1
    captured = capsys.readouterr()
    assert captured.err == (f"molstress: error: {bad}: a damaged fields file (its dataset tau "
                            "is missing)\n")
    assert captured.out.startswith(f"{path}: kernel-element fields")
