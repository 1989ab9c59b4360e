"""Compare the colour cameras of capture folders: flat-region noise, mean grey, clipped share.

    python scripts/colour_camera.py ../shared/data/doa-rgbd outputs/synth/<key>/captures

Every ``*_rgb.jpg`` / ``*_rgb.png`` under each folder is measured
(:mod:`affordlearn.capture.colour_camera`); one line per folder gives the median and the 5-95 %
range of each statistic. No labels are read.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from affordlearn.capture.colour_camera import frame_statistics
from affordlearn.capture.io import read_rgb
from affordlearn.errors import AffordlearnError


def folder_statistics(folder: Path) -> dict[str, np.ndarray]:
    paths = sorted(p for p in folder.rglob("*_rgb.*") if p.suffix.lower() in (".jpg", ".jpeg", ".png"))
    if not paths:
        raise SystemExit(f"{folder}: no *_rgb.jpg or *_rgb.png images")
    rows = []
    for path in paths:
        try:
            rows.append(frame_statistics(read_rgb(path)))
        except AffordlearnError as err:  # truncated, empty, not 8-bit, ...: one line, as every stage says it
            raise SystemExit(str(err)) from None
    return {key: np.array([row[key] for row in rows]) for key in rows[0]}


def main(argv: list[str]) -> int:
    if not argv or argv[0] in ("-h", "--help"):
        print(__doc__.strip().splitlines()[0] + "\nusage: python scripts/colour_camera.py FOLDER [FOLDER ...]")
        return 0 if argv else 2
    print(f"{'folder':<50} {'frames':>6}  {'noise (grey levels)':>22}  {'mean grey':>18}  {'clipped %':>16}")
    for name in argv:
        stats = folder_statistics(Path(name))
        cells = []
        for key, scale, digits in (("noise", 1, 2), ("mean_grey", 1, 1), ("clipped", 100, 2)):
            low, mid, high = np.percentile(stats[key] * scale, [5, 50, 95])
            cells.append(f"{mid:.{digits}f} ({low:.{digits}f}-{high:.{digits}f})")
        print(f"{name[-50:]:<50} {len(stats['noise']):>6}  {cells[0]:>22}  {cells[1]:>18}  {cells[2]:>16}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
