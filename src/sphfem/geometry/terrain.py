"""Terrain from an elevation raster: the floor of a 3-D tank as a surface z = f(x, y).

Rasters: ESRI ASCII grids (``.asc``, read here: a header of ``ncols``, ``nrows``, ``xllcorner`` or ``xllcenter``,
``yllcorner`` or ``yllcenter``, ``cellsize``, optionally ``NODATA_value``, then ``nrows`` rows of elevations, the
northernmost first) and GeoTIFF (``.tif``, ``.tiff``; needs rasterio, the ``sites`` extra). Raster coordinates map
to the case's by ``(X - offset) * scale``; the offset defaults to the crop's lower-left corner and its lowest
elevation, so the terrain's lowest point lies on z = 0 and the crop's corner at the tank's origin. Between cell
centres the surface is bilinear; beyond the outermost centres it is held at the edge value.

The floor's boundary particles lie on the lattice of the tank's footprint (spacing dx, under the side walls too)
in ``layers`` layers beneath the surface along its normal, (k + 1/2) dx deep: the spacing along the surface is
dx / cos(slope) (1.06 dx at 20 degrees, 1.22 dx at 35 degrees). Side walls stand on the terrain.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np


class TerrainError(ValueError):
    """A raster that cannot be used; the message is one line."""


@dataclass(slots=True, frozen=True)
class Terrain:
    """A surface on a regular grid: x (nx,), y (ny,) the cell centres, z (nx, ny) the elevations (m, case frame)."""

    x: np.ndarray
    y: np.ndarray
    z: np.ndarray

    def height(self, xy: np.ndarray) -> np.ndarray:
        """Bilinear elevation at points (n, >= 2), held at the edge values outside the grid."""
        return _bilinear(self.x, self.y, self.z, np.asarray(xy, dtype=float)[:, 0], np.asarray(xy, dtype=float)[:, 1])

    def normal(self, xy: np.ndarray) -> np.ndarray:
        """Unit upward normals (n, 3) of the surface (central differences of the bilinear surface)."""
        xy = np.asarray(xy, dtype=float)
        e = 0.25 * min(self.x[1] - self.x[0] if self.x.size > 1 else 1.0, self.y[1] - self.y[0] if self.y.size > 1 else 1.0)
        gx = (self.height(xy + [e, 0.0]) - self.height(xy - [e, 0.0])) / (2 * e)
        gy = (self.height(xy + [0.0, e]) - self.height(xy - [0.0, e])) / (2 * e)
        n = np.stack([-gx, -gy, np.ones_like(gx)], axis=1)
        return n / np.linalg.norm(n, axis=1, keepdims=True)


def _bilinear(gx, gy, gz, x, y) -> np.ndarray:
    def locate(g, v):
        if g.size == 1:
            return np.zeros(v.shape, dtype=np.int64), np.zeros(v.shape)
        v = np.clip(v, g[0], g[-1])
        i = np.clip(np.searchsorted(g, v) - 1, 0, g.size - 2)
        return i, (v - g[i]) / (g[i + 1] - g[i])

    i, fx = locate(gx, x)
    j, fy = locate(gy, y)
    i1 = np.minimum(i + 1, gx.size - 1)
    j1 = np.minimum(j + 1, gy.size - 1)
    return ((1 - fx) * (1 - fy) * gz[i, j] + fx * (1 - fy) * gz[i1, j] + (1 - fx) * fy * gz[i, j1]
            + fx * fy * gz[i1, j1])


def read_asc(path: Path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """An ESRI ASCII grid: cell-centre coordinates x (ncols,), y (nrows,) ascending, z (ncols, nrows), NaN for NODATA."""
    try:
        lines = path.read_text().split("\n")
    except (OSError, UnicodeDecodeError) as exc:
        raise TerrainError(f"{path}: cannot read the raster ({exc})") from None
    head = {}
    k = 0
    while k < len(lines) and lines[k].strip() and lines[k].split()[0][0].isalpha():
        parts = lines[k].split()
        if len(parts) != 2:
            raise TerrainError(f"{path}: header line {k + 1} {lines[k].strip()!r} is not 'key value'")
        head[parts[0].lower()] = parts[1]
        k += 1
    try:
        nc, nr = int(head["ncols"]), int(head["nrows"])
        cs = float(head["cellsize"])
        centre = "xllcenter" in head
        x0 = float(head["xllcenter" if centre else "xllcorner"])
        y0 = float(head["yllcenter" if centre else "yllcorner"])
        nodata = float(head.get("nodata_value", "nan"))
        values = np.array(" ".join(lines[k:]).split(), dtype=float)
    except (KeyError, ValueError) as exc:
        raise TerrainError(f"{path}: not an ESRI ASCII grid (header needs ncols, nrows, xllcorner or xllcenter, "
                           f"yllcorner or yllcenter, cellsize; {type(exc).__name__}: {exc})") from None
    if nc < 1 or nr < 1 or not cs > 0:
        raise TerrainError(f"{path}: ncols = {nc}, nrows = {nr}, cellsize = {cs}: need positive sizes")
    if values.size != nc * nr:
        raise TerrainError(f"{path}: {values.size} elevations for ncols x nrows = {nc} x {nr} = {nc * nr}")
    z = values.reshape(nr, nc)[::-1].T.copy()  # rows run north to south in the file
    z[z == nodata] = np.nan
    off = 0.0 if centre else 0.5 * cs
    return x0 + off + cs * np.arange(nc), y0 + off + cs * np.arange(nr), z


def write_asc(path: Path, z: np.ndarray, cellsize: float, corner=(0.0, 0.0), centre: bool = False,
              decimals: int = 6) -> Path:
    """Write elevations z (ncols, nrows) (x east, y north, as :func:`read_asc` returns them) as an ESRI ASCII grid
    whose lower-left cell has its corner (or, with ``centre``, its centre) at ``corner``; rows north first, values
    to ``decimals`` places, NaN as NODATA -9999."""
    nx, ny = z.shape
    key = "center" if centre else "corner"
    head = (f"ncols {nx}\nnrows {ny}\nxll{key} {corner[0]}\nyll{key} {corner[1]}\ncellsize {cellsize}\n"
            "NODATA_value -9999\n")
    values = np.where(np.isnan(z), -9999.0, z)
    rows = "\n".join(" ".join(f"{values[i, j]:.{decimals}f}" for i in range(nx)) for j in range(ny - 1, -1, -1))
    path.write_text(head + rows + "\n")
    return path


def read_geotiff(path: Path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    try:
        import rasterio
    except ImportError:
        raise TerrainError(f"{path}: reading GeoTIFF needs rasterio (pip install 'sphfem[sites]'), or convert the "
                           "raster to ESRI ASCII (.asc)") from None
    with rasterio.open(path) as src:
        t = src.transform
        if t.b != 0 or t.d != 0:
            raise TerrainError(f"{path}: a rotated raster (transform {t}); resample it north-up first")
        z = src.read(1, masked=True).astype(float).filled(np.nan)
        x = t.c + t.a * (np.arange(src.width) + 0.5)
        y = t.f + t.e * (np.arange(src.height) + 0.5)
    z = z.T
    if t.e < 0:  # north-up: rows from the top
        y, z = y[::-1], z[:, ::-1]
    return x, y, np.ascontiguousarray(z)


@lru_cache(maxsize=4)
def _terrain(path: str, mtime: float, crop, offset, scale: float, resample) -> Terrain:
    p = Path(path)
    x, y, z = read_geotiff(p) if p.suffix.lower() in (".tif", ".tiff") else read_asc(p)
    cs = (x[1] - x[0]) if x.size > 1 else (y[1] - y[0]) if y.size > 1 else 1.0
    if crop is not None:
        x0, y0, x1, y1 = crop
        ix = (x >= x0) & (x <= x1)
        iy = (y >= y0) & (y <= y1)
        if ix.sum() < 2 or iy.sum() < 2:
            raise TerrainError(f"crop {list(crop)}: holds {ix.sum()} x {iy.sum()} cell centres of the raster "
                               f"(x {x[0]:g} .. {x[-1]:g}, y {y[0]:g} .. {y[-1]:g}); needs at least 2 x 2")
        x, y, z = x[ix], y[iy], z[np.ix_(ix, iy)]
    if np.isnan(z).any():
        raise TerrainError(f"{path}: {int(np.isnan(z).sum())} NODATA cells in the area used; crop them away")
    if offset is None:
        offset = (x[0] - 0.5 * cs, y[0] - 0.5 * cs, float(z.min()))
    x = (x - offset[0]) * scale
    y = (y - offset[1]) * scale
    z = (z - offset[2]) * scale
    if resample is not None:  # new cells over the same extent (cell edges), centres half a new cell inside

        def cells(g):
            half = 0.5 * (g[1] - g[0]) if g.size > 1 else 0.5 * cs * scale
            lo, hi = g[0] - half, g[-1] + half
            n = max(2, int(round((hi - lo) / resample)))
            return lo + (hi - lo) * (np.arange(n) + 0.5) / n

        xs, ys = cells(x), cells(y)
        nx, ny = xs.size, ys.size
        gx, gy = np.meshgrid(xs, ys, indexing="ij")
        z = _bilinear(x, y, z, gx.ravel(), gy.ravel()).reshape(nx, ny)
        x, y = xs, ys
    return Terrain(np.ascontiguousarray(x), np.ascontiguousarray(y), np.ascontiguousarray(z))


def load_terrain(spec) -> Terrain:
    """The case's ``[terrain]`` (schema ``Terrain``) as a surface in the case frame; :class:`TerrainError` if unusable."""
    p = Path(spec.path)
    if not p.is_file():
        raise TerrainError(f"{p}: no such raster file")
    return _terrain(str(p.resolve()), p.stat().st_mtime, tuple(spec.crop) if spec.crop else None,
                    tuple(spec.offset) if spec.offset else None, float(spec.scale), spec.resample)


def check_cover(terrain: Terrain, size, dx: float) -> None:
    """The raster covers the tank's footprint (within half a cell) and lies inside the tank's height."""
    half = [0.5 * (g[1] - g[0]) if g.size > 1 else 0.0 for g in (terrain.x, terrain.y)]
    tol = 1e-9 * max(size)
    for a, (g, name) in enumerate(((terrain.x, "x"), (terrain.y, "y"))):
        if g[0] - half[a] > tol or g[-1] + half[a] < size[a] - tol:
            raise TerrainError(f"the raster spans {name} = {g[0] - half[a]:g} .. {g[-1] + half[a]:g} m in the case "
                               f"frame; it must cover the tank's 0 .. {size[a]:g} m (set offset, crop or scale)")
    low, high = float(terrain.z.min()), float(terrain.z.max())
    if low < -tol or high > size[2] - 2 * dx:
        raise TerrainError(f"the terrain's elevations run {low:g} .. {high:g} m in the case frame; they must lie in "
                           f"0 .. {size[2] - 2 * dx:g} m (the tank's height less 2 dx; set offset or scale)")


def floor_particles(terrain: Terrain, size, dx: float, layers: int,
                    pad: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Boundary particles (n, 3) of the terrain: under each footprint lattice point (spacing dx, over the side
    walls' pad), ``layers`` particles (k + 1/2) dx beneath the surface along its normal; their ghost nodes
    (n, 3), the mirror images through the surface, (k + 1/2) dx above it (mDBC, English et al. 2022); and the
    volume (n,) each stands for, dx^3 / n_z: a footprint cell dx^2 covers dx^2 / n_z of the sloping surface, and
    the layer is dx deep along its normal."""
    from .lattice import axis_points, grid_points

    xy = grid_points(axis_points(-pad, size[0] + pad, dx, False), axis_points(-pad, size[1] + pad, dx, False))
    top = np.column_stack([xy, terrain.height(xy)])
    n = terrain.normal(xy)
    depth = [(k + 0.5) * dx * n for k in range(layers)]
    volume = np.tile(dx**3 / n[:, 2], layers)
    return np.concatenate([top - d for d in depth]), np.concatenate([top + d for d in depth]), volume


def depth_below(terrain: Terrain, pts: np.ndarray) -> np.ndarray:
    """Height of points above the surface, along the vertical (negative below it)."""
    return pts[:, 2] - terrain.height(pts[:, :2])


def layer_base(terrain: Terrain, pts: np.ndarray, dx: float, gap: float = 0.5) -> np.ndarray:
    """Lowest height above the ground (vertically) a fluid particle may start at, under points (n, >= 2): ``gap``
    dx off the ground along its normal, gap dx / n_z (0 for a fluid that is packed). A layer ``depth`` deep takes
    the lattice points from there up to depth above it: depth / dx particles per column on average, its mass
    rho depth per unit of footprint."""
    return gap * dx / terrain.normal(pts[:, :2])[:, 2]


def layer_pressure(terrain: Terrain | None, pts: np.ndarray, layers, g: float, margin: float, dx: float,
                   gap: float = 0.5) -> np.ndarray:
    """Initial pressure (Pa) of layers ``(lo, hi, rho, depth)`` of fluid (see ``layer_base``) at points inside a
    layer's footprint (within ``margin``): that of a layer sliding along the ground, rho g times the depth below
    its surface normal to the ground, times the normal component of gravity: rho g n_z^2 (s - z), the surface s
    ``gap`` dx above the layer's highest lattice rows (ground + depth + layer_base - gap dx: on a flat ground the
    box's surface); it grows on below the ground."""
    p = np.zeros(pts.shape[0])
    if not layers:
        return p
    ground = terrain.height(pts[:, :2])
    nz = terrain.normal(pts[:, :2])[:, 2]
    surface = ground + layer_base(terrain, pts, dx, gap) - gap * dx
    for lo, hi, rho, depth in layers:
        over = np.ones(pts.shape[0], dtype=bool)
        for a in range(2):
            over &= (pts[:, a] >= lo[a] - margin) & (pts[:, a] <= hi[a] + margin)
        p += np.where(over, rho * g * nz**2 * np.maximum(0.0, surface + depth - pts[:, 2]), 0.0)
    return p


__all__ = ["Terrain", "TerrainError", "load_terrain", "check_cover", "floor_particles", "depth_below", "layer_base",
           "layer_pressure", "read_asc",
           "write_asc"]
