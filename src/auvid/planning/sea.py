"""The voxel sea model: an occupancy grid of the water column with its georeference.

Axes follow the local NED frame: index i -> x north, j -> y east, k -> z down (depth, positive).
Voxel (i, j, k) is centred at ``origin + (i dx, j dy, k dz)``; the surface is depth 0. A geographic
model also keeps the latitude/longitude of the local frame's x = y = 0 and converts with the
equirectangular approximation (x = R dlat, y = R cos(lat0) dlon; R = 6371008.8 m, the IUGG mean
earth radius), good to well under a voxel over a harbour-sized cell.

``from_seabed`` turns a seabed depth raster and no-go masks into voxels with the safety margins:
a voxel is free only if all of it lies at least ``min_depth`` below the surface and ``clearance``
above the seabed (and above obstruction tops), and at least ``inflation`` (the vehicle's size) from
every solid voxel - so any point of a route through free voxels keeps those margins.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from auvid.planning.settings import Margins, SyntheticSea

EARTH_RADIUS_M = 6371008.8
LOCAL_CRS = "local"


@dataclass
class SeaModel:
    blocked: np.ndarray  # (nx, ny, nz) bool, True = no-go
    resolution: tuple[float, float, float]  # (dx, dy, dz) metres
    origin: tuple[float, float, float] = (0.0, 0.0, 0.0)  # NED metres of voxel (0, 0, 0)'s centre
    crs: str = LOCAL_CRS  # CRS of the source data ("local": metres, no geographic reference)
    geo_origin: tuple[float, float] | None = None  # (lat, lon) of local x = y = 0
    seabed: np.ndarray | None = None  # (nx, ny) seabed depth at the column centres, NaN = land
    layers: dict[str, np.ndarray] = field(default_factory=dict)  # 2D masks for figures
    source: str = ""

    @property
    def shape(self) -> tuple[int, int, int]:
        return tuple(self.blocked.shape)

    # -- coordinates -------------------------------------------------------------------------
    def to_world(self, idx) -> np.ndarray:
        """Voxel indices (n, 3) -> NED metres (n, 3)."""
        idx = np.atleast_2d(np.asarray(idx, float))
        return np.asarray(self.origin) + idx * np.asarray(self.resolution)

    def to_index(self, xyz, name: str = "point") -> np.ndarray:
        """NED metres -> the nearest voxel index; outside the grid is an error naming ``name``."""
        xyz = np.asarray(xyz, float)
        if xyz.shape != (3,) or not np.all(np.isfinite(xyz)):
            raise ValueError(f"{name} must be three finite numbers (x, y, z), got {xyz.tolist()}")
        if xyz[2] < 0:
            raise ValueError(f"{name} {xyz.tolist()} is above the surface (depth z < 0)")
        idx = np.round((xyz - np.asarray(self.origin)) / np.asarray(self.resolution)).astype(int)
        if np.any(idx < 0) or np.any(idx >= np.array(self.shape)):
            lo, hi = self.to_world(np.zeros(3))[0], self.to_world(np.array(self.shape) - 1)[0]
            raise ValueError(f"{name} {xyz.tolist()} m is outside the sea model "
                             f"(x {lo[0]:.1f}..{hi[0]:.1f}, y {lo[1]:.1f}..{hi[1]:.1f}, "
                             f"z {lo[2]:.1f}..{hi[2]:.1f})")
        return idx

    def lonlat_to_local(self, lon, lat) -> tuple[np.ndarray, np.ndarray]:
        if self.geo_origin is None:
            raise ValueError(f"CRS mismatch: a position in lon/lat was given but the sea model "
                             f"({self.source or 'synthetic'}) has CRS {self.crs!r} with no "
                             "geographic reference; give it in metres (units=local) or grid indices")
        return lonlat_to_local(lon, lat, *self.geo_origin)

    def local_to_lonlat(self, x, y) -> tuple[np.ndarray, np.ndarray]:
        if self.geo_origin is None:
            raise ValueError(f"sea model with CRS {self.crs!r} has no geographic reference")
        lat0, lon0 = self.geo_origin
        lat = lat0 + np.degrees(np.asarray(x) / EARTH_RADIUS_M)
        lon = lon0 + np.degrees(np.asarray(y) / (EARTH_RADIUS_M * np.cos(np.radians(lat0))))
        return lon, lat

    def point_index(self, point, units: str, name: str) -> np.ndarray:
        """A start or goal as given in config (``grid`` indices, ``local`` metres, ``lonlat`` +
        depth) -> a voxel index, with clear errors for points off the grid or above the surface."""
        p = np.asarray(point, float)
        if p.shape != (3,) or not np.all(np.isfinite(p)):
            raise ValueError(f"{name} must be three finite numbers, got {list(point)}")
        if units == "grid":
            if np.any(p != np.round(p)):
                raise ValueError(f"{name} {p.tolist()} in grid units must be integers")
            if p[2] < 0 or self.to_world(p)[0, 2] < 0:
                raise ValueError(f"{name} {p.tolist()} is above the surface")
            idx = p.astype(int)
            if np.any(idx < 0) or np.any(idx >= np.array(self.shape)):
                raise ValueError(f"{name} {idx.tolist()} is outside the grid of shape {self.shape}")
            return idx
        if units == "local":
            return self.to_index(p, name)
        if units == "lonlat":
            x, y = self.lonlat_to_local(p[0], p[1])
            return self.to_index(np.array([float(x), float(y), p[2]]), name)
        raise ValueError(f"unknown units {units!r} for {name}: choose grid, local or lonlat")

    def georeference(self) -> dict:
        return {"shape": list(self.shape), "resolution_m": list(self.resolution),
                "origin_ned_m": list(self.origin), "crs": self.crs,
                "geo_origin_lat_lon": None if self.geo_origin is None else list(self.geo_origin),
                "frame": "local NED: x north, y east, z down (depth positive), metres",
                "projection": None if self.geo_origin is None else "equirectangular about geo_origin",
                "source": self.source}


def lonlat_to_local(lon, lat, lat0: float, lon0: float):
    x = np.radians(np.asarray(lat, float) - lat0) * EARTH_RADIUS_M
    y = np.radians(np.asarray(lon, float) - lon0) * EARTH_RADIUS_M * np.cos(np.radians(lat0))
    return x, y


def inflation_kernel(radius: float, resolution) -> np.ndarray:
    """Offsets whose voxel comes closer than ``radius`` to the centre voxel (box-to-box gap)."""
    d = np.asarray(resolution, float)
    if radius <= 0:
        return np.ones((1, 1, 1), bool)
    half = np.ceil(radius / d).astype(int) + 1
    axes = [np.arange(-h, h + 1) for h in half]
    o = np.meshgrid(*axes, indexing="ij")
    gap2 = sum((np.maximum(0, np.abs(o[m]) - 1) * d[m]) ** 2 for m in range(3))
    return gap2 < radius**2


def from_seabed(seabed: np.ndarray, resolution, depth_max: float, margins: Margins,
                nogo: np.ndarray | None = None, obstruction_top: np.ndarray | None = None,
                **kwargs) -> SeaModel:
    """Voxelise a seabed depth raster (nx, ny; metres, positive down, NaN or <= 0 = land).

    ``nogo``: columns closed whole (land, traffic separation zones); ``obstruction_top``: depth of
    the top of an obstruction in a column (NaN = none), solid from there down.
    """
    from scipy import ndimage

    seabed = np.asarray(seabed, float)
    dx, dy, dz = (float(v) for v in resolution)
    if min(dx, dy, dz) <= 0:
        raise ValueError(f"resolution must be positive, got {resolution}")
    if not np.isfinite(depth_max) or depth_max <= 0:
        raise ValueError(f"depth_max must be a positive depth in metres, got {depth_max}")
    nz = int(np.floor(depth_max / dz)) + 1
    depth = np.arange(nz) * dz  # voxel centre depths (origin z = 0: the surface)
    top, bottom = depth - dz / 2, depth + dz / 2
    land = ~np.isfinite(seabed) | (seabed <= 0)
    if nogo is not None:
        land = land | np.asarray(nogo, bool)
    bed = np.where(land, -np.inf, seabed)
    solid = bottom[None, None, :] > bed[:, :, None] - margins.clearance
    if obstruction_top is not None:
        ot = np.where(np.isfinite(obstruction_top), obstruction_top, np.inf)
        solid |= bottom[None, None, :] > ot[:, :, None] - margins.clearance
    solid = ndimage.binary_dilation(solid, structure=inflation_kernel(margins.inflation, (dx, dy, dz)))
    blocked = solid | (top < margins.min_depth)[None, None, :]
    return SeaModel(blocked=blocked, resolution=(dx, dy, dz), seabed=np.where(land, np.nan, seabed),
                    **kwargs)


def synthetic_trench(sea: SyntheticSea, margins: Margins, seed: int) -> SeaModel:
    """A seeded trench: a meandering deep channel across a shelf, rock pinnacles in and beside it
    (some reach the surface, some can be passed over) and an island on one bank.

    The channel runs from 10 % north / 85 % east to 90 % north / 40 % east of the box, so routes
    between its ends (e.g. the paper's grid points (15, 78, 3) -> (85, 48, 15)) follow it.
    """
    shape, resolution = sea.shape, sea.resolution
    shelf_depth, trench_depth, trench_width = sea.shelf_depth, sea.trench_depth, sea.trench_width
    nx, ny, nz = (int(v) for v in shape)
    dx, dy, dz = (float(v) for v in resolution)
    if min(nx, ny, nz) < 4:
        raise ValueError(f"synthetic trench shape must be at least 4 voxels per axis, got {shape}")
    rng = np.random.default_rng(seed)
    x = np.arange(nx)[:, None] * dx
    y = np.arange(ny)[None, :] * dy
    lx, ly = (nx - 1) * dx, (ny - 1) * dy
    a = np.array([0.1 * lx, 0.85 * ly])
    b = np.array([0.9 * lx, 0.40 * ly])
    axis = b - a
    length = float(np.hypot(*axis))
    along = ((x - a[0]) * axis[0] + (y - a[1]) * axis[1]) / length  # metres along the axis
    across = ((x - a[0]) * -axis[1] + (y - a[1]) * axis[0]) / length
    phase = rng.uniform(0, 2 * np.pi)
    meander = 0.12 * length * np.sin(np.pi * np.clip(along / length, 0, 1) * 1.5 + phase) \
        * np.sin(np.pi * np.clip(along / length, 0, 1))
    off = across - meander
    profile = np.exp(-((off / trench_width) ** 2))
    seabed = shelf_depth + (trench_depth - shelf_depth) * profile
    # gentle seeded roughness (a few long waves), +-1.5 m
    for _ in range(4):
        kx, ky = rng.normal(0, 2 * np.pi / 200.0, 2)
        seabed = seabed + 0.75 * np.sin(kx * x + ky * y + rng.uniform(0, 2 * np.pi))
    # pinnacles in the middle of the channel: Gaussian mounds, tops 0-14 m deep
    for _ in range(int(sea.pinnacles)):
        t = rng.uniform(0.25, 0.75) * length
        s = rng.uniform(-0.8, 0.8) * trench_width
        base = a + axis / length * t
        cx = base[0] - axis[1] / length * s
        cy = base[1] + axis[0] / length * s
        r = rng.uniform(12.0, 25.0)
        top = rng.uniform(0.0, 14.0)
        mound = np.exp(-(((x - cx) ** 2 + (y - cy) ** 2) / (2 * r**2)))
        seabed = np.minimum(seabed, seabed - (seabed - top) * mound * 1.2)
    land = np.zeros((nx, ny), bool)
    if sea.island:
        base = a + axis * 0.5
        cx, cy = base[0] - axis[1] / length * 2.2 * trench_width, base[1] + axis[0] / length * 2.2 * trench_width
        land = ((x - cx) / 45.0) ** 2 + ((y - cy) / 30.0) ** 2 < 1.0
    depth_max = (nz - 1) * dz
    model = from_seabed(np.where(land, np.nan, seabed), resolution, depth_max, margins,
                        crs=LOCAL_CRS, source=f"synthetic trench (seed {seed})")
    model.layers["land"] = land
    return model
