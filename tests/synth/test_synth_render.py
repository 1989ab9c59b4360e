"""Renderer: exact geometry of ideal depth, determinism, misregistration, shading sanity."""

from dataclasses import replace

import numpy as np

from affordlearn.synth import catalogue as C
from affordlearn.synth import meshes as M
from affordlearn.synth.catalogue import Part
from affordlearn.synth.noise import KinectParams
from affordlearn.synth.render import PinholeCamera, look_at, render, sample_view

INTR = PinholeCamera(160, 120, 142.6, 142.6, 79.5, 59.5)  # a quarter-size Kinect: fast tests


def top_down(inst, height=0.8, **changes):
    view = sample_view(inst, np.random.default_rng(1))
    cam = np.array([0.0, 0.0, height])
    return replace(view, camera_position=cam.tolist(), camera_rotation=look_at(cam, np.zeros(3)).tolist(),
                   object_rotation=np.eye(3).tolist(), object_translation=[0, 0, 0], table_size=[3.0, 3.0],
                   table_centre=[0.0, 0.0], **changes)


def box_part(size=(0.1, 0.1, 0.2), material="plastic"):
    return [Part(M.box(size, (0, 0, size[2] / 2)), material, "plain", (0.8, 0.2, 0.2), (0.1, 0.1, 0.9))]


def test_ideal_depth_is_exact_on_box_top_and_table():
    inst = C.sample_instance("Block", np.random.default_rng(0))
    out = render(box_part(), top_down(inst), INTR, kinect=None)
    z = out["ideal_depth"]
    mask = out["mask_rgb"]
    # Box top at 0.2 m under a camera at 0.8 m; the table at 0.8 m.
    np.testing.assert_allclose(z[60, 80], 0.6, atol=1e-5)
    np.testing.assert_allclose(z[5, 5], 0.8, atol=1e-5)
    # Its image: a 0.1 m square at 0.6 m is 0.1 / 0.6 * 142.6 = 23.8 px wide.
    cols = np.flatnonzero(mask[60])
    assert abs(len(cols) - 0.1 / 0.6 * 142.6) <= 2


def test_render_is_deterministic():
    inst = C.sample_instance("Mug", np.random.default_rng(4))
    view = sample_view(inst, np.random.default_rng(5))
    a = render(C.build_parts(inst), view, INTR)
    b = render(C.build_parts(inst), view, INTR)
    assert np.array_equal(a["rgb"], b["rgb"]) and np.array_equal(a["depth"], b["depth"])
    c = render(C.build_parts(inst), replace(view, noise_seed=view.noise_seed + 1), INTR)
    assert not np.array_equal(a["depth"], c["depth"])


def test_depth_is_the_colour_frame_shifted_by_the_misregistration():
    inst = C.sample_instance("Block", np.random.default_rng(0))
    out = render(box_part(), top_down(inst, misregistration=[3, 2]), INTR, KinectParams())
    np.testing.assert_array_equal(out["mask"][2:, 3:], out["mask_rgb"][:-2, :-3])
    assert not out["mask"][:2].any() and not out["mask"][:, :3].any()


def test_object_casts_a_shadow_and_lit_side_is_brighter():
    inst = C.sample_instance("Block", np.random.default_rng(0))
    light = np.array([1.0, 0.0, 1.0]) / np.sqrt(2)  # light from +x: shadow falls towards -x
    view = top_down(inst, light_direction=light.tolist(), surface="paper", surface_colour=[0.8, 0.8, 0.8])
    out = render(box_part(), view, INTR, kinect=None, colour_noise=0.0)
    grey = out["rgb"].mean(axis=2)
    cols = np.flatnonzero(out["mask_rgb"][60])
    left, right = cols.min() - 6, cols.max() + 6
    # Image x is world -x for this top-down camera (look_at: right = -x), so the shadow side is image right.
    assert grey[60, right] < 0.8 * grey[60, left]


def test_projector_shadow_removes_depth_beside_a_tall_object():
    inst = C.sample_instance("Block", np.random.default_rng(0))
    out = render(box_part((0.06, 0.06, 0.3)), top_down(inst, misregistration=[0, 0]), INTR, KinectParams())
    d = out["depth"]
    mask = out["mask"]
    ring = np.zeros_like(mask)
    rows, cols = np.nonzero(mask)
    ring[rows.min():rows.max() + 1, max(cols.min() - 8, 0):cols.max() + 9] = True
    ring &= ~mask
    assert (d[ring] == 0).mean() > 0.15  # the projector, 7.5 cm beside the camera, cannot see there
    assert (d[:20] == 0).mean() < 0.05


def test_material_crops_show_their_material():
    from affordlearn.synth.materials import MATERIALS
    from affordlearn.synth.render import crop_view, render_crop

    for k, material in enumerate(MATERIALS):
        rng = np.random.default_rng(k)
        types = [n for n, t in C.CATALOGUE.items() if material in t.materials]
        best = 0.0
        for _ in range(4):
            inst = C.sample_instance(types[int(rng.integers(len(types)))], rng, material=material)
            parts = C.build_parts(inst)
            out = render_crop(parts, crop_view(inst, parts, material, rng), 64, 570.3)
            assert out["rgb"].shape == (64, 64, 3) and out["depth"] is None
            best = max(best, float((out["material"] == MATERIALS.index(material)).mean()))
        assert best >= 0.6, material


def test_part_labels_name_the_hit_part_and_follow_the_depth_shift():
    inst = C.sample_instance("Knife", np.random.default_rng(2))
    parts = C.build_parts(inst)
    out = render(parts, top_down(inst, height=0.5, misregistration=[3, 2]), INTR, KinectParams())
    labels = out["part_rgb"]
    # exactly the object pixels carry a part, and only the knife's own parts appear
    np.testing.assert_array_equal(labels >= 0, out["mask_rgb"])
    seen = {C.PART_NAMES[k] for k in np.unique(labels[labels >= 0])}
    assert seen == {"blade", "handle"}
    np.testing.assert_array_equal(out["part"][2:, 3:], labels[:-2, :-3])
    assert (out["part"][:2] == -1).all()


def test_cloth_probability_sets_the_share_of_views_on_a_cloth():
    from affordlearn.synth.render import ViewRanges, sample_view

    inst = C.sample_instance("Mug", np.random.default_rng(0))

    def surfaces(p, n=60):
        rng = np.random.default_rng(3)
        return [sample_view(inst, rng, ViewRanges(cloth_probability=p)).surface for _ in range(n)]

    assert set(surfaces(1.0)) == {"cloth"}
    assert "cloth" not in surfaces(0.0) and len(set(surfaces(0.0))) == 4
    share = np.mean([s == "cloth" for s in surfaces(0.6, 300)])
    assert 0.5 < share < 0.7
    # None keeps the five surfaces alike, drawn exactly as before the option existed
    rng_a, rng_b = np.random.default_rng(5), np.random.default_rng(5)
    assert sample_view(inst, rng_a, ViewRanges()) == sample_view(inst, rng_b, ViewRanges(cloth_probability=None))


def test_auto_exposure_gain_meets_the_mean_grey_of_a_uniform_frame():
    from affordlearn.synth.render import auto_exposure_gain

    linear = np.full((8, 8, 3), 0.05, np.float32)
    gain = auto_exposure_gain(linear, 108.0)
    # (gain * 0.05) ** (1 / 2.2) * 255 = 108  ->  gain = (108 / 255) ** 2.2 / 0.05
    np.testing.assert_allclose(gain, (108 / 255) ** 2.2 / 0.05, rtol=2e-3)
    # more light in the scene, proportionally less gain
    np.testing.assert_allclose(auto_exposure_gain(linear * 4, 108.0), gain / 4, rtol=2e-3)
    # a target no gain can reach (half the frame black, the other half clipped at most) ends the search range
    half = linear.copy()
    half[:4] = 0.0
    assert auto_exposure_gain(half, 200.0) > 900.0


def test_mean_grey_sets_the_rendered_frames_mean_grey():
    from affordlearn.synth.render import ViewRanges

    inst = C.sample_instance("Mug", np.random.default_rng(4))
    parts = C.build_parts(inst)
    rng_a, rng_b = np.random.default_rng(5), np.random.default_rng(5)
    fixed = sample_view(inst, rng_a, ViewRanges())
    auto = sample_view(inst, rng_b, ViewRanges(mean_grey=(104.0, 112.0)))
    # drawn last: every other field is the view's without auto exposure
    assert fixed.mean_grey is None and 104.0 <= auto.mean_grey <= 112.0
    assert replace(auto, mean_grey=None) == fixed
    for target in (60.0, auto.mean_grey, 160.0):
        rgb = render(parts, replace(auto, mean_grey=target), INTR, kinect=None)["rgb"].astype(float)
        grey = rgb @ np.array([0.299, 0.587, 0.114])
        # blur keeps the mean and the noise is zero-mean; vignetting and clipping are metered
        assert abs(grey.mean() - target) < 1.5
