"""CNN embedder: preprocessing known answers, missing/bad model files, the real int8 MobileNetV2."""

import json

import cv2
import numpy as np
import pytest

from affordlearn.features.cnn import IMAGENET_MEAN, IMAGENET_STD, imagenet_blob, load_embedder
from tests.conftest import SHARED, SHARED_MODEL, TRASHNET, need_shared


def test_blob_is_rgb_nchw_with_imagenet_normalisation():
    red = np.zeros((50, 80, 3), dtype=np.uint8)
    red[:] = (255, 0, 0)
    blob = imagenet_blob([red, np.full((300, 300, 3), 255, dtype=np.uint8)])
    assert blob.shape == (2, 3, 224, 224) and blob.dtype == np.float32
    expected_red = (np.array([1.0, 0.0, 0.0]) - IMAGENET_MEAN) / IMAGENET_STD
    np.testing.assert_allclose(blob[0, :, 100, 100], expected_red, rtol=1e-5)
    np.testing.assert_allclose(blob[1, :, 7, 200], (1.0 - IMAGENET_MEAN) / IMAGENET_STD, rtol=1e-5)
    with pytest.raises(ValueError):
        imagenet_blob([np.zeros((10, 10), dtype=np.uint8)])


def test_missing_model_gives_a_reason_not_a_crash(tmp_path):
    embedder, reason = load_embedder(tmp_path / "absent.onnx")
    assert embedder is None
    assert str(tmp_path / "absent.onnx") in reason and "not found" in reason and "\n" not in reason


def test_unreadable_model_gives_a_reason_not_a_crash(tmp_path):
    bad = tmp_path / "bad.onnx"
    bad.write_bytes(b"this is not an ONNX protobuf")
    embedder, reason = load_embedder(bad)
    assert embedder is None
    assert str(bad) in reason and "not a usable ONNX model" in reason and "\n" not in reason


@pytest.fixture(scope="module")
def embedder():
    need_shared(SHARED_MODEL)
    embedder, reason = load_embedder(SHARED_MODEL)
    assert embedder is not None, reason
    return embedder


def trashnet_images(names):
    need_shared(TRASHNET)
    return [cv2.imread(str(TRASHNET / name.split("_")[0] / name))[:, :, ::-1].copy() for name in names]


def test_embedding_is_the_pooled_1280_d_layer_batched_and_deterministic(embedder):
    assert embedder.dim == 1280 and "pooled" in embedder.description
    images = trashnet_images(["carton_000.jpg", "glass_001.jpg", "metal_000.jpg"])
    batched = embedder.embed(images)
    assert batched.shape == (3, 1280) and batched.dtype == np.float32
    assert np.all(np.isfinite(batched)) and batched.min() >= 0.0  # post-ReLU6 activations
    one_by_one = np.vstack([embedder.embed([image]) for image in images])
    np.testing.assert_allclose(batched, one_by_one, rtol=1e-5, atol=1e-5)
    np.testing.assert_array_equal(embedder.embed(images), batched)
    assert embedder.embed([]).shape == (0, 1280)
    # Different photos give clearly different embeddings.
    assert np.linalg.norm(batched[0] - batched[1]) > 0.1 * np.linalg.norm(batched[0])


def test_real_photo_top_classes_are_plausible(embedder):
    names = json.loads((SHARED / "models" / "imagenet1k-class-names.json").read_text())
    logits = embedder.logits(trashnet_images(["carton_000.jpg", "glass_002.jpg"]))
    assert logits.shape == (2, 1000)
    top5 = [[names[i] for i in np.argsort(-row)[:5]] for row in logits]
    assert any("carton" in name for name in top5[0]), top5[0]
    assert any("bottle" in name or "beaker" in name for name in top5[1]), top5[1]
