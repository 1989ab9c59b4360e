"""Single-view renderings of meshes standing on a table, by ray casting (known answers).

Used by the geometry, features and stage tests: ``render_view`` gives the object's points, the
table plane and (optionally) a depth image of the whole scene; ``write_scene_dataset`` writes
such scenes as a capture folder (SPEC section 3).
"""

from __future__ import annotations

import numpy as np
import pytest

o3d = pytest.importorskip("open3d")

WIDTH, HEIGHT, FOCAL = 320, 240, 285.0


def look_at(eye: np.ndarray, target: np.ndarray) -> np.ndarray:
    """World -> camera extrinsic (4 x 4), camera x right, y down, z forward."""
    forward = target - eye
    forward /= np.linalg.norm(forward)
    right = np.cross(forward, np.array([0.0, 0.0, 1.0]))
    right /= np.linalg.norm(right)
    down = np.cross(forward, right)
    rot = np.stack([right, down, forward])
    ext = np.eye(4)
    ext[:3, :3] = rot
    ext[:3, 3] = -rot @ eye
    return ext


def render_view(mesh, distance=0.7, elevation_deg=45.0, azimuth_deg=30.0, with_table=False, target_z=None,
                target=None):
    """Ray-cast one view of ``mesh`` (world frame, table z = 0).

    Returns camera-frame points of the object (n, 3), their pixels (row, col), the table plane
    in the camera frame (unit normal towards the camera) and, with ``with_table``, a uint16
    depth image (mm) of object plus table.
    """
    scene = o3d.t.geometry.RaycastingScene()
    obj_id = scene.add_triangles(o3d.t.geometry.TriangleMesh.from_legacy(mesh))
    if with_table:
        table = o3d.geometry.TriangleMesh.create_box(1.2, 1.2, 0.01)
        table.translate([-0.6, -0.6, -0.01])
        scene.add_triangles(o3d.t.geometry.TriangleMesh.from_legacy(table))
    bbox = mesh.get_axis_aligned_bounding_box()
    centre = np.asarray(bbox.get_center(), dtype=np.float64)
    if target_z is not None:
        centre[2] = target_z
    if target is not None:
        centre = np.asarray(target, dtype=np.float64)
    el, az = np.deg2rad(elevation_deg), np.deg2rad(azimuth_deg)
    eye = centre + distance * np.array([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)])
    ext = look_at(eye, centre)
    k = np.array([[FOCAL, 0, WIDTH / 2], [0, FOCAL, HEIGHT / 2], [0, 0, 1.0]])
    rays = scene.create_rays_pinhole(
        o3d.core.Tensor(k), o3d.core.Tensor(ext), WIDTH, HEIGHT
    )
    hit = scene.cast_rays(rays)
    t = hit["t_hit"].numpy()
    geom = hit["geometry_ids"].numpy()
    dirs = rays.numpy()[..., 3:]
    world = rays.numpy()[..., :3] + np.where(np.isfinite(t), t, 0.0)[..., None] * dirs
    cam = world @ ext[:3, :3].T + ext[:3, 3]
    on_obj = np.isfinite(t) & (geom == obj_id)
    rows, cols = np.nonzero(on_obj)
    xyz = cam[rows, cols]
    n_c = ext[:3, :3] @ np.array([0.0, 0.0, 1.0])
    d = -n_c @ ext[:3, 3]
    plane = np.append(n_c, d)
    if d < 0:
        plane = -plane
    depth = None
    if with_table:
        z = np.where(np.isfinite(t), cam[..., 2], 0.0)
        depth = np.round(z * 1000).astype(np.uint16)
    return xyz, np.stack([rows, cols], axis=1).astype(np.int32), plane, depth


def intrinsics_dict():
    return {"width": WIDTH, "height": HEIGHT, "fx": FOCAL, "fy": FOCAL, "cx": WIDTH / 2,
            "cy": HEIGHT / 2, "depth_scale": 1000.0, "depth_max_m": 1.5}


def cylinder(radius=0.04, height=0.12):
    mesh = o3d.geometry.TriangleMesh.create_cylinder(radius, height, resolution=96, split=8)
    mesh.translate([0, 0, height / 2])
    return mesh


def box(w=0.10, d=0.06, h=0.15, yaw_deg=20.0):
    mesh = o3d.geometry.TriangleMesh.create_box(w, d, h)
    mesh.translate([-w / 2, -d / 2, 0])
    rot = mesh.get_rotation_matrix_from_xyz((0, 0, np.deg2rad(yaw_deg)))
    mesh.rotate(rot, center=(0, 0, 0))
    return mesh


def sphere(radius=0.05):
    mesh = o3d.geometry.TriangleMesh.create_sphere(radius, resolution=60)
    mesh.translate([0, 0, radius])
    return mesh


def rod(radius=0.006, length=0.30):
    mesh = o3d.geometry.TriangleMesh.create_cylinder(radius, length, resolution=32, split=16)
    mesh.rotate(mesh.get_rotation_matrix_from_xyz((0, np.pi / 2, 0)), center=(0, 0, 0))
    mesh.translate([0, 0, radius])
    return mesh


def shape_views():
    """name -> (xyz, pixel, plane, None) of each known shape."""
    return {
        "cylinder": render_view(cylinder()),
        "box": render_view(box()),
        "sphere": render_view(sphere()),
        "rod": render_view(rod(), azimuth_deg=60.0),
    }


def scene_rgb(depth: np.ndarray, object_pixels: np.ndarray, colour=(200, 40, 30), seed=0) -> np.ndarray:
    """A colour image for a rendered scene: blue table, coloured object, a little noise."""
    rng = np.random.default_rng(seed)
    rgb = np.zeros(depth.shape + (3,), np.uint8)
    rgb[depth > 0] = (40, 70, 160)
    rgb[object_pixels[:, 0], object_pixels[:, 1]] = colour
    noise = rng.integers(-6, 7, size=rgb.shape)
    return np.clip(rgb.astype(int) + noise, 0, 255).astype(np.uint8)


def write_scene_dataset(root, scenes, affordances=("containing", "rolling")):
    """Write ``scenes`` ({object: [(depth uint16, rgb uint8), ...]}) as a capture folder."""
    import json
    from pathlib import Path

    import cv2

    root = Path(root)
    root.mkdir(parents=True, exist_ok=True)
    (root / "intrinsics.json").write_text(json.dumps(intrinsics_dict()))
    lines = ["object,category,material," + ",".join(affordances)]
    for k, obj in enumerate(scenes):
        lines.append(f"{obj},{obj.lower()},plastic," + ",".join(str((k + j) % 2) for j in range(len(affordances))))
        (root / obj).mkdir(exist_ok=True)
        for i, (depth, rgb) in enumerate(scenes[obj], start=1):
            cv2.imwrite(str(root / obj / f"{obj}{i:03d}_depth.png"), depth)
            cv2.imwrite(str(root / obj / f"{obj}{i:03d}_rgb.png"), cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR))
    (root / "labels.csv").write_text("\n".join(lines) + "\n")
    return root
