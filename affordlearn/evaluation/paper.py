"""The published Table 1 of Hjelm, Ek, Detry and Kragic (2019), as printed.

These numbers are a citation, not a result of this package: they were read off
``\\label{table:affordance-classification}`` ("Affordance classification ... F1-score and accuracy
in parenthesis") of the paper and are only ever shown beside our own numbers, labelled "paper".
Counts are (positive, negative) captures out of the paper's 265/266 RGB-D images.
"""

from __future__ import annotations

from affordlearn.evaluation.methods import TABLE1, names

#: Table 1's method ids in its column order, and their printed names (from the one registry).
METHODS: dict[str, str] = names(TABLE1)

#: affordance -> (positives, negatives, {method: (F1, accuracy %)}, LMCA-R % features kept)
PAPER_TABLE1: dict[str, tuple[int, int, dict[str, tuple[float, float]], int]] = {
    "containing": (124, 142, {"knn": (0.87, 87.6), "lmca": (0.91, 91.9), "svm": (0.92, 93.0), "cnn_svm": (0.90, 91.2)}, 42),
    "cutting": (11, 255, {"knn": (0.36, 95.2), "lmca": (0.43, 95.7), "svm": (0.22, 94.9), "cnn_svm": (0.39, 92.6)}, 19),
    "drinking": (36, 230, {"knn": (0.64, 90.4), "lmca": (0.79, 94.1), "svm": (0.71, 91.6), "cnn_svm": (0.68, 88.4)}, 24),
    "eating_from": (25, 241, {"knn": (0.67, 94.0), "lmca": (0.60, 93.2), "svm": (0.59, 92.5), "cnn_svm": (0.71, 92.0)}, 27),
    "hammering": (21, 245, {"knn": (0.32, 92.3), "lmca": (0.48, 93.0), "svm": (0.31, 92.9), "cnn_svm": (0.41, 82.0)}, 34),
    "handle_grasping": (56, 210, {"knn": (0.77, 91.4), "lmca": (0.85, 94.0), "svm": (0.83, 92.8), "cnn_svm": (0.80, 89.0)}, 36),
    "hanging": (45, 221, {"knn": (0.37, 79.8), "lmca": (0.49, 82.1), "svm": (0.07, 81.6), "cnn_svm": (0.59, 82.3)}, 47),
    "lifting_top": (79, 187, {"knn": (0.63, 77.3), "lmca": (0.63, 79.0), "svm": (0.69, 80.0), "cnn_svm": (0.75, 86.3)}, 45),
    "loop_grasping": (31, 235, {"knn": (0.38, 87.0), "lmca": (0.45, 86.6), "svm": (0.00, 87.6), "cnn_svm": (0.65, 89.4)}, 39),
    "opening": (118, 148, {"knn": (0.86, 87.1), "lmca": (0.89, 90.0), "svm": (0.89, 90.4), "cnn_svm": (0.88, 89.8)}, 48),
    "playing": (16, 250, {"knn": (0.51, 96.0), "lmca": (0.64, 96.4), "svm": (0.62, 96.2), "cnn_svm": (0.45, 85.7)}, 29),
    "pounding": (86, 180, {"knn": (0.68, 78.1), "lmca": (0.78, 85.8), "svm": (0.75, 82.4), "cnn_svm": (0.71, 78.8)}, 46),
    "pouring": (162, 104, {"knn": (0.88, 84.4), "lmca": (0.90, 87.9), "svm": (0.90, 87.6), "cnn_svm": (0.90, 87.6)}, 49),
    "putting": (56, 210, {"knn": (0.73, 88.8), "lmca": (0.83, 92.6), "svm": (0.79, 90.2), "cnn_svm": (0.58, 67.4)}, 33),
    "rolling": (105, 161, {"knn": (0.79, 83.2), "lmca": (0.78, 83.1), "svm": (0.78, 82.6), "cnn_svm": (0.72, 78.8)}, 53),
    "scraping": (41, 225, {"knn": (0.77, 93.4), "lmca": (0.78, 93.6), "svm": (0.79, 93.4), "cnn_svm": (0.75, 90.6)}, 37),
    "shaking": (127, 139, {"knn": (0.86, 86.4), "lmca": (0.90, 90.8), "svm": (0.91, 91.5), "cnn_svm": (0.89, 90.0)}, 46),
    "spraying": (9, 257, {"knn": (0.07, 96.3), "lmca": (0.33, 96.4), "svm": (0.05, 96.2), "cnn_svm": (0.56, 94.4)}, 30),
    "squeezing": (89, 177, {"knn": (0.60, 73.0), "lmca": (0.68, 78.5), "svm": (0.66, 76.4), "cnn_svm": (0.73, 80.5)}, 50),
    "squeezing_out": (14, 252, {"knn": (0.37, 95.8), "lmca": (0.45, 95.5), "svm": (0.46, 95.8), "cnn_svm": (0.34, 92.3)}, 36),
    "stacking": (38, 228, {"knn": (0.78, 94.6), "lmca": (0.81, 95.2), "svm": (0.72, 93.0), "cnn_svm": (0.76, 93.4)}, 21),
    "stirring": (39, 227, {"knn": (0.70, 92.5), "lmca": (0.86, 96.0), "svm": (0.80, 94.1), "cnn_svm": (0.75, 91.0)}, 25),
    "tool": (53, 213, {"knn": (0.84, 94.1), "lmca": (0.91, 96.5), "svm": (0.89, 95.7), "cnn_svm": (0.88, 95.4)}, 28),
}

#: The "Average" row as printed: {method: (F1, accuracy %)}, and LMCA-R's average % kept.
PAPER_AVERAGE: dict[str, tuple[float, float]] = {
    "knn": (0.63, 88.63),
    "lmca": (0.70, 90.75),
    "svm": (0.63, 90.10),
    "cnn_svm": (0.69, 87.34),
}
PAPER_AVERAGE_KEPT_PERCENT = 37

#: The 23 affordances of the paper, in its table order.
PAPER_AFFORDANCES: tuple[str, ...] = tuple(PAPER_TABLE1)
