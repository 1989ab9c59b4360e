"""Materials and procedural textures for objects and table surfaces.

A material fixes how a surface reflects light (albedo palette, specular strength and sharpness,
mirror-like reflection, transparency) and how the Kinect sees it (depth dropout). Textures are
functions of the hit point in the part's own frame, so a pattern stays on the object when it
moves. All noise is hash-based value noise: deterministic, no global random state.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: The six material classes of the paper's material feature, in its order.
MATERIALS = ("glass", "carton", "porcelain", "metal", "plastic", "wood")


@dataclass(frozen=True)
class Material:
    """How a material looks in colour and in depth.

    Parameters
    ----------
    palette : tuple of RGB triples in [0, 1]
        Base colours an instance picks from (then jitters).
    specular, shininess : float
        Blinn-Phong highlight strength and exponent.
    reflect : float
        Weight of the mirror reflection of the room (polished metal, glaze).
    transmit : float
        Fraction of light passing through (glass); the rest is reflection and tint.
    depth_dropout : float
        Fraction of the surface the Kinect returns no depth for (glass: the pattern passes
        through; polished metal: the pattern is reflected away).
    see_through : float
        Fraction of the surface where the Kinect reads what lies behind (glass).
    """

    name: str
    palette: tuple
    specular: float
    shininess: float
    reflect: float = 0.0
    transmit: float = 0.0
    depth_dropout: float = 0.0
    see_through: float = 0.0


MATERIAL_TABLE: dict[str, Material] = {
    "glass": Material("glass", ((0.85, 0.92, 0.9), (0.75, 0.88, 0.78), (0.6, 0.45, 0.25), (0.9, 0.9, 0.92)),
                      specular=0.9, shininess=120, reflect=0.18, transmit=0.75,
                      depth_dropout=0.78, see_through=0.12),
    "carton": Material("carton", ((0.62, 0.47, 0.3), (0.9, 0.88, 0.82), (0.8, 0.2, 0.15), (0.2, 0.4, 0.7),
                                  (0.95, 0.75, 0.2), (0.3, 0.6, 0.3)),
                       specular=0.05, shininess=8),
    "porcelain": Material("porcelain", ((0.93, 0.92, 0.88), (0.85, 0.85, 0.82), (0.6, 0.7, 0.8), (0.8, 0.55, 0.5),
                                        (0.5, 0.6, 0.45), (0.25, 0.25, 0.3)),
                          specular=0.6, shininess=60, reflect=0.08),
    "metal": Material("metal", ((0.75, 0.75, 0.77), (0.6, 0.6, 0.62), (0.78, 0.68, 0.5), (0.45, 0.45, 0.48)),
                      specular=1.0, shininess=40, reflect=0.55, depth_dropout=0.3),
    "plastic": Material("plastic", ((0.85, 0.15, 0.12), (0.1, 0.35, 0.8), (0.1, 0.65, 0.25), (0.95, 0.8, 0.1),
                                    (0.95, 0.95, 0.95), (0.12, 0.12, 0.12), (0.95, 0.45, 0.1), (0.6, 0.2, 0.6)),
                        specular=0.35, shininess=25),
    "wood": Material("wood", ((0.7, 0.5, 0.3), (0.55, 0.36, 0.2), (0.82, 0.66, 0.45), (0.4, 0.25, 0.14)),
                     specular=0.08, shininess=10),
}

#: Table surfaces the objects stand on.
SURFACES = ("cloth", "wood", "laminate", "tiles", "paper")


def _hash01(ix: np.ndarray, iy: np.ndarray, iz: np.ndarray, seed: int) -> np.ndarray:
    """Pseudo-random values in [0, 1) for integer lattice points (a 32-bit integer hash)."""
    h = (ix.astype(np.uint32) * np.uint32(73856093)) ^ (iy.astype(np.uint32) * np.uint32(19349663))
    h ^= iz.astype(np.uint32) * np.uint32(83492791)
    h ^= np.uint32(seed * 2654435761 % (1 << 32))
    h ^= h >> np.uint32(16)
    h *= np.uint32(0x7FEB352D)
    h ^= h >> np.uint32(15)
    h *= np.uint32(0x846CA68B)
    h ^= h >> np.uint32(16)
    return h.astype(np.float64) / 4294967296.0


def value_noise(p: np.ndarray, seed: int) -> np.ndarray:
    """Smooth 3-D value noise in [0, 1] at points ``p`` (n x 3, lattice units)."""
    p = np.asarray(p, float)
    i0 = np.floor(p)
    f = p - i0
    f = f * f * (3 - 2 * f)
    i0 = i0.astype(np.int64)
    out = np.zeros(len(p))
    for dx in (0, 1):
        wx = f[:, 0] if dx else 1 - f[:, 0]
        for dy in (0, 1):
            wy = f[:, 1] if dy else 1 - f[:, 1]
            for dz in (0, 1):
                wz = f[:, 2] if dz else 1 - f[:, 2]
                out += wx * wy * wz * _hash01(i0[:, 0] + dx, i0[:, 1] + dy, i0[:, 2] + dz, seed)
    return out


def fbm(p: np.ndarray, seed: int, octaves: int = 3) -> np.ndarray:
    """Fractal sum of value noise, normalised to [0, 1]."""
    total, amp, norm = np.zeros(len(p)), 1.0, 0.0
    for o in range(octaves):
        total += amp * value_noise(p * (2.0 ** o), seed + 101 * o)
        norm += amp
        amp *= 0.5
    return total / norm


def object_albedo(material: str, texture: str, local: np.ndarray, colour, accent, seed: int) -> np.ndarray:
    """Albedo (n x 3) of an object part at local points ``local`` (n x 3, metres).

    ``texture`` picks the pattern: "plain", "grain" (wood along local z), "brushed" (metal),
    "print" (carton/label bands and text-like marks), "band" (glaze stripes), "speckle".
    """
    n = len(local)
    colour = np.asarray(colour, float)
    accent = np.asarray(accent, float)
    if n == 0:
        return np.zeros((0, 3))
    if texture == "grain":
        r = np.hypot(local[:, 0], local[:, 1]) * 600 + 6 * fbm(local * np.array([40, 40, 6.0]), seed)
        rings = 0.5 + 0.5 * np.sin(r)
        fibre = fbm(local * np.array([300, 300, 25.0]), seed + 7)
        return colour[None, :] * (0.72 + 0.22 * rings[:, None] + 0.16 * (fibre[:, None] - 0.5))
    if texture == "brushed":
        streak = fbm(local * np.array([900, 900, 15.0]), seed, octaves=2)
        return colour[None, :] * (0.85 + 0.25 * (streak[:, None] - 0.5))
    if texture == "print":
        # Label bands along the height plus blocky "text" marks: the lines of a package.
        z = local[:, 2]
        band = np.floor(z * 28 + 3 * value_noise(np.column_stack([z * 10, z * 0, z * 0]), seed)).astype(int)
        pick = _hash01(band, band * 0, band * 0, seed) < 0.35
        base = np.where(pick[:, None], accent[None, :], colour[None, :])
        marks = value_noise(local * np.array([260, 260, 120.0]), seed + 3) > 0.72
        text_rows = (np.sin(z * 700) > 0.3) & (_hash01(band, band, band, seed + 1) < 0.5)
        ink = marks & text_rows
        base = np.where(ink[:, None], base * 0.25, base)
        fibre = fbm(local * 500, seed + 9, octaves=2)
        return base * (0.9 + 0.15 * fibre[:, None])
    if texture == "band":
        z = local[:, 2]
        stripe = (np.sin(z * 180 + 2 * np.pi * (seed % 7) / 7) > 0.85)
        return np.where(stripe[:, None], accent[None, :], colour[None, :]) * (
            0.97 + 0.06 * value_noise(local * 200, seed)[:, None])
    if texture == "speckle":
        s = value_noise(local * 900, seed)
        return colour[None, :] * (0.9 + 0.2 * s[:, None])
    return colour[None, :] * (0.95 + 0.1 * value_noise(local * 120, seed)[:, None])


def _smooth_noise(shape: tuple[int, int], cell_px: float, rng: np.random.Generator) -> np.ndarray:
    """Smooth noise image in [0, 1] with features ``cell_px`` pixels across (upsampled lattice)."""
    import cv2

    h, w = shape
    small = rng.random((max(2, int(h / cell_px) + 2), max(2, int(w / cell_px) + 2))).astype(np.float32)
    return cv2.resize(small, (w, h), interpolation=cv2.INTER_CUBIC).clip(0, 1)


def surface_texture(surface: str, colour, shape: tuple[int, int], px_per_m: float,
                    rng: np.random.Generator, origin: tuple[int, int] = (0, 0)) -> np.ndarray:
    """Albedo image (h x w x 3, float32) of a table top; pixel (row, col) = world (y, x) * px_per_m.

    ``origin`` is the (row, col) of the image's first pixel in table-texture pixels, so a window
    of the table (the part the camera sees) can be made alone, with planks and tiles in place.

    Table tops cover many pixels, so their patterns are images made from upsampled random
    lattices (fast) and looked up by world position, not evaluated point by point.
    """
    h, w = shape
    colour = np.asarray(colour, np.float32)
    yy, xx = np.mgrid[origin[0]:origin[0] + h, origin[1]:origin[1] + w].astype(np.float32) / px_per_m
    if surface == "cloth":
        folds = _smooth_noise(shape, 0.25 * px_per_m, rng)
        fibre = _smooth_noise(shape, 1.5, rng)
        shade = 0.82 + 0.25 * (folds - 0.5) + 0.12 * (fibre - 0.5)
    elif surface == "wood":
        plank_w = rng.uniform(0.09, 0.16)
        plank = np.floor(yy / plank_w).astype(int)
        tone = 0.8 + 0.3 * rng.random(plank.max() + 2)[plank]
        warp = _smooth_noise(shape, 0.05 * px_per_m, rng)
        grain = 0.5 + 0.5 * np.sin(yy * 400 + 9 * warp + plank * 1.7)
        fibre = _smooth_noise(shape, 2.0, rng)
        shade = tone * (0.82 + 0.14 * grain + 0.08 * (fibre - 0.5))
        frac = yy / plank_w - np.floor(yy / plank_w)
        shade = np.where((frac < 0.015) | (frac > 0.985), shade * 0.45, shade)
    elif surface == "tiles":
        size = rng.uniform(0.1, 0.2)
        cy, cx = np.floor(yy / size).astype(int), np.floor(xx / size).astype(int)
        fy, fx = yy / size - cy, xx / size - cx
        grout = np.minimum(np.minimum(fy, 1 - fy), np.minimum(fx, 1 - fx)) < 0.025
        tile_tone = 0.9 + 0.15 * rng.random((cy.max() + 2, cx.max() + 2))[cy, cx]
        shade = np.where(grout, 0.6, tile_tone * (0.97 + 0.06 * _smooth_noise(shape, 3.0, rng)))
    elif surface == "paper":
        shade = 0.92 + 0.1 * _smooth_noise(shape, 1.5, rng) + 0.06 * (_smooth_noise(shape, 0.2 * px_per_m, rng) - 0.5)
    else:  # laminate
        shade = 0.9 + 0.08 * _smooth_noise(shape, 1.2, rng) + 0.1 * (_smooth_noise(shape, 0.3 * px_per_m, rng) - 0.5)
    return (shade[..., None] * colour[None, None, :]).astype(np.float32)


SURFACE_COLOURS = {
    "cloth": ((0.12, 0.3, 0.55), (0.2, 0.45, 0.25), (0.5, 0.5, 0.52), (0.55, 0.15, 0.15), (0.75, 0.7, 0.6)),
    "wood": ((0.62, 0.44, 0.28), (0.75, 0.6, 0.42), (0.45, 0.3, 0.18)),
    "laminate": ((0.85, 0.85, 0.83), (0.6, 0.6, 0.62), (0.9, 0.86, 0.78), (0.3, 0.3, 0.32)),
    "tiles": ((0.88, 0.88, 0.86), (0.7, 0.78, 0.82), (0.8, 0.72, 0.6)),
    "paper": ((0.93, 0.93, 0.9), (0.75, 0.62, 0.45)),
}
