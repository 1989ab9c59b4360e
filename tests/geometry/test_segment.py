"""segment-plane on ray-cast scenes (object on a table) and on bad input."""

import numpy as np
import pytest

from affordlearn.errors import AffordlearnError
from affordlearn.geometry.backproject import check_intrinsics
from affordlearn.geometry.cluster import voxel_clusters
from affordlearn.geometry.segment import SegmentationError, segment_object
from affordlearn.geometry.shape import table_aligned_box

from tests.geometry.scenes import box, cylinder, intrinsics_dict, render_view


def _iou(a, b):
    a, b = a > 0, b > 0
    return (a & b).sum() / max((a | b).sum(), 1)


@pytest.fixture(scope="module")
def mug_scene():
    xyz, pixel, plane, depth = render_view(cylinder(0.04, 0.10), with_table=True, distance=0.7)
    truth = np.zeros(depth.shape, np.uint8)
    truth[pixel[:, 0], pixel[:, 1]] = 255
    return depth, truth, plane


def test_segments_the_object_not_the_table(mug_scene):
    depth, truth, plane = mug_scene
    seg = segment_object(depth, intrinsics_dict(), colour_contrast=False)
    assert abs(seg.plane[:3] @ plane[:3]) > 0.999 and seg.plane[3] == pytest.approx(plane[3], abs=0.003)
    # The bottom centimetre is below the seed height but grows back in: IoU stays high.
    assert _iou(seg.mask, truth) > 0.9
    assert not seg.filled.any()
    sides = table_aligned_box(seg.xyz, seg.plane)[0]
    np.testing.assert_allclose(sides, [0.10, 0.08, 0.08], atol=0.01)


def test_segmentation_is_deterministic(mug_scene):
    depth, _, _ = mug_scene
    a = segment_object(depth, intrinsics_dict(), seed=5)
    b = segment_object(depth, intrinsics_dict(), seed=5)
    np.testing.assert_array_equal(a.xyz, b.xyz)
    np.testing.assert_array_equal(a.mask, b.mask)


def test_picks_the_object_nearest_the_centre():
    # Two boxes; the camera looks at the first: it is the object, the other is left out.
    near = box(0.06, 0.06, 0.08, 0)
    far = box(0.06, 0.06, 0.08, 0).translate([0.0, 0.22, 0.0])
    target = [0.0, 0.0, 0.04]
    _, _, _, depth = render_view(near + far, with_table=True, target=target)
    _, near_pixel, _, _ = render_view(box(0.06, 0.06, 0.08, 0), target=target)
    truth = np.zeros(depth.shape, np.uint8)
    truth[near_pixel[:, 0], near_pixel[:, 1]] = 255
    seg = segment_object(depth, intrinsics_dict(), colour_contrast=False)
    assert _iou(seg.mask, truth) > 0.85


def test_all_missing_depth_is_a_one_line_reason():
    depth = np.zeros((240, 320), np.uint16)
    with pytest.raises(SegmentationError, match="no valid reading"):
        segment_object(depth, intrinsics_dict())
    far = np.full((240, 320), 65535, np.uint16)  # Kinect far background only
    with pytest.raises(SegmentationError, match="no valid reading"):
        segment_object(far, intrinsics_dict())


def test_only_the_table_is_a_one_line_reason():
    tiny = box(0.001, 0.001, 0.001, 0)
    _, _, _, depth = render_view(tiny, with_table=True, target_z=0.0)
    with pytest.raises(SegmentationError, match="no object above the table plane") as err:
        segment_object(depth, intrinsics_dict(), colour_contrast=False)
    assert "\n" not in str(err.value)


@pytest.mark.parametrize("key, value, message", [
    ("fx", float("nan"), "fx is not finite"), ("depth_scale", 0, "must be positive"), ("cy", "abc", "not a number"),
])
def test_bad_intrinsics_name_the_file_and_value(key, value, message):
    k = intrinsics_dict()
    k[key] = value
    with pytest.raises(AffordlearnError, match=message) as err:
        check_intrinsics(k, "data/intrinsics.json")
    assert str(err.value).startswith("data/intrinsics.json:")


def test_voxel_clusters_separate_gapped_blobs_and_drop_small_ones():
    rng = np.random.default_rng(0)
    a = rng.uniform(0, 0.05, (400, 3))
    b = rng.uniform(0, 0.05, (300, 3)) + [0.2, 0, 0]
    speck = np.array([[0.5, 0.5, 0.5]])
    labels = voxel_clusters(np.concatenate([a, b, speck]), 0.01, min_points=5)
    assert set(labels[:400]) == {0} and set(labels[400:700]) == {1} and labels[700] == -1
