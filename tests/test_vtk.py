"""VTK output (``io.vtk``): what VTK's own reader, the one ParaView uses, gets from our files."""

import xml.etree.ElementTree as ET

import numpy as np
import pytest
from vtkmodules import vtkIOXML as vtk_xml
from vtkmodules.util.numpy_support import vtk_to_numpy
from vtkmodules.vtkCommonExecutionModel import vtkStreamingDemandDrivenPipeline

from molstress import Box
from molstress.analysis import kernel_fields, principal_stresses
from molstress.cli import main
from molstress.io import Snapshot, read_snapshot, write_fields_vtu, write_snapshot, write_vtu
from molstress.io.vtk import VTK_VERTEX, snapshot_point_data

from .conftest import PYSPH_DATA, gizmo_snapshot, random_set


def read_vtu(path):
    """(points (N, 3), {name: (N, ncomp) array}, {field name: array}, time steps) as VTK reads
    the file."""
    r = vtk_xml.vtkXMLUnstructuredGridReader()
    r.SetFileName(str(path))
    r.Update()
    assert r.GetErrorCode() == 0
    g = r.GetOutput()
    n = g.GetNumberOfPoints()
    assert g.GetNumberOfCells() == n
    assert all(g.GetCellType(c) == VTK_VERTEX for c in range(n))
    cells = vtk_to_numpy(g.GetCells().GetConnectivityArray())
    np.testing.assert_array_equal(cells, np.arange(n))
    pd, fd = g.GetPointData(), g.GetFieldData()
    point = {pd.GetArrayName(i): vtk_to_numpy(pd.GetArray(i)).reshape(n, -1)
             for i in range(pd.GetNumberOfArrays())}
    field = {fd.GetArrayName(i): vtk_to_numpy(fd.GetArray(i))
             for i in range(fd.GetNumberOfArrays())}
    steps = r.GetOutputInformation(0).Get(vtkStreamingDemandDrivenPipeline.TIME_STEPS())
    return vtk_to_numpy(g.GetPoints().GetData()), point, field, steps


def padded(a, n, dim):
    """a (n,), (n, dim) or (n, dim, dim) as the file should hold it: (n, 1), (n, 3), (n, 9)."""
    if a.ndim == 1:
        return a[:, None]
    if a.ndim == 2:
        return np.pad(a, ((0, 0), (0, 3 - dim)))
    return np.pad(a, ((0, 0), (0, 3 - dim), (0, 3 - dim))).reshape(n, 9)


@pytest.mark.nojit
@pytest.mark.parametrize("dim", [1, 2, 3])
def test_vtk_reads_back_a_snapshot_bit_for_bit(tmp_path, rng, dim):
    x, v, m, box = random_set(rng, 40, dim, periodic=[True, False, True][:dim])
    snap = Snapshot(x=x, v=v, m=m, box=box, time=0.375, H=rng.uniform(0.2, 0.3, 40),
                    rho=rng.uniform(900, 1100, 40), p=rng.normal(size=40),
                    a=rng.normal(size=(40, dim)), ids=np.arange(7, 47, dtype=np.uint64))
    data = snapshot_point_data(snap)
    assert sorted(data) == ["H", "a", "id", "m", "p", "rho", "v"]
    pts, point, field, steps = read_vtu(write_vtu(tmp_path / "s.vtu", x, box, data, time=0.375))
    np.testing.assert_array_equal(pts, padded(x, 40, dim))
    assert sorted(point) == sorted(data)
    for name, a in data.items():
        np.testing.assert_array_equal(point[name], padded(np.asarray(a), 40, dim), err_msg=name)
    assert point["id"].dtype == np.uint64 and point["v"].shape == (40, 3)
    assert steps == (0.375,) and field["TimeValue"].tolist() == [0.375]
    np.testing.assert_array_equal(field["box_lengths"], box.lengths)
    np.testing.assert_array_equal(field["periodic"], box.periodic)


def test_fields_vtu_keeps_each_principal_stress_with_its_direction(tmp_path, rng):
    """The analysis in ParaView's hands: the 3D kernel fields of a random set read back as
    written, and from the file alone tau t_k = tau_k t_k (Eq. 21) with tau_I >= tau_II >=
    tau_III and orthonormal t_k, which a direction stored as a row rather than a column of the
    eigenvector matrix, or paired with another eigenvalue, would fail."""
    x, v, m, box = random_set(rng, 300, 3)
    f = kernel_fields(x, v, m, 0.45, box)
    pr = principal_stresses(f.tau)
    _, point, _, steps = read_vtu(write_fields_vtu(tmp_path / "f.vtu", f, pr, time=2.5))
    assert steps == (2.5,)
    for name in ("rho", "U", "grad_U", "tau", "div_tau", "spherical_force", "n_eff", "H"):
        np.testing.assert_array_equal(point[name], padded(getattr(f, name), 300, 3), err_msg=name)
    tau = point["tau"].reshape(-1, 3, 3)
    np.testing.assert_array_equal(tau, np.swapaxes(tau, 1, 2))
    lam = np.stack([point[f"tau_{k}"][:, 0] for k in ("I", "II", "III")], axis=1)
    t = np.stack([point[f"t_{k}"] for k in ("I", "II", "III")], axis=2)  # columns t_k
    assert np.all(lam[:, 0] >= lam[:, 1]) and np.all(lam[:, 1] >= lam[:, 2])
    scale = np.abs(lam).max()
    np.testing.assert_allclose(tau @ t, t * lam[:, None, :], atol=1e-12 * scale)
    np.testing.assert_allclose(np.swapaxes(t, 1, 2) @ t, np.broadcast_to(np.eye(3), tau.shape),
                               atol=1e-12)


def test_the_vtk_command_converts_a_run_directory(tmp_path, capsys, rng):
    x, v, m, box = random_set(rng, 30, 2)
    run = tmp_path / "run"
    for k, t in enumerate((0.0, 0.5, 1.0)):
        write_snapshot(run / f"snapshot_{k:03d}.hdf5", Snapshot(x=x, v=(1 + k) * v, m=m, box=box,
                                                                time=t, H=0.3, rho=1.0))
    write_snapshot(run / "checkpoint.hdf5", Snapshot(x=x, v=v, m=m, box=box, H=0.3, rho=1.0))
    assert main(["vtk", str(run)]) == 0
    assert "3 snapshot(s) as .vtu" in capsys.readouterr().out
    pvd = ET.parse(run / "vtk" / "snapshots.pvd").getroot()
    assert pvd.get("type") == "Collection"
    sets = pvd.find("Collection").findall("DataSet")
    assert [float(d.get("timestep")) for d in sets] == [0.0, 0.5, 1.0]
    for k, d in enumerate(sets):
        assert d.get("file") == f"snapshot_{k:03d}.vtu"   # relative to the collection
        _, point, _, steps = read_vtu(run / "vtk" / d.get("file"))
        assert steps == (0.5 * k,)
        np.testing.assert_array_equal(point["v"][:, :2], (1 + k) * v)
    assert not (run / "vtk" / "checkpoint.vtu").exists()
    # a damaged snapshot (a copy cut short) is said before any is converted: the others
    # were written without the collection that names them (and analysed, for analyze)
    data = (run / "snapshot_002.hdf5").read_bytes()
    (run / "snapshot_002.hdf5").write_bytes(data[:len(data) // 2])
    for command in ("vtk", "analyze"):                   # analyze: none of them is analysed
        assert main([command, str(run), "--out", str(tmp_path / "cut")]) == 1
        assert "snapshot_002.hdf5: unreadable HDF5 file" in capsys.readouterr().err
        assert not (tmp_path / "cut").exists()


def test_the_vtk_command_reads_gizmo_and_pysph_output(tmp_path, capsys):
    out = tmp_path / "out"
    gizmo = gizmo_snapshot("snapshot_002.hdf5")
    pysph = PYSPH_DATA / "taylor_green_00027.hdf5"
    assert main(["vtk", str(gizmo), "--out", str(out)]) == 0
    snap = read_snapshot(gizmo)
    pts, point, _, steps = read_vtu(out / "snapshot_002.vtu")
    np.testing.assert_array_equal(pts[:, :2], snap.x)
    np.testing.assert_array_equal(point["id"][:, 0], snap.ids)
    assert steps == (snap.time,)
    assert main(["vtk", str(pysph), "--domain", "0", "1", "0", "1", "--out", str(out)]) == 0
    snap = read_snapshot(pysph, domain=[(0, 1), (0, 1)])
    pts, point, _, _ = read_vtu(out / "taylor_green_00027.vtu")
    np.testing.assert_array_equal(pts[:, :2], snap.x)
    np.testing.assert_array_equal(point["rho"][:, 0], snap.rho)
    capsys.readouterr()


def test_analyze_writes_fields_vtu_beside_fields_hdf5(tmp_path, capsys):
    import h5py

    out = tmp_path / "ana"
    assert main(["analyze", str(gizmo_snapshot("snapshot_002.hdf5")), "--out", str(out),
                 "--no-figures", "--vtk"]) == 0
    assert f"fields: {out / 'fields.vtu'}" in capsys.readouterr().out
    _, point, _, _ = read_vtu(out / "fields.vtu")
    with h5py.File(out / "fields.hdf5") as f:
        for name in ("rho", "U", "tau", "vorticity"):
            np.testing.assert_array_equal(point[name], padded(f[name][:], 10000, 2))
        np.testing.assert_array_equal(point["tau_II"][:, 0], f["tau_principal"][:, 1])
        np.testing.assert_array_equal(point["t_I"][:, :2], f["tau_directions"][:, :, 0])


@pytest.mark.nojit
@pytest.mark.parametrize("data,msg", [
    ({"v": np.zeros((5, 3))}, "'v': shape (5, 3) is not (N,), (N, 2) or (N, 2, 2)"),
    ({"p": np.zeros(4)}, "'p': expected 5 rows"),
    ({"name": np.array(["a"] * 5)}, "numbers only"),
])
def test_bad_point_data_is_refused_and_nothing_is_written(tmp_path, data, msg):
    with pytest.raises(ValueError, match=msg.replace("(", r"\(").replace(")", r"\)")):
        write_vtu(tmp_path / "s.vtu", np.zeros((5, 2)), Box([1.0, 1.0]), data)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.nojit
def test_point_data_of_any_numeric_type_reads_back_as_its_numbers(tmp_path):
    """Booleans (as UInt8 0/1), another byte order, float16 (which VTK has not: as Float64)
    and integers keep their values as VTK reads them; a time that is not finite is refused
    before anything is written."""
    n, rng = 6, np.random.default_rng(7)
    flags, big = rng.random(n) > 0.5, rng.normal(size=(n, 2)).astype(">f8")
    half, counts = rng.normal(size=n).astype(np.float16), np.arange(n, dtype=np.int32) - 2
    path = write_vtu(tmp_path / "s.vtu", rng.random((n, 2)), Box([1.0, 1.0]),
                     {"flags": flags, "big": big, "half": half, "counts": counts})
    _, point, _, _ = read_vtu(path)
    assert point["flags"].dtype == np.uint8 and point["counts"].dtype == np.int32
    np.testing.assert_array_equal(point["flags"][:, 0], flags)
    np.testing.assert_array_equal(point["big"], padded(big.astype("<f8"), n, 2))
    assert point["half"].dtype == np.float64
    np.testing.assert_array_equal(point["half"][:, 0], half.astype(np.float64))
    np.testing.assert_array_equal(point["counts"][:, 0], counts)
    with pytest.raises(ValueError, match="^VTK time must be finite, not nan$"):
        write_vtu(tmp_path / "t.vtu", np.zeros((1, 2)), Box([1.0, 1.0]), {}, time=np.nan)
    assert not (tmp_path / "t.vtu").exists()
