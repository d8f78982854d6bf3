"""Particle snapshots for ParaView: one ``.vtu`` point cloud per output time plus a ``.pvd``.

Layout under ``out_dir``::

    particles.pvd               collection: one <DataSet timestep=... file=vtk/...> per frame
    vtk/particles_00000.vtu     frame 0
    vtk/particles_00001.vtu     frame 1, ...

The ``.vtu`` files are written by :func:`pyevtk.hl.pointsToVTK` and the collection by
:class:`pyevtk.vtk.VtkGroup`. Both are written to a temporary name and moved into place
(:func:`landsurge.output.files.atomic_path`), and the ``.pvd`` is rewritten after every
frame, so a run that stops early still leaves a complete, readable series.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
from pyevtk.hl import pointsToVTK
from pyevtk.vtk import VtkGroup

from landsurge.output.files import atomic_path

_XML_UNSAFE = set('"<>&')


class VtkSeriesWriter:
    """Write a time series of 2-D particle snapshots as VTK files with a ParaView collection.

    Parameters
    ----------
    out_dir:
        Run output folder; frames go to ``out_dir/vtk/`` and the collection to
        ``out_dir/<stem>.pvd``.
    stem:
        Base name of the frame files and of the collection.

    Frames already present in ``out_dir/vtk`` from an earlier run are not deleted, but
    they are overwritten frame by frame and only the frames of this writer are listed
    in the ``.pvd``.
    """

    def __init__(self, out_dir: str | os.PathLike, stem: str = "particles") -> None:
        self.out_dir = Path(out_dir)
        self.stem = stem
        self.vtk_dir = self.out_dir / "vtk"
        self.pvd_path = self.out_dir / f"{stem}.pvd"
        self._frames: list[tuple[float, Path]] = []

    @property
    def files(self) -> list[Path]:
        """The ``.vtu`` files written so far, in write order."""
        return [path for _, path in self._frames]

    @property
    def times(self) -> list[float]:
        """The simulated times of the frames written so far, in seconds."""
        return [time_s for time_s, _ in self._frames]

    def write(
        self,
        time_s: float,
        x: np.ndarray,
        y: np.ndarray,
        point_data: dict[str, np.ndarray],
    ) -> Path:
        """Write one frame (z = 0) and rewrite the collection; return the ``.vtu`` path.

        ``point_data`` maps field names to per-particle arrays: 1-D arrays are scalar
        fields (floats stored as Float64, integers and booleans as Int32, or Int64 when
        out of the Int32 range), and arrays of shape ``(n, 2)`` or ``(n, 3)`` are vector
        fields (e.g. velocity; a 2-D vector gets a zero z component).
        """
        x_c, y_c = _coordinates(x, y)
        data = {name: _point_field(name, values, x_c.size) for name, values in point_data.items()}
        vtu_path = self.vtk_dir / f"{self.stem}_{len(self._frames):05d}.vtu"
        with atomic_path(vtu_path) as tmp:
            pointsToVTK(_without_suffix(tmp), x_c, y_c, np.zeros_like(x_c), data=data)
        self._frames.append((float(time_s), vtu_path))
        self._write_collection()
        return vtu_path

    def _write_collection(self) -> None:
        """Rewrite the ``.pvd`` collection atomically, with paths relative to ``out_dir``."""
        with atomic_path(self.pvd_path) as tmp:
            group = VtkGroup(_without_suffix(tmp))
            for time_s, path in self._frames:
                group.addFile(filepath=str(path), sim_time=time_s)
            group.save()


def _without_suffix(path: Path) -> str:
    """Return ``path`` without its suffix (pyevtk appends ``.vtu`` / ``.pvd`` itself)."""
    return str(path.with_suffix(""))


def _coordinates(x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Return x and y as C-contiguous float64 1-D arrays of the same, non-zero length."""
    x_c = np.ascontiguousarray(x, dtype=np.float64)
    y_c = np.ascontiguousarray(y, dtype=np.float64)
    if x_c.ndim != 1 or x_c.shape != y_c.shape:
        raise ValueError(f"x and y must be 1-D of equal length, got shapes {x_c.shape} and {y_c.shape}")
    if x_c.size == 0:
        raise ValueError("cannot write a VTK frame with no particles")
    return x_c, y_c


def _point_field(name: str, values: np.ndarray, n_points: int) -> np.ndarray | tuple:
    """Convert one point-data array to what pyevtk accepts (a 1-D array or a 3-tuple)."""
    if not name or _XML_UNSAFE & set(name):
        raise ValueError(f"point-data name {name!r} must be non-empty and free of {''.join(sorted(_XML_UNSAFE))}")
    array = np.asarray(values)
    if array.shape == (n_points,):
        return _scalar_field(array)
    if array.ndim == 2 and array.shape[0] == n_points and array.shape[1] in (2, 3):
        return _vector_field(array)
    raise ValueError(
        f"point-data {name!r} has shape {array.shape}; expected ({n_points},), "
        f"({n_points}, 2) or ({n_points}, 3)"
    )


def _scalar_field(array: np.ndarray) -> np.ndarray:
    """Return a scalar field as contiguous Int32 (integers, booleans) or Float64.

    Integers outside the Int32 range are kept as Int64 rather than wrapped.
    """
    if array.dtype.kind not in "biu":
        return np.ascontiguousarray(array, dtype=np.float64)
    if array.dtype.kind != "b" and not _fits_int32(array):
        return np.ascontiguousarray(array, dtype=np.int64)
    return np.ascontiguousarray(array, dtype=np.int32)


def _fits_int32(array: np.ndarray) -> bool:
    """Whether every value of an integer array fits in Int32."""
    info = np.iinfo(np.int32)
    return bool(array.size == 0 or (array.min() >= info.min and array.max() <= info.max))


def _vector_field(array: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Return an (n, 2) or (n, 3) field as three contiguous float64 components."""
    components = [np.ascontiguousarray(array[:, k], dtype=np.float64) for k in range(array.shape[1])]
    if len(components) == 2:
        components.append(np.zeros_like(components[0]))
    return tuple(components)
