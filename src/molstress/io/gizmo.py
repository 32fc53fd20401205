"""GIZMO-format HDF5 snapshots (read and write), in SI units.

Layout (GIZMO's ``io.c``, the Gadget HDF5 convention that ``yt.load`` recognises as a GIZMO
dataset): a ``Header`` group of attributes and a ``PartType0`` group with ``Coordinates`` (N, 3;
z = 0 in 2D, y = z = 0 in 1D), ``Velocities``, ``Masses``, ``Density``, ``SmoothingLength`` (= H,
the kernel support radius), ``ParticleIDs`` and optionally ``Pressure`` and ``Acceleration``.
GIZMO may write one snapshot in several files (``NumFilesPerSnapshot``), each with the whole
header and its share of the particles; the reader joins them.
Files we write carry a ``molstress`` group with the dimension, box lengths, periodicity, units,
the resolved configuration (JSON) and a CRC-32 of its and the Header's attributes
(``checksum``, ``io.hdf5.seal``); each dataset has HDF5's Fletcher-32 checksum (``io.hdf5.put``).

Open ours in yt with ``yt.load(path, unit_base=molstress.io.YT_UNIT_BASE)`` (SI code units).
"""

from __future__ import annotations

import json
import os
import re
from contextlib import ExitStack
from dataclasses import dataclass, field, replace
from pathlib import Path

import h5py
import numpy as np

from ..core import validate
from ..core.box import Box, from_domain, pad3
from .checkpoint import is_checkpoint
from .fields import is_fields
from .hdf5 import check_seal, put, read_data, read_hdf5, seal, write_hdf5

#: GIZMO snapshot format revision we follow (``GIZMO_version`` in the header: year of the code).
GIZMO_FORMAT_VERSION = 2022
#: Code units of the files we write, in cgs (GIZMO's header convention): SI.
SI_UNITS_CGS = {"UnitLength_In_CGS": 100.0, "UnitMass_In_CGS": 1000.0, "UnitVelocity_In_CGS": 100.0}
#: ``unit_base`` for ``yt.load`` so that yt reads our files in SI.
YT_UNIT_BASE = {"length": (1.0, "m"), "velocity": (1.0, "m/s"), "mass": (1.0, "kg")}

#: Our own group in the files we write.
GROUP = "molstress"
#: What analyze's output (io.fields) is, given where a snapshot should be.
ANALYSIS = ("a kernel-element analysis (molstress analyze's fields), not a snapshot: molstress "
            "info describes it, molstress.io.read_fields reads it, and analyze --vtk writes "
            "its fields for ParaView")
#: What a file that is neither is.
NOT_HDF5 = "not an HDF5 file (nor PySPH's .npz), so not a GIZMO or PySPH snapshot"


@dataclass(frozen=True)
class Snapshot:
    """Particle data of one snapshot (SI units).

    x (N, dim) m; v (N, dim) m/s; m (N,) kg; box: Box; time s; H (N,) m kernel support radius;
    rho (N,) kg/m^dim; p (N,) Pa (in 2D N/m); a (N, dim) m/s^2; ids (N,) integers;
    config: the resolved configuration that produced it (JSON-serialisable dict);
    source: "molstress" or "gizmo" (who wrote the file); kernel, n_ngb: the kernel (our name)
    and N_NGB of the code that wrote it, where its header records them (GIZMO's
    Kernel_Function_ID and Effective_Kernel_NeighborNumber, ours too), else None.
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
    kernel: str | None = None
    n_ngb: float | None = None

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
        out = {"x": x, "v": validate.vectors("v", self.v, dim, n),
               "m": validate.positive("m", self.m, n)}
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
        if self.kernel is not None:
            from ..kernels import get
            get(self.kernel)                       # an unknown name, with a did-you-mean
        if self.n_ngb is not None:
            if not (np.isfinite(self.n_ngb) and self.n_ngb > 0):
                raise ValueError(f"n_ngb must be finite and > 0, got {self.n_ngb!r}")
            out["n_ngb"] = float(self.n_ngb)
        return replace(self, time=float(self.time), **out)


#: The ``SnapshotFileBase`` of our runs, and of GIZMO's example parameter files.
BASE = "snapshot"
#: The copy of its parameter file that GIZMO writes into its OutputDir.
GIZMO_PARAMETERS = "parameters-usedvalues"


def run_snapshot(run_dir: str | os.PathLike, k: int) -> Path:
    """Where a run writes its snapshot number k: RUN_DIR/snapshot_NNN.hdf5 (three digits or
    more)."""
    return Path(run_dir) / f"{BASE}_{k:03d}.hdf5"


def run_snapshots(run_dir: str | os.PathLike, base: str = BASE,
                  suffixes: str = "hdf5") -> list[Path]:
    """The snapshots of a run directory in the order of their numbers, so snapshot_1000
    follows snapshot_999: the files BASE_NNN.hdf5 (``run_snapshot``'s names, and GIZMO's
    for a snapshot in one file, whose BASE is its SnapshotFileBase; ``suffixes``, as
    "hdf5|npz", adds others) and the folders snapdir_NNN of GIZMO's snapshots in several
    files (NumFilesPerSnapshot > 1), which ``read_snapshot`` reads as one; the parts
    BASE_NNN.K.hdf5 are not among them."""
    run_dir = Path(run_dir)
    if not run_dir.is_dir():
        return []
    found = [(snapshot_number(p, base, suffixes), p) for p in run_dir.iterdir()]
    return [p for k, p in sorted((k, p) for k, p in found if k is not None)]


#: The files of another code's output that ``output_snapshots`` takes: GIZMO's, and PySPH's
#: NAME_NNNNN.hdf5 or .npz (its output directory's dumps, numbered by iteration).
OUTPUT_SUFFIXES = "hdf5|npz"
#: Such a file's name, its base the group (no dot in it: a part BASE_NNN.K.hdf5 is none).
NUMBERED = re.compile(rf"([^.]+)_\d+\.(?:{OUTPUT_SUFFIXES})")


def output_snapshots(folder: str | os.PathLike) -> list[Path]:
    """``run_snapshots`` of a folder that is ours, any GIZMO run's output directory, or
    PySPH's, under the base name that ``snapshot_base`` finds there."""
    base = snapshot_base(folder)
    return run_snapshots(folder, base, "hdf5" if base == BASE else OUTPUT_SUFFIXES)


def snapshot_base(folder: str | os.PathLike) -> str:
    """The base name of the snapshots BASE_NNN.hdf5 in ``folder``, among the bases that its
    files BASE_NNN.hdf5 and BASE_NNN.npz (PySPH's) have: the SnapshotFileBase of GIZMO's
    parameters-usedvalues there (the copy of its parameter file that GIZMO writes into its
    OutputDir), else ours, ``snapshot``, else the one base there is (ValueError for several,
    which cannot be told apart); ``snapshot`` where there is none."""
    folder = Path(folder)
    try:
        names = [p.name for p in folder.iterdir() if p.is_file()]
    except OSError:
        return BASE
    bases = sorted({m[1] for m in map(NUMBERED.fullmatch, names) if m is not None})
    named = output_parameters(folder).get("SnapshotFileBase") if bases else None
    if named in bases:
        return named
    if len(bases) > 1 and BASE not in bases:
        raise _fail(folder, "holds the snapshots of several runs (" +
                            ", ".join(f"{b}_NNN.hdf5" for b in bases) +
                            f") and no {GIZMO_PARAMETERS} that names its SnapshotFileBase: "
                            "give the files")
    return BASE if BASE in bases or not bases else bases[0]


def output_parameters(folder: str | os.PathLike) -> dict[str, str]:
    """GIZMO's parameters-usedvalues in ``folder`` (the copy of its parameter file that GIZMO
    writes into its OutputDir) as {tag: value}, each as written; {} where there is none or it
    cannot be read."""
    try:
        text = (Path(folder) / GIZMO_PARAMETERS).read_text(encoding="utf-8", errors="replace")
    except OSError:
        return {}                                # missing or unreadable: as if not there
    words = (line.split("%")[0].split() for line in text.splitlines())  # "Tag value", % a comment
    return {w[0]: w[1] for w in words if len(w) >= 2}


def time_max(folder: str | os.PathLike) -> float | None:
    """The TimeMax [s] of GIZMO's run whose output ``folder`` is, from its parameters-usedvalues
    in code units (UnitLength_in_cm / UnitVelocity_in_cm_per_s, as the snapshots' times are
    converted); None where it is not there or not a time (a comoving run's is a scale factor)."""
    par = output_parameters(folder)
    try:
        if int(par.get("ComovingIntegrationOn", "0")) != 0:
            return None
        t, ul, uv = (float(par[k]) for k in ("TimeMax", "UnitLength_in_cm",
                                             "UnitVelocity_in_cm_per_s"))
    except (KeyError, ValueError):
        return None
    ut = (ul / 100.0) / (uv / 100.0)
    return t * ut if np.isfinite(t * ut) and ul > 0 and uv > 0 else None


def snapshot_number(path: str | os.PathLike, base: str = BASE,
                    suffixes: str = "hdf5") -> int | None:
    """NNN of the file BASE_NNN.hdf5 (or another of ``suffixes``) or of the folder
    snapdir_NNN (``run_snapshots``), else None (for a part BASE_NNN.K.hdf5 too)."""
    path = Path(path)
    m = re.fullmatch(rf"{re.escape(base)}_(\d+)\.(?:{suffixes})|snapdir_(\d+)", path.name)
    if m is None or not (path.is_file() if m[1] else path.is_dir()):
        return None
    return int(m[1] or m[2])


def snapshot_time(path: str | os.PathLike) -> float:
    """The time [s] in a GIZMO-format snapshot's header (a file, or a snapdir folder: its
    file 0's), or in PySPH output's solver_data, without reading its particles (ValueError
    for a file that is neither)."""
    from . import pysph

    path, is_pysph = _snapshot_file(path)
    if is_pysph:
        return pysph.read_time(path)
    with read_hdf5(path) as f:
        _file_count(f, path)                     # a Header, as read_snapshot names its lack
        _check_seal(f, path)
        return _time(f["Header"].attrs, path)    # 0 without one, as read_snapshot reads it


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
    with write_hdf5(path) as f:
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
        kernel = kernel if isinstance(kernel, dict) else {}
        n_ngb = snap.n_ngb if snap.n_ngb is not None else kernel.get("n_ngb")
        if n_ngb is not None:
            h.attrs["Effective_Kernel_NeighborNumber"] = float(n_ngb)
        name = snap.kernel if snap.kernel is not None else kernel.get("name")
        if name is not None:
            from ..kernels import KERNELS
            k = KERNELS.get(name)
            if k is not None and k.gizmo_id is not None:
                h.attrs["Kernel_Function_ID"] = k.gizmo_id
        g = f.create_group("PartType0")
        put(g, "Coordinates", pad3(snap.x))
        put(g, "Velocities", pad3(snap.v))
        put(g, "Masses", snap.m)
        put(g, "Density", snap.rho)
        put(g, "SmoothingLength", snap.H)
        put(g, "ParticleIDs", ids)
        if snap.p is not None:
            put(g, "Pressure", snap.p)
        if snap.a is not None:
            put(g, "Acceleration", pad3(snap.a))
        ms = f.create_group(GROUP)
        ms.attrs.update({
            "dim": box.dim, "box_lengths": box.lengths, "periodic": box.periodic.astype(np.int8),
            "units": "SI", "version": __version__,
            "config": json.dumps(snap.config, sort_keys=True, default=str),
        })
        seal(ms, h)
    return path


def _fail(path, why: str) -> ValueError:
    return ValueError(f"{path}: {why}")


def _gizmo_box(path: Path, x: np.ndarray, dim: int, box_size: float, periodic: bool | None,
               domain) -> tuple[np.ndarray | float, np.ndarray, bool]:
    """(lo, lengths, periodic) [m] of a snapshot GIZMO wrote. Its header records BoxSize but
    neither the box's aspect (the compile-time BOX_LONG_X/Y/Z multiply BoxSize per axis) nor
    whether it is periodic: without ``domain`` the box is BoxSize on every axis, periodic
    unless ``periodic`` is False; with it, ``domain``'s, as given. In a periodic box particles
    beyond it (BOX_LONG > 1, or a domain that misses them) would be folded onto others, and
    are refused; without a domain, so are particles spanning less than 90 % of an axis
    (BOX_LONG < 1, or an isolated body in an open box), which would meet periodic images
    that are not there (BoxMismatch, naming the axis and what to give)."""
    per = True if periodic is None else periodic
    if domain is not None:
        d_lo, box = from_domain(domain, per)
        if box.dim != dim:
            raise _fail(path, f"domain has {box.dim} axes, the snapshot's positions {dim}")
        lo, lengths = d_lo, box.lengths
    else:
        lo, lengths = np.zeros(dim), np.full(dim, box_size)
    if not per:
        return lo, lengths, per
    hint = ("GIZMO's header records neither BOX_LONG_X/Y/Z nor whether the box is periodic: "
            "give the box as domain (CLI --domain XMIN XMAX ..., and --open if it is not "
            "periodic)")
    first, last = x.min(axis=0), x.max(axis=0)
    # float32 positions may round onto the box's far face: the fold takes that
    slack = 1e-6 * lengths
    for a in range(dim):
        start, end = lo[a], lo[a] + lengths[a]
        if first[a] < start - slack[a] or last[a] > end + slack[a]:
            out = first[a] if first[a] < start - slack[a] else last[a]
            reason = (f"particles reach x{a + 1} = {out:.6g} m, outside the periodic box "
                      f"[{start:.6g}, {end:.6g}) m")
        elif domain is None and last[a] - first[a] < FILLED * lengths[a]:
            reason = (f"particles span {last[a] - first[a]:.6g} m of the periodic box's "
                      f"{lengths[a]:.6g} m along x{a + 1}")
        else:
            continue
        raise BoxMismatch(f"{path}: {reason}; {hint}", reason, box_size)
    return lo, lengths, per


class BoxMismatch(ValueError):
    """A snapshot of GIZMO's that leaves, or does not fill, the periodic box it is read in;
    ``reason`` says where, without the advice, and ``box_size`` is its header's BoxSize [m]."""

    def __init__(self, message: str, reason: str, box_size: float):
        super().__init__(message)
        self.reason, self.box_size = reason, box_size


#: The share of each axis of a periodic box that GIZMO's particles must span (a fluid fills it).
FILLED = 0.9


def _kernel_of(hdr: dict, config: dict) -> dict:
    """The kernel (our name) and N_NGB that a header records, as Snapshot's fields, or where it
    does not (a kernel without a GIZMO ID, such as Wendland C6) those of our run's config; None
    where neither records one, for a kernel ID we do not have, or an N_NGB that is not a
    positive number."""
    from ..kernels import KERNELS, from_gizmo_id

    kid = _number(hdr, "Kernel_Function_ID")
    k = from_gizmo_id(int(kid)) if kid is not None and kid == int(kid) else None
    name = k.name if k is not None else None
    n_ngb = _number(hdr, "Effective_Kernel_NeighborNumber")
    n_ngb = n_ngb if n_ngb is not None and n_ngb > 0 else None
    run = config.get("kernel", {}) if isinstance(config.get("kernel"), dict) else {}
    if name is None and run.get("name") in KERNELS:
        name = run["name"]
    if n_ngb is None and isinstance(run.get("n_ngb"), (int, float)) and run["n_ngb"] > 0:
        n_ngb = float(run["n_ngb"])
    return {"kernel": name, "n_ngb": n_ngb}


def _detect_dim(coords: np.ndarray) -> int:
    """GIZMO writes unused coordinates as exact zeros."""
    if np.all(coords[:, 2] == 0.0):
        return 1 if np.all(coords[:, 1] == 0.0) else 2
    return 3


def read_snapshot(path: str | os.PathLike, periodic: bool | None = None, domain=None,
                  array: str | None = None) -> Snapshot:
    """Read a GIZMO-format snapshot (ours or GIZMO's) into SI units, or PySPH's output.

    PySPH's files (``.hdf5`` or ``.npz``, told apart from GIZMO's by their layout) are read by
    ``io.pysph.read_pysph``, which needs ``domain`` = ((xmin, xmax), ...), since they do not
    record it, and takes ``array`` (the particle array's name) and ``periodic`` (default
    True). Ours record their box, so ``domain`` is refused for them; GIZMO's record BoxSize but
    not its stretch per axis (BOX_LONG_X/Y/Z), and ``domain`` gives their box where it is not
    BoxSize on every axis (``_gizmo_box``: a periodic box they leave, or without a domain do
    not fill, is refused).
    ``array`` is for PySPH's alone.

    ``path`` is a single-file snapshot, any one file of a snapshot that GIZMO wrote in several
    (``NumFilesPerSnapshot`` > 1: ``snapdir_NNN/snapshot_NNN.K.hdf5``, K = 0 … count − 1, read
    together in the order of K), or the ``snapdir_NNN`` folder itself. The dimension and box
    come from our ``molstress`` group when present; otherwise the dimension is detected from
    all-zero coordinate columns and the box is ``domain``'s or ``BoxSize`` on every axis,
    periodic unless ``periodic=False`` (GIZMO's header does not record periodicity). Raises
    ValueError for a
    missing file, a non-HDF5 file, a file that is not a gas snapshot, or a multi-file snapshot
    with a part missing, a part from another snapshot or a particle count short of its total.
    """
    from . import pysph

    path, is_pysph = _snapshot_file(path)
    if is_pysph:
        return pysph.read_pysph(path, domain, True if periodic is None else periodic, array)
    if array is not None:
        raise _fail(path, "a GIZMO snapshot holds one gas: array is for PySPH output")
    with read_hdf5(path) as f:
        count = _file_count(f, path)
        if count == 1:
            return _read([f], [path], periodic, domain)
    parts = _parts(path, count)
    with ExitStack() as files:       # a damaged part is named, not file 0
        return _read([files.enter_context(read_hdf5(q)) for q in parts], parts,
                     periodic, domain)


def _snapshot_file(path: str | os.PathLike) -> tuple[Path, bool]:
    """The file to read of the snapshot at ``path`` (a snapdir folder's file 0) and whether it
    is PySPH's output; ValueError where it is missing or is not HDF5 (nor PySPH's .npz)."""
    from . import pysph

    path = Path(path)
    if path.is_dir():
        path = first_part(path)
    if not path.is_file():          # /dev/null exists, but holds no snapshot
        raise _fail(path, "not a regular file" if path.exists() else "no such file")
    if pysph.is_pysph(path):
        return path, True
    if not h5py.is_hdf5(path):
        raise _fail(path, NOT_HDF5)
    return path, False


def records_box(path: str | os.PathLike) -> bool:
    """Whether a GIZMO-format snapshot records its box (one of ours), so that it takes no
    domain; GIZMO's own (a file or a snapdir folder) do not."""
    path = Path(path)
    if path.is_dir():
        return False                 # a multi-file snapshot: GIZMO's
    try:
        with read_hdf5(path) as f:
            return _ours(f) is not None
    except ValueError:
        return False                 # read_snapshot names what is wrong with it


def _check_seal(f: h5py.File, path: Path) -> None:
    """ValueError where the attributes of our snapshot's Header and molstress group no longer
    match their checksum (``io.hdf5.seal``); GIZMO's files and our older ones have none."""
    ours = _ours(f)
    if ours is not None and isinstance(f.get("Header"), h5py.Group):
        check_seal(path, "snapshot", ours, f["Header"])


def _ours(f: h5py.File) -> h5py.Group | None:
    """Our group in an open snapshot file, which records its box; None in GIZMO's own."""
    group = f.get(GROUP)
    return group if group is not None and "dim" in group.attrs else None


def first_part(folder: Path) -> Path:
    """File 0 of the multi-file snapshot in ``folder`` (GIZMO's snapdir_NNN)."""
    first = sorted(folder.glob("*.0.hdf5"))
    own = output_snapshots(folder)
    if not first and own:
        raise _fail(folder, f"a run directory, which holds {len(own)} snapshot"
                            f"{'s' * (len(own) != 1)}: give one of them, e.g. {own[-1]}")
    if not first and (folder / "fields.hdf5").is_file():
        raise _fail(folder, f"a folder of {ANALYSIS}")
    if not first:
        raise _fail(folder, "a folder, but neither a run directory (no "
                            "SNAPSHOTFILEBASE_NNN.hdf5, as snapshot_000.hdf5) nor a multi-file "
                            "snapshot (no *.0.hdf5)")
    if len(first) > 1:
        raise _fail(folder, "a folder, but not of one multi-file snapshot (it must hold exactly "
                            f"one file *.0.hdf5, and holds {len(first)})")
    return first[0]


def _file_count(f: h5py.File, path: Path) -> int:
    if "Header" not in f:
        if is_checkpoint(f):
            raise _fail(path, "a molstress checkpoint, not a snapshot: its run's snapshots "
                              "are the snapshot_NNN.hdf5 beside it (molstress run --resume "
                              "continues the run)")
        if is_fields(f):
            raise _fail(path, ANALYSIS)
        raise _fail(path, "not a GIZMO snapshot (needs the groups Header and PartType0)")
    count = _first(f["Header"].attrs, "NumFilesPerSnapshot", path, 1, integer=True)
    if count < 1:
        raise _fail(path, f"NumFilesPerSnapshot is {count}")
    return count


def _parts(path: Path, count: int) -> list[Path]:
    """The ``count`` files STEM.0.hdf5 … of the snapshot that ``path`` (one of them) is part of."""
    base, dot, k = path.name.removesuffix(".hdf5").rpartition(".")
    if not path.name.endswith(".hdf5") or not dot or not k.isdigit():
        raise _fail(path, f"one of the {count} files of a snapshot (NumFilesPerSnapshot), but "
                          "not named STEM.K.hdf5, so its other files cannot be found")
    parts = [path.with_name(f"{base}.{j}.hdf5") for j in range(count)]
    for j, q in enumerate(parts):
        if not q.is_file() or not h5py.is_hdf5(q):
            raise _fail(path, f"file {j} of the snapshot's {count} is missing or not HDF5: {q}")
    return parts


def _unit(hdr, key: str, cgs: float, path: Path) -> float:
    """The SI value of the code unit ``key`` of a Header (``cgs``, that unit's size in cgs, is
    1 m, 1 kg or 1 m/s: the default, and the divisor of a header's value)."""
    value = _first(hdr, key, path, cgs)
    if not value > 0:
        raise _fail(path, f"its Header's {key} is {value:g}, not a positive size of a unit")
    return value / cgs


def _time(hdr, path: Path) -> float:
    """A Header's Time [s]: in code units, of UnitLength_In_CGS / UnitVelocity_In_CGS."""
    ut = _unit(hdr, "UnitLength_In_CGS", 100.0, path) / _unit(hdr, "UnitVelocity_In_CGS",
                                                              100.0, path)
    return _first(hdr, "Time", path, 0.0) * ut


def _number(hdr, key: str) -> float | None:
    """The first value of a Header attribute (GIZMO writes scalars and arrays per particle
    type alike) as a finite float; None where it is missing, empty, not a number or not
    finite."""
    if key not in hdr:
        return None
    a = np.ravel(hdr[key])
    if a.size == 0 or a.dtype.kind not in "iuf" or not np.isfinite(a[0]):
        return None
    return float(a[0])


def _first(hdr, key: str, path: Path, default: float | None = None,
           integer: bool = False) -> float | int:
    """``_number`` of a Header attribute that must be a number (a whole one where
    ``integer``): ``default`` where it is missing (ValueError without a default), and
    ValueError, naming the file and the attribute, where it is anything else."""
    if key not in hdr and default is not None:
        return default
    if key not in hdr:
        raise _fail(path, f"Header lacks the attribute {key}")
    value = _number(hdr, key)
    if value is None or (integer and value != int(value)):
        a = np.ravel(hdr[key])
        shown = a[0].item() if a.size == 1 else a.tolist()
        raise _fail(path, f"its Header's {key} is {shown!r}, not "
                          f"{'a whole number' if integer else 'a finite number'}")
    return int(value) if integer else value


#: Header attributes that every file of one snapshot shares.
SHARED = ("BoxSize", "Time", "NumFilesPerSnapshot", "MassTable", "UnitLength_In_CGS",
          "UnitMass_In_CGS", "UnitVelocity_In_CGS")


def _read(files: list[h5py.File], paths: list[Path], periodic: bool | None,
          domain=None) -> Snapshot:
    """The gas (PartType0) of the files of one snapshot, joined in their order; in the box of
    ``domain`` for GIZMO's own (see ``_gizmo_box``)."""
    f, path = files[0], paths[0]
    _check_seal(f, path)
    hdrs = [dict(g["Header"].attrs) if "Header" in g else None for g in files]
    hdr = hdrs[0]
    _first(hdr, "NumPart_ThisFile", path, integer=True)     # present, and a whole number
    box_size = _first(hdr, "BoxSize", path)
    if _first(hdr, "ComovingIntegrationOn", path, 0) != 0:
        raise _fail(path, "cosmological (comoving) snapshots are not supported")
    for h, q in zip(hdrs[1:], paths[1:], strict=True):
        if h is None or "NumPart_ThisFile" not in h:
            raise _fail(q, "not a GIZMO snapshot file (its Header or NumPart_ThisFile is missing)")
        for key in SHARED:
            if not np.array_equal(h.get(key), hdr.get(key)):
                raise _fail(q, f"does not belong with {path}: its Header's {key} differs")
    counts = [_first(h, "NumPart_ThisFile", q, integer=True)
              for h, q in zip(hdrs, paths, strict=True)]
    n = sum(counts)
    if n <= 0:
        raise _fail(path, "PartType0 holds no particles")
    if len(files) > 1 and "NumPart_Total" in hdr:
        total = _first(hdr, "NumPart_Total", path, integer=True) + (
            _first(hdr, "NumPart_Total_HighWord", path, 0, integer=True) << 32)
        if total != n:
            raise _fail(path, f"its {len(files)} files hold {n} gas particles, the header's "
                              f"NumPart_Total {total}")
    for g, q, k in zip(files, paths, counts, strict=True):
        if k > 0 and "PartType0" not in g:
            raise _fail(q, "not a GIZMO snapshot (needs the groups Header and PartType0)")
    # (gas group, path, count) of the files that hold gas
    held = [(g["PartType0"], q, k) for g, q, k in zip(files, paths, counts, strict=True)
            if k > 0]

    def dataset(name: str, cols: int | None, required: bool = True,
                dtype=np.float64) -> np.ndarray | None:
        """PartType0/name of every file that holds gas, joined; None where none has it."""
        have = [name in grp for grp, _, _ in held]
        if not any(have):
            if required:
                raise _fail(held[0][1], f"PartType0 lacks the dataset {name}")
            return None
        if not all(have):
            q = held[have.index(False)][1]
            raise _fail(q, f"PartType0 lacks the dataset {name} that the snapshot's other "
                           "files have")
        out = []
        kinds, what = ("iu", "integers") if dtype is None else ("iuf", "numbers")
        for grp, q, k in held:
            ds = grp[name]
            if not isinstance(ds, h5py.Dataset):
                raise _fail(q, f"PartType0/{name} is not a dataset")
            if ds.dtype.kind not in kinds:
                raise _fail(q, f"PartType0/{name} holds {ds.dtype}, not {what}")
            shape = (k,) if cols is None else (k, cols)
            if ds.shape != shape:        # before reading it: a wrong count may be huge
                raise _fail(q, f"PartType0/{name} has shape {ds.shape}, expected {shape}")
            arr = np.asarray(read_data(ds, q, "snapshot"), dtype=dtype)
            if dtype is np.float64 and not np.all(np.isfinite(arr)):
                raise _fail(q, f"PartType0/{name} contains NaN or inf")
            out.append(arr)
        return np.concatenate(out) if len(out) > 1 else out[0]

    coords = dataset("Coordinates", 3)
    vel = dataset("Velocities", 3)
    mass = dataset("Masses", None, required=False)
    if mass is None:
        table = _first(hdr, "MassTable", path, 0.0)
        if table <= 0:
            raise _fail(path, "PartType0 lacks Masses and MassTable[0] is zero")
        mass = np.full(n, table)

    # Convert GIZMO code units to SI (ours are SI already: the factors are 1).
    ul = _unit(hdr, "UnitLength_In_CGS", 100.0, path)
    ours = _ours(f) if len(files) == 1 else None
    lo = 0.0
    if ours is not None:
        if domain is not None:
            raise _fail(path, "a snapshot of ours records its own box: domain is for GIZMO's "
                              "and PySPH's")
        try:
            dim = int(ours.attrs["dim"])
            lengths = np.asarray(ours.attrs["box_lengths"], dtype=np.float64) * ul     # SI
            per = np.asarray(ours.attrs["periodic"]).astype(bool) if periodic is None else \
                periodic
            config = json.loads(ours.attrs.get("config", "{}"))
        except (KeyError, TypeError, ValueError) as exc:    # what we write is none of these
            raise _fail(path, f"its group {GROUP} is damaged ({exc})") from None
        source = "molstress"
    else:
        dim = _detect_dim(coords)
        lo, lengths, per = _gizmo_box(path, coords[:, :dim] * ul, dim,
                                      box_size * ul, periodic, domain)
        config = {}
        source = "gizmo"

    um = _unit(hdr, "UnitMass_In_CGS", 1000.0, path)
    uv = _unit(hdr, "UnitVelocity_In_CGS", 100.0, path)
    ut = ul / uv
    rho_u = um / ul**dim
    p_u = um * ul ** (2 - dim) / ut**2

    def scaled(arr, unit):
        return None if arr is None else arr * unit

    acc = dataset("Acceleration", 3, required=False)
    ids = dataset("ParticleIDs", None, required=False, dtype=None)
    # read before the try, whose errors get the path: dataset's name their file already
    H = scaled(dataset("SmoothingLength", None, required=False), ul)
    rho = scaled(dataset("Density", None, required=False), rho_u)
    p = scaled(dataset("Pressure", None, required=False), p_u)
    time = _time(hdr, path)
    try:
        snap = Snapshot(
            x=coords[:, :dim] * ul - lo, v=vel[:, :dim] * uv, m=mass * um,
            box=Box(lengths, per), time=time,
            H=H, rho=rho, p=p, a=None if acc is None else acc[:, :dim] * (uv / ut),
            ids=ids, config=config, source=source, **_kernel_of(hdr, config))
        return snap.validated()
    except ValueError as exc:
        raise _fail(path, str(exc)) from None
