"""Known answers from the project's renderer: the object on the table is found, not the wall behind
the table, not a gripper held above it, not a second object at the edge of the view; a table with
nothing on it is a skip with its reason, not a wall."""

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from omegaconf import OmegaConf

from affordlearn.geometry.segment import SegmentationError, segment_on_support
from affordlearn.stages._common import CONF_DIR
from affordlearn.geometry.segment_folder import segment_kwargs
from affordlearn.synth import catalogue as C
from affordlearn.synth import meshes as M
from affordlearn.synth.noise import to_millimetres
from affordlearn.synth.render import PinholeCamera, look_at, render, sample_view

CAMERA = PinholeCamera(320, 240, 285.0, 285.0, 159.5, 119.5)  # a half-size Kinect: fast
K = {"width": 320, "height": 240, "fx": 285.0, "fy": 285.0, "cx": 159.5, "cy": 119.5, "depth_scale": 1000.0,
     "depth_max_m": 3.0}  # the whole wall in range: harder than a Kinect's 1.5 m
KWARGS = segment_kwargs(OmegaConf.load(Path(CONF_DIR) / "segment" / "default.yaml"), seed=0)
# (distance m, elevation deg): the corners and middle of 0.5-1.2 m x 30-90 degrees.
VIEWS = [(0.5, 30.0), (1.2, 30.0), (0.8, 60.0), (0.5, 90.0), (1.2, 90.0)]
TABLE_BEHIND_M = 0.25  # the table's far edge (and the wall) this far behind the object


def mug():
    inst = C.sample_instance("Mug", np.random.default_rng(3), material="plastic")
    return inst, C.build_parts(inst)


def scene_view(inst, distance, elevation_deg, *, wall: bool):
    """The object at the origin seen along +x from ``distance`` at ``elevation_deg``; the table's far
    edge ``TABLE_BEHIND_M`` behind it, and with ``wall`` a wall rising there from the floor."""
    view = sample_view(inst, np.random.default_rng(11))
    lo, hi = C.build_parts(inst)[0].mesh.bounds
    el = np.deg2rad(elevation_deg)
    target = np.array([0.0, 0.0, 0.04])
    cam = target + distance * np.array([-np.cos(el), 0.0, np.sin(el)])
    # Looking straight down, image "up" points away from the camera's side as at the other elevations.
    rot = look_at(cam, target) if elevation_deg < 89 else look_at(cam + [-1e-3, 0, 0], target)
    size = (1.4, 1.2)
    return replace(
        view, pose="upright", object_rotation=np.eye(3).tolist(), object_translation=[0.0, 0.0, 0.0],
        camera_position=cam.tolist(), camera_rotation=rot.tolist(), table_size=list(size),
        table_centre=[TABLE_BEHIND_M - size[0] / 2, 0.0], platform=[0.0, 0.0], misregistration=[2, 1],
        wall_point=[TABLE_BEHIND_M + 0.01 if wall else 5.0, 0.0, 0.0], wall_normal=[-1.0, 0.0, 0.0],
    )


def fingers(height_m, side_m):
    """A gripper's two fingers (2 x 1.5 x 6 cm, 5 cm apart) and its palm, the fingertips ``height_m``
    above the table, ``side_m`` beside the object."""
    parts = [M.box((0.02, 0.015, 0.06), (0.0, side_m + dy, height_m + 0.03)) for dy in (-0.025, 0.025)]
    parts.append(M.box((0.04, 0.08, 0.02), (0.0, side_m, height_m + 0.07)))
    return M.merge(parts)[0]


def second_object(distance, elevation_deg):
    """A 4 cm cube near the image's side edge at the object's depth."""
    side = 0.85 * (CAMERA.width / 2) / CAMERA.fx * distance
    return M.box((0.04, 0.04, 0.04), (0.0, side, 0.02))


def capture(parts, view, clutter=()):
    out = render(parts, view, CAMERA, clutter=tuple(clutter))
    return to_millimetres(out["depth"]), out["rgb"], out["mask"]


def true_normal(view):
    """The table's unit normal in the camera frame (towards the camera)."""
    return np.asarray(view.camera_rotation).T @ np.array([0.0, 0.0, 1.0])


def iou(a, b):
    a, b = a > 0, b > 0
    return (a & b).sum() / max((a | b).sum(), 1)


@pytest.fixture(scope="module")
def object_scenes():
    inst, parts = mug()
    scenes = []
    for distance, elevation in VIEWS:
        view = scene_view(inst, distance, elevation, wall=True)
        clutter = [fingers(0.05 + 0.05 * (len(scenes) % 3), 0.16), second_object(distance, elevation)]
        scenes.append(((distance, elevation), view, capture(parts, view, clutter)))
    return scenes


def test_the_object_is_found_in_every_view_not_the_wall_gripper_or_edge_object(object_scenes):
    for (distance, elevation), view, (depth, rgb, truth) in object_scenes:
        seg = segment_on_support(depth, K, rgb=rgb, **KWARGS)
        where = f"{distance} m, {elevation} deg"
        assert abs(seg.plane[:3] @ true_normal(view)) > 0.995, f"{where}: the plane is not the table"
        assert iou(seg.mask, truth) > 0.6, f"{where}: mask IoU {iou(seg.mask, truth):.2f}; chosen {seg.chosen}"
        assert seg.chosen, where


def test_the_wall_and_the_gripper_are_rejected_with_their_reasons(object_scenes):
    reasons = [r for _, _, (depth, rgb, _) in object_scenes[:3] for r in
               segment_on_support(depth, K, rgb=rgb, **KWARGS).rejected]
    assert any("beyond the table's edge" in r for r in reasons), reasons
    assert any("above the table" in r for r in reasons), reasons


@pytest.mark.parametrize("distance,elevation", [(0.8, 45.0), (1.2, 30.0)])
def test_nothing_on_the_table_is_a_skip_with_its_reason_not_the_wall(distance, elevation):
    inst, _ = mug()
    view = scene_view(inst, distance, elevation, wall=True)
    depth, rgb, _ = capture(None, view, [fingers(0.08, 0.1)])
    with pytest.raises(SegmentationError, match="no object") as err:
        segment_on_support(depth, K, rgb=rgb, **KWARGS)
    assert "\n" not in str(err.value)


def test_a_wall_with_more_points_than_the_table_is_not_taken_for_it():
    # A camera tilted 45 degrees down (world z up, camera y down the image): the table z = 0 seen
    # 0.6 m below the camera, and a wall x = 1 behind it filling twice as much of the view.
    from affordlearn.geometry.plane import fit_table_plane

    rng = np.random.default_rng(0)
    table = np.column_stack([rng.uniform(0.3, 1.0, 4000), rng.uniform(-0.4, 0.4, 4000), np.zeros(4000)])
    wall = np.column_stack([np.ones(8000), rng.uniform(-0.6, 0.6, 8000), rng.uniform(0.0, 1.2, 8000)])
    eye = np.array([0.0, 0.0, 0.6])
    rot = look_at(eye, np.array([0.6, 0.0, 0.0]))  # camera -> world
    cam = (np.vstack([table, wall]) - eye) @ rot
    up = rot.T @ np.array([0.0, 0.0, 1.0])
    plane, _ = fit_table_plane(cam, 0.01, 200, 0, 6000, 0.3, max_down=0.4)
    assert abs(plane[:3] @ up) > 0.999  # the table
    plane, _ = fit_table_plane(cam, 0.01, 200, 0, 6000, 0.3, max_down=None)
    assert abs(plane[:3] @ up) < 0.1  # the wall, when the plane may face down the image


def test_candidate_verdict_known_answers():
    from affordlearn.geometry.segment import candidate_verdict, table_reach

    # A table 0.3-1.0 m from the camera's foot over bearings -30..30 degrees.
    r, theta = np.meshgrid(np.linspace(0.3, 1.0, 71), np.deg2rad(np.linspace(-30, 30, 121)))
    table = np.column_stack([(r * np.cos(theta)).ravel(), (r * np.sin(theta)).ravel()])
    reach = table_reach(table)
    rest = KWARGS["rest"]  # the YAML's: lowest 1 %, a 3 cm gap, 90 % of the feet seen
    n = 200
    rng = np.random.default_rng(0)
    height = np.linspace(0.004, 0.10, n)
    z = np.full(n, 0.9)

    def at(radius, across=0.06):  # a blob round (radius, 0) on the table plane, 6 cm deep, `across` wide
        return np.column_stack([radius + rng.uniform(-0.03, 0.03, n), rng.uniform(-across / 2, across / 2, n)])

    assert candidate_verdict(height, at(0.6), z, reach, **rest) is None  # on the table, the table behind it
    wall = candidate_verdict(height, at(1.0, across=0.6), z, reach, **rest)  # 60 cm wide at the far edge
    assert "beyond the table's edge" in wall
    assert candidate_verdict(height, at(1.0), z, reach, **rest) is None  # 6 cm wide: a mug hiding the table behind it
    off_side = at(0.6, across=0.6) + [0, 0.8]  # furniture off the table's side
    assert "beyond the table's edge" in candidate_verdict(height, off_side, z, reach, **rest)
    held = height + 0.065  # its lowest points 7 cm up
    assert "held 7 cm above the table" in candidate_verdict(held, at(0.6), z, reach, feet_share=1.0, **rest)
    # ... unless it hides the table under it, as a ball's upper half does
    assert candidate_verdict(held, at(0.6), z, reach, feet_share=0.6, **rest) is None
    # the gap grows with the depth noise beyond 1 m: 2.5 cm up is resting at 1.4 m, not at 0.9 m
    low = height + 0.035
    assert candidate_verdict(low, at(0.6), z, reach, **rest) is not None
    assert candidate_verdict(low, at(0.6), np.full(n, 1.4), reach, **rest) is None
