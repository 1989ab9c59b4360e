"""Scenes, ray casting and shading: one object on a table seen by a Kinect v1.

A :class:`View` fixes everything about one capture except the object: its pose on the table,
the table's surface, the camera, the light, the depth/colour misregistration and the seed of
the sensor noise. :func:`render` ray casts the scene with open3d's ``RaycastingScene``, shades
the colour image from the same hit points (ambient plus a directional light with cast shadows,
material albedo and textures, Blinn-Phong highlights, mirror reflections for metal, refraction
and Fresnel reflection for glass) and turns the ideal depth into Kinect depth
(:mod:`affordlearn.synth.noise`).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, replace
from functools import lru_cache

import cv2
import numpy as np
import open3d as o3d

from affordlearn.synth import meshes as M
from affordlearn.synth.catalogue import CATALOGUE, PART_NAMES, Instance, Part, build_parts
from affordlearn.synth.materials import (
    MATERIAL_TABLE, MATERIALS, SURFACE_COLOURS, SURFACES, object_albedo, surface_texture,
)
from affordlearn.synth.noise import KinectParams, kinect_depth, shift_image

OBJECT, TABLE, FLOOR, WALL, CLUTTER = 0, 1, 2, 3, 4  # CLUTTER: the first of render's extra meshes
TABLE_PX_PER_M = 500.0


@dataclass(frozen=True)
class PinholeCamera:
    """The renderer's camera: image size and pinhole intrinsics in pixels. A capture folder's camera
    (:class:`affordlearn.capture.dataset.Intrinsics`) holds these and the depth encoding too."""

    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float

    def matrix(self) -> np.ndarray:
        return np.array([[self.fx, 0, self.cx], [0, self.fy, self.cy], [0, 0, 1.0]])


@dataclass(frozen=True)
class View:
    """Everything about a capture except the object itself (all plain lists: JSON-able)."""

    pose: str
    object_rotation: list        # 3x3, object frame -> world
    object_translation: list     # 3
    camera_position: list        # 3, world
    camera_rotation: list        # 3x3, camera (x right, y down, z forward) -> world
    light_direction: list        # unit, towards the light
    light_intensity: float
    ambient: float
    light_colour: list
    surface: str
    surface_colour: list
    table_size: list             # x, y extent (m)
    table_centre: list           # x, y of the table centre (m); the object stands near 0, 0
    table_height: float          # floor is this far below the table top
    wall_point: list
    wall_normal: list
    wall_colour: list
    floor_colour: list
    exposure: float
    white_balance: list
    misregistration: list        # dx, dy (px): depth image = colour image shifted by this
    noise_seed: int
    platform: list = (0.0, 0.0)  # side, height (m) of a raised square platform under the object (0: none)
    mean_grey: float | None = None  # auto exposure: the gain that gives the image this mean 8-bit grey (None: `exposure`)

    def to_json(self) -> dict:
        return asdict(self)


@dataclass(frozen=True)
class ViewRanges:
    """Ranges views are sampled from (config group synth/, key ``view``)."""

    distance_m: tuple = (0.5, 0.9)
    elevation_deg: tuple = (35.0, 65.0)
    roll_deg: float = 3.0
    target_jitter_m: float = 0.02
    light_elevation_deg: tuple = (30.0, 80.0)
    light_intensity: tuple = (0.55, 0.95)
    ambient: tuple = (0.2, 0.42)
    misregistration_px: tuple = (4, 2)
    misregistration_jitter_px: int = 1
    platform_probability: float = 0.0     # share of views with the object on a raised platform
    platform_size_m: float = 0.4          # its square top's side
    platform_height_m: tuple = (0.05, 0.15)
    cloth_probability: float | None = None  # share of views on a cloth (the rest: the other surfaces alike); None: all alike
    exposure: tuple = (0.9, 1.15)         # colour camera gain, uniform in this range
    white_balance: float = 0.06           # each channel's gain is uniform in 1 -/+ this
    mean_grey: tuple | None = None        # auto exposure: mean 8-bit grey of the image, uniform in this range;
                                          # None: the fixed gain `exposure`


def look_at(position: np.ndarray, target: np.ndarray, roll: float = 0.0) -> np.ndarray:
    """Camera-to-world rotation for a camera at ``position`` looking at ``target`` (z up world)."""
    f = np.asarray(target, float) - np.asarray(position, float)
    f = f / np.linalg.norm(f)
    r = np.cross(f, np.array([0, 0, 1.0]))
    if np.linalg.norm(r) < 1e-6:  # looking straight down or up: image "right" is world x
        r = np.cross(f, np.array([0, -1.0, 0]))
    r /= np.linalg.norm(r)
    d = np.cross(f, r)
    rot = np.column_stack([r, d, f])
    if roll:
        rot = rot @ M.rotation("z", roll)
    return rot


def posed_vertices(parts: list[Part], rotation: np.ndarray) -> np.ndarray:
    return np.vstack([p.mesh.vertices for p in parts]) @ rotation.T


def sample_view(instance: Instance, rng: np.random.Generator, ranges: ViewRanges = ViewRanges()) -> View:
    """A random but plausible capture of ``instance``: pose, table, camera, light."""
    otype = CATALOGUE[instance.type]
    poses = list(otype.poses)
    w = np.array([otype.poses[p] for p in poses])
    pose = poses[int(rng.choice(len(poses), p=w / w.sum()))]
    yaw = rng.uniform(0, 2 * np.pi)
    tilt = {"upright": np.eye(3), "side": M.rotation("x", np.pi / 2), "flip": M.rotation("x", np.pi)}[pose]
    rot = M.rotation("z", yaw) @ tilt
    verts = posed_vertices(build_parts(instance), rot)
    lo, hi = verts.min(axis=0), verts.max(axis=0)
    centre_xy = (lo[:2] + hi[:2]) / 2
    trans = np.array([-centre_xy[0], -centre_xy[1], -lo[2]])
    target = np.array([0, 0, (hi[2] - lo[2]) / 2]) + rng.normal(0, ranges.target_jitter_m, 3) * [1, 1, 0.3]

    dist = rng.uniform(*ranges.distance_m)
    elev = np.deg2rad(rng.uniform(*ranges.elevation_deg))
    az = rng.uniform(0, 2 * np.pi)
    cam = target + dist * np.array([np.cos(elev) * np.cos(az), np.cos(elev) * np.sin(az), np.sin(elev)])
    cam_rot = look_at(cam, target, np.deg2rad(rng.normal(0, ranges.roll_deg)))

    l_el = np.deg2rad(rng.uniform(*ranges.light_elevation_deg))
    l_az = rng.uniform(0, 2 * np.pi)
    light = np.array([np.cos(l_el) * np.cos(l_az), np.cos(l_el) * np.sin(l_az), np.sin(l_el)])
    light_colour = np.clip(1 + rng.normal(0, 0.04, 3), 0.85, 1.15)

    if ranges.cloth_probability is None:
        surface = SURFACES[int(rng.integers(len(SURFACES)))]
    else:  # real rigs often drape one plain cloth over the support (doa-rgbd: a blue cloth over a box)
        others = [s for s in SURFACES if s != "cloth"]
        surface = "cloth" if rng.random() < ranges.cloth_probability else others[int(rng.integers(len(others)))]
    pal = SURFACE_COLOURS[surface]
    surf_colour = np.clip(np.asarray(pal[int(rng.integers(len(pal)))]) * rng.uniform(0.9, 1.1, 3), 0.02, 1)
    size = np.array([rng.uniform(1.2, 1.8), rng.uniform(0.8, 1.2)])
    centre = rng.uniform(-0.25, 0.25, 2) * size / 2
    forward = np.array([-np.cos(az), -np.sin(az), 0.0])
    wall_point = target + forward * (dist * np.cos(elev) + rng.uniform(1.0, 2.0))
    base_dx, base_dy = ranges.misregistration_px
    j = ranges.misregistration_jitter_px
    mis = [int(base_dx + rng.integers(-j, j + 1)), int(base_dy + rng.integers(-j, j + 1))]
    view = View(
        pose=pose, object_rotation=rot.tolist(), object_translation=trans.tolist(),
        camera_position=cam.tolist(), camera_rotation=cam_rot.tolist(),
        light_direction=light.tolist(), light_intensity=float(rng.uniform(*ranges.light_intensity)),
        ambient=float(rng.uniform(*ranges.ambient)), light_colour=light_colour.tolist(),
        surface=surface, surface_colour=surf_colour.tolist(), table_size=size.tolist(),
        table_centre=centre.tolist(), table_height=float(rng.uniform(0.7, 0.8)),
        wall_point=wall_point.tolist(), wall_normal=(-forward).tolist(),
        wall_colour=(np.array([0.82, 0.8, 0.76]) * rng.uniform(0.8, 1.05)).tolist(),
        floor_colour=(np.array([0.5, 0.48, 0.45]) * rng.uniform(0.7, 1.2)).tolist(),
        exposure=float(rng.uniform(*ranges.exposure)),
        white_balance=rng.uniform(1 - ranges.white_balance, 1 + ranges.white_balance, 3).tolist(),
        misregistration=mis, noise_seed=int(rng.integers(1, 2**31 - 1)),
    )
    # Drawn last and only when asked for, so views without a platform stay what they were.
    if ranges.platform_probability > 0 and rng.random() < ranges.platform_probability:
        view = replace(view, platform=[float(ranges.platform_size_m), float(rng.uniform(*ranges.platform_height_m))])
    if ranges.mean_grey is not None:
        view = replace(view, mean_grey=float(rng.uniform(*ranges.mean_grey)))
    return view


# ---------------------------------------------------------------------------------------------


def _tensor_mesh(mesh: M.Mesh) -> o3d.t.geometry.TriangleMesh:
    t = o3d.t.geometry.TriangleMesh()
    t.vertex.positions = o3d.core.Tensor(mesh.vertices.astype(np.float32))
    t.triangle.indices = o3d.core.Tensor(mesh.triangles.astype(np.int32))
    return t


def _background_meshes(view: View) -> list[M.Mesh]:
    sx, sy = view.table_size
    cx, cy = view.table_centre
    side, rise = view.platform  # a platform: the table top sinks by its height, the object stays at z = 0
    table = M.box((sx, sy, 0.03), (cx, cy, -rise - 0.015))
    if rise > 0:  # one surface with the table (the same cloth over both, as real rigs drape it)
        table = M.merge([table, M.box((side, side, rise), (0.0, 0.0, -rise / 2))])[0]
    floor = M.box((12, 12, 0.02), (0, 0, -rise - view.table_height - 0.01))
    n = np.asarray(view.wall_normal)
    wall = M.transform(M.box((0.02, 12, 6)), M.rotation("z", float(np.arctan2(n[1], n[0]))),
                       np.asarray(view.wall_point) + np.array([0, 0, 3.0 - rise - view.table_height]))
    return [table, floor, wall]


def _rays(intr: PinholeCamera, view: View) -> tuple[np.ndarray, np.ndarray]:
    """Ray origins and directions (world, float32); a direction's camera-z component is 1, so
    ``t_hit`` is the depth along the optical axis."""
    u, v = np.meshgrid(np.arange(intr.width, dtype=np.float32), np.arange(intr.height, dtype=np.float32))
    d_cam = np.stack([(u - intr.cx) / intr.fx, (v - intr.cy) / intr.fy, np.ones_like(u)], -1).reshape(-1, 3)
    d = d_cam @ np.asarray(view.camera_rotation, np.float32).T
    o = np.broadcast_to(np.asarray(view.camera_position, np.float32), d.shape)
    return o, d


def _cast(scene, origins, dirs):
    r = scene.cast_rays(o3d.core.Tensor(np.hstack([origins, dirs]).astype(np.float32)))
    return (r["t_hit"].numpy(), r["geometry_ids"].numpy().astype(np.int64),
            r["primitive_ids"].numpy().astype(np.int64), r["primitive_uvs"].numpy(),
            r["primitive_normals"].numpy())


def _occluded(scene, points, towards, tfar: float = np.inf) -> np.ndarray:
    """Whether the segment from each point along ``towards`` (parameter up to ``tfar``) is blocked."""
    if len(points) == 0:
        return np.zeros(0, bool)
    rays = o3d.core.Tensor(np.hstack([points, towards]).astype(np.float32))
    return scene.test_occlusions(rays, tnear=0.0, tfar=float(tfar)).numpy().astype(bool)


def _dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise dot product of n x 3 arrays (much faster than ``_dot(a, b)``)."""
    return a[:, 0] * b[:, 0] + a[:, 1] * b[:, 1] + a[:, 2] * b[:, 2]


def _unit(a: np.ndarray) -> np.ndarray:
    return a / np.sqrt(np.maximum(_dot(a, a), 1e-24))[:, None]


def _passes_sphere(points: np.ndarray, directions: np.ndarray, centre: np.ndarray, radius: float) -> np.ndarray:
    """Rays from ``points`` along ``directions`` (unit) that come within ``radius`` of ``centre``.

    Only those can be shadowed by the object: the table and room are convex planes that cannot
    shadow each other where the camera sees them, so secondary rays are cast for these alone.
    """
    w = centre[None, :] - points
    s = _dot(w, directions)
    d2 = _dot(w, w) - np.maximum(s, 0) ** 2
    return d2 < radius**2


def _environment(direction: np.ndarray) -> np.ndarray:
    """A fake room for mirror reflections: bright ceiling and window, darker floor."""
    z = direction[:, 2]
    az = np.arctan2(direction[:, 1], direction[:, 0])
    window = (np.sin(az * 2) > 0.6) & (z > 0.05) & (z < 0.6)
    env = 0.3 + 0.45 * np.clip(z, 0, 1) + 0.5 * window - 0.15 * np.clip(-z, 0, 1)
    return env.astype(np.float32)[:, None]


class _ObjectGeometry:
    """The posed object: merged mesh, per-triangle part, smooth vertex normals."""

    def __init__(self, parts: list[Part], view: View):
        self.rot = np.asarray(view.object_rotation)
        self.trans = np.asarray(view.object_translation)
        merged, self.owner = M.merge([p.mesh for p in parts])
        self.mesh = M.transform(merged, self.rot, self.trans)
        self.vnormals = M.vertex_normals(self.mesh).astype(np.float32)
        self.parts = parts
        lo, hi = self.mesh.bounds
        self.centre = ((lo + hi) / 2).astype(np.float32)
        self.radius = float(np.linalg.norm(hi - lo) / 2)


def _smooth_normals(geom: _ObjectGeometry, prim: np.ndarray, uv: np.ndarray, face_n: np.ndarray) -> np.ndarray:
    tri = geom.mesh.triangles[prim]
    vn = geom.vnormals
    w0 = 1 - uv[:, 0] - uv[:, 1]
    n = w0[:, None] * vn[tri[:, 0]] + uv[:, 0:1] * vn[tri[:, 1]] + uv[:, 1:2] * vn[tri[:, 2]]
    n = _unit(n)
    s = _dot(n, face_n)[:, None]
    n *= np.where(s < 0, -1, 1).astype(np.float32)
    crease = np.abs(s[:, 0]) < np.cos(np.deg2rad(35))  # keep sharp edges sharp
    n[crease] = face_n[crease]
    return n


def hash_part(part: Part) -> int:
    """A stable seed for a part's texture (from its colours; Python's hash() is salted)."""
    c = np.round(np.asarray(part.colour + part.accent) * 1000).astype(np.int64)
    return int((c * np.array([3, 5, 7, 11, 13, 17])).sum() * 2654435761 % (2**31))


def _lookup(image: np.ndarray, row: np.ndarray, col: np.ndarray) -> np.ndarray:
    """Bilinear lookup of an image at float pixel positions (any number of them)."""
    n = len(row)
    width = 1024  # cv2.remap wants maps shorter than 32767 rows: fold the list into a block
    pad = (-n) % width
    maps = [np.concatenate([a.astype(np.float32), np.zeros(pad, np.float32)]).reshape(-1, width) for a in (col, row)]
    out = cv2.remap(image, maps[0], maps[1], cv2.INTER_LINEAR, borderMode=cv2.BORDER_REFLECT)
    return out.reshape(-1, image.shape[2])[:n]


@dataclass
class _Look:
    """Per-hit surface properties (compacted arrays over the hit pixels)."""

    albedo: np.ndarray
    spec: np.ndarray
    shin: np.ndarray
    refl: np.ndarray
    trans: np.ndarray
    dropout: np.ndarray
    through: np.ndarray
    material: np.ndarray


@dataclass(frozen=True)
class _TableTexture:
    image: np.ndarray
    origin: tuple  # (row, col) of image[0, 0] in table-texture pixels


def _table_texture(view: View, table_points: np.ndarray) -> _TableTexture:
    """The table's albedo over the window the camera sees (plus a margin for glass refraction)."""
    rng = np.random.default_rng([view.noise_seed, 1])
    size = (int(view.table_size[1] * TABLE_PX_PER_M), int(view.table_size[0] * TABLE_PX_PER_M))
    if len(table_points) == 0:
        return _TableTexture(np.zeros((2, 2, 3), np.float32), (0, 0))
    corner = np.asarray(view.table_centre) - np.asarray(view.table_size) / 2
    rc = (table_points[:, 1::-1] - corner[::-1]) * TABLE_PX_PER_M
    margin = 40
    r0, c0 = (np.maximum(np.floor(rc.min(axis=0)) - margin, 0)).astype(int)
    r1, c1 = np.minimum(np.ceil(rc.max(axis=0)) + margin, size).astype(int)
    shape = (max(int(r1 - r0), 2), max(int(c1 - c0), 2))
    image = surface_texture(view.surface, view.surface_colour, shape, TABLE_PX_PER_M, rng, (int(r0), int(c0)))
    return _TableTexture(image, (int(r0), int(c0)))


def _look(geom: _ObjectGeometry | None, view: View, gid, prim, points, table_tex) -> _Look:
    n = len(gid)
    f32 = np.float32
    lk = _Look(np.zeros((n, 3), f32), np.full(n, 0.04, f32), np.full(n, 8.0, f32), np.zeros(n, f32),
               np.zeros(n, f32), np.zeros(n, f32), np.zeros(n, f32), np.full(n, -1, np.int64))
    on_table = np.flatnonzero(gid == TABLE)
    if len(on_table):
        xy = points[on_table, :2] - (np.asarray(view.table_centre) - np.asarray(view.table_size) / 2)
        lk.albedo[on_table] = _lookup(table_tex.image, xy[:, 1] * TABLE_PX_PER_M - table_tex.origin[0],
                                      xy[:, 0] * TABLE_PX_PER_M - table_tex.origin[1])
        glossy = view.surface in ("laminate", "tiles")
        lk.spec[on_table] = 0.15 if glossy else 0.03
        lk.shin[on_table] = 30 if glossy else 6
    lk.albedo[gid == FLOOR] = view.floor_colour
    lk.albedo[gid == WALL] = view.wall_colour
    lk.albedo[gid >= CLUTTER] = 0.35  # mid grey: a gripper's fingers, a second object
    if geom is None:
        return lk
    on_obj = np.flatnonzero(gid == OBJECT)
    part_of = geom.owner[prim[on_obj]]
    local = (points[on_obj] - geom.trans) @ geom.rot
    for k, part in enumerate(geom.parts):
        sel = part_of == k
        if not sel.any():
            continue
        idx = on_obj[sel]
        mat = MATERIAL_TABLE[part.material]
        seed = (hash_part(part) + k) % (2**31)
        lk.albedo[idx] = object_albedo(part.material, part.texture, local[sel], part.colour, part.accent, seed)
        lk.spec[idx], lk.shin[idx], lk.refl[idx], lk.trans[idx] = mat.specular, mat.shininess, mat.reflect, mat.transmit
        lk.dropout[idx], lk.through[idx] = mat.depth_dropout, mat.see_through
        lk.material[idx] = MATERIALS.index(part.material)
    return lk


def _highlight(normals, view_dir, spec, shin, lit, view: View) -> np.ndarray:
    half = np.asarray(view.light_direction, np.float32)[None, :] - view_dir
    half = _unit(half)
    ndh = np.clip(_dot(normals, half), 0, 1)
    return spec * ndh**shin * lit * np.float32(view.light_intensity)


def _shade(normals, view_dir, lk: _Look, lit, view: View) -> np.ndarray:
    """Ambient + Lambert + Blinn-Phong, plus a mirror image of the room for reflective parts."""
    light = np.asarray(view.light_direction, np.float32)
    ndl = np.clip(normals @ light, 0, 1) * lit
    colour = lk.albedo * (np.float32(view.ambient) + np.float32(view.light_intensity) * ndl)[:, None]
    colour += _highlight(normals, view_dir, lk.spec, lk.shin, lit, view)[:, None]
    shiny = np.flatnonzero(lk.refl > 0)
    if len(shiny):
        v, n = view_dir[shiny], normals[shiny]
        r = v - 2 * _dot(v, n)[:, None] * n
        rf = lk.refl[shiny][:, None]
        colour[shiny] = colour[shiny] * (1 - rf) + rf * _environment(r) * (0.35 + 0.65 * lk.albedo[shiny])
    return colour * np.asarray(view.light_colour, np.float32)[None, :]


def _glass(scene_bg, view, origins, unit_dir, normals, lk: _Look, lit, table_tex, light, scene, cam_fwd):
    """Colour of glass hits (what lies behind, bent and tinted, plus Fresnel reflection) and the
    depth of what lies behind (the Kinect sometimes reads through glass)."""
    bent = unit_dir + 0.25 * normals
    bent = _unit(bent)
    tb, gb, pb, _, nb = _cast(scene_bg, origins, bent)
    ok = np.isfinite(tb)
    gb = np.where(ok, gb + 1, -1)  # the background scene's ids start at the table
    pts = origins + bent * np.where(ok, tb, 0)[:, None]
    nb = np.where((_dot(nb, bent) > 0)[:, None], -nb, nb)
    lk_b = _look(None, view, gb, pb, pts, table_tex)
    lit_b = (~_occluded(scene, pts + nb * 1e-3, np.broadcast_to(light, pts.shape))).astype(np.float32)
    behind = _shade(nb, bent, lk_b, lit_b, view)
    behind[~ok] = 0.2
    cos_v = np.clip(-_dot(normals, unit_dir), 0, 1)
    fresnel = 0.04 + 0.96 * (1 - cos_v) ** 5
    tr = lk.trans[:, None] * (1 - fresnel[:, None]) * (0.55 + 0.45 * cos_v[:, None])
    r = unit_dir - 2 * _dot(unit_dir, normals)[:, None] * normals
    colour = tr * behind * lk.albedo + (fresnel[:, None] + 0.08) * _environment(r)
    colour += _highlight(normals, unit_dir, lk.spec, lk.shin, lit, view)[:, None]
    z_behind = np.where(ok, (pts - origins) @ cam_fwd, 0).astype(np.float32)
    return colour, z_behind


_GAMMA_LUT = (np.linspace(0, 1, 4096, dtype=np.float32) ** np.float32(1 / 2.2)).astype(np.float32)


@lru_cache(maxsize=8)
def _vignette(h: int, w: int) -> np.ndarray:
    yy, xx = np.mgrid[0:h, 0:w].astype(np.float32)
    r2 = ((xx - w / 2) ** 2 + (yy - h / 2) ** 2) / ((w / 2) ** 2 + (h / 2) ** 2)
    return (1 - 0.25 * r2).astype(np.float32)


def _gamma(img: np.ndarray) -> np.ndarray:
    return _GAMMA_LUT[np.clip(img * (len(_GAMMA_LUT) - 1), 0, len(_GAMMA_LUT) - 1).astype(np.int32)]


def auto_exposure_gain(linear: np.ndarray, mean_grey: float, iterations: int = 40) -> float:
    """The gain that gives the gamma-encoded image ``linear`` (H x W x 3, linear light) a mean grey of
    ``mean_grey`` (8-bit Rec. 601 luma), as a camera's auto exposure meters the whole frame.

    Mean grey rises monotonically with the gain (clipping only flattens it), so bisection on the
    log of the gain finds it. A target the image cannot reach (black, or whiter than full clipping) gives the
    end of the search range.
    """
    sample = np.asarray(linear, np.float32).reshape(-1, 1, 3)
    low, high = np.log(1e-3), np.log(1e3)
    for _ in range(iterations):
        middle = 0.5 * (low + high)
        encoded = _gamma(sample * np.float32(np.exp(middle)))
        grey = float(np.mean(cv2.cvtColor(encoded, cv2.COLOR_RGB2GRAY))) * 255.0  # Rec. 601 luma
        low, high = (middle, high) if grey < mean_grey else (low, middle)
    return float(np.exp(0.5 * (low + high)))


def _finish_colour(colour: np.ndarray, view: View, rng: np.random.Generator, blur_sigma: float,
                   colour_noise: float) -> np.ndarray:
    """Exposure (fixed, or auto to ``view.mean_grey``), white balance, vignetting, gamma, optical
    blur and sensor noise -> uint8 RGB."""
    h, w = colour.shape[:2]
    balance, vignette = np.asarray(view.white_balance, np.float32), _vignette(h, w)[..., None]
    exposure = view.exposure
    if view.mean_grey is not None:  # metered on a coarse grid of the white-balanced, vignetted frame
        exposure = auto_exposure_gain(colour[::4, ::4] * balance * vignette[::4, ::4], view.mean_grey)
    gain = np.float32(exposure) * balance
    img = colour * gain[None, None, :] * vignette
    # Gamma through a lookup table: a power over every pixel is the slowest step otherwise.
    img = _gamma(img)
    if blur_sigma > 0:
        img = cv2.GaussianBlur(img, (0, 0), blur_sigma)
    img += rng.standard_normal(img.shape, dtype=np.float32) * np.float32(colour_noise)
    return np.clip(np.rint(img * 255), 0, 255).astype(np.uint8)


def _part_labels(geom: _ObjectGeometry | None, gid: np.ndarray, prim: np.ndarray) -> np.ndarray:
    """Per hit: the PART_NAMES index of the object part it hit, -1 off the object."""
    labels = np.full(len(gid), -1, np.int16)
    if geom is None:
        return labels
    on_obj = np.flatnonzero(gid == OBJECT)
    name_index = np.array([PART_NAMES.index(p.name) for p in geom.parts], np.int16)
    labels[on_obj] = name_index[geom.owner[prim[on_obj]]]
    return labels


def render(parts: list[Part] | None, view: View, intr: PinholeCamera, kinect: KinectParams | None = KinectParams(),
           blur_sigma: float = 0.7, colour_noise: float = 0.012, clutter: tuple = ()) -> dict:
    """Render one capture.

    ``clutter``: further meshes (world frame) in the scene but not the object (off its masks): a
    gripper held over the table, a second object, a board behind it.

    Returns
    -------
    dict with ``rgb`` (H x W x 3 uint8, RGB), ``depth`` (H x W float metres, 0 = missing, in the
    depth image's frame: the colour frame shifted by ``view.misregistration``; None when
    ``kinect`` is None), ``mask`` (object pixels, depth frame, bool), ``mask_rgb`` (object pixels,
    colour frame), ``material`` (H x W int, index into MATERIALS or -1, colour frame),
    ``part_rgb`` / ``part`` (H x W int16, index into PART_NAMES or -1; colour / depth frame) and
    ``ideal_depth`` (colour frame, metres).
    """
    rng = np.random.default_rng(view.noise_seed)
    h, w = intr.height, intr.width
    scene = o3d.t.geometry.RaycastingScene()
    geom = _ObjectGeometry(parts, view) if parts else None
    background = _background_meshes(view)
    for m in ([geom.mesh] if geom else [M.box((1e-3, 1e-3, 1e-3), (0, 0, -100))]) + background + list(clutter):
        scene.add_triangles(_tensor_mesh(m))

    # Shadows are cast by the object alone (a room wall far away must not darken the table).
    scene_obj = o3d.t.geometry.RaycastingScene()
    if geom is not None:
        scene_obj.add_triangles(_tensor_mesh(geom.mesh))
    origins, dirs = _rays(intr, view)
    t, gid, prim, uv, face_n = _cast(scene, origins, dirs)
    idx = np.flatnonzero(np.isfinite(t))
    # From here on, arrays are compacted over the hit pixels.
    o, d, t_h, g, pr = origins[idx], dirs[idx], t[idx], gid[idx], prim[idx]
    unit = _unit(d)
    pts = o + d * t_h[:, None]
    normals = face_n[idx]
    if geom is not None:
        on_obj = g == OBJECT
        normals[on_obj] = _smooth_normals(geom, pr[on_obj], uv[idx][on_obj], normals[on_obj])
    normals = np.where((_dot(normals, unit) > 0)[:, None], -normals, normals)

    table_tex = _table_texture(view, pts[g == TABLE])
    lk = _look(geom, view, g, pr, pts, table_tex)

    light = np.asarray(view.light_direction, np.float32)
    lit = np.ones(len(idx), np.float32)
    if geom is not None:
        cand = np.flatnonzero(_passes_sphere(pts, np.broadcast_to(light, pts.shape), geom.centre, geom.radius * 1.05))
        lit[cand] = ~_occluded(scene_obj, pts[cand] + normals[cand] * 1e-3, np.broadcast_to(light, (len(cand), 3)))
    colour = _shade(normals, unit, lk, lit, view)

    z_behind = np.zeros(len(idx), np.float32)
    glassy = np.flatnonzero(lk.trans > 0)
    if len(glassy):
        scene_bg = o3d.t.geometry.RaycastingScene()
        for m in background:
            scene_bg.add_triangles(_tensor_mesh(m))
        sub = _Look(*(getattr(lk, f)[glassy] for f in _Look.__dataclass_fields__))
        cam_fwd = np.asarray(view.camera_rotation, np.float32)[:, 2]
        colour[glassy], z_behind[glassy] = _glass(scene_bg, view, o[glassy], unit[glassy], normals[glassy], sub,
                                                  lit[glassy], table_tex, light, scene_obj, cam_fwd)

    def image(values, fill=0, dtype=np.float32):
        out = np.full((h * w,) + values.shape[1:], fill, dtype)
        out[idx] = values
        return out.reshape((h, w) + values.shape[1:])

    rgb = _finish_colour(image(colour), view, rng, blur_sigma, colour_noise)
    z_ideal = image(t_h)
    mask_rgb = image(g == OBJECT, False, bool)
    part_rgb = image(_part_labels(geom, g, pr), -1, np.int16)
    out = {"rgb": rgb, "mask_rgb": mask_rgb, "material": image(lk.material, -1, np.int64), "part_rgb": part_rgb,
           "ideal_depth": z_ideal, "depth": None, "mask": None, "part": None}
    if kinect is None:
        return out

    theta = np.arccos(np.clip(-_dot(normals, unit), 0, 1))
    # The IR projector sits beside the IR camera: points it cannot see get no pattern.
    shadowed = np.zeros(len(idx), bool)
    if geom is not None:
        cam_rot = np.asarray(view.camera_rotation, np.float32)
        projector = np.asarray(view.camera_position, np.float32) + cam_rot[:, 0] * np.float32(kinect.baseline_m)
        to_proj = projector[None, :] - pts
        cand = np.flatnonzero(_passes_sphere(pts, _unit(to_proj), geom.centre, geom.radius * 1.05))
        start = pts[cand] + normals[cand] * 1e-3
        shadowed[cand] = _occluded(scene_obj, start, projector[None, :] - start, tfar=0.999)
    depth = kinect_depth(z_ideal, image(theta), image(lk.dropout), image(lk.through), image(z_behind),
                         image(shadowed, False, bool), rng, kinect)
    dx, dy = view.misregistration
    out["depth"] = shift_image(depth, dx, dy)
    out["mask"] = shift_image(mask_rgb, dx, dy)
    out["part"] = shift_image(part_rgb, dx, dy, fill=-1)
    return out


def crop_view(instance: Instance, parts: list[Part], material: str, rng: np.random.Generator,
              distance_m: tuple = (0.22, 0.4), ranges: ViewRanges = ViewRanges()) -> View | None:
    """A close-up view aimed at a random surface point of the instance's ``material`` parts.

    The point is drawn area-weighted over those parts' triangles, the camera placed along the
    surface normal (tilted towards the sky so it stays above the table). None when the
    instance has no part of that material.
    """
    view = sample_view(instance, rng, ranges)
    rot = np.asarray(view.object_rotation)
    trans = np.asarray(view.object_translation)
    tris, normals, areas = [], [], []
    for p in parts:
        if p.material != material:
            continue
        v = p.mesh.vertices[p.mesh.triangles] @ rot.T + trans
        cross = np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0])
        tris.append(v.mean(axis=1))
        normals.append(cross)
        areas.append(np.linalg.norm(cross, axis=1))
    if not tris:
        return None
    centres, normals, areas = np.vstack(tris), np.vstack(normals), np.concatenate(areas)
    k = int(rng.choice(len(areas), p=areas / areas.sum()))
    point = centres[k]
    n = normals[k] / max(np.linalg.norm(normals[k]), 1e-12)
    # Outward: away from the object's axis (normals of procedural meshes may point inwards).
    if np.dot(n, point - np.array([0, 0, point[2] * 0.5])) < 0:
        n = -n
    direction = n + np.array([0, 0, 0.6]) + rng.normal(0, 0.2, 3)
    direction[2] = abs(direction[2]) + 0.2
    direction /= np.linalg.norm(direction)
    cam = point + direction * rng.uniform(*distance_m)
    from dataclasses import replace

    return replace(view, camera_position=cam.tolist(), camera_rotation=look_at(cam, point).tolist())


def render_crop(parts: list[Part], view: View, size_px: int, focal_px: float) -> dict:
    """Colour-only render of a ``size_px`` square window around the optical axis."""
    intr = PinholeCamera(size_px, size_px, focal_px, focal_px, size_px / 2 - 0.5, size_px / 2 - 0.5)
    return render(parts, view, intr, kinect=None)
