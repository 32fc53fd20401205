"""HDF5 files opened so that a file system's failures reach the user as one line.

Writes: ``write_hdf5`` builds the file in memory (HDF5's core driver, no backing store) and
writes its image in one call, atomically (``atomic_path``). HDF5 writing to a disk that fills
up failed in ways a run could not report: a RuntimeError from ``close``, a screen of
'Exception ignored' from h5py's cleanup, messages of several lines naming the temporary file,
and at times a crash (SIGBUS, SIGSEGV). Now a full disk is the one OSError of that write,
naming the file. The price is memory for one file's image while it is written, and time: a
snapshot of 336² particles (12.7 MB) takes 53 ms to write instead of 30, a checkpoint (16.3 MB)
40 ms instead of 15 (one MFM step of them takes 0.14 s on 2 threads, a WCSPH step 0.024 s,
and outputs come hundreds of steps apart).

Reads: HDF5 locks every file it opens (``flock``). On a file system without working locks
(NFS without its lock daemon, some Lustre and GPFS mounts) that fails with ENOLCK, EIO,
EOPNOTSUPP or Lustre's 524, and h5py opens nothing: the well-known "unable to lock file",
which users get past by exporting ``HDF5_USE_FILE_LOCKING=FALSE``. ``open_hdf5`` opens such a
file without the lock instead, as that variable would. A lock that another process holds
(EAGAIN: GIZMO writing a snapshot in place, or an h5py session that has the file open to
write) is still refused, and said to be. Our own files need no lock: they are renamed into
place whole, so no reader meets one half written.

A damaged file (a copy cut short, a byte changed in its metadata) fails as HDF5 comes to the
part it cannot parse: h5py raises an OSError, a KeyError or RuntimeError ("Unable to
synchronously open object (message type not found)"), or a ValueError of a datatype it cannot
represent. ``read_hdf5`` turns each of them into one ValueError that names the file.

Checksums: a byte changed in a dataset's data (a coordinate's digits) leaves the metadata
whole, and HDF5 read it as written. So ``put`` stores every array of ours with HDF5's
Fletcher-32 filter, in chunks of whole rows of at most ``CHUNK_BYTES``, and ``read_data``
turns HDF5's failure to read such a chunk ("filter returned failure during read") into a
ValueError that names the file and the dataset: a resume no longer goes on from a damaged
checkpoint. Any HDF5 reader (h5py, yt, GIZMO reading initial conditions) checks the sums by
itself; files of older versions, GIZMO's and PySPH's have none and are read as before.
Attributes have no such filter: ``seal`` stores a CRC-32 of a file's attributes (a
checkpoint's, a fields file's; a snapshot's Header and molstress group), which ``check_seal``
compares. The sums cost 4 bytes a chunk, plus an index of 2.3 kB for each chunked dataset (a
file of 100 particles grows from 24 kB to 45 kB), and time: in ``benchmarks/bench_io.py``
(336², 2 cores) a checkpoint took 56 ms to write instead of 42 and 15 ms to read instead of 7,
a snapshot 5 to 10 ms more either way, where one MFM step of them takes 0.14 s and outputs come
hundreds of steps apart.
"""

from __future__ import annotations

import contextlib
import errno
import json
import os
import zlib
from collections.abc import Iterator
from pathlib import Path

import h5py
import numpy as np

from .atomic import atomic_path

#: errno of a lock that another process holds, as against a file system that has no locks
HELD = {errno.EAGAIN, errno.EWOULDBLOCK}

#: bytes of a checksummed chunk (``put``): HDF5's default chunk cache is 1 MiB
CHUNK_BYTES = 1 << 20

#: the attribute that holds the CRC-32 of its object's other attributes (``seal``)
CHECKSUM = "checksum"


def open_hdf5(path: str | os.PathLike) -> h5py.File:
    """``h5py.File(path, "r")``, opened without HDF5's file lock where the file system
    cannot lock; ValueError, naming ``path``, where another process holds the lock."""
    try:
        return h5py.File(path, "r")
    except OSError as exc:
        if "unable to lock file" not in str(exc):
            raise
        if exc.errno in HELD:
            raise ValueError(f"{path}: another process has it open to write (HDF5's file lock "
                             "is taken); let it close the file, then try again") from None
        return h5py.File(path, "r", locking=False)


@contextlib.contextmanager
def read_hdf5(path: str | os.PathLike) -> Iterator[h5py.File]:
    """``open_hdf5(path)`` for a block that reads it (``with read_hdf5(path) as f:``), in which
    HDF5's failure to read the file is a ValueError ``PATH: unreadable HDF5 file (why)``: an
    OSError, or the KeyError, RuntimeError, ValueError or TypeError that h5py itself raises
    for metadata it cannot parse. Other exceptions, and those of our own code, pass as they
    are."""
    try:
        with open_hdf5(path) as f:
            yield f
    except OSError as exc:
        raise ValueError(f"{path}: unreadable HDF5 file ({exc})") from None
    except (KeyError, RuntimeError, ValueError, TypeError) as exc:
        if not _raised_by_h5py(exc):     # ours, which names the file where it should
            raise
        why = exc.args[0] if len(exc.args) == 1 else exc    # a KeyError's str() adds quotes
        raise ValueError(f"{path}: unreadable HDF5 file ({why})") from None


@contextlib.contextmanager
def read_own(path: Path, kind: str, is_kind, magic: str,
             unversioned: bool = False) -> Iterator[h5py.File]:
    """``read_hdf5(path)`` of one of our own files, a ``kind`` (checkpoint, fields file) of
    the format ``magic``, once it is known to be one: a ValueError naming ``path`` where there
    is no file, it is not HDF5, ``is_kind(f)`` says it is not a ``kind`` (of any version),
    its attributes fail their checksum (``check_seal``), or its format attribute is another
    version's (or missing, unless ``unversioned``: the first version had none)."""
    if not path.is_file():
        raise ValueError(f"{path}: no {kind} there")
    if not h5py.is_hdf5(path):
        raise ValueError(f"{path}: not an HDF5 file, so not a {kind}")
    with read_hdf5(path) as f:       # truncated, or damaged where HDF5 reads it
        if not is_kind(f):
            raise ValueError(f"{path}: not a molstress {kind}")
        check_seal(path, kind, f)
        fmt = text(f.attrs.get("format"))
        if fmt != magic and not (fmt is None and unversioned):
            raise ValueError(f"{path}: {kind} format {fmt!r} of another molstress version; "
                             f"this one reads {magic!r}")
        yield f


def _raised_by_h5py(exc: BaseException) -> bool:
    """Whether the innermost frame of ``exc``'s traceback is h5py's (its .pyx or .py files)."""
    tb = exc.__traceback__
    while tb is not None and tb.tb_next is not None:
        tb = tb.tb_next
    return tb is not None and "h5py" in Path(tb.tb_frame.f_code.co_filename).parts


@contextlib.contextmanager
def write_hdf5(path: str | os.PathLike) -> Iterator[h5py.File]:
    """An empty HDF5 file to fill (``with write_hdf5(path) as f:``), written to ``path``
    atomically when the block ends without an exception (nothing is written when it raises).
    A failed write (a full disk, a quota) is an OSError naming ``path``."""
    path = Path(path)
    with h5py.File(path.name, "w", driver="core", backing_store=False) as f:
        yield f
        f.flush()
        image = f.id.get_file_image()
    with atomic_path(path) as tmp:
        tmp.write_bytes(image)


def put(group: h5py.Group, name: str, data) -> h5py.Dataset:
    """``group[name] = data``, stored with a Fletcher-32 checksum of each chunk (chunks of whole
    rows, of CHUNK_BYTES at most). A scalar or an empty array, which HDF5 cannot chunk, is
    stored as it is."""
    a = np.asarray(data)
    if a.ndim == 0 or a.size == 0:
        return group.create_dataset(name, data=a)
    chunks = -(-a.nbytes // CHUNK_BYTES)       # as many as it takes, of equal rows: HDF5
    rows = -(-len(a) // chunks)               # stores the last one whole, padding and all
    return group.create_dataset(name, data=a, chunks=(rows,) + a.shape[1:], fletcher32=True)


def read_data(ds: h5py.Dataset, path: str | os.PathLike, what: str) -> np.ndarray:
    """``ds[()]``; a ValueError ``PATH: a damaged WHAT (its NAME ...)`` where a filter of the
    dataset fails: a checksum that does not match its data (``put``), or a compressed chunk
    that does not decompress. Either way the data changed after they were written."""
    try:
        return ds[()]
    except OSError as exc:
        if "filter returned failure" not in str(exc):
            raise
        raise ValueError(f"{path}: a damaged {what} (its {ds.name.lstrip('/')} fails HDF5's "
                         "checksum or decompression: its data changed after they were "
                         "written)") from None


def dataset(f: h5py.Group, name: str, path: str | os.PathLike, what: str) -> h5py.Dataset:
    """``f[name]`` of one of our files, a ``what`` (checkpoint, fields file); a ValueError
    ``PATH: a damaged WHAT (its dataset NAME is missing)`` where it is not a dataset."""
    ds = f.get(name)
    if not isinstance(ds, h5py.Dataset):
        raise ValueError(f"{path}: a damaged {what} (its dataset {name} is missing)")
    return ds


def read_array(f: h5py.Group, name: str, shape: tuple[int, ...], path: str | os.PathLike,
               what: str, row: str, positive: bool = False,
               integers: bool = False) -> np.ndarray:
    """The dataset ``name`` of one of our files, a ``what``, as we write it: of ``shape``,
    float64 (integers where ``integers``), finite, and > 0 where ``positive``; its shape and
    type checked before it is read. A ValueError ``PATH: a damaged WHAT (its NAME ...)``
    otherwise, a bad value named by its ``row`` (particle, point) along the first axis: where
    a file was damaged (or edited) after it was written, the reader would take arrays of
    another shape or type, or NaN, as they are."""
    ds = dataset(f, name, path, what)
    if ds.shape != shape:
        raise ValueError(f"{path}: a damaged {what} (its {name} has shape {ds.shape}, "
                         f"expected {shape})")
    if not (ds.dtype.kind in "iu" if integers else
            (ds.dtype.kind == "f" and ds.dtype.itemsize == 8)):
        raise ValueError(f"{path}: a damaged {what} (its {name} holds {ds.dtype}, not "
                         f"{'integers' if integers else 'float64'})")
    a = read_data(ds, path, what)
    if integers:
        return a
    a = a.astype(np.float64, copy=False)     # native byte order
    bad = ~np.isfinite(a)
    if positive:
        bad |= ~(a > 0)
    if bad.any():
        i = int(np.argmax(bad.reshape(shape[0], -1).any(axis=1)))
        how = "is not a finite number > 0" if positive else "is not finite"
        raise ValueError(f"{path}: a damaged {what} (its {name} {how} at {row} {i}: "
                         f"{a[i].tolist()})")
    return a


def put_text(obj: h5py.HLObject, key: str, value: str) -> None:
    """``obj.attrs[key] = value`` as a string of fixed length (UTF-8; h5py reads it as bytes,
    see ``text``), stored in the attribute itself: a variable-length string keeps its bytes in
    the file's global heap, whose damage can crash HDF5 as it reads them."""
    b = value.encode()
    obj.attrs.create(key, b, dtype=h5py.string_dtype("utf-8", max(1, len(b))))


def seal(holder: h5py.HLObject, *others: h5py.HLObject) -> None:
    """Store as ``holder``'s attribute CHECKSUM the CRC-32 of the attributes, as stored, of
    ``others`` and of ``holder`` itself, which ``check_seal`` compares: HDF5 keeps no sum of
    attributes, so a changed digit of a checkpoint's t or of its config's ν was resumed from.
    Call it once they are all written."""
    holder.attrs[CHECKSUM] = np.uint32(_crc(others + (holder,)))


def check_seal(path: str | os.PathLike, what: str, holder: h5py.HLObject,
               *others: h5py.HLObject) -> None:
    """A ValueError ``PATH: a damaged WHAT (...)`` where the attributes that ``seal(holder,
    *others)`` summed no longer match their CHECKSUM; nothing to check where ``holder`` has
    none (files of older versions)."""
    if CHECKSUM not in holder.attrs:
        return
    stored = holder.attrs[CHECKSUM]
    if not (np.ndim(stored) == 0 and np.asarray(stored).dtype.kind in "iu"
            and int(stored) == _crc(others + (holder,))):
        raise ValueError(f"{path}: a damaged {what} (its attributes do not match their "
                         "checksum: one of them changed after it was written)")


def text(value) -> str | None:
    """A string attribute as str (h5py reads those of fixed length as bytes); None for a value
    of another type, or bytes that are not UTF-8."""
    if isinstance(value, bytes):
        try:
            return value.decode()
        except UnicodeDecodeError:
            return None
    return value if isinstance(value, str) else None


def _crc(objs: tuple[h5py.HLObject, ...]) -> int:
    """CRC-32 of the attributes of ``objs`` but CHECKSUM, in a canonical form: JSON, with
    numpy's scalars and arrays as Python's, and bytes (as fixed-length strings read) as str."""
    def plain(v):
        if isinstance(v, np.ndarray):
            v = v.tolist()           # Python numbers, bytes for strings
        elif isinstance(v, np.generic):
            v = v.item()
        if isinstance(v, bytes):
            return v.decode(errors="surrogateescape")
        return [plain(u) for u in v] if isinstance(v, list) else v
    attrs = [{k: plain(v) for k, v in o.attrs.items() if k != CHECKSUM} for o in objs]
    return zlib.crc32(json.dumps(attrs, sort_keys=True).encode(errors="surrogateescape"))
