"""VTK output for ParaView and VisIt: particles as a VTK XML unstructured grid (``.vtu``).

A ``.vtu`` holds one vertex cell per particle, its point data (scalars, vectors padded to three
components, dim × dim tensors padded to 3 × 3 and stored row by row, as ParaView reads a
9-component array), and as field data the time (``TimeValue``, which ParaView's readers take
as the time step) and the box. The binary arrays follow the XML in one raw appended block,
each after its length as a UInt64, little-endian (VTK's ``header_type="UInt64"``): no
compression, so any VTK since 6 reads it. A ``.pvd`` collection lists several ``.vtu`` with
their times, so that ParaView opens a run as one time series.

Positions are as molstress holds them: in the box [0, L_a) on each axis, z = 0 for 2D data
(and y = z = 0 for 1D).
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from xml.sax.saxutils import quoteattr

import numpy as np

from ..core import Box, validate
from .atomic import atomic_path, write_text

#: VTK's cell type of a single point.
VTK_VERTEX = 1


def _vtk_type(dtype: np.dtype) -> str:
    """VTK's name of a little-endian numeric dtype: Float64, Int32, UInt8, ..."""
    kind = {"f": "Float", "i": "Int", "u": "UInt"}[dtype.kind]
    return f"{kind}{8 * dtype.itemsize}"


def _padded(name: str, a: np.ndarray, n: int, dim: int) -> np.ndarray:
    """(n, ncomp) little-endian array of the point-data field a: (n,) a scalar, (n, dim) a
    vector padded to 3 components, (n, dim, dim) a tensor padded to 3 × 3 (9 components)."""
    a = np.asarray(a)
    if a.dtype.kind == "b":
        a = a.astype(np.uint8)
    if a.dtype.kind not in "fiu":
        raise ValueError(f"VTK point data {name!r}: numbers only, not dtype {a.dtype}")
    a = a.astype(a.dtype.newbyteorder("<"), copy=False)
    if a.dtype.kind == "f" and a.dtype.itemsize not in (4, 8):
        a = a.astype("<f8")
    if a.shape[:1] != (n,):
        raise ValueError(f"VTK point data {name!r}: expected {n} rows, got shape {a.shape}")
    if a.shape == (n,):
        return a[:, None]
    if a.shape == (n, dim):
        out = np.zeros((n, 3), dtype=a.dtype)
        out[:, :dim] = a
        return out
    if a.shape == (n, dim, dim):
        out = np.zeros((n, 3, 3), dtype=a.dtype)
        out[:, :dim, :dim] = a
        return out.reshape(n, 9)
    raise ValueError(f"VTK point data {name!r}: shape {a.shape} is not (N,), (N, {dim}) or "
                     f"(N, {dim}, {dim})")


class _Appended:
    """The raw appended block: arrays in order, each after its byte count (UInt64)."""

    def __init__(self):
        self.blocks: list[bytes] = []
        self.offset = 0

    def add(self, name: str, a: np.ndarray) -> str:
        """Queue ``a`` (n, ncomp) and return its <DataArray> element."""
        a = np.ascontiguousarray(a)
        ncomp = 1 if a.ndim == 1 else a.shape[1]
        ntup = a.shape[0]
        data = a.tobytes()
        head = np.uint64(len(data)).astype("<u8").tobytes()
        xml = (f'<DataArray type="{_vtk_type(a.dtype)}" Name={quoteattr(name)} '
               f'NumberOfComponents="{ncomp}" NumberOfTuples="{ntup}" format="appended" '
               f'offset="{self.offset}"/>')
        self.blocks += [head, data]
        self.offset += len(head) + len(data)
        return xml


def write_vtu(path: str | os.PathLike, x: np.ndarray, box: Box,
              point_data: Mapping[str, np.ndarray], time: float = 0.0) -> Path:
    """Write particles at x (N, dim) [m] in ``box`` as a VTK XML unstructured grid, atomically.

    point_data: name -> (N,), (N, dim) or (N, dim, dim) array (SI units, the names the
    molstress arrays have); time [s] goes into the field data as ``TimeValue``. Returns path.
    """
    dim = validate.check_box(box).dim
    x = validate.vectors("x", x, dim)
    n = x.shape[0]
    if not np.isfinite(time):
        raise ValueError(f"VTK time must be finite, not {time!r}")
    app = _Appended()
    field = [app.add("TimeValue", np.array([time], dtype="<f8")),
             app.add("box_lengths", box.lengths.astype("<f8")),
             app.add("periodic", box.periodic.astype(np.uint8))]
    pdata = [app.add(name, _padded(name, a, n, dim)) for name, a in point_data.items()]
    points = app.add("Points", _padded("Points", x, n, dim))
    cells = [app.add("connectivity", np.arange(n, dtype="<i8")),
             app.add("offsets", np.arange(1, n + 1, dtype="<i8")),
             app.add("types", np.full(n, VTK_VERTEX, dtype=np.uint8))]
    head = "\n".join([
        '<?xml version="1.0"?>',
        '<VTKFile type="UnstructuredGrid" version="1.0" byte_order="LittleEndian" '
        'header_type="UInt64">',
        "<UnstructuredGrid>",
        "<FieldData>", *field, "</FieldData>",
        f'<Piece NumberOfPoints="{n}" NumberOfCells="{n}">',
        "<PointData>", *pdata, "</PointData>",
        "<Points>", points, "</Points>",
        "<Cells>", *cells, "</Cells>",
        "</Piece>",
        "</UnstructuredGrid>",
        '<AppendedData encoding="raw">',
        "_",
    ])
    path = Path(path)
    with atomic_path(path) as tmp, open(tmp, "wb") as f:
        f.write(head.encode())
        for block in app.blocks:
            f.write(block)
        f.write(b"\n</AppendedData>\n</VTKFile>\n")
    return path


def write_pvd(path: str | os.PathLike, entries: Sequence[tuple[float, str | os.PathLike]]) -> Path:
    """Write a ParaView collection of (time [s], file) entries, atomically; the files are
    referred to relative to the collection's folder. Returns path."""
    path = Path(path)
    rows = []
    for t, file in entries:
        rel = os.path.relpath(Path(file).resolve(), path.parent.resolve())
        rows.append(f'<DataSet timestep="{float(t)!r}" group="" part="0" '
                    f'file={quoteattr(Path(rel).as_posix())}/>')
    text = "\n".join(['<?xml version="1.0"?>',
                      '<VTKFile type="Collection" version="0.1" byte_order="LittleEndian">',
                      "<Collection>", *rows, "</Collection>", "</VTKFile>", ""])
    write_text(path, text)
    return path


def snapshot_point_data(snap) -> dict[str, np.ndarray]:
    """The per-particle arrays of a ``Snapshot`` that it has, by their molstress names, as
    ``Snapshot.validated`` gives them (checked, scalars broadcast to (N,))."""
    snap = snap.validated()
    data = {"v": snap.v, "m": snap.m, "rho": snap.rho, "p": snap.p, "H": snap.H, "a": snap.a,
            "id": snap.ids}
    return {name: a for name, a in data.items() if a is not None}
