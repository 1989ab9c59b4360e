"""Feature groups: the named, contiguous blocks of columns the feature vector is made of."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class FeatureGroup:
    """A named, contiguous block of feature columns ``[start, stop)``.

    ``point_based`` groups are histograms over per-point (or per-pixel) codes, so a column's
    weight can be projected back onto the points of the cloud.
    """

    name: str
    start: int
    stop: int
    point_based: bool = False

    @property
    def width(self) -> int:
        return self.stop - self.start


def validate_groups(groups: list[FeatureGroup], n_columns: int) -> None:
    """Raise ``ValueError`` unless the groups tile ``[0, n_columns)`` in order."""
    position = 0
    for g in groups:
        if g.start != position or g.stop <= g.start:
            raise ValueError(f"group {g.name!r} spans [{g.start}, {g.stop}), expected to start at {position}")
        position = g.stop
    if position != n_columns:
        raise ValueError(f"groups cover {position} columns, the features have {n_columns}")
