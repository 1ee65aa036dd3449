"""The ground under a world: a DEM read from a file, resampled into the local frame, and the
exact clearance tests of points and segments above it.

Reading. SRTM ``.hgt`` tiles (1″: 3601², 3″: 1201² big-endian int16 posts, first row the
northern edge, first column the western, the name the south-west corner, void −32768; heights
above the EGM96 geoid) are read with numpy. GeoTIFFs go through rasterio (the ``geo`` extra),
imported only for them. A ``.npz`` grid (``heights`` rows north to south, ``north``, ``west``,
``step`` in degrees, optional ``void`` and ``datum``) carries a DEM that is not a whole tile.

The local surface. The ground is a regular grid in the local frame over the world's bounds
(one cell wider on every side), with the DEM's own post spacing; each node's height is the DEM
bilinearly interpolated at the node's latitude and longitude (the tangent-plane point (x, y, 0),
as ``uavplan.mission.geo`` converts) less the origin's ``alt_amsl``. Between nodes the surface
is **bilinear per cell**: that surface is the one every test here is exact for.

Segments. A segment's height above the ground is, inside one cell, the difference of a linear
function and a bilinear one of the segment's parameter t: a quadratic in t, whose minimum over
the piece lies at an end or at its vertex (closed form). The pieces are the cells the segment's
horizontal projection crosses, in order: the grid-line crossings in x and in y, merged (the
sequence a 2D Amanatides-Woo walk visits), all segments of a batch at once, so the cost grows
with the cells crossed, never with the DEM's size.
"""

from __future__ import annotations

import hashlib
import math
import re
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from uavplan.errors import InputError

if TYPE_CHECKING:
    from collections.abc import Callable

HGT_VOID = -32768
# SRTM's heights are orthometric, above the EGM96 geoid.
EGM96 = "EGM96 geoid"
_HGT_SIZES = {1201: 3.0, 3601: 1.0}  # posts per side -> arc-seconds between posts
_HGT_NAME = re.compile(r"^([NS])(\d{2})([EW])(\d{3})", re.IGNORECASE)
# Metres of a degree of latitude (WGS84 mean); for sizing cells only, never for positions.
_DEGREE_M = 111_320.0
TOLERANCE = 1e-9  # tangency tolerance, times the world's scale (as in geometry.py)
BLOCK = 8  # cells a side of the blocks whose highest ground bounds a segment's broad phase


# ----------------------------------------------------------------------------------------------
# Reading DEM files


@dataclass(frozen=True, eq=False)
class Dem:
    """A DEM as read: posts (R, C) in rows and columns, and where they lie on the Earth.

    ``posts``: (R, C) raw heights (int16 for SRTM, possibly a read-only memory map); ``void``:
    the value marking a missing post (or NaN). ``pixel`` maps (N,) latitudes and longitudes
    (degrees) to (N,) fractional row and column indices of the posts (row 0 the first).
    ``datum``: the vertical datum the heights are above. ``sha256``: the file's content digest.
    """

    posts: np.ndarray
    void: float
    pixel: Callable[[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]]
    spacing_m: float  # between posts: north-south (geographic), or the CRS's unit in metres
    geographic: bool  # posts on a latitude/longitude grid (east-west spacing shrinks by cos φ)
    datum: str
    sha256: str
    source: str


def read_dem(path: str | Path, where: str) -> Dem:
    """Read a DEM by its suffix: ``.hgt``, ``.tif``/``.tiff`` or ``.npz``. Any problem is one
    InputError line naming ``where`` (the world file's field) and the file."""
    path = Path(path)
    suffix = path.suffix.lower()
    if not path.is_file():
        raise InputError(f"{where}: {path}: no such file")
    if suffix == ".hgt":
        return read_hgt(path, where)
    if suffix in (".tif", ".tiff"):
        return read_geotiff(path, where)
    if suffix == ".npz":
        return read_npz_grid(path, where)
    raise InputError(
        f"{where}: {path}: unknown DEM format {suffix or '(no suffix)'} "
        "(allowed: .hgt, .tif, .tiff, .npz)"
    )


def _file_digest(path: Path) -> str:
    digest = hashlib.sha256()
    with path.open("rb") as handle:
        for block in iter(lambda: handle.read(1 << 22), b""):
            digest.update(block)
    return digest.hexdigest()


def _geographic_pixel(north: float, west: float, step: float):
    """``Dem.pixel`` for posts on a latitude/longitude grid with the first post at (north, west)."""

    def pixel(lat: np.ndarray, lon: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return (north - np.asarray(lat)) / step, (np.asarray(lon) - west) / step

    return pixel


def read_hgt(path: Path, where: str) -> Dem:
    """An SRTM ``.hgt`` tile, memory-mapped (a 1″ tile is 26 MB; only the crop is converted)."""
    match = _HGT_NAME.match(path.name)
    if not match:
        raise InputError(
            f"{where}: {path}: an .hgt file is named by its south-west corner "
            f"(such as N36W085.hgt), got {path.name!r}"
        )
    hemisphere, lat, side, lon = match.groups()
    south = int(lat) * (1 if hemisphere.upper() == "N" else -1)
    west = int(lon) * (1 if side.upper() == "E" else -1)
    size = path.stat().st_size
    posts = next((n for n in _HGT_SIZES if size == 2 * n * n), None)
    if posts is None:
        raise InputError(
            f"{where}: {path}: {size} bytes is not an SRTM tile "
            f"(1201x1201 or 3601x3601 big-endian int16: {2 * 1201**2} or {2 * 3601**2} bytes);"
            " the file is truncated or not .hgt"
        )
    step = _HGT_SIZES[posts] / 3600.0
    grid = np.memmap(path, dtype=">i2", mode="r", shape=(posts, posts))
    return _geographic_dem(path, grid, HGT_VOID, south + 1.0, float(west), step, EGM96)


def _geographic_dem(
    path: Path, posts: np.ndarray, void: float, north: float, west: float, step: float, datum: str
) -> Dem:
    """A Dem of posts on a latitude/longitude grid, the first at (north, west), ``step``
    degrees apart."""
    return Dem(
        posts=posts,
        void=void,
        pixel=_geographic_pixel(north, west, step),
        spacing_m=step * _DEGREE_M,
        geographic=True,
        datum=datum,
        sha256=_file_digest(path),
        source=str(path),
    )


def read_npz_grid(path: Path, where: str) -> Dem:
    """A ``.npz`` grid: ``heights`` (R, C) rows north to south, ``north`` and ``west`` (the
    first post, degrees), ``step`` (degrees between posts), optional ``void`` and ``datum``."""
    try:
        with np.load(path, allow_pickle=False) as data:
            content = {key: data[key] for key in data.files}
    except (OSError, ValueError) as error:
        raise InputError(f"{where}: {path}: not a readable .npz grid ({error})") from None
    missing = [key for key in ("heights", "north", "west", "step") if key not in content]
    if missing:
        raise InputError(f"{where}: {path}: the .npz grid has no {missing[0]!r} array")
    heights = content["heights"]
    if heights.ndim != 2 or min(heights.shape) < 2 or heights.dtype.kind not in "iuf":
        raise InputError(
            f"{where}: {path}: heights must be a 2D numeric grid of at least 2x2 posts, "
            f"got shape {heights.shape} of {heights.dtype}"
        )
    step = float(content["step"])
    if not step > 0:
        raise InputError(f"{where}: {path}: step must be > 0 degrees, got {step:g}")
    void = float(content["void"]) if "void" in content else float("nan")
    datum = str(content["datum"]) if "datum" in content else EGM96
    north, west = float(content["north"]), float(content["west"])
    return _geographic_dem(path, heights, void, north, west, step, datum)


def read_geotiff(path: Path, where: str) -> Dem:
    """A single-band GeoTIFF through rasterio, in a geographic CRS or a projected one that the
    file defines (positions are then transformed by rasterio)."""
    try:
        import rasterio
        import rasterio.warp
    except ImportError:
        raise InputError(
            f"{where}: {path}: reading a GeoTIFF needs rasterio: pip install 'uavplan[geo]'"
        ) from None
    try:
        with rasterio.open(path) as dataset:
            crs, transform = dataset.crs, dataset.transform
            band = dataset.read(1)
            nodata = dataset.nodata
    except rasterio.errors.RasterioError as error:
        raise InputError(f"{where}: {path}: not a readable GeoTIFF ({error})") from None
    if crs is None:
        raise InputError(
            f"{where}: {path}: the GeoTIFF has no coordinate reference system, so its "
            "positions cannot be placed (give it one, e.g. gdal_edit.py -a_srs EPSG:4326)"
        )
    if min(band.shape) < 2:
        raise InputError(f"{where}: {path}: the GeoTIFF has {band.shape} pixels, need >= 2x2")
    inverse = ~transform
    geographic = bool(crs.is_geographic)

    def pixel(lat: np.ndarray, lon: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        lat, lon = np.asarray(lat, float), np.asarray(lon, float)
        if geographic:
            xs, ys = lon, lat
        else:
            xs, ys = rasterio.warp.transform("EPSG:4326", crs, lon.ravel(), lat.ravel())
            xs, ys = np.reshape(xs, lon.shape), np.reshape(ys, lat.shape)
        columns, rows = inverse @ (xs, ys)
        # The affine maps pixel corners; a post is a pixel's centre.
        return np.asarray(rows) - 0.5, np.asarray(columns) - 0.5

    size = abs(transform.a) * (_DEGREE_M if geographic else 1.0)
    return Dem(
        posts=band,
        void=float("nan") if nodata is None else float(nodata),
        pixel=pixel,
        spacing_m=float(size),
        geographic=geographic,
        datum=EGM96 if geographic else f"as the file's CRS ({crs.to_string()})",
        sha256=_file_digest(path),
        source=str(path),
    )


# ----------------------------------------------------------------------------------------------
# The surface in the local frame


@dataclass(frozen=True, eq=False)
class Terrain:
    """The ground as a bilinear surface on a regular grid in the local frame.

    ``heights``: (NY, NX) ground z (metres above the origin's ``alt_amsl``) at the nodes
    (x0 + i·dx, y0 + j·dy), row j, column i. ``clearance``: the least height above the ground
    every checked point keeps. ``datum``: the DEM's vertical datum; ``sha256``: the DEM file's
    content digest; ``voids_filled``: posts that were void and filled from their neighbours.
    """

    x0: float
    y0: float
    dx: float
    dy: float
    heights: np.ndarray
    clearance: float = 0.0
    datum: str = EGM96
    sha256: str = ""
    voids_filled: int = 0

    @property
    def shape(self) -> tuple[int, int]:
        return self.heights.shape

    @property
    def highest(self) -> float:
        return float(self.heights.max())

    def _grid(self, x: np.ndarray, y: np.ndarray):
        """Cell indices (clamped to the grid) and the fractional offsets in them."""
        ny, nx = self.heights.shape
        gx = (np.asarray(x, float) - self.x0) / self.dx
        gy = (np.asarray(y, float) - self.y0) / self.dy
        i = np.clip(np.floor(gx), 0, nx - 2).astype(np.intp)
        j = np.clip(np.floor(gy), 0, ny - 2).astype(np.intp)
        return i, j, gx - i, gy - j

    def _bilinear(self, i, j, u, v) -> np.ndarray:
        h = self.heights
        h00, h10, h01, h11 = h[j, i], h[j, i + 1], h[j + 1, i], h[j + 1, i + 1]
        return (h00 * (1.0 - u) + h10 * u) * (1.0 - v) + (h01 * (1.0 - u) + h11 * u) * v

    def ground(self, xy: np.ndarray) -> np.ndarray:
        """(N,) ground z under each of the (N, 2) (or (N, 3)) points."""
        p = np.asarray(xy, dtype=float).reshape(-1, np.shape(xy)[-1])
        return self._bilinear(*self._grid(p[:, 0], p[:, 1]))

    def ground_range(self, low: np.ndarray, high: np.ndarray) -> tuple[float, float]:
        """The lowest and highest ground over the horizontal box ``low``..``high`` ((2,) each),
        bounded by the nodes of the cells the box meets (the bilinear surface of a cell lies
        between its corners): never above the true lowest, never below the true highest."""
        ny, nx = self.heights.shape
        origin, cell = np.array([self.x0, self.y0]), np.array([self.dx, self.dy])
        first = np.floor((np.asarray(low, float) - origin) / cell).astype(int)
        last = np.floor((np.asarray(high, float) - origin) / cell).astype(int) + 1
        i0, j0 = np.clip(first, 0, [nx - 2, ny - 2])
        i1, j1 = np.clip(last, 1, [nx - 1, ny - 1])
        nodes = self.heights[j0 : j1 + 1, i0 : i1 + 1]
        return float(nodes.min()), float(nodes.max())

    def height_above(self, points: np.ndarray) -> np.ndarray:
        """(N,) height of each (N, 3) point above the ground under it (negative below)."""
        p = np.asarray(points, dtype=float).reshape(-1, 3)
        return p[:, 2] - self.ground(p)

    def vertical_clearance(self, points: np.ndarray) -> np.ndarray:
        """(N,) height above the ground less the clearance: a *vertical* distance to the
        clearance surface (the ground raised by the clearance), not a Euclidean one. Above
        that surface it is an upper bound of the Euclidean distance to it (the vertical drop is
        one way there; on a slope the nearest point is closer)."""
        return self.height_above(points) - self.clearance

    @cached_property
    def steepest(self) -> float:
        """The largest gradient norm |∇g| of the bilinear surface (at a cell corner: within a
        cell each partial derivative is linear in the other coordinate)."""
        h = self.heights
        along_x = np.diff(h, axis=1) / self.dx  # (NY, NX-1): ∂g/∂x on the cells' x edges
        along_y = np.diff(h, axis=0) / self.dy  # (NY-1, NX)
        corners = [
            np.hypot(along_x[rows, :], along_y[:, cols])
            for rows in (slice(0, -1), slice(1, None))
            for cols in (slice(0, -1), slice(1, None))
        ]
        return float(max(c.max() for c in corners))

    def distance_bound(self, points: np.ndarray) -> np.ndarray:
        """(N,) the signed "distance" of each (N, 3) point to the clearance surface that the
        potential field and the fuzzy step use: the vertical clearance divided by
        sqrt(1 + steepest²). Its sign is exact (negative below the surface); above it, it is a
        lower bound of the Euclidean distance to the surface (no nearer than that where the
        surface is at most ``steepest`` steep), and it is 1-Lipschitz, as a true distance is,
        so stepping by it never steps across the surface."""
        return self.vertical_clearance(points) / math.sqrt(1.0 + self.steepest**2)

    def normal(self, point: np.ndarray) -> np.ndarray:
        """(3,) the unit upward normal of the ground under the (3,) ``point``: (−∂g/∂x,
        −∂g/∂y, 1), normalised (one cell's gradient, where a node or edge is shared)."""
        i, j, u, v = self._grid(np.atleast_1d(point[0]), np.atleast_1d(point[1]))
        h = self.heights
        h00, h10, h01, h11 = h[j, i], h[j, i + 1], h[j + 1, i], h[j + 1, i + 1]
        gx = ((h10 - h00) * (1.0 - v) + (h11 - h01) * v) / self.dx
        gy = ((h01 - h00) * (1.0 - u) + (h11 - h10) * u) / self.dy
        up = np.array([-gx[0], -gy[0], 1.0])
        return up / np.linalg.norm(up)

    def points_clear(self, points: np.ndarray, scale: float) -> np.ndarray:
        """(N,) True where a (N, 3) point keeps the clearance above the ground (less the
        tangency tolerance TOLERANCE × ``scale``)."""
        return self.height_above(points) >= self.clearance - TOLERANCE * scale

    def segments_clear(self, a: np.ndarray, b: np.ndarray, scale: float) -> np.ndarray:
        """(K,) True where every point of segment a[k]→b[k] ((K, 3) each) keeps the clearance
        above the ground (less TOLERANCE × ``scale``)."""
        a = np.asarray(a, dtype=float).reshape(-1, 3)
        b = np.asarray(b, dtype=float).reshape(-1, 3)
        need = self.clearance - TOLERANCE * scale
        # Broad phase: a segment whose lower end is above the highest ground under its box
        # (an upper bound) keeps the clearance; the rest get the exact test.
        clear = np.minimum(a[:, 2], b[:, 2]) >= self._highest_under(a, b) + need
        rest = np.flatnonzero(~clear)
        if len(rest):
            clear[rest] = self.lowest_heights(a[rest], b[rest]) >= need
        return clear

    @cached_property
    def _block_highest(self) -> np.ndarray:
        """(BY, BX) the highest node of each block of BLOCK × BLOCK cells (its nodes on the
        block's edges included): no point of the bilinear surface over the block is higher."""
        h = self.heights
        ny, nx = h.shape
        by, bx = -(-(ny - 1) // BLOCK), -(-(nx - 1) // BLOCK)
        padded = np.full((by * BLOCK + 1, bx * BLOCK + 1), -np.inf)
        padded[:ny, :nx] = h
        inner = padded[:-1, :-1].reshape(by, BLOCK, bx, BLOCK).max(axis=(1, 3))
        # Each block also reaches the first row and column of nodes of the next block.
        top = padded[BLOCK::BLOCK, :-1].reshape(by, bx, BLOCK).max(axis=2)
        right = padded[:-1, BLOCK::BLOCK].reshape(by, BLOCK, bx).max(axis=1)
        corner = padded[BLOCK::BLOCK, BLOCK::BLOCK]
        return np.maximum(np.maximum(inner, top), np.maximum(right, corner))

    def _highest_under(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """(K,) an upper bound of the ground under each segment's horizontal box: the blocks
        at its corners where the box spans at most two blocks a side, else the highest node."""
        blocks = self._block_highest
        by, bx = blocks.shape
        span = BLOCK * np.array([self.dx, self.dy])
        origin = np.array([self.x0, self.y0])
        low = np.floor((np.minimum(a[:, :2], b[:, :2]) - origin) / span).astype(np.intp)
        high = np.floor((np.maximum(a[:, :2], b[:, :2]) - origin) / span).astype(np.intp)
        limit = np.array([bx - 1, by - 1])
        low = np.minimum(np.maximum(low, 0), limit)
        high = np.minimum(np.maximum(high, 0), limit)
        small = ((high - low) <= 1).all(axis=1)
        bound = np.maximum(
            np.maximum(blocks[low[:, 1], low[:, 0]], blocks[low[:, 1], high[:, 0]]),
            np.maximum(blocks[high[:, 1], low[:, 0]], blocks[high[:, 1], high[:, 0]]),
        )
        return np.where(small, bound, self.highest)

    @cached_property
    def _cells(self) -> np.ndarray:
        """(NY−1, NX−1, 4) each cell's bilinear coefficients (A, B, C, D): the ground at
        offsets (u, v) ∈ [0, 1]² in the cell is A + B·u + C·v + D·u·v."""
        h = self.heights
        h00, h10, h01, h11 = h[:-1, :-1], h[:-1, 1:], h[1:, :-1], h[1:, 1:]
        return np.ascontiguousarray(
            np.stack([h00, h10 - h00, h01 - h00, h00 - h10 - h01 + h11], -1)
        )

    def lowest_heights(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """(K,) the least height above the ground along each segment a[k]→b[k] ((K, 3) each),
        exact for the bilinear surface (up to rounding)."""
        a = np.asarray(a, dtype=float).reshape(-1, 3)
        b = np.asarray(b, dtype=float).reshape(-1, 3)
        count = len(a)
        ny, nx = self.heights.shape
        scale = np.array([1.0 / self.dx, 1.0 / self.dy])
        start = (a[:, :2] - (self.x0, self.y0)) * scale  # grid coordinates, (K, 2)
        step = (b[:, :2] - a[:, :2]) * scale
        # The walk's breakpoints: t where the projection crosses an interior grid line.
        tx, kx = _crossings(start[:, 0], step[:, 0], nx)
        ty, ky = _crossings(start[:, 1], step[:, 1], ny)
        if len(kx) + len(ky) == 0:  # every segment within one cell: one piece each
            t0, t1, k = np.zeros(count), np.ones(count), np.arange(count)
        else:
            segment = np.arange(count)
            ts = np.concatenate([np.zeros(count), np.ones(count), tx, ty])
            ids = np.concatenate([segment, segment, kx, ky])
            order = np.lexsort((ts, ids))
            ts, ids = ts[order], ids[order]
            same = ids[:-1] == ids[1:]
            t0, t1, k = ts[:-1][same], ts[1:][same], ids[:-1][same]
        # Per piece: the segment's grid start, grid step, z and climb (one gather).
        per = np.column_stack([start, step, a[:, 2], b[:, 2] - a[:, 2]])[k]  # (P, 6)
        du, dv, dz = per[:, 2], per[:, 3], per[:, 5]
        # Each piece's cell, from its middle (robust: the ends may round onto a line);
        # np.minimum/np.maximum: np.clip's values without its Python wrappers' cost.
        at_start = per[:, :2] + t0[:, None] * per[:, 2:4]  # (P, 2) grid point at t0
        middle = at_start + (0.5 * (t1 - t0))[:, None] * per[:, 2:4]
        cell = np.minimum(np.maximum(np.floor(middle), 0.0), (nx - 2, ny - 2)).astype(np.intp)
        coefficients = self._cells[cell[:, 1], cell[:, 0]]  # (P, 4)
        big_a, big_b, big_c, big_d = coefficients.T
        # The height over the piece in its own parameter s = t − t0 ∈ [0, t1 − t0] (well
        # conditioned: the offsets in the cell stay within [0, 1]): c0 + c1 s + c2 s².
        u, v = (at_start - cell).T
        c0 = per[:, 4] + t0 * dz - (big_a + big_b * u + (big_c + big_d * u) * v)
        c1 = dz - big_b * du - big_c * dv - big_d * (u * dv + v * du)
        c2 = -big_d * du * dv
        length = t1 - t0
        convex = c2 > 0
        vertex = np.where(convex, -c1 / np.where(convex, 2.0 * c2, 1.0), 0.0)
        vertex = np.minimum(np.maximum(vertex, 0.0), length)
        lowest = np.minimum(
            np.minimum(c0, c0 + length * (c1 + length * c2)), c0 + vertex * (c1 + vertex * c2)
        )
        if len(k) == count:
            return lowest
        # Pieces come grouped by segment, each segment at least one: reduce per group.
        starts = np.flatnonzero(np.concatenate([[True], k[1:] != k[:-1]]))
        return np.minimum.reduceat(lowest, starts)


def _crossings(start: np.ndarray, step: np.ndarray, nodes: int) -> tuple[np.ndarray, np.ndarray]:
    """The (L,) parameters t in (0, 1) at which start[k] + t·step[k] crosses an interior grid
    line (integers 1..nodes−2), and the (L,) segment k of each, for (K,) starts and steps."""
    end = start + step
    low = np.maximum(np.floor(np.minimum(start, end)) + 1.0, 1.0)
    high = np.minimum(np.ceil(np.maximum(start, end)) - 1.0, nodes - 2.0)
    counts = np.maximum(high - low + 1.0, 0.0).astype(np.intp)
    counts[step == 0] = 0
    total = int(counts.sum())
    segment = np.repeat(np.arange(len(start)), counts)
    if total == 0:
        return np.zeros(0), segment
    first = np.cumsum(counts) - counts
    line = low[segment] + (np.arange(total) - first[segment])
    t = (line - start[segment]) / step[segment]
    return np.minimum(np.maximum(t, 0.0), 1.0), segment


# ----------------------------------------------------------------------------------------------
# Building the local surface


@dataclass(frozen=True)
class LocalFrame:
    """What resampling needs of a world: the bounds' horizontal extent and the origin."""

    x_min: float
    y_min: float
    x_max: float
    y_max: float
    lat: float
    lon: float
    alt_amsl: float


def local_terrain(
    dem: Dem, frame: LocalFrame, clearance: float, fill_voids: bool, where: str
) -> Terrain:
    """Crop ``dem`` to the frame's bounds and resample it onto a local grid (see the module
    docstring). Voids inside the bounds are refused unless ``fill_voids``; voids in the one
    cell of padding around them are always filled (nearest valid post) and counted."""
    import pymap3d

    # The local grid as fine as the DEM's finer direction (east-west, on a geographic grid).
    cell = float(dem.spacing_m) * (math.cos(math.radians(frame.lat)) if dem.geographic else 1.0)
    xs = _axis(frame.x_min, frame.x_max, cell)
    ys = _axis(frame.y_min, frame.y_max, cell)
    gx, gy = np.meshgrid(xs, ys)
    lat, lon, _ = pymap3d.enu2geodetic(
        gx, gy, np.zeros_like(gx), frame.lat, frame.lon, frame.alt_amsl
    )
    rows, cols = dem.pixel(np.asarray(lat), np.asarray(lon))
    total_rows, total_cols = dem.posts.shape
    outside = (rows < 0) | (rows > total_rows - 1) | (cols < 0) | (cols > total_cols - 1)
    # The bounds' nodes: all but the padding's outer ring.
    inner = np.zeros(gx.shape, dtype=bool)
    inner[1:-1, 1:-1] = True
    if outside[inner].any():
        bad = tuple(np.argwhere(outside & inner)[0])
        raise InputError(
            f"{where}: {dem.source} does not cover the world's bounds (x={gx[bad]:.1f}, "
            f"y={gy[bad]:.1f} m, at lat {float(lat[bad]):.6f}, lon {float(lon[bad]):.6f}, "
            "lies outside it)"
        )
    rows = np.clip(rows, 0, total_rows - 1)
    cols = np.clip(cols, 0, total_cols - 1)
    # Only the window of posts the nodes fall among is converted (a tile is memory-mapped).
    r0, c0 = int(np.floor(rows.min())), int(np.floor(cols.min()))
    r1 = min(int(np.floor(rows.max())) + 2, total_rows)
    c1 = min(int(np.floor(cols.max())) + 2, total_cols)
    window = np.array(dem.posts[r0:r1, c0:c1], dtype=float)
    void = np.isnan(window) if math.isnan(dem.void) else window == dem.void
    rr, cc = rows - r0, cols - c0
    last_r, last_c = window.shape[0] - 1, window.shape[1] - 1
    ri = np.clip(np.floor(rr), 0, max(last_r - 1, 0)).astype(np.intp)
    ci = np.clip(np.floor(cc), 0, max(last_c - 1, 0)).astype(np.intp)
    ri1, ci1 = np.minimum(ri + 1, last_r), np.minimum(ci + 1, last_c)
    if void.any():
        used, under = np.zeros_like(void), np.zeros_like(void)
        for r_index, c_index in ((ri, ci), (ri, ci1), (ri1, ci), (ri1, ci1)):
            used[r_index, c_index] = True
            under[r_index[inner], c_index[inner]] = True
        under &= void
        if under.any() and not fill_voids:
            r, c = np.argwhere(under)[0]
            raise InputError(
                f"{where}: {dem.source} has {int(under.sum())} void posts under the world's "
                f"bounds (the first at row {r + r0}, column {c + c0}); fill them "
                "(terrain: {voids: fill}) or use a DEM without voids there"
            )
        if void.all():
            raise InputError(f"{where}: {dem.source} has no valid post near the world's bounds")
        filled = int((void & used).sum())
        window = _fill_nearest(window, void)
    else:
        filled = 0
    fr, fc = rr - ri, cc - ci
    w = window
    dem_heights = (w[ri, ci] * (1.0 - fc) + w[ri, ci1] * fc) * (1.0 - fr) + (
        w[ri1, ci] * (1.0 - fc) + w[ri1, ci1] * fc
    ) * fr
    return Terrain(
        x0=float(xs[0]),
        y0=float(ys[0]),
        dx=float(xs[1] - xs[0]),
        dy=float(ys[1] - ys[0]),
        heights=np.ascontiguousarray(dem_heights - frame.alt_amsl),
        clearance=clearance,
        datum=dem.datum,
        sha256=dem.sha256,
        voids_filled=filled,
    )


def _axis(low: float, high: float, cell: float) -> np.ndarray:
    """Node coordinates from one cell below ``low`` to one above ``high``, evenly spaced at
    about ``cell`` (at least two cells)."""
    count = max(int(math.ceil((high - low) / cell)), 1)
    step = (high - low) / count
    return low + step * np.arange(-1, count + 2)


def _fill_nearest(values: np.ndarray, void: np.ndarray) -> np.ndarray:
    """``values`` with each void post replaced by its nearest valid post's value."""
    from scipy.ndimage import distance_transform_edt

    index = distance_transform_edt(void, return_distances=False, return_indices=True)
    return values[tuple(index)]


# ----------------------------------------------------------------------------------------------
# A synthetic surface: the ground of generated worlds, given in the world file itself

# The datum of a synthetic surface: its heights are z in the local frame.
SYNTHETIC_DATUM = "synthetic (heights above the origin's alt_amsl)"
# Nodes a synthetic grid may have (a 2,000 x 2,000 grid): a bigger one is a mistake in the file.
SYNTHETIC_MAX_NODES = 4_000_000
# Node heights are rounded to this many decimals (millimetres), so that the digest of the grid
# does not hang on the last bit of exp and sin.
_SYNTHETIC_DECIMALS = 3


@dataclass(frozen=True)
class Pass:
    """A notch in a ridge: centred ``offset`` metres along the crest from the ridge's
    ``through`` point, lowering the crest by the fraction ``depth`` (0-1) over a Gaussian of
    e-folding ``width`` metres along the crest."""

    offset: float
    depth: float
    width: float


@dataclass(frozen=True)
class Ridge:
    """A straight ridge through ``through`` (2,) whose crest runs at ``angle_deg`` from +x:
    ``height`` metres at the crest, falling off across it as a Gaussian of e-folding ``width``
    metres, with its passes."""

    through: tuple[float, float]
    angle_deg: float
    height: float
    width: float
    passes: tuple[Pass, ...] = ()

    def heights(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Its height at the (N,) points x, y."""
        angle = math.radians(self.angle_deg)
        along_x, along_y = math.cos(angle), math.sin(angle)
        dx, dy = x - self.through[0], y - self.through[1]
        along = dx * along_x + dy * along_y
        across = dy * along_x - dx * along_y
        crest = np.full_like(along, self.height)
        for notch in self.passes:
            crest = crest * (
                1.0 - notch.depth * np.exp(-(((along - notch.offset) / notch.width) ** 2))
            )
        return crest * np.exp(-((across / self.width) ** 2))


@dataclass(frozen=True)
class Wave:
    """A plane wave of foothills: ``amplitude`` metres, ``wavelength`` metres, travelling at
    ``angle_deg`` from +x, ``phase`` radians at (0, 0)."""

    amplitude: float
    wavelength: float
    angle_deg: float
    phase: float

    def heights(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        angle = math.radians(self.angle_deg)
        k = 2.0 * math.pi / self.wavelength
        return self.amplitude * np.sin(k * (math.cos(angle) * x + math.sin(angle) * y) + self.phase)


@dataclass(frozen=True)
class SyntheticSurface:
    """A procedural ground, ``terrain: {synthetic: {...}}`` in a world file: ``base`` plus
    the ridges plus the waves, sampled at nodes ``cell`` metres apart over the bounds (one cell
    wider on every side), bilinear between them as every DEM here. Deterministic: the same
    fields give the same grid, and so the same digest."""

    cell: float
    ridges: tuple[Ridge, ...] = ()
    waves: tuple[Wave, ...] = ()
    base: float = 0.0

    def heights(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """The analytic ground at the (N,) (or any shape) points x, y (before sampling)."""
        x, y = np.asarray(x, float), np.asarray(y, float)
        total = np.full(np.broadcast(x, y).shape, self.base)
        for feature in (*self.ridges, *self.waves):
            total = total + feature.heights(x, y)
        return total

    def terrain(self, low: np.ndarray, high: np.ndarray, clearance: float, where: str) -> Terrain:
        """The surface sampled over the horizontal bounds ``low``..``high`` ((2,) each)."""
        xs = _axis(float(low[0]), float(high[0]), self.cell)
        ys = _axis(float(low[1]), float(high[1]), self.cell)
        if len(xs) * len(ys) > SYNTHETIC_MAX_NODES:
            raise InputError(
                f"{where}: cell {self.cell:g} m makes {len(xs)} x {len(ys)} nodes over the "
                f"bounds (at most {SYNTHETIC_MAX_NODES}); use a larger cell"
            )
        gx, gy = np.meshgrid(xs, ys)
        heights = np.round(self.heights(gx, gy), _SYNTHETIC_DECIMALS)
        heights = np.ascontiguousarray(heights, dtype=np.float64)
        return Terrain(
            x0=float(xs[0]),
            y0=float(ys[0]),
            dx=float(xs[1] - xs[0]),
            dy=float(ys[1] - ys[0]),
            heights=heights,
            clearance=clearance,
            datum=SYNTHETIC_DATUM,
            sha256=hashlib.sha256(heights.astype("<f8").tobytes()).hexdigest(),
        )

    def to_dict(self) -> dict:
        """The surface in the world-file form (``terrain.synthetic``)."""
        data: dict = {"cell": self.cell}
        if self.base:
            data["base"] = self.base
        data["ridges"] = [
            {
                "through": list(r.through),
                "angle_deg": r.angle_deg,
                "height": r.height,
                "width": r.width,
                "passes": [
                    {"offset": p.offset, "depth": p.depth, "width": p.width} for p in r.passes
                ],
            }
            for r in self.ridges
        ]
        data["waves"] = [
            {
                "amplitude": w.amplitude,
                "wavelength": w.wavelength,
                "angle_deg": w.angle_deg,
                "phase": w.phase,
            }
            for w in self.waves
        ]
        return data


def synthetic_surface(value, where) -> SyntheticSurface:
    """The checked ``terrain.synthetic`` mapping of a world file (``where``: its Where)."""
    from uavplan.fields import (
        expect_list,
        expect_mapping,
        expect_number,
        expect_positive,
        expect_vector,
        require_keys,
    )

    spec = require_keys(expect_mapping(value, where), ("cell",), ("base", "ridges", "waves"), where)

    def fraction(item, place) -> float:
        number = expect_number(item, place)
        if not 0.0 <= number <= 1.0:
            place.fail(f"must be within 0 and 1, got {number!r}")
        return number

    def entries(mapping, key: str, place, required: tuple[str, ...], optional=()):
        """(Where, checked mapping) of each item of the optional list ``mapping[key]``."""
        for index, item in enumerate(expect_list(mapping.get(key, []), place / key)):
            at = place / key / index
            yield at, require_keys(expect_mapping(item, at), required, optional, at)

    ridges = []
    ridge_keys = ("through", "angle_deg", "height", "width")
    for place, body in entries(spec, "ridges", where, ridge_keys, ("passes",)):
        passes = []
        for at, fields in entries(body, "passes", place, ("offset", "depth", "width")):
            passes.append(
                Pass(
                    expect_number(fields["offset"], at / "offset"),
                    fraction(fields["depth"], at / "depth"),
                    expect_positive(fields["width"], at / "width"),
                )
            )
        through = expect_vector(body["through"], place / "through", 2)
        ridges.append(
            Ridge(
                (float(through[0]), float(through[1])),
                expect_number(body["angle_deg"], place / "angle_deg"),
                expect_number(body["height"], place / "height"),
                expect_positive(body["width"], place / "width"),
                tuple(passes),
            )
        )
    waves = []
    wave_keys = ("amplitude", "wavelength", "angle_deg", "phase")
    for place, body in entries(spec, "waves", where, wave_keys):
        waves.append(
            Wave(
                expect_number(body["amplitude"], place / "amplitude"),
                expect_positive(body["wavelength"], place / "wavelength"),
                expect_number(body["angle_deg"], place / "angle_deg"),
                expect_number(body["phase"], place / "phase"),
            )
        )
    return SyntheticSurface(
        cell=expect_positive(spec["cell"], where / "cell"),
        ridges=tuple(ridges),
        waves=tuple(waves),
        base=expect_number(spec.get("base", 0.0), where / "base"),
    )
