"""Snapshots and analysis output (GIZMO-format HDF5, SI units, atomic writes); PySPH's output is
read too (``read_snapshot`` with its domain)."""

from .fields import write_fields
from .gizmo import YT_UNIT_BASE, Snapshot, read_snapshot, write_snapshot

__all__ = ["Snapshot", "YT_UNIT_BASE", "read_snapshot", "write_fields", "write_snapshot"]
