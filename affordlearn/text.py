"""Text for people: display names of affordances and feature groups, and LaTeX escaping.

One place for both, so a table, a figure and the report always print a name the same way.
"""

from __future__ import annotations

_UPPER = {"fpfh": "FPFH", "hog": "HoG", "cnn": "CNN", "rgb": "RGB", "kl": "KL"}


def display_name(name: str) -> str:
    """``"handle_grasping"`` -> ``"Handle Grasping"``; ``"fpfh_r5cm"`` -> ``"FPFH r5cm"``."""
    words = str(name).replace("-", "_").split("_")
    out = []
    for i, word in enumerate(words):
        if word.lower() in _UPPER:
            out.append(_UPPER[word.lower()])
        elif i == 0 or not (word[:1].isalpha() and word[1:2].isdigit()):
            out.append(word.capitalize())
        else:
            out.append(word)  # keep short codes such as r5cm as they are
    return " ".join(w for w in out if w)


_LATEX_SPECIAL = (("\\", r"\textbackslash{}"), ("&", r"\&"), ("%", r"\%"), ("_", r"\_"), ("#", r"\#"), ("$", r"\$"))


def latex_escape(text: str) -> str:
    """Escape the characters LaTeX treats specially in running text (backslash first)."""
    for char, repl in _LATEX_SPECIAL:
        text = text.replace(char, repl)
    return text
