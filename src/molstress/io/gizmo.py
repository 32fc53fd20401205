"""GIZMO-format HDF5 snapshots (read and write), in SI units.

Layout (GIZMO's ``io.c``, the Gadget HDF5 convention that ``yt.load`` recognises as a GIZMO
dataset): a ``Header`` group of attributes and a ``PartType0`` group with ``Coordinates`` (N, 3;
z = 0 in 2D, y = z = 0 in 1D), ``Velocities``, ``Masses``, ``Density``, ``SmoothingLength`` (= H,
the kernel support radius), ``ParticleIDs`` and optionally ``Pressure`` and ``Acceleration``.
Files we write carry a ``molstress`` group with the dimension, box lengths, periodicity, units
and the resolved configuration (JSON).

Open ours in yt with ``yt.load(path, unit_base=molstress.io.YT_UNIT_BASE)`` (SI code units).
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field, replace
from pathlib import Path

import h5py
import numpy as np

from ..core import validate
from ..core.box import Box, pad3
from .atomic import atomic_path

#: GIZMO snapshot format revision we follow (``GIZMO_version`` in the header: year of the code).
GIZMO_FORMAT_VERSION = 2022
#: Code units of the files we write, in cgs (GIZMO's header convention): SI.
SI_UNITS_CGS = {"UnitLength_In_CGS": 100.0, "UnitMass_In_CGS": 1000.0, "UnitVelocity_In_CGS": 100.0}
#: ``unit_base`` for ``yt.load`` so that yt reads our files in SI.
YT_UNIT_BASE = {"length": (1.0, "m"), "velocity": (1.0, "m/s"), "mass": (1.0, "kg")}

#: Our own group in the files we write.
GROUP = "molstress"


@dataclass(frozen=True)
class Snapshot:
    """Particle data of one snapshot (SI units).

    x (N, dim) m; v (N, dim) m/s; m (N,) kg; box: Box; time s; H (N,) m kernel support radius;
    rho (N,) kg/m^dim; p (N,) Pa (in 2D N/m); a (N, dim) m/s^2; ids (N,) integers;
    config: the resolved configuration that produced it (JSON-serialisable dict);
    source: "molstress" or "gizmo" (who wrote the file).
    """

    x: np.ndarray
    v: np.ndarray
    m: np.ndarray
    box: Box
    time: float = 0.0
    H: np.ndarray | None = None
    rho: np.ndarray | None = None
    p: np.ndarray | None = None
    a: np.ndarray | None = None
    ids: np.ndarray | None = None
    config: dict = field(default_factory=dict)
    source: str = "molstress"

    @property
    def dim(self) -> int:
        return self.box.dim

    @property
    def n(self) -> int:
        return self.x.shape[0]

    def validated(self) -> Snapshot:
        """A copy with every array checked and converted to float64 (raises ValueError)."""
        validate.check_box(self.box)
        dim = self.box.dim
        x = validate.inside("x", validate.vectors("x", self.x, dim), self.box)
        n = x.shape[0]
        if n == 0:
            raise ValueError("snapshot holds no particles")
        out = {"x": x, "v": validate.vectors("v", self.v, dim, n), "m": validate.positive("m", self.m, n)}
        for name in ("H", "rho"):
            if getattr(self, name) is not None:
                out[name] = validate.positive(name, getattr(self, name), n)
        if self.p is not None:
            p = np.asarray(self.p, dtype=np.float64)
            if p.shape != (n,) or not np.all(np.isfinite(p)):
                raise ValueError(f"p must be finite with shape ({n},), got {p.shape}")
            out["p"] = p
        if self.a is not None:
            out["a"] = validate.vectors("a", self.a, dim, n)
        if self.ids is not None:
            ids = np.asarray(self.ids)
            if ids.shape != (n,) or not np.issubdtype(ids.dtype, np.integer):
                raise ValueError(f"ids must be integers with shape ({n},)")
            out["ids"] = ids
        if not np.isfinite(self.time):
            raise ValueError("time must be finite")
        return replace(self, time=float(self.time), **out)


def write_snapshot(path: str | os.PathLike, snap: Snapshot) -> Path:
    """Write ``snap`` as a GIZMO-format HDF5 file, atomically; ``H`` and ``rho`` are required."""
    from .. import __version__

    snap = snap.validated()
    if snap.H is None or snap.rho is None:
        raise ValueError("write_snapshot needs H (SmoothingLength) and rho (Density)")
    n, box = snap.n, snap.box
    ids = snap.ids if snap.ids is not None else np.arange(1, n + 1, dtype=np.uint64)
    npart = np.array([n, 0, 0, 0, 0, 0], dtype=np.uint32)
    path = Path(path)
    with atomic_path(path) as tmp, h5py.File(tmp, "w") as f:
        h = f.create_group("Header")
        h.attrs.update({
            "GIZMO_version": GIZMO_FORMAT_VERSION,
            "NumPart_ThisFile": npart, "NumPart_Total": npart,
            "NumPart_Total_HighWord": np.zeros(6, dtype=np.uint32),
            "MassTable": np.zeros(6), "Time": snap.time, "Redshift": 0.0,
            "BoxSize": float(box.lengths.max()), "NumFilesPerSnapshot": 1,
            "HubbleParam": 1.0, "ComovingIntegrationOn": 0,
            "Flag_Sfr": 0, "Flag_Cooling": 0, "Flag_StellarAge": 0, "Flag_Metals": 0,
            "Flag_Feedback": 0, "Flag_DoublePrecision": 1, "Flag_IC_Info": 0,
            **SI_UNITS_CGS,
        })
        kernel = snap.config.get("kernel", {}) if isinstance(snap.config, dict) else {}
        if isinstance(kernel, dict) and "n_ngb" in kernel:
            h.attrs["Effective_Kernel_NeighborNumber"] = float(kernel["n_ngb"])
        if isinstance(kernel, dict) and "name" in kernel:
            from ..kernels import KERNELS
            k = KERNELS.get(kernel["name"])
            if k is not None and k.gizmo_id is not None:
                h.attrs["Kernel_Function_ID"] = k.gizmo_id
        g = f.create_group("PartType0")
        g["Coordinates"] = pad3(snap.x)
        g["Velocities"] = pad3(snap.v)
        g["Masses"] = snap.m
        g["Density"] = snap.rho
        g["SmoothingLength"] = snap.H
        g["ParticleIDs"] = ids
        if snap.p is not None:
            g["Pressure"] = snap.p
        if snap.a is not None:
            g["Acceleration"] = pad3(snap.a)
        ms = f.create_group(GROUP)
        ms.attrs.update({
            "dim": box.dim, "box_lengths": box.lengths, "periodic": box.periodic.astype(np.int8),
            "units": "SI", "version": __version__,
            "config": json.dumps(snap.config, sort_keys=True, default=str),
        })
    return path


def _fail(path, why: str) -> ValueError:
    return ValueError(f"{path}: {why}")


def _detect_dim(coords: np.ndarray) -> int:
    """GIZMO writes unused coordinates as exact zeros."""
    if np.all(coords[:, 2] == 0.0):
        return 1 if np.all(coords[:, 1] == 0.0) else 2
    return 3


def read_snapshot(path: str | os.PathLike, periodic: bool | None = None) -> Snapshot:
    """Read a GIZMO-format snapshot (ours or GIZMO's) into SI units.

    The dimension and box come from our ``molstress`` group when present; otherwise the
    dimension is detected from all-zero coordinate columns and the box is ``BoxSize`` on every
    axis, periodic unless ``periodic=False`` (GIZMO's header does not record periodicity).
    Raises ValueError for a missing file, a non-HDF5 file, or a file that is not a single-file
    gas snapshot.
    """
    path = Path(path)
    if not path.is_file():
        raise _fail(path, "no such file")
    if not h5py.is_hdf5(path):
        raise _fail(path, "not an HDF5 file, so not a GIZMO snapshot")
    try:
        with h5py.File(path, "r") as f:
            return _read(f, path, periodic)
    except OSError as exc:
        raise _fail(path, f"unreadable HDF5 file ({exc})") from None


def _read(f: h5py.File, path: Path, periodic: bool | None) -> Snapshot:
    if "Header" not in f or "PartType0" not in f:
        raise _fail(path, "not a GIZMO snapshot (needs the groups Header and PartType0)")
    hdr = dict(f["Header"].attrs)
    for key in ("NumPart_ThisFile", "BoxSize"):
        if key not in hdr:
            raise _fail(path, f"Header lacks the attribute {key}")
    if int(np.ravel(hdr.get("NumFilesPerSnapshot", 1))[0]) != 1:
        raise _fail(path, "multi-file snapshots are not supported; join the files first")
    if int(np.ravel(hdr.get("ComovingIntegrationOn", 0))[0]) != 0:
        raise _fail(path, "cosmological (comoving) snapshots are not supported")
    g = f["PartType0"]
    n = int(np.ravel(hdr["NumPart_ThisFile"])[0])
    if n <= 0:
        raise _fail(path, "PartType0 holds no particles")

    def dataset(name: str, shape: tuple, required: bool = True) -> np.ndarray | None:
        if name not in g:
            if required:
                raise _fail(path, f"PartType0 lacks the dataset {name}")
            return None
        arr = np.asarray(g[name][()], dtype=np.float64)
        if arr.shape != shape:
            raise _fail(path, f"PartType0/{name} has shape {arr.shape}, expected {shape}")
        if not np.all(np.isfinite(arr)):
            raise _fail(path, f"PartType0/{name} contains NaN or inf")
        return arr

    coords = dataset("Coordinates", (n, 3))
    vel = dataset("Velocities", (n, 3))
    mass = dataset("Masses", (n,), required=False)
    if mass is None:
        table = float(np.ravel(hdr.get("MassTable", [0.0]))[0])
        if table <= 0:
            raise _fail(path, "PartType0 lacks Masses and MassTable[0] is zero")
        mass = np.full(n, table)

    ours = f.get(GROUP)
    if ours is not None and "dim" in ours.attrs:
        dim = int(ours.attrs["dim"])
        lengths = np.asarray(ours.attrs["box_lengths"], dtype=np.float64)
        per = np.asarray(ours.attrs["periodic"]).astype(bool)
        config = json.loads(ours.attrs.get("config", "{}"))
        source = "molstress"
    else:
        dim = _detect_dim(coords)
        lengths = np.full(dim, float(np.ravel(hdr["BoxSize"])[0]))
        per = True
        config = {}
        source = "gizmo"
    if periodic is not None:
        per = periodic

    # Convert GIZMO code units to SI (ours are SI already: the factors are 1).
    ul = float(hdr.get("UnitLength_In_CGS", 100.0)) / 100.0
    um = float(hdr.get("UnitMass_In_CGS", 1000.0)) / 1000.0
    uv = float(hdr.get("UnitVelocity_In_CGS", 100.0)) / 100.0
    ut = ul / uv
    rho_u = um / ul**dim
    p_u = um * ul ** (2 - dim) / ut**2

    def scaled(arr, unit):
        return None if arr is None else arr * unit

    acc = dataset("Acceleration", (n, 3), required=False)
    ids = np.asarray(g["ParticleIDs"][()]) if "ParticleIDs" in g else None
    try:
        snap = Snapshot(
            x=coords[:, :dim] * ul, v=vel[:, :dim] * uv, m=mass * um,
            box=Box(lengths * ul, per), time=float(np.ravel(hdr.get("Time", 0.0))[0]) * ut,
            H=scaled(dataset("SmoothingLength", (n,), required=False), ul),
            rho=scaled(dataset("Density", (n,), required=False), rho_u),
            p=scaled(dataset("Pressure", (n,), required=False), p_u),
            a=None if acc is None else acc[:, :dim] * (uv / ut),
            ids=ids, config=config, source=source)
        return snap.validated()
    except ValueError as exc:
        raise _fail(path, str(exc)) from None
