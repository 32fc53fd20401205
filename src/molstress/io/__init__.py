"""Snapshots and analysis output (GIZMO-format HDF5, SI units, atomic writes; ``read_fields``
reads an analysis' fields.hdf5 back); PySPH's output is read too (``read_snapshot`` with its
domain); VTK ``.vtu``/``.pvd`` for ParaView (``io.vtk``)."""

from .fields import FieldsFile, read_fields, write_fields, write_fields_vtu
from .gizmo import (YT_UNIT_BASE, Snapshot, output_snapshots, read_snapshot, run_snapshots,
                    write_snapshot)
from .vtk import write_pvd, write_vtu

__all__ = ["FieldsFile", "Snapshot", "YT_UNIT_BASE", "output_snapshots", "read_fields",
           "read_snapshot", "run_snapshots", "write_fields", "write_fields_vtu", "write_pvd",
           "write_snapshot", "write_vtu"]
