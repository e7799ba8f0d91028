"""ParaView output: one ``.vtu`` per snapshot and part, and a ``.pvd`` time index (``vtk/sphfem.pvd``).

Parts: ``fluid`` and ``boundary`` (walls and obstacles), then one ``solid_NAME`` per FEM body.
Files are written atomically; the ``.pvd`` is rewritten
after each complete snapshot, so it only ever lists whole files.
"""

from __future__ import annotations

from pathlib import Path
from xml.sax.saxutils import quoteattr

import meshio
import numpy as np

from .atomic import atomic_path, write_text


def write_vtu(path: Path, points: np.ndarray, point_data: dict[str, np.ndarray], cells=None,
              cell_data: dict[str, np.ndarray] | None = None) -> None:
    """A mesh (``cells`` = (meshio cell type, connectivity)) or, without cells, points as vertices."""
    pts = np.zeros((points.shape[0], 3))
    pts[:, : points.shape[1]] = points
    pdata = {}
    for k, v in point_data.items():
        if v.ndim == 2 and v.shape[1] == 2:  # pad 2-D vectors so ParaView shows them as vectors
            v = np.column_stack([v, np.zeros(len(v))])
        pdata[k] = v
    if cells is None:
        block = [("vertex", np.arange(len(pts), dtype=np.int64).reshape(-1, 1))] if len(pts) else []
        cdata = None
    else:
        block = [cells]
        cdata = {k: [v] for k, v in (cell_data or {}).items()} or None
    mesh = meshio.Mesh(pts, block, point_data=pdata, cell_data=cdata)
    with atomic_path(path) as tmp:
        meshio.write(tmp, mesh, file_format="vtu", binary=True, compression="zlib")


class PvdSeries:
    """A ParaView collection: (time, part, file) entries, rewritten atomically as entries are added."""

    def __init__(self, folder: Path, name: str = "sphfem", entries: list[tuple[float, int, str]] | None = None):
        """``entries``: those of a resumed run (the list is extended in place); the .pvd is rewritten with them."""
        self.folder = Path(folder)
        self.folder.mkdir(parents=True, exist_ok=True)
        self.path = self.folder / f"{name}.pvd"
        self.entries = entries if entries is not None else []
        if self.entries:
            self.write()

    def add(self, t: float, files: list[str]) -> None:
        for part, f in enumerate(files):
            self.entries.append((t, part, f))
        self.write()

    def write(self) -> None:
        rows = "\n".join(
            f'    <DataSet timestep="{t:.9g}" group="" part="{part}" file={quoteattr(f)}/>' for t, part, f in self.entries
        )
        text = (
            '<?xml version="1.0"?>\n<VTKFile type="Collection" version="0.1" byte_order="LittleEndian">\n'
            f"  <Collection>\n{rows}\n  </Collection>\n</VTKFile>\n"
        )
        write_text(self.path, text)
