"""Display names for affordances and feature groups in figures and tables."""

from __future__ import annotations

__all__ = ["display_name"]


def display_name(name: str) -> str:
    """``"handle_grasping"`` -> ``"Handle Grasping"``; ``"fpfh_r5cm"`` -> ``"FPFH r5cm"``."""
    words = str(name).replace("-", "_").split("_")
    upper = {"fpfh": "FPFH", "hog": "HoG", "cnn": "CNN", "rgb": "RGB", "kl": "KL"}
    out = []
    for i, word in enumerate(words):
        if word.lower() in upper:
            out.append(upper[word.lower()])
        elif i == 0 or not (word[:1].isalpha() and word[1:2].isdigit()):
            out.append(word.capitalize())
        else:
            out.append(word)  # keep short codes such as r5cm as they are
    return " ".join(w for w in out if w)
