"""Material classifier: improved Fisher vector of dense SIFT (+ CNN embedding), linear SVMs.

The paper's material group: "the concatenation of a Fisher Vector (FV) representation of the
SIFT features of the image and the output of the 5th layer of a re-trained GoogleLeNet"; "we
take the scores of the SVM over an object as the decomposition score of the different
materials". Here:

1. Dense SIFT: ``cv2.SIFT_create().compute`` on a regular grid of keypoints at several sizes,
   on the grey image resized so that its longer side is ``max_side``; RootSIFT (L1 normalise,
   square root), so that Euclidean distances between descriptors compare them as Hellinger
   distances of histograms.
2. PCA to ``n_pca`` dimensions (decorrelates, so a diagonal GMM fits).
3. Diagonal GMM with ``n_gmm`` components (scikit-learn ``GaussianMixture``, seeded).
4. Improved Fisher vector (Perronnin, Sanchez and Mensink, ECCV 2010): gradients of the
   log-likelihood with respect to the means and variances, normalised by the Fisher information,
   then signed square root ("power" normalisation) and L2 normalisation.
5. Concatenated with the L2-normalised CNN embedding of the image, times ``cnn_weight``, when
   an embedder is given (MobileNetV2 from the ONNX Model Zoo instead of the paper's re-trained
   GoogLeNet).
6. One-vs-rest ``LinearSVC`` (optionally on standardised inputs); its decision values are the
   material scores.

Everything fitted is kept as plain arrays (``save_npz``/``load_npz``, no pickle), and scoring is
pure numpy on those arrays, so a loaded model scores exactly like the fitted one.
"""

from __future__ import annotations

import json
import logging
from pathlib import Path

import cv2
import numpy as np
from sklearn.mixture import GaussianMixture
from sklearn.model_selection import StratifiedKFold
from sklearn.svm import LinearSVC
from threadpoolctl import threadpool_limits

from affordlearn.capture.io import save_npz
from affordlearn.determinism import row_products
from affordlearn.errors import AffordlearnError

log = logging.getLogger(__name__)

#: The paper's material group, in column order.
MATERIAL_GROUP_CLASSES = ("glass", "carton", "porcelain", "metal", "plastic", "wood")
IMAGE_EXTENSIONS = (".jpg", ".jpeg", ".png", ".bmp", ".tif", ".tiff", ".webp")
_MODEL_FORMAT = 1


def dense_sift(rgb: np.ndarray, step: int = 8, bin_sizes: tuple[int, ...] = (4, 6, 8), max_side: int = 256) -> np.ndarray:
    """RootSIFT descriptors (float32, n x 128) on a dense grid at several scales.

    Parameters
    ----------
    rgb : ndarray of uint8 (h, w, 3) or (h, w)
    step : int
        Grid spacing in pixels of the resized image.
    bin_sizes : tuple of int
        Width in pixels of a SIFT spatial bin, one scale per entry (a descriptor covers 4 x 4
        bins, i.e. 16-32 pixels for the default), as in VLFeat's dense SIFT. OpenCV's keypoint
        ``size`` is 2/3 of the bin width (its bins are 3 * size / 2 wide). Each grid point gets
        one keypoint per scale, kept where its support lies inside the image; larger scales
        are computed on a proportionally shrunk image (the grid spacing shrinks with it).
    max_side : int
        The image is resized (aspect kept) so that its longer side is this long: crops of any
        resolution give descriptors at comparable scales and cost.
    """
    image = np.asarray(rgb)
    gray = cv2.cvtColor(image, cv2.COLOR_RGB2GRAY) if image.ndim == 3 else image
    gray = np.ascontiguousarray(gray, dtype=np.uint8)
    scale = max_side / max(gray.shape)
    sift = cv2.SIFT_create()
    base_bin = min(bin_sizes)
    chunks = []
    for bin_size in bin_sizes:
        # A descriptor with b-pixel bins equals one with base_bin-pixel bins on the image shrunk
        # by base_bin / b: computing every scale at the smallest support is 2-3x cheaper.
        factor = scale * base_bin / bin_size
        new_w, new_h = max(1, round(gray.shape[1] * factor)), max(1, round(gray.shape[0] * factor))
        level = cv2.resize(gray, (new_w, new_h), interpolation=cv2.INTER_AREA if factor < 1 else cv2.INTER_LINEAR)
        level_step = step * base_bin / bin_size
        half = 2.0 * base_bin
        ys = np.arange(half, new_h - half + 1e-9, level_step)
        xs = np.arange(half, new_w - half + 1e-9, level_step)
        if len(ys) == 0 or len(xs) == 0:
            continue
        # Upright keypoints (angle 0), as in dense SIFT.
        keypoints = [cv2.KeyPoint(float(x), float(y), 2.0 * base_bin / 3.0) for y in ys for x in xs]
        _, desc = sift.compute(level, keypoints)
        if desc is not None and len(desc):
            chunks.append(desc.astype(np.float32))
    if not chunks:
        return np.zeros((0, 128), dtype=np.float32)
    desc = np.concatenate(chunks)
    desc /= np.maximum(desc.sum(axis=1, keepdims=True), 1e-12)
    return np.sqrt(desc)


def gmm_log_posteriors(x: np.ndarray, weights: np.ndarray, means: np.ndarray, variances: np.ndarray) -> np.ndarray:
    """Log posterior of every diagonal-GMM component for every row of ``x`` (n x K)."""
    precisions = 1.0 / variances
    # log N(x | mu, diag(var)) expanded so that only (n x D) @ (D x K) products appear.
    quad = (x**2) @ precisions.T - 2.0 * x @ (means * precisions).T + np.sum(means**2 * precisions, axis=1)
    log_norm = -0.5 * (means.shape[1] * np.log(2.0 * np.pi) + np.sum(np.log(variances), axis=1))
    log_joint = np.log(weights) + log_norm - 0.5 * quad
    return log_joint - np.logaddexp.reduce(log_joint, axis=1, keepdims=True)


def fisher_vector_gradients(x: np.ndarray, weights: np.ndarray, means: np.ndarray,
                            variances: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Fisher-information-normalised gradients of the mean log-likelihood (each K x D).

    With posteriors ``q`` and ``u = (x - mu_k) / sigma_k`` (Sanchez et al. 2013, eqs. 15-16):
    ``G_mu_k = sum_t q_tk u_t / (T sqrt(w_k))`` and
    ``G_sigma_k = sum_t q_tk (u_t^2 - 1) / (T sqrt(2 w_k))``, i.e. the gradients with respect
    to ``mu_k`` and ``sigma_k`` times ``sigma_k / sqrt(w_k)`` and ``sigma_k / sqrt(2 w_k)``.
    """
    x = np.asarray(x, dtype=np.float64)
    n = len(x)
    q = np.exp(gmm_log_posteriors(x, weights, means, variances))
    # Zeroth, first and second order statistics: only (K x T) @ (T x D) products.
    s0 = q.sum(axis=0)
    s1 = q.T @ x
    s2 = q.T @ (x**2)
    sigma = np.sqrt(variances)
    grad_means = (s1 - means * s0[:, None]) / sigma / (n * np.sqrt(weights)[:, None])
    grad_sigmas = (s2 - 2.0 * means * s1 + (means**2 - variances) * s0[:, None]) / variances / (
        n * np.sqrt(2.0 * weights)[:, None])
    return grad_means, grad_sigmas


def improved_fisher_vector(x: np.ndarray, weights: np.ndarray, means: np.ndarray, variances: np.ndarray) -> np.ndarray:
    """Improved Fisher vector (2 K D) of local descriptors ``x`` (T x D) under a diagonal GMM.

    :func:`fisher_vector_gradients` (means then sigmas, component-major), then signed square
    root and L2 normalisation (Perronnin et al. 2010). No descriptors give the zero vector.
    """
    n_components, dim = means.shape
    if len(x) == 0:
        return np.zeros(2 * n_components * dim)
    grad_means, grad_sigmas = fisher_vector_gradients(x, weights, means, variances)
    fv = np.concatenate([grad_means.ravel(), grad_sigmas.ravel()])
    fv = np.sign(fv) * np.sqrt(np.abs(fv))
    norm = np.linalg.norm(fv)
    return fv / norm if norm > 0 else fv


def _l2_rows(a: np.ndarray) -> np.ndarray:
    a = np.asarray(a, dtype=np.float64)
    return a / np.maximum(np.linalg.norm(a, axis=1, keepdims=True), 1e-12)


def read_material_folder(folder: str | Path) -> tuple[list[np.ndarray], list[str], list[tuple[str, str]]]:
    """Images (uint8 RGB) and class names from ``folder/<class>/<image>``, sorted, and skips.

    Unreadable image files are skipped with a logged one-line reason naming the file; files
    without an image extension are ignored.

    Returns
    -------
    images, labels, skipped : skipped is a list of (path, reason)

    Raises
    ------
    AffordlearnError
        The folder is missing, or fewer than two classes have readable images.
    """
    folder = Path(folder)
    if not folder.is_dir():
        raise AffordlearnError(f"{folder}: material image folder not found")
    images, labels, skipped = [], [], []
    for class_dir in sorted(p for p in folder.iterdir() if p.is_dir() and not p.name.startswith(".")):
        for path in sorted(class_dir.iterdir()):
            if not path.is_file() or path.suffix.lower() not in IMAGE_EXTENSIONS:
                continue
            bgr = cv2.imread(str(path), cv2.IMREAD_COLOR)
            if bgr is None or bgr.size == 0:
                reason = "unreadable image, skipped"
                log.warning("%s: %s", path, reason)
                skipped.append((str(path), reason))
                continue
            images.append(np.ascontiguousarray(bgr[:, :, ::-1]))
            labels.append(class_dir.name)
    n_classes = len(set(labels))
    if n_classes < 2:
        raise AffordlearnError(
            f"{folder}: need images in at least 2 class subfolders to train the material classifier, "
            f"found {len(images)} images in {n_classes} class(es)")
    return images, labels, skipped


class MaterialClassifier:
    """One-vs-rest linear SVMs on improved Fisher vectors of dense SIFT (+ CNN embedding).

    Parameters
    ----------
    n_pca : int
        PCA dimension of the RootSIFT descriptors.
    n_gmm : int
        Diagonal GMM components (the Fisher vector has 2 * n_pca * n_gmm dimensions).
    sift_step, sift_bin_sizes, max_side : see :func:`dense_sift`.
    svm_c : float
        LinearSVC regularisation.
    cnn_weight : float
        Norm of the CNN block beside the unit-norm Fisher vector. The embedding is the stronger
        cue on real photos: 5-fold accuracy on materials-trashnet was 0.75-0.77 with weight 1,
        0.79-0.82 with 1.5 and 0.80-0.81 with 2 (FV alone 0.57-0.60, CNN alone 0.79).
    standardize : bool
        Standardise every input dimension before the SVMs. Off by default: the Fisher vector
        and the embedding are L2-normalised already, and on materials-trashnet standardising
        lowered 5-fold accuracy (0.82 -> 0.80 with CNN, 0.63 -> 0.61 without). When off, the
        stored scaler is the identity (mean 0, scale 1).
    max_descriptors : int
        Descriptors subsampled (seeded) from the training images to fit PCA and the GMM.

    Attributes
    ----------
    classes_ : list of str
        Class names (sorted), the columns of ``decision_scores``.
    used_cnn_ : bool
        Whether the CNN embedding is part of the input.
    skipped_ : list of (str, str)
        Files ``fit_folder`` skipped, with reasons.

    References
    ----------
    Perronnin, Sanchez and Mensink, "Improving the Fisher Kernel for Large-Scale Image
    Classification", ECCV 2010. Cimpoi et al., "Describing Textures in the Wild", CVPR 2014.
    """

    def __init__(self, n_pca: int = 64, n_gmm: int = 32, sift_step: int = 8,
                 sift_bin_sizes: tuple[int, ...] = (4, 6, 8), max_side: int = 256, svm_c: float = 1.0,
                 max_descriptors: int = 20000, cnn_weight: float = 2.0,
                 standardize: bool = False):
        self.n_pca = n_pca
        self.n_gmm = n_gmm
        self.sift_step = sift_step
        self.sift_bin_sizes = tuple(int(s) for s in sift_bin_sizes)
        self.max_side = max_side
        self.svm_c = svm_c
        self.max_descriptors = max_descriptors
        self.cnn_weight = cnn_weight
        self.standardize = standardize
        self.embedder = None
        self.skipped_: list[tuple[str, str]] = []

    # ---- fitting -----------------------------------------------------------------------------
    def fit_folder(self, folder: str | Path, seed: int, embedder=None) -> "MaterialClassifier":
        """Fit on ``folder/<class>/<image>`` (class = subfolder name). See :func:`read_material_folder`."""
        images, labels, skipped = read_material_folder(folder)
        self.fit(images, labels, seed, embedder=embedder)
        self.skipped_ = skipped
        return self

    def fit(self, images: list[np.ndarray], labels, seed: int, embedder=None) -> "MaterialClassifier":
        """Fit on uint8 RGB images and their class names; ``embedder`` adds the CNN embedding."""
        labels = [str(label) for label in labels]
        if len(images) != len(labels):
            raise ValueError(f"{len(images)} images but {len(labels)} labels")
        if len(set(labels)) < 2:
            raise ValueError("need at least 2 classes to train the material classifier")
        descriptors = [self.local_descriptors(image) for image in images]
        embeddings = embedder.embed(images) if embedder is not None else None
        return self._fit_encoded(descriptors, embeddings, labels, seed, embedder)

    def local_descriptors(self, image: np.ndarray) -> np.ndarray:
        """Dense RootSIFT of one image with this classifier's grid settings."""
        return dense_sift(image, self.sift_step, self.sift_bin_sizes, self.max_side)

    def _fit_encoded(self, descriptors, embeddings, labels, seed, embedder) -> "MaterialClassifier":
        rng = np.random.default_rng(seed)
        pool = np.concatenate([d for d in descriptors if len(d)], axis=0).astype(np.float64)
        if len(pool) > self.max_descriptors:
            pool = pool[np.sort(rng.choice(len(pool), self.max_descriptors, replace=False))]
        n_pca = min(self.n_pca, pool.shape[1], len(pool))
        self.pca_mean_ = pool.mean(axis=0)
        centred = pool - self.pca_mean_
        # Eigenvectors of the 128 x 128 covariance: same subspace as an SVD of the pool, far cheaper.
        eigenvalues, eigenvectors = np.linalg.eigh(centred.T @ centred / len(pool))
        components = eigenvectors[:, np.argsort(eigenvalues)[::-1][:n_pca]].T
        # Fix each component's sign (largest entry positive) so the model is reproducible.
        signs = np.sign(components[np.arange(len(components)), np.argmax(np.abs(components), axis=1)])
        self.pca_components_ = components * signs[:, None]
        projected = centred @ self.pca_components_.T
        # float32 EM is 2-3x faster; the fitted parameters are kept (and used) in float64.
        # One BLAS thread: with several, float32 sums change order from run to run and EM
        # amplifies that into a different model (seen: GMM means differing by 0.55).
        with threadpool_limits(limits=1):
            gmm = GaussianMixture(n_components=self.n_gmm, covariance_type="diag", reg_covar=1e-4,
                                  max_iter=100, random_state=seed).fit(projected.astype(np.float32))
        self.gmm_weights_ = gmm.weights_.astype(np.float64)
        self.gmm_means_ = gmm.means_.astype(np.float64)
        self.gmm_variances_ = gmm.covariances_.astype(np.float64)
        self.used_cnn_ = embeddings is not None
        self.embedder = embedder
        X = self._encode(descriptors, embeddings)
        if self.standardize:
            self.scaler_mean_ = X.mean(axis=0)
            scale = X.std(axis=0)
            self.scaler_scale_ = np.where(scale > 1e-12, scale, 1.0)
        else:
            self.scaler_mean_, self.scaler_scale_ = np.zeros(X.shape[1]), np.ones(X.shape[1])
        svm = LinearSVC(C=self.svm_c, random_state=seed, max_iter=20000, dual="auto")
        with threadpool_limits(limits=1):
            svm.fit((X - self.scaler_mean_) / self.scaler_scale_, labels)
        self.classes_ = [str(c) for c in svm.classes_]
        coef, intercept = svm.coef_.astype(np.float64), svm.intercept_.astype(np.float64)
        if len(self.classes_) == 2:
            # Binary LinearSVC keeps one hyperplane (positive = classes_[1]); give each class a column.
            coef, intercept = np.vstack([-coef, coef]), np.concatenate([-intercept, intercept])
        self.svm_coef_, self.svm_intercept_ = coef, intercept
        return self

    # ---- scoring -----------------------------------------------------------------------------
    def _encode(self, descriptors: list[np.ndarray], embeddings: np.ndarray | None) -> np.ndarray:
        fvs = np.array([
            improved_fisher_vector((np.asarray(d, np.float64) - self.pca_mean_) @ self.pca_components_.T,
                                   self.gmm_weights_, self.gmm_means_, self.gmm_variances_)
            for d in descriptors])
        if not self.used_cnn_:
            return fvs
        return np.hstack([fvs, self.cnn_weight * _l2_rows(embeddings)])

    def decision_scores(self, crops: list[np.ndarray], embeddings: np.ndarray | None = None) -> np.ndarray:
        """SVM decision values (float64, n x n_classes, columns ``classes_``) of uint8 RGB crops.

        Parameters
        ----------
        crops : list of ndarray
        embeddings : ndarray (n, E), optional
            The crops' CNN embeddings when already computed (the features stage computes them
            once for ``cnn.npz``); otherwise the embedder given at fit/load time computes them.
        """
        if not hasattr(self, "svm_coef_"):
            raise ValueError("MaterialClassifier is not fitted")
        if len(crops) == 0:
            return np.zeros((0, len(self.classes_)))
        if self.used_cnn_ and embeddings is None:
            if self.embedder is None:
                raise AffordlearnError("the material model was trained with the CNN embedding, "
                                       "but no CNN model is loaded")
            embeddings = self.embedder.embed(crops)
        X = self._encode([self.local_descriptors(c) for c in crops], embeddings)
        return self._scores(X)

    def _scores(self, X: np.ndarray) -> np.ndarray:
        # Row-stable: a crop's scores must not depend on which other crops share the batch
        # (features with or without a skipped capture, predict's batch of one).
        return row_products((X - self.scaler_mean_) / self.scaler_scale_, self.svm_coef_) + self.svm_intercept_

    def group_scores(self, crops: list[np.ndarray], embeddings: np.ndarray | None = None,
                     names: tuple[str, ...] = MATERIAL_GROUP_CLASSES) -> np.ndarray:
        """Scores in the order of ``names`` (the paper's material group); 0 for absent classes.

        A material the training folder has no images of gets a constant 0 column, which
        standardisation downstream turns into an uninformative feature.
        """
        scores = self.decision_scores(crops, embeddings)
        out = np.zeros((len(scores), len(names)))
        for j, name in enumerate(names):
            if name in self.classes_:
                out[:, j] = scores[:, self.classes_.index(name)]
        return out

    # ---- persistence (NPZ, no pickle) ---------------------------------------------------------
    def save_npz(self, path: str | Path) -> None:
        """Write every fitted array and setting to ``path`` (NPZ, loadable with allow_pickle=False)."""
        params = {"n_pca": self.n_pca, "n_gmm": self.n_gmm, "sift_step": self.sift_step,
                  "sift_bin_sizes": list(self.sift_bin_sizes), "max_side": self.max_side, "svm_c": self.svm_c,
                  "max_descriptors": self.max_descriptors,
                  "cnn_weight": self.cnn_weight, "standardize": self.standardize}
        save_npz(
            path, format_version=np.array(_MODEL_FORMAT), params=np.array(json.dumps(params)),
            classes=np.array(self.classes_, dtype=str), used_cnn=np.array(self.used_cnn_),
            pca_mean=self.pca_mean_, pca_components=self.pca_components_, gmm_weights=self.gmm_weights_,
            gmm_means=self.gmm_means_, gmm_variances=self.gmm_variances_, scaler_mean=self.scaler_mean_,
            scaler_scale=self.scaler_scale_, svm_coef=self.svm_coef_, svm_intercept=self.svm_intercept_)

    @classmethod
    def load_npz(cls, path: str | Path, embedder=None) -> "MaterialClassifier":
        """Read a model written by :meth:`save_npz`; ``embedder`` is needed if it used the CNN."""
        try:
            with np.load(path, allow_pickle=False) as data:
                arrays = {key: data[key] for key in data.files}
        except (OSError, ValueError) as err:
            raise AffordlearnError(f"{path}: not a readable material model ({err})") from None
        required = ("format_version", "params", "classes", "used_cnn", "pca_mean", "pca_components",
                    "gmm_weights", "gmm_means", "gmm_variances", "scaler_mean", "scaler_scale",
                    "svm_coef", "svm_intercept")
        missing = [key for key in required if key not in arrays]
        if missing:
            raise AffordlearnError(f"{path}: not a material model (missing {', '.join(missing)})")
        if int(arrays["format_version"]) != _MODEL_FORMAT:
            raise AffordlearnError(f"{path}: material model format {int(arrays['format_version'])}, "
                                   f"expected {_MODEL_FORMAT}")
        model = cls(**json.loads(str(arrays["params"])))
        model.classes_ = [str(c) for c in arrays["classes"]]
        model.used_cnn_ = bool(arrays["used_cnn"])
        for key in required[4:]:
            setattr(model, f"{key}_", np.asarray(arrays[key], dtype=np.float64))
        if model.used_cnn_ and embedder is None:
            log.warning("%s: material model uses the CNN embedding; scoring needs embeddings", path)
        model.embedder = embedder
        return model


def cross_val_fold_accuracies(folder: str | Path, seed: int, embedder=None, n_splits: int = 5,
                              **params) -> np.ndarray:
    """Stratified ``n_splits``-fold accuracies of the material classifier on an image folder.

    Descriptors and embeddings are computed once; PCA, GMM, scaler and SVMs are refitted on each
    training fold only (nothing is fitted on the test fold).
    """
    images, labels, _ = read_material_folder(folder)
    labels = np.array(labels)
    template = MaterialClassifier(**params)
    descriptors = [template.local_descriptors(image) for image in images]
    embeddings = embedder.embed(images) if embedder is not None else None
    folds = StratifiedKFold(n_splits=n_splits, shuffle=True, random_state=seed)
    accuracies = []
    for train, test in folds.split(np.zeros(len(labels)), labels):
        model = MaterialClassifier(**params)._fit_encoded(
            [descriptors[i] for i in train], None if embeddings is None else embeddings[train],
            list(labels[train]), seed, embedder)
        X = model._encode([descriptors[i] for i in test], None if embeddings is None else embeddings[test])
        scores = model._scores(X)
        predicted = np.array(model.classes_)[np.argmax(scores, axis=1)]
        accuracies.append(float(np.mean(predicted == labels[test])))
    return np.array(accuracies)
