"""Checkpoints: the whole state of a run in one HDF5 file (``checkpoint.h5`` in the run folder), written atomically.

A checkpoint is a tree: groups of arrays (datasets, stored bit for bit) and scalars (attributes: int, float, bool,
str). :meth:`sphfem.simulation.Simulation.checkpoint_tree` builds it from its systems (the fluid's particles,
sources and sensors; each FEM body's u, v, a and forces; the loop's time, step, dt, probe rows and VTK index) and
:meth:`~sphfem.simulation.Simulation.restore` puts it back, so a resumed run continues bit for bit.

Why HDF5 (h5py) and not ``.npz``: a checkpoint is nested (one group per system), carries metadata as attributes
(the sphfem version and the resolved case, read without loading the particles), and any HDF5 tool (``h5dump``,
``h5py``, ParaView's readers, MATLAB) opens it; its arrays are stored uncompressed, so writing costs little more
than the bytes (see ``benchmarks/checkpoint.py``).

The file is written beside the target under a temporary name, flushed to disk and renamed over it: a crash
(even ``kill -9``) leaves the previous checkpoint or the new one, never a half-written file.
"""

from __future__ import annotations

import os
from pathlib import Path

import h5py
import numpy as np

from .atomic import atomic_path

FILE = "checkpoint.h5"
FORMAT = 1  # bumped when the layout changes; an older file is refused with the version that wrote it


class CheckpointError(Exception):
    """A checkpoint that cannot be read or does not fit the case; the message is one line."""


def _write_group(group: h5py.Group, tree: dict) -> None:
    for key, value in tree.items():
        if isinstance(value, dict):
            _write_group(group.create_group(key), value)
        elif isinstance(value, np.ndarray):
            group.create_dataset(key, data=value)
        elif isinstance(value, bool | int | float | str | np.integer | np.floating | np.bool_):
            group.attrs[key] = value
        else:
            raise TypeError(f"checkpoint: {key!r} is a {type(value).__name__}, not an array or a scalar")


def _scalar(value):
    if isinstance(value, np.bool_):
        return bool(value)
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, np.floating):
        return float(value)
    return value


def _read_group(group: h5py.Group) -> dict:
    tree = {key: _scalar(value) for key, value in group.attrs.items()}
    for key, item in group.items():
        tree[key] = _read_group(item) if isinstance(item, h5py.Group) else item[()]
    return tree


def write_checkpoint(path: Path, tree: dict, meta: dict) -> int:
    """Write ``tree`` (nested dicts of arrays and scalars) and ``meta`` (scalars) atomically; returns the bytes."""
    path = Path(path)
    with atomic_path(path) as tmp:
        with h5py.File(tmp, "w") as f:
            f.attrs["format"] = FORMAT
            for key, value in meta.items():
                f.attrs[key] = value
            _write_group(f.create_group("state"), tree)
        with open(tmp, "rb") as fh:  # on disk before the rename: a power cut keeps one whole file too
            os.fsync(fh.fileno())
    return path.stat().st_size


def read_meta(path: Path) -> dict:
    """The metadata of a checkpoint (version, case, time) without reading the state."""
    path = Path(path)
    if not path.exists():
        raise CheckpointError(f"{path}: no checkpoint (a run writes one every output.checkpoint_interval seconds "
                              "of wall time, on Ctrl-C and at its end)")
    try:
        with h5py.File(path, "r") as f:
            meta = {key: _scalar(value) for key, value in f.attrs.items()}
    except OSError as exc:
        raise CheckpointError(f"{path}: not a readable checkpoint ({exc})") from None
    if meta.get("format") != FORMAT:
        raise CheckpointError(f"{path}: checkpoint format {meta.get('format')} written by sphfem "
                              f"{meta.get('sphfem_version', '?')}; this sphfem reads format {FORMAT}")
    return meta


def read_checkpoint(path: Path) -> tuple[dict, dict]:
    """(state tree, metadata) of a checkpoint."""
    meta = read_meta(path)
    try:
        with h5py.File(path, "r") as f:
            tree = _read_group(f["state"])
    except (OSError, KeyError) as exc:
        raise CheckpointError(f"{path}: damaged checkpoint ({exc})") from None
    return tree, meta
