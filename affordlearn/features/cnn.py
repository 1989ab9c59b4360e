"""CNN embedding of an object's image crop: an ImageNet ONNX model run with OpenCV DNN.

The embedding is the input of the classifier layer: the global-average-pooled last feature map
(1280 values for MobileNetV2). In the ONNX Model Zoo's int8 MobileNetV2 the pooled tensor itself
is int8, but OpenCV's graph exposes the float (dequantised) 7x7x1280 map that feeds the pooling;
its spatial mean is the pooled embedding without the extra int8 rounding. The layer is found by
probing the net once (the last float32 tensor before the logits with a channel count different
from the number of classes), so a float model works too; when no such layer exists the 1000
logits are the embedding (``CnnEmbedder.layer`` says which one is used).

Preprocessing is ImageNet's: RGB, resized to 224 x 224 (the crop is warped, as in R-CNN, so the
whole object stays in view), scaled to [0, 1], normalised by mean (0.485, 0.456, 0.406) and
std (0.229, 0.224, 0.225). The model is ``mobilenetv2-12-int8.onnx`` from the ONNX Model Zoo
(Apache-2.0).
"""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

INPUT_SIZE = 224
IMAGENET_MEAN = np.array([0.485, 0.456, 0.406], dtype=np.float32)
IMAGENET_STD = np.array([0.229, 0.224, 0.225], dtype=np.float32)


def imagenet_blob(crops: list[np.ndarray]) -> np.ndarray:
    """N x 3 x 224 x 224 float32 network input from uint8 RGB crops of any size."""
    planes = []
    for crop in crops:
        crop = np.asarray(crop)
        if crop.ndim != 3 or crop.shape[2] != 3 or crop.dtype != np.uint8 or min(crop.shape[:2]) < 1:
            raise ValueError(f"expected a non-empty uint8 h x w x 3 RGB crop, got {crop.dtype} {crop.shape}")
        shrinking = crop.shape[0] > INPUT_SIZE or crop.shape[1] > INPUT_SIZE
        resized = cv2.resize(np.ascontiguousarray(crop), (INPUT_SIZE, INPUT_SIZE),
                             interpolation=cv2.INTER_AREA if shrinking else cv2.INTER_LINEAR)
        normalised = (resized.astype(np.float32) / 255.0 - IMAGENET_MEAN) / IMAGENET_STD
        planes.append(normalised.transpose(2, 0, 1))
    return np.ascontiguousarray(np.stack(planes), dtype=np.float32)


def _find_embedding_layer(net) -> tuple[str, str]:
    """Name of the penultimate pooled-feature layer (or the output), and a note saying which."""
    names = list(net.getLayerNames())
    output_name = net.getUnconnectedOutLayersNames()[0]
    net.setInput(np.zeros((1, 3, INPUT_SIZE, INPUT_SIZE), dtype=np.float32))
    # Only the tail of the graph can hold the pooled features; probing it is one forward pass.
    tail = names[-16:]
    outs = net.forward(tail)
    n_classes = int(np.prod(net.forward(output_name).shape[1:]))
    for name, out in zip(reversed(tail), reversed(outs)):
        if out.dtype != np.float32 or out.ndim not in (2, 4) or out.shape[0] != 1:
            continue
        if out.shape[1] != n_classes and out.shape[1] >= 64:
            return name, f"pooled features of layer {name} ({out.shape[1]}-d, spatial mean)"
    return output_name, f"{n_classes} logits of the output layer (no pooled float layer found)"


class CnnEmbedder:
    """ImageNet CNN run with OpenCV DNN; ``embed`` gives one vector per image crop.

    Parameters
    ----------
    net : cv2.dnn.Net
    model_path : str
    batch_size : int
        Crops per forward pass.

    Attributes
    ----------
    layer : str
        Name of the layer the embedding is read from.
    description : str
        Which features these are, for manifests and logs.
    dim : int
    """

    def __init__(self, net, model_path: str, batch_size: int = 8):
        self.net = net
        self.model_path = str(model_path)
        self.batch_size = batch_size
        self.layer, self.description = _find_embedding_layer(net)
        self.dim = int(self.embed([np.zeros((INPUT_SIZE, INPUT_SIZE, 3), dtype=np.uint8)]).shape[1])

    def embed(self, crops: list[np.ndarray]) -> np.ndarray:
        """Embeddings (float32, n x dim) of uint8 RGB crops, in order."""
        chunks = []
        for start in range(0, len(crops), self.batch_size):
            self.net.setInput(imagenet_blob(crops[start:start + self.batch_size]))
            out = self.net.forward(self.layer)
            chunks.append(out.reshape(out.shape[0], out.shape[1], -1).mean(axis=2))
        if not chunks:
            return np.zeros((0, getattr(self, "dim", 0)), dtype=np.float32)
        return np.ascontiguousarray(np.concatenate(chunks), dtype=np.float32)

    def logits(self, crops: list[np.ndarray]) -> np.ndarray:
        """Class logits (float32, n x n_classes), one crop per pass (the int8 classifier layer
        of OpenCV rejects batches)."""
        out_name = self.net.getUnconnectedOutLayersNames()[0]
        rows = []
        for crop in crops:
            self.net.setInput(imagenet_blob([crop]))
            rows.append(self.net.forward(out_name).reshape(-1))
        return np.asarray(rows, dtype=np.float32)


def load_embedder(model_path: str | Path, batch_size: int = 8) -> tuple[CnnEmbedder | None, str]:
    """Load an ONNX ImageNet model, or say why it cannot be used.

    Returns
    -------
    (embedder, reason)
        ``embedder`` is None when the file is missing or not a usable ONNX model; ``reason``
        is then a one-line message naming the file. On success ``reason`` describes which
        features the embedding holds.
    """
    path = Path(model_path)
    if not path.is_file():
        return None, f"{path}: CNN model file not found"
    try:
        net = cv2.dnn.readNetFromONNX(str(path))
        embedder = CnnEmbedder(net, str(path), batch_size=batch_size)
    except cv2.error as err:
        lines = str(err).strip().splitlines() or ["OpenCV error"]
        detail = lines[-1].split(" error: ")[-1].split(" in function ")[0]
        return None, f"{path}: not a usable ONNX model ({detail})"
    return embedder, f"{path}: {embedder.description}"
