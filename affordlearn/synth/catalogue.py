"""The object catalogue: procedural household objects, their materials and affordances.

Each :class:`ObjectType` has shape-parameter ranges, allowed materials, instance-level flags
(a cup with or without a handle, a bottle with or without a cap) and a rule giving its
affordances from the flags and the material, as a person labelling the object would.
``sample_instance`` draws one object; ``build_parts`` turns it into coloured meshes.

Labelling conventions (chosen to match the paper's Table 1 and Table 2 associations):
*containing* means a closed or closable container that stores its contents (bottles, jars,
cans, packages); open vessels (cups, bowls, vases) afford *putting* things in. *Lifting top*
means a lid or cap that comes off upwards; *opening* a cap, lid or flap of a package.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from affordlearn.synth import meshes as M
from affordlearn.synth.materials import MATERIAL_TABLE

#: The paper's 23 affordances, in the column order of labels.csv (alphabetical).
AFFORDANCES = (
    "containing", "cutting", "drinking", "eating_from", "hammering", "handle_grasping", "hanging",
    "lifting_top", "loop_grasping", "opening", "playing", "pounding", "pouring", "putting",
    "rolling", "scraping", "shaking", "spraying", "squeezing", "squeezing_out", "stacking",
    "stirring", "tool",
)

#: Positive captures per affordance in the paper's Table 1 (265 captures).
PAPER_COUNTS = {
    "containing": 124, "cutting": 11, "drinking": 36, "eating_from": 25, "hammering": 21,
    "handle_grasping": 56, "hanging": 45, "lifting_top": 79, "loop_grasping": 31, "opening": 118,
    "playing": 16, "pounding": 86, "pouring": 162, "putting": 56, "rolling": 105, "scraping": 41,
    "shaking": 127, "spraying": 9, "squeezing": 89, "squeezing_out": 14, "stacking": 38,
    "stirring": 39, "tool": 53,
}


@dataclass(frozen=True)
class Part:
    """One mesh of an object with its look: material, texture pattern and colours, and what the part
    is (one of :data:`PART_NAMES`: synth writes per-pixel part labels so a projection can be scored)."""

    mesh: M.Mesh
    material: str
    texture: str
    colour: tuple
    accent: tuple
    name: str = "body"


@dataclass(frozen=True)
class Instance:
    """One object: a type with sampled shape parameters, flags, material and colours."""

    type: str
    params: dict
    flags: dict
    material: str
    second_material: str
    colour: tuple
    accent: tuple
    second_colour: tuple
    seed: int

    @property
    def labels(self) -> frozenset:
        return CATALOGUE[self.type].labels(self.flags, self.material)


@dataclass(frozen=True)
class ObjectType:
    """A kind of object and how to make, look at and label instances of it.

    Parameters
    ----------
    name : str
        CamelCase prefix of object folder names (``Mug`` -> ``Mug017``).
    category : str
        The ``category`` column of labels.csv.
    params : dict name -> (low, high)
        Shape-parameter ranges (metres, or ratios), sampled uniformly.
    materials : dict name -> weight
        Main material (the labels.csv ``material`` column).
    affords : str
        Affordances every instance has (space separated).
    when : dict condition -> str
        Extra affordances when a condition holds: a flag name, ``!flag``, or a material.
    flags : dict name -> probability
        Instance-level variation that changes affordances (or only the look).
    second : dict name -> weight
        Material of secondary parts (handles, caps, lids).
    poses : dict name -> weight
        ``upright`` (as built), ``side`` (lying on its side), ``flip`` (upside down).
    weight : float
        Prior frequency of the type when a dataset is sampled.
    """

    name: str
    category: str
    build: Callable[[Instance], list]
    params: dict
    materials: dict
    affords: str
    when: dict = field(default_factory=dict)
    flags: dict = field(default_factory=dict)
    second: dict = field(default_factory=lambda: {"plastic": 1.0})
    poses: dict = field(default_factory=lambda: {"upright": 1.0})
    weight: float = 1.0

    def labels(self, flags: dict, material: str) -> frozenset:
        out = set(self.affords.split())
        for cond, extra in self.when.items():
            neg = cond.startswith("!")
            key = cond[1:] if neg else cond
            holds = material == key if key in MATERIAL_TABLE else bool(flags.get(key, False))
            if holds != neg:
                out |= set(extra.split())
        unknown = out - set(AFFORDANCES)
        if unknown:  # a typo in the catalogue, not a user error
            raise ValueError(f"{self.name}: unknown affordances {sorted(unknown)}")
        return frozenset(out)


# ---------------------------------------------------------------------------------------------
# Shape helpers (object frame: z up, resting near z = 0, centred on the z axis)


def _part(mesh, inst: Instance, which: str = "main", texture: str | None = None, colour=None,
          name: str = "body") -> Part:
    if which == "main":
        mat, col = inst.material, inst.colour
    elif which == "second":
        mat, col = inst.second_material, inst.second_colour
    else:  # a fixed material name
        mat, col = which, colour if colour is not None else inst.second_colour
    if colour is not None:
        col = colour
    tex = texture or DEFAULT_TEXTURE[mat]
    if name not in PART_NAMES:  # a typo in the catalogue, not a user error
        raise ValueError(f"unknown part name {name!r}")
    return Part(mesh, mat, tex, tuple(col), tuple(inst.accent), name)


#: What a part is. Index k is written as k + 1 in synth's truth/<capture>_parts.png (0: not the object).
#: A "loop" is a closed handle one grasps through or hangs by (a mug's handle, a pot's side loops, a
#: hanging hole); a "handle" is one grasped around (a knife's, a pan's).
PART_NAMES: tuple[str, ...] = (
    "body", "handle", "loop", "ring", "blade", "head", "face", "claw", "shaft", "bowl", "tines", "lid", "cap",
    "knob", "spout", "nozzle", "trigger", "label", "ring_pull", "bristles", "wires", "rim", "neck", "beak",
)

DEFAULT_TEXTURE = {"glass": "plain", "carton": "print", "porcelain": "plain", "metal": "brushed",
                   "plastic": "speckle", "wood": "grain"}


def open_vessel(r0, r1, height, wall, base, bulge=0.0, n=14) -> np.ndarray:
    """(r, z) profile of an open vessel: outside up, over the rim, inside down to the base."""
    t = np.linspace(0, 1, n)
    r = r0 + (r1 - r0) * t + bulge * np.sin(np.pi * t)
    z = height * t
    outer = np.column_stack([r, z])
    inner = np.column_stack([np.maximum(r - wall, 0.002), np.maximum(z, base)])[::-1]
    inner = inner[inner[:, 1] > base - 1e-9]
    return np.vstack([[0, 0], outer, inner, [0, base]])


def closed_body(radii, heights) -> np.ndarray:
    """(r, z) profile of a closed solid through the given radii at the given heights."""
    return np.vstack([[0, heights[0]], np.column_stack([radii, heights]), [0, heights[-1]]])


def bottle_profile(radius, height, shoulder, neck_r, neck_len) -> np.ndarray:
    zs = height * shoulder
    zn = height - neck_len
    a = np.linspace(0, np.pi / 2, 7)
    sh_r = neck_r + (radius - neck_r) * np.cos(a)
    sh_z = zs + (zn - zs) * np.sin(a)
    prof = [[0, 0], [radius * 0.94, 0], [radius, 0.006], [radius, zs]]
    prof += list(zip(sh_r[1:], sh_z[1:]))
    prof += [[neck_r, height], [neck_r * 0.75, height], [neck_r * 0.75, height - 0.01], [0, height - 0.01]]
    return np.array(prof, float)


def side_handle(radius, z_center, height, thickness, reach) -> M.Mesh:
    """A D-shaped loop handle on the +x side of a body of ``radius``."""
    a = np.linspace(-np.pi / 2, np.pi / 2, 20)
    path = np.column_stack([radius - 0.003 + reach * np.cos(a), np.zeros_like(a), z_center + height / 2 * np.sin(a)])
    return M.sweep(path, thickness, 10)


def along_x(mesh: M.Mesh) -> M.Mesh:
    """Lay a z-axis mesh along +x."""
    return M.transform(mesh, M.rotation("y", np.pi / 2))


def rod(length, radius, x0=0.0, z=0.0, segments=16) -> M.Mesh:
    """A cylinder lying along x from ``x0`` to ``x0 + length`` at height ``z``."""
    return M.transform(along_x(M.cylinder(radius, length, segments)), None, (x0, 0, z))


def flat_bar(length, width, thickness, x0=0.0, z=0.0, corner=0.004) -> M.Mesh:
    """A flat rounded bar lying along x: spatula and knife handles, blades' spines."""
    outline = M.rounded_rect(length, width, corner)
    return M.transform(M.extrude(outline, thickness), None, (x0 + length / 2, 0, z))


def holed_bar(length, width, thickness, hole, x0=0.0, z=0.0, corner=0.004) -> M.Mesh:
    """A flat rounded bar along x with a hole (``hole``: its length and width) through its middle.

    The end of a flat handle that hangs on a hook: a putty knife's, a turner's, a brush's, a
    ladle's slot. Real ones have the hole through the grip, not a ring beyond it.
    """
    outline = M.rounded_rect(length, width, corner, steps=6)
    plate = M.extrude_with_hole(outline, (0.0, 0.0), (hole[0] / 2, hole[1] / 2), thickness)
    return M.transform(plate, None, (x0 + length / 2, 0, z))


def flat_grip(length, width, thickness, z, hole=None, end=0.035, corner=0.004) -> tuple[M.Mesh, M.Mesh | None]:
    """A flat handle along x from 0 to ``length`` at height ``z``, and its holed end, if any.

    With ``hole`` (the hole's length and width) the grip's first ``end`` metres are a
    :func:`holed_bar` that the solid rest overlaps by 5 mm, so no seam shows; without, the solid
    grip is the whole handle and the second mesh is None.
    """
    if hole is None:
        return flat_bar(length, width, thickness, 0, z, corner=corner), None
    start = end - 0.005
    return (flat_bar(length - start, width, thickness, start, z, corner=corner),
            holed_bar(end, width, thickness, hole, 0, z, corner))


def hang_loop(x, z, radius=0.012, thickness=0.0025) -> M.Mesh:
    """A flat ring at a handle's end: the hole or loop a utensil hangs from."""
    return M.transform(M.torus_arc(radius, thickness, steps=24, segments=8), M.rotation("x", np.pi / 2), (x, 0, z))


# ---------------------------------------------------------------------------------------------
# Builders: Instance -> list[Part]


def _cup(i: Instance):
    p = i.params
    prof = open_vessel(p["radius"] * p["taper"], p["radius"], p["height"], p["wall"], 0.006)
    parts = [_part(M.lathe(prof, 48), i, texture="band" if i.material == "porcelain" else None)]
    if i.flags.get("handle"):
        parts.append(_part(side_handle(p["radius"] * (0.5 + 0.5 * p["taper"]), p["height"] * 0.55,
                                       p["height"] * 0.55, 0.005, 0.022), i, name="loop"))
    return parts


def _mug(i: Instance):
    p = i.params
    prof = open_vessel(p["radius"], p["radius"] * 1.02, p["height"], p["wall"], 0.008)
    return [_part(M.lathe(prof, 48), i, texture="band" if i.material == "porcelain" else None),
            _part(side_handle(p["radius"], p["height"] * 0.5, p["height"] * 0.65, 0.006, 0.026), i, name="loop")]


def _glass(i: Instance):
    p = i.params
    prof = open_vessel(p["radius"] * p["taper"], p["radius"], p["height"], 0.0025, 0.008)
    return [_part(M.lathe(prof, 48), i)]


def _bowl(i: Instance):
    p = i.params
    a = np.linspace(0, np.pi / 2, 12)
    r = p["foot"] + (p["radius"] - p["foot"]) * np.sin(a)
    z = p["height"] * (1 - np.cos(a))
    outer = np.column_stack([r, z])
    inner = np.column_stack([np.maximum(r - 0.004, 0.002), np.maximum(z, 0.005)])[::-1]
    prof = np.vstack([[0, 0], outer, inner, [0, 0.005]])
    return [_part(M.lathe(prof, 56), i, texture="band" if i.material == "porcelain" else None)]


def _plate(i: Instance):
    p = i.params
    R, f = p["radius"], p["radius"] * p["well"]
    prof = np.array([[0, 0], [f, 0], [f * 1.03, 0.004], [R, p["rim"]], [R, p["rim"] + 0.004],
                     [R - 0.006, p["rim"] + 0.004], [f, 0.008], [0, 0.008]])
    return [_part(M.lathe(prof, 64), i, texture="band" if i.material == "porcelain" else None)]


def _bottle(i: Instance):
    p = i.params
    prof = bottle_profile(p["radius"], p["height"], p["shoulder"], p["neck"], p["neck_len"])
    parts = [_part(M.lathe(prof, 40), i)]
    if i.flags.get("label"):
        z0, z1 = p["height"] * 0.2, p["height"] * p["shoulder"] * 0.95
        parts.append(_part(M.lathe(np.array([[p["radius"] + 0.0008, z0], [p["radius"] + 0.0008, z1]]), 40),
                           i, which="carton", colour=i.accent, texture="print", name="label"))
    if i.flags.get("cap"):
        parts.append(_part(M.transform(M.cylinder(p["neck"] * 1.2, 0.02, 20), None, (0, 0, p["height"] - 0.004)),
                           i, "second", name="cap"))
    return parts


def _jar(i: Instance):
    p = i.params
    R, H = p["radius"], p["height"]
    a = np.linspace(0, np.pi / 2, 5)
    radii = np.concatenate([[R * 0.9, R], R * 0.85 + 0.15 * R * np.cos(a), [R * 0.85]])
    heights = np.concatenate([[0, 0.008], H * 0.82 + 0.12 * H * np.sin(a), [H]])
    parts = [_part(M.lathe(closed_body(radii, heights), 44), i)]
    if i.flags.get("lid"):
        parts.append(_part(M.transform(M.cylinder(R * 0.9, 0.018, 40), None, (0, 0, H - 0.005)), i, "second",
                           texture="plain", name="lid"))
    if i.flags.get("label"):
        parts.append(_part(M.lathe(np.array([[R + 0.0008, H * 0.2], [R + 0.0008, H * 0.7]]), 44), i,
                           which="carton", colour=i.accent, texture="print", name="label"))
    return parts


def _vase(i: Instance):
    p = i.params
    t = np.linspace(0, 1, 16)
    r = p["radius"] * (0.7 + 0.45 * np.sin(np.pi * (t * 0.85 + 0.1))) + p["flare"] * t ** 4
    z = p["height"] * t
    outer = np.column_stack([r, z])
    inner = np.column_stack([r - 0.004, z])[::-1][:4]
    prof = np.vstack([[0, 0], outer, inner, [0, p["height"] * 0.75]])
    return [_part(M.lathe(prof, 48), i, texture="band" if i.material == "porcelain" else None)]


def _can(i: Instance):
    p = i.params
    R, H = p["radius"], p["height"]
    body = M.lathe(np.array([[0, 0], [R * 0.85, 0], [R, 0.006], [R, H - 0.008], [R * 0.88, H],
                             [R * 0.8, H - 0.003], [0, H - 0.003]]), 40)
    parts = [_part(body, i, texture="plain" if i.flags.get("ring_pull") else None)]
    band = M.lathe(np.array([[R + 0.0008, 0.01], [R + 0.0008, H - 0.012]]), 40)
    parts.append(_part(band, i, which="carton", colour=i.accent, texture="print", name="label"))
    if i.flags.get("ring_pull"):
        parts.append(_part(M.box((0.02, 0.012, 0.002), (R * 0.3, 0, H - 0.001)), i, "metal",
                           colour=(0.7, 0.7, 0.72), name="ring_pull"))
    return parts


def _box(i: Instance):
    p = i.params
    return [_part(M.box((p["width"], p["depth"], p["height"]), (0, 0, p["height"] / 2)), i)]


def _carton(i: Instance):
    p = i.params
    w, H = p["width"], p["height"]
    body = M.box((w, w, H), (0, 0, H / 2))
    gable = M.extrude(np.array([[-w / 2, 0], [w / 2, 0], [0, w * 0.45]]), w)
    gable = M.transform(gable, M.rotation("x", np.pi / 2), (0, 0, H))
    fin = M.box((w, 0.004, 0.015), (0, 0, H + w * 0.45 + 0.006))
    parts = [_part(body, i), _part(gable, i), _part(fin, i)]
    if i.flags.get("cap"):
        # A screw cap standing on the front slope of the gable.
        parts.append(_part(M.transform(M.cylinder(0.012, 0.014, 20), None, (-w * 0.25, 0, H + w * 0.19)),
                           i, "plastic", name="cap"))
    return parts


def _tub(i: Instance):
    p = i.params
    outline = M.rounded_rect(p["length"], p["width"], 0.015)
    body = M.transform(M.extrude(outline * 0.96, p["height"]), None, (0, 0, p["height"] / 2))
    lid = M.transform(M.extrude(outline, 0.012), None, (0, 0, p["height"] + 0.004))
    return [_part(body, i, texture="plain"), _part(lid, i, "second", texture="plain", name="lid")]


def _tube(i: Instance):
    p = i.params
    L, R = p["length"], p["radius"]
    body = M.lathe(np.array([[0, 0], [R * 0.7, 0], [R, 0.012], [R, L], [0, L]]), 28)
    v = body.vertices.copy()
    t = np.clip(v[:, 2] / L, 0, 1)
    v[:, 1] *= 1 - 0.85 * t ** 1.5  # the tube flattens to its crimped end
    v[:, 0] *= 1 + 0.3 * t
    body = along_x(M.Mesh(v, body.triangles))
    cap = along_x(M.cylinder(R * 0.55, 0.016, 20))
    cap = M.transform(cap, None, (-0.016, 0, 0))
    return [_part(M.transform(body, None, (0, 0, R)), i, texture="print"),
            _part(M.transform(cap, None, (0, 0, R)), i, "second", texture="plain", name="cap")]


def _squeeze_bottle(i: Instance):
    p = i.params
    R, H = p["radius"], p["height"]
    a = np.linspace(0, np.pi / 2, 6)
    radii = np.concatenate([[R * 0.9, R], R * (0.3 + 0.7 * np.cos(a))])
    heights = np.concatenate([[0, 0.01], H * 0.72 + H * 0.16 * np.sin(a)])
    body = M.lathe(closed_body(radii, heights), 40)
    cap = M.transform(M.cone_frustum(R * 0.32, R * 0.12, H * 0.16, 24), None, (0, 0, H * 0.88))
    parts = [_part(body, i), _part(cap, i, "second", texture="plain", name="cap")]
    if i.flags.get("label"):
        parts.append(_part(M.lathe(np.array([[R + 0.0008, H * 0.2], [R + 0.0008, H * 0.6]]), 40), i,
                           which="carton", colour=i.accent, texture="print", name="label"))
    return parts


def _spray_bottle(i: Instance):
    p = i.params
    R, H = p["radius"], p["height"]
    body = M.lathe(bottle_profile(R, H, 0.75, 0.014, 0.03), 40)
    head = M.box((0.06, 0.03, 0.035), (0.012, 0, H + 0.02))
    nozzle = M.transform(rod(0.018, 0.006), None, (0.042, 0, H + 0.025))
    a = np.linspace(0, 1, 10)
    trig = M.sweep(np.column_stack([0.03 + 0.012 * np.sin(a * 2.5), np.zeros_like(a), H + 0.002 - 0.05 * a]), 0.005, 8)
    parts = [_part(body, i), _part(head, i, "second", texture="plain", name="head"),
             _part(nozzle, i, "second", name="nozzle"), _part(trig, i, "second", name="trigger")]
    if i.flags.get("label"):
        parts.append(_part(M.lathe(np.array([[R + 0.0008, H * 0.15], [R + 0.0008, H * 0.55]]), 40), i,
                           which="carton", colour=i.accent, texture="print", name="label"))
    return parts


def _spray_can(i: Instance):
    p = i.params
    R, H = p["radius"], p["height"]
    a = np.linspace(0, np.pi / 2, 6)
    radii = np.concatenate([[R * 0.92, R], np.maximum(R * np.cos(a), 0.012)])
    heights = np.concatenate([[0, 0.006], H + 0.03 * np.sin(a)])
    parts = [_part(M.lathe(closed_body(radii, heights), 40), i, which="metal", colour=i.colour, texture="print")]
    if i.flags.get("cap"):
        parts.append(_part(M.transform(M.cylinder(R * 0.97, 0.05, 40), None, (0, 0, H)), i, "plastic",
                           colour=i.second_colour, texture="plain", name="cap"))
    else:
        parts.append(_part(M.transform(M.cylinder(0.009, 0.045, 16), None, (0, 0, H)), i, "plastic",
                           colour=i.second_colour, name="nozzle"))
    return parts


def _shaker(i: Instance):
    p = i.params
    R, H = p["radius"], p["height"]
    body = M.lathe(closed_body([R * 0.85, R, R, R * 0.9], [0, 0.005, H * 0.8, H]), 36)
    lid = M.lathe(closed_body([R * 0.92, R * 0.92, R * 0.5], [H - 0.004, H + 0.01, H + 0.022]), 36)
    return [_part(body, i), _part(lid, i, "metal", colour=(0.75, 0.75, 0.78), name="lid")]


def _kettle(i: Instance):
    p = i.params
    R, H = p["radius"], p["height"]
    body = M.lathe(closed_body([R * 0.95, R, R * 0.8, R * 0.45], [0, 0.01, H * 0.7, H]), 48)
    lid = M.lathe(closed_body([R * 0.48, R * 0.35, R * 0.15, 0.008], [H, H + 0.012, H + 0.02, H + 0.035]), 32)
    a = np.linspace(0.15 * np.pi, 0.85 * np.pi, 18)
    handle = M.sweep(np.column_stack([R * 0.55 * np.cos(a), np.zeros_like(a), H * 0.85 + H * 0.45 * np.sin(a)]),
                     0.008, 10)
    t = np.linspace(0, 1, 10)
    spout = M.sweep(np.column_stack([-R * 0.8 - 0.06 * t, np.zeros_like(t), H * 0.25 + H * 0.5 * t]),
                    0.014 - 0.006 * t, 12)
    return [_part(body, i), _part(lid, i, name="lid"), _part(handle, i, "second", texture="plain", name="handle"),
            _part(spout, i, name="spout")]


def _teapot(i: Instance):
    p = i.params
    R, H = p["radius"], p["height"]
    a = np.linspace(-np.pi / 2, np.pi / 2, 12)
    body = M.lathe(closed_body(R * 0.55 + R * 0.45 * np.cos(a), H * 0.5 + H * 0.5 * np.sin(a)), 48)
    lid = M.lathe(closed_body([R * 0.45, R * 0.3, 0.01, 0.008], [H - 0.01, H + 0.01, H + 0.02, H + 0.03]), 32)
    handle = side_handle(R * 0.95, H * 0.5, H * 0.6, 0.007, 0.035)
    t = np.linspace(0, 1, 10)
    spout = M.sweep(np.column_stack([-R * 0.8 - 0.05 * t, np.zeros_like(t), H * 0.3 + H * 0.45 * t ** 0.8]),
                    0.013 - 0.006 * t, 12)
    tex = "band"
    return [_part(body, i, texture=tex), _part(lid, i, texture=tex, name="lid"), _part(handle, i, name="loop"),
            _part(spout, i, name="spout")]


def _pot(i: Instance):
    p = i.params
    R, H = p["radius"], p["height"]
    parts = [_part(M.lathe(open_vessel(R, R, H, 0.003, 0.004), 56), i)]
    for side in (1, -1):
        loop = M.transform(M.torus_arc(0.018, 0.004, -np.pi / 2, np.pi / 2, 14, 8), M.rotation("x", np.pi / 2),
                           (0, 0, 0))
        loop = M.transform(loop, M.rotation("z", 0 if side > 0 else np.pi), (0, 0, 0))
        loop = M.transform(M.Mesh(loop.vertices + np.array([side * (R - 0.004), 0, 0]), loop.triangles), None,
                           (0, 0, H * 0.82))
        parts.append(_part(loop, i, "second", name="loop"))
    if i.flags.get("lid"):
        lid = M.lathe(closed_body([R * 1.02, R * 0.9, 0.015], [H, H + 0.012, H + 0.02]), 56)
        knob = M.transform(M.cylinder(0.012, 0.02, 20), None, (0, 0, H + 0.018))
        parts += [_part(lid, i, texture="plain" if i.material == "glass" else None, name="lid"),
                  _part(knob, i, "second", name="knob")]
    return parts


def _saucepan(i: Instance):
    p = i.params
    R, H = p["radius"], p["height"]
    L = p["handle"]
    tip = np.array([R - 0.005 + L * np.cos(0.15) - 0.012, 0, H * 0.8 + L * np.sin(0.15)])
    parts = [_part(M.lathe(open_vessel(R, R, H, 0.003, 0.004), 56), i),
            _part(M.transform(flat_bar(L, 0.024, 0.012), M.rotation("y", -0.15), (R - 0.005, 0, H * 0.8)),
                  i, "second", name="handle"),
             _part(hang_loop(tip[0] + 0.016, tip[2], 0.01, 0.003), i, "second", name="loop")]  # it hangs by this
    if i.flags.get("lid"):
        parts.append(_part(M.lathe(closed_body([R * 1.02, R * 0.9, 0.012], [H, H + 0.01, H + 0.018]), 56), i, name="lid"))
        parts.append(_part(M.transform(M.cylinder(0.01, 0.018, 16), None, (0, 0, H + 0.016)), i, "second", name="knob"))
    return parts


def _pan(i: Instance):
    p = i.params
    R, H = p["radius"], p["height"]
    prof = open_vessel(R * 0.8, R, H, 0.004, 0.005)
    L = p["handle"]
    handle = M.transform(flat_bar(L, 0.03, 0.012), M.rotation("y", -0.2), (R - 0.01, 0, H * 0.75))
    tip = np.array([R - 0.01 + L * np.cos(0.2) - 0.015, 0, H * 0.75 + L * np.sin(0.2)])
    return [_part(M.lathe(prof, 56), i), _part(handle, i, "second", name="handle"),
            _part(hang_loop(tip[0] + 0.018, tip[2], 0.011, 0.003), i, "second", name="loop")]


def _hammer(i: Instance):
    p = i.params
    L = p["length"]
    handle = rod(L, p["grip"], 0, p["head"] / 2, 16)
    head = M.box((p["head"], p["head_len"], p["head"]), (L, 0, p["head"] / 2))
    face = M.transform(M.cylinder(p["head"] * 0.55, 0.012, 20), M.rotation("x", np.pi / 2),
                       (L, -p["head_len"] / 2, p["head"] / 2))
    parts = [_part(handle, i, "second", name="handle"), _part(head, i, name="head"), _part(face, i, name="face")]
    if i.flags.get("claw"):
        a = np.linspace(0, 1, 8)
        claw = M.sweep(np.column_stack([L + 0.004 * a, p["head_len"] / 2 + 0.045 * a, p["head"] / 2 - 0.012 * a ** 2]),
                       p["head"] * 0.3 * (1 - 0.6 * a), 8)
        parts.append(_part(claw, i, name="claw"))
    return parts


def _mallet(i: Instance):
    p = i.params
    L = p["length"]
    handle = rod(L, p["grip"], 0, p["head_r"], 16)
    head = M.transform(M.cylinder(p["head_r"], p["head_len"], 32), M.rotation("x", np.pi / 2),
                       (L + p["head_r"] * 0.8, p["head_len"] / 2, p["head_r"]))
    return [_part(handle, i, "wood", name="handle"), _part(head, i, name="head")]


def _knife(i: Instance):
    p = i.params
    L, W, H = p["blade"], p["width"], p["handle"]
    x = np.linspace(0, 1, 9)
    top = np.column_stack([L * x, W * (1 - x ** 3) * 0.5 + 0.001])
    bottom = np.column_stack([L * x[::-1], -W * 0.15 * (1 - x[::-1] ** 1.5) - 0.0005])
    blade = np.vstack([top, bottom])
    blade_mesh = M.transform(M.extrude(blade, 0.0018), None, (H, 0, p["grip"] * 0.3))
    g = p["grip"]
    handle = flat_bar(H, 0.02 + 0.3 * g, g, 0, g / 2)
    return [_part(blade_mesh, i, "metal", colour=(0.78, 0.78, 0.8), name="blade"), _part(handle, i, "second", name="handle")]


def _spoon(i: Instance):
    p = i.params
    L = p["handle"]
    bowl_r = p["bowl"]
    bowl = M.lathe(open_vessel(bowl_r * 0.5, bowl_r, bowl_r * 0.45, 0.0015, 0.0015, bulge=0.0), 28)
    bowl = M.transform(M.scale(bowl, (1.5, 1.0, 1.0)), None, (L + bowl_r * 1.3, 0, 0))
    handle = M.transform(flat_bar(L + bowl_r * 0.4, 0.012 + 0.01 * (i.material == "wood"),
                                  0.003 + 0.005 * (i.material == "wood")), M.rotation("y", 0.12), (0, 0, 0.018))
    return [_part(bowl, i, name="bowl"), _part(handle, i, name="handle")]


def _fork(i: Instance):
    p = i.params
    L = p["handle"]
    handle = M.transform(flat_bar(L, 0.013, 0.0035), M.rotation("y", 0.1), (0, 0, 0.012))
    head = flat_bar(0.03, 0.025, 0.003, L - 0.004, 0.003)
    parts = [_part(handle, i, name="handle"), _part(head, i, name="head")]
    for k in range(4):
        tine = M.transform(flat_bar(0.035, 0.0035, 0.003, L + 0.024, 0.003), None, (0, -0.0095 + k * 0.0063, 0))
        parts.append(_part(tine, i, name="tines"))
    return parts


def _ladle(i: Instance):
    p = i.params
    R = p["bowl"]
    bowl = M.lathe(open_vessel(R * 0.4, R, R * 0.8, 0.002, 0.002), 36)
    a = np.linspace(0, 1, 14)
    L = p["handle"]
    path = np.column_stack([R * 0.95 + L * a, np.zeros_like(a), R * 0.8 + 0.05 * np.sin(a * np.pi / 2) - 0.02 * a])
    handle = M.sweep(path, 0.005, 8)
    parts = [_part(bowl, i, name="bowl"), _part(handle, i, name="handle")]
    # Real ladles hang by a slot through a flat end of the handle.
    parts.append(_part(holed_bar(0.06, 0.018, 0.006, (0.038, 0.007), path[-1, 0] - 0.006, path[-1, 2], 0.007),
                       i, name="loop"))
    return parts


def _spatula(i: Instance):
    p = i.params
    L = p["handle"]
    head = flat_bar(p["head_len"], p["head_w"], 0.003, L - 0.01, 0.0015, corner=0.01)
    neck = M.transform(flat_bar(0.05, 0.014, 0.004), M.rotation("y", 0.2), (L - 0.05, 0, 0.013))
    handle, holed = flat_grip(L - 0.04, 0.024, 0.016, 0.022, (0.02, 0.008) if i.flags.get("hole") else None)
    parts = [_part(head, i, name="head"), _part(neck, i, name="neck"), _part(handle, i, "second", name="handle")]
    if holed is not None:
        parts.append(_part(holed, i, "second", name="loop"))
    return parts


def _scraper(i: Instance):
    p = i.params
    L = p["handle"]
    W = p["blade_w"]
    blade = M.transform(M.extrude(np.array([[0, -0.012], [p["blade_len"], -W / 2], [p["blade_len"], W / 2], [0, 0.012]]),
                                  0.0015), None, (L, 0, 0.0015))
    handle, holed = flat_grip(L, 0.028, 0.02, 0.012, (0.011, 0.011) if i.flags.get("hole") else None, corner=0.008)
    parts = [_part(blade, i, "metal", colour=(0.7, 0.7, 0.72), name="blade"), _part(handle, i, "second", name="handle")]
    if holed is not None:
        parts.append(_part(holed, i, "second", name="loop"))
    return parts


def _whisk(i: Instance):
    p = i.params
    L, W, reach = p["handle"], p["width"], p["loop_len"]
    parts = [_part(rod(L, 0.012, 0, W, 16), i, "second", name="handle")]
    n = int(round(p["wires"]))
    s = np.linspace(0, 2 * np.pi, 40)
    # Each wire is a teardrop loop in a plane through the handle axis, widest near its far end.
    lateral = W * np.sin(s) * np.abs(np.sin(s / 2)) ** 1.5
    x = L + reach * np.sin(s / 2)
    for k in range(n):
        ang = np.pi * k / n
        path = np.column_stack([x, lateral * np.cos(ang), W + lateral * np.sin(ang)])
        parts.append(_part(M.sweep(path[:-1], 0.0012, 6, closed=True), i, name="wires"))
    if i.flags.get("loop"):
        parts.append(_part(hang_loop(-0.012, W, 0.011, 0.003), i, name="loop"))
    return parts


def _scissors(i: Instance):
    p = i.params
    L = p["blade"]
    parts = []
    for side in (1, -1):
        blade = M.extrude(np.array([[0, 0.004 * side], [L, 0.001 * side], [L, -0.001 * side], [0, -0.008 * side]]),
                          0.002)
        blade = M.transform(blade, M.rotation("z", side * p["open"]), (0, 0, 0.002 + 0.002 * (side > 0)))
        # Moulded finger loops about 1.2 cm thick: the part that stands off the table.
        ring = M.transform(M.torus_arc(p["ring"], 0.006, steps=24, segments=8), M.rotation("x", np.pi / 2),
                           (-p["ring"] - 0.01, side * (p["ring"] + 0.004), 0.006))
        parts += [_part(blade, i, "metal", colour=(0.78, 0.78, 0.8), name="blade"), _part(ring, i, "second", name="ring")]
    return parts


def _saw(i: Instance):
    """A hand saw lying flat: a tapered steel blade and a closed D-shaped grip (the loop a hand
    goes through, and the saw hangs from) at its heel. Sizes of toolbox hand saws (35-48 cm long):
    the camera's 0.5-0.9 m distance keeps longer ones out of frame."""
    p = i.params
    L, heel, tip = p["blade"], p["heel"], p["tip"]
    g = p["grip"]
    # Back edge straight (y = heel / 2), toothed edge sloping up to the tip.
    outline = np.array([[0.0, heel / 2], [L, heel / 2], [L, heel / 2 - tip], [0.0, -heel / 2]])
    blade = M.transform(M.extrude(outline, 0.001), None, (0, 0, g))
    hl, hh = p["handle_len"], p["handle_h"]
    loop = M.rounded_rect(hl, hh, min(hl, hh) * 0.3)
    path = np.column_stack([loop[:, 0] - hl / 2 + 0.02, loop[:, 1] + heel / 2 - hh / 2, np.full(len(loop), g)])
    # The grip's back half (away from the blade) is the handle the palm closes on; the rest of the
    # closed D is the loop the fingers go through: two named parts, so each affordance has its part.
    back = path[:, 0] < np.median(path[:, 0])
    start = int(np.flatnonzero(back & ~np.roll(back, 1))[0])
    path, back = np.roll(path, -start, axis=0), np.roll(back, -start)
    k = int(back.sum())
    handle = M.sweep(path[:k + 1], g, 10)
    loop = M.sweep(np.vstack([path[k:], path[:1]]), g, 10)
    return [_part(blade, i, "metal", colour=(0.8, 0.8, 0.82), name="blade"),
            _part(handle, i, "second", name="handle"), _part(loop, i, "second", name="loop")]


def _screwdriver(i: Instance):
    p = i.params
    H, S = p["handle"], p["shaft"]
    handle = along_x(M.lathe(closed_body([p["grip"] * 0.8, p["grip"], p["grip"], p["grip"] * 0.6],
                                         [0, 0.01, H * 0.85, H]), 20))
    handle = M.transform(handle, None, (0, 0, p["grip"]))
    shaft = rod(S, 0.003, H, p["grip"], 10)
    return [_part(handle, i, "second", texture="plain", name="handle"),
            _part(shaft, i, "metal", colour=(0.7, 0.7, 0.72), name="shaft")]


def _brush(i: Instance):
    p = i.params
    L = p["handle"]
    handle, holed = flat_grip(L, 0.02, 0.012, 0.03, (0.009, 0.009) if i.flags.get("hole") else None, end=0.03,
                              corner=0.008)
    head = M.box((p["head"], 0.05, 0.022), (L + p["head"] / 2, 0, 0.03))
    bristles = M.box((p["head"] * 0.95, 0.045, 0.02), (L + p["head"] / 2, 0, 0.01))
    parts = [_part(handle, i, name="handle"), _part(head, i, name="head"),
             _part(bristles, i, "plastic", colour=i.accent, texture="speckle", name="bristles")]
    if holed is not None:
        parts.append(_part(holed, i, name="loop"))
    return parts


def _ball(i: Instance):
    r = i.params["radius"]
    return [_part(M.transform(M.sphere(r, 16, 32), None, (0, 0, r)), i, texture="band")]


def _duck(i: Instance):
    p = i.params
    s = p["size"]
    body = M.transform(M.scale(M.sphere(1.0, 12, 24), (s * 0.6, s * 0.42, s * 0.35)), None, (0, 0, s * 0.35))
    head = M.transform(M.sphere(s * 0.24, 12, 24), None, (s * 0.32, 0, s * 0.78))
    beak = M.transform(along_x(M.cone_frustum(s * 0.08, 0.004, s * 0.18, 16)), None, (s * 0.52, 0, s * 0.74))
    return [_part(body, i, texture="plain"), _part(head, i, texture="plain", name="head"),
            _part(beak, i, "plastic", colour=(0.95, 0.5, 0.1), texture="plain", name="beak")]


def _block(i: Instance):
    p = i.params
    s = p["size"]
    return [_part(M.box((s, s * p["aspect"], s), (0, 0, s / 2)), i)]


def _rolling_pin(i: Instance):
    p = i.params
    L, R = p["length"], p["radius"]
    body = rod(L, R, 0, R, 32)
    h1 = rod(0.08, R * 0.45, -0.08, R, 16)
    h2 = rod(0.08, R * 0.45, L, R, 16)
    return [_part(body, i), _part(h1, i, "second", name="handle"), _part(h2, i, "second", name="handle")]


def _sponge(i: Instance):
    p = i.params
    L, W, H = p["length"], p["width"], p["height"]
    return [_part(M.box((L, W, H * 0.75), (0, 0, H * 0.375)), i, colour=i.colour, texture="speckle"),
            _part(M.box((L, W, H * 0.25), (0, 0, H * 0.875)), i, "plastic", colour=i.accent, texture="speckle")]


def _flowerpot(i: Instance):
    p = i.params
    R, H = p["radius"], p["height"]
    prof = open_vessel(R * 0.72, R, H, 0.008, 0.012)
    rim = M.lathe(np.array([[R - 0.004, H - 0.02], [R + 0.006, H - 0.02], [R + 0.006, H], [R - 0.004, H]]), 48)
    return [_part(M.lathe(prof, 48), i, texture="plain"), _part(rim, i, texture="plain", name="rim")]


def _pitcher(i: Instance):
    p = i.params
    R, H = p["radius"], p["height"]
    prof = open_vessel(R, R * 0.9, H, 0.004, 0.006, bulge=0.012)
    return [_part(M.lathe(prof, 48), i), _part(side_handle(R * 0.95, H * 0.55, H * 0.6, 0.007, 0.035), i, name="loop")]


# ---------------------------------------------------------------------------------------------

_TYPES = [
    ObjectType("Cup", "cup", _cup, {"radius": (0.03, 0.045), "height": (0.07, 0.11), "taper": (0.7, 0.95),
                                    "wall": (0.003, 0.006)},
               {"porcelain": 3, "plastic": 2, "glass": 1, "metal": 1}, "drinking pouring putting",
               when={"handle": "hanging loop_grasping", "!handle": "stacking rolling", "plastic": "squeezing"},
               flags={"handle": 0.5}, poses={"upright": 0.8, "side": 0.2}),
    ObjectType("Mug", "mug", _mug, {"radius": (0.035, 0.048), "height": (0.08, 0.11), "wall": (0.004, 0.007)},
               {"porcelain": 4, "metal": 1, "plastic": 1},
               "drinking pouring putting hanging loop_grasping", poses={"upright": 0.85, "side": 0.15}),
    ObjectType("Glass", "drinking_glass", _glass, {"radius": (0.03, 0.042), "height": (0.08, 0.14),
                                                   "taper": (0.75, 1.0)},
               {"glass": 4, "plastic": 1}, "drinking pouring putting stacking rolling",
               poses={"upright": 0.85, "side": 0.15}),
    ObjectType("Bowl", "bowl", _bowl, {"radius": (0.06, 0.1), "height": (0.04, 0.08), "foot": (0.025, 0.04)},
               {"porcelain": 3, "plastic": 2, "metal": 1, "wood": 1, "glass": 1},
               "eating_from pouring putting stacking", poses={"upright": 0.9, "flip": 0.1}),
    ObjectType("Plate", "plate", _plate, {"radius": (0.09, 0.13), "well": (0.55, 0.75), "rim": (0.012, 0.025)},
               {"porcelain": 3, "plastic": 1}, "eating_from stacking"),
    ObjectType("Bottle", "bottle", _bottle, {"radius": (0.028, 0.045), "height": (0.18, 0.3), "shoulder": (0.55, 0.75),
                                             "neck": (0.01, 0.016), "neck_len": (0.03, 0.06)},
               {"plastic": 3, "glass": 2}, "containing pouring shaking rolling",
               when={"cap": "opening lifting_top", "plastic": "squeezing", "glass": "pounding"},
               flags={"cap": 0.8, "label": 0.6}, second={"plastic": 3, "metal": 1},
               poses={"upright": 0.6, "side": 0.4}, weight=3),
    ObjectType("Jar", "jar", _jar, {"radius": (0.035, 0.055), "height": (0.08, 0.14)},
               {"glass": 3, "plastic": 1}, "containing pouring shaking rolling",
               when={"lid": "lifting_top opening", "!lid": "putting", "glass": "pounding"},
               flags={"lid": 0.8, "label": 0.5}, second={"metal": 2, "plastic": 1}, weight=1.5),
    ObjectType("Vase", "vase", _vase, {"radius": (0.035, 0.06), "height": (0.14, 0.24), "flare": (0.0, 0.03)},
               {"glass": 2, "porcelain": 2}, "pouring putting"),
    ObjectType("Can", "can", _can, {"radius": (0.032, 0.042), "height": (0.09, 0.13)},
               {"metal": 1}, "containing opening pouring shaking rolling pounding",
               when={"ring_pull": "drinking", "!ring_pull": "stacking"}, flags={"ring_pull": 0.5},
               poses={"upright": 0.7, "side": 0.3}, weight=1.5),
    ObjectType("CerealBox", "box", _box, {"width": (0.14, 0.22), "depth": (0.05, 0.08), "height": (0.18, 0.3)},
               {"carton": 1}, "containing opening pouring shaking stacking squeezing",
               poses={"upright": 0.6, "side": 0.4}),
    ObjectType("Carton", "milk_carton", _carton, {"width": (0.065, 0.095), "height": (0.14, 0.2)},
               {"carton": 1}, "containing opening pouring shaking squeezing",
               when={"cap": "lifting_top"}, flags={"cap": 0.5}, poses={"upright": 0.8, "side": 0.2}),
    ObjectType("Tub", "storage_box", _tub, {"length": (0.12, 0.2), "width": (0.08, 0.14), "height": (0.05, 0.1)},
               {"plastic": 1}, "containing lifting_top opening stacking shaking"),
    ObjectType("Tube", "tube", _tube, {"length": (0.12, 0.19), "radius": (0.014, 0.022)},
               {"plastic": 1}, "containing opening shaking squeezing squeezing_out",
               when={"flip_cap": "lifting_top"}, flags={"flip_cap": 0.5}),
    ObjectType("SqueezeBottle", "squeeze_bottle", _squeeze_bottle, {"radius": (0.028, 0.04), "height": (0.16, 0.22)},
               {"plastic": 1}, "containing opening pouring shaking squeezing squeezing_out lifting_top",
               flags={"label": 0.6}, poses={"upright": 0.7, "side": 0.3}),
    ObjectType("SprayBottle", "spray_bottle", _spray_bottle, {"radius": (0.03, 0.04), "height": (0.16, 0.22)},
               {"plastic": 1}, "containing opening spraying squeezing shaking",
               flags={"label": 0.6}, poses={"upright": 0.75, "side": 0.25}),
    ObjectType("SprayCan", "spray_can", _spray_can, {"radius": (0.025, 0.033), "height": (0.14, 0.2)},
               {"metal": 1}, "containing spraying shaking rolling pounding",
               when={"cap": "lifting_top"}, flags={"cap": 0.7}, poses={"upright": 0.7, "side": 0.3}),
    ObjectType("Shaker", "salt_shaker", _shaker, {"radius": (0.018, 0.026), "height": (0.07, 0.1)},
               {"glass": 2, "plastic": 1}, "containing opening shaking pouring lifting_top rolling"),
    ObjectType("Kettle", "kettle", _kettle, {"radius": (0.065, 0.085), "height": (0.12, 0.17)},
               {"metal": 2, "plastic": 1}, "containing opening pouring shaking lifting_top handle_grasping"),
    ObjectType("Teapot", "teapot", _teapot, {"radius": (0.055, 0.075), "height": (0.09, 0.13)},
               {"porcelain": 1}, "containing opening pouring lifting_top loop_grasping"),
    ObjectType("Pot", "pot", _pot, {"radius": (0.07, 0.1), "height": (0.08, 0.13)},
               {"metal": 1}, "pouring putting loop_grasping",
               when={"lid": "lifting_top containing opening shaking", "!lid": "stacking"}, flags={"lid": 0.6},
               second={"metal": 1}),
    ObjectType("Saucepan", "saucepan", _saucepan, {"radius": (0.06, 0.085), "height": (0.06, 0.09),
                                                   "handle": (0.12, 0.18)},
               {"metal": 1}, "pouring putting handle_grasping hanging",
               when={"lid": "lifting_top opening containing"}, flags={"lid": 0.5}, second={"plastic": 2, "wood": 1}),
    ObjectType("Pan", "frying_pan", _pan, {"radius": (0.09, 0.13), "height": (0.03, 0.05), "handle": (0.14, 0.2)},
               {"metal": 1}, "eating_from handle_grasping hanging pounding", second={"plastic": 2, "wood": 1}),
    ObjectType("Hammer", "hammer", _hammer, {"length": (0.22, 0.32), "grip": (0.011, 0.016), "head": (0.022, 0.03),
                                             "head_len": (0.08, 0.12)},
               {"metal": 1}, "hammering handle_grasping pounding tool", flags={"claw": 0.5},
               second={"wood": 2, "plastic": 1}, weight=1.5),
    ObjectType("Mallet", "mallet", _mallet, {"length": (0.2, 0.28), "grip": (0.011, 0.015), "head_r": (0.025, 0.04),
                                             "head_len": (0.08, 0.12)},
               {"wood": 2, "plastic": 1}, "hammering handle_grasping pounding tool", second={"wood": 1}),
    ObjectType("Knife", "knife", _knife, {"blade": (0.1, 0.2), "width": (0.02, 0.04), "handle": (0.09, 0.12),
                                           "grip": (0.012, 0.028)},
               {"metal": 1}, "cutting handle_grasping scraping stirring tool", second={"plastic": 2, "wood": 1}),
    ObjectType("Spoon", "spoon", _spoon, {"handle": (0.12, 0.2), "bowl": (0.015, 0.025)},
               {"metal": 2, "wood": 2, "plastic": 1}, "stirring pouring scraping tool"),
    ObjectType("Fork", "fork", _fork, {"handle": (0.12, 0.16)}, {"metal": 2, "plastic": 1}, "stirring tool"),
    ObjectType("Ladle", "ladle", _ladle, {"handle": (0.18, 0.25), "bowl": (0.035, 0.05)},
               {"metal": 1, "plastic": 1}, "handle_grasping hanging pouring stirring tool"),
    ObjectType("Spatula", "turner", _spatula, {"handle": (0.18, 0.24), "head_len": (0.07, 0.1), "head_w": (0.05, 0.08)},
               {"plastic": 2, "metal": 1, "wood": 1}, "handle_grasping scraping tool",
               when={"hole": "hanging", "wood": "stirring"}, flags={"hole": 0.5}, second={"plastic": 1, "wood": 1}),
    ObjectType("Scraper", "putty_knife", _scraper, {"handle": (0.1, 0.13), "blade_len": (0.06, 0.09),
                                                    "blade_w": (0.04, 0.08)},
               {"metal": 1}, "handle_grasping scraping tool", when={"hole": "hanging"}, flags={"hole": 0.5},
               second={"plastic": 2, "wood": 1}),
    ObjectType("Whisk", "whisk", _whisk, {"handle": (0.1, 0.14), "width": (0.025, 0.035), "loop_len": (0.1, 0.14),
                                          "wires": (4, 6)},
               {"metal": 1}, "handle_grasping stirring tool", when={"loop": "hanging"}, flags={"loop": 0.5},
               second={"plastic": 1, "metal": 1, "wood": 1}),
    ObjectType("Scissors", "scissors", _scissors, {"blade": (0.08, 0.12), "ring": (0.012, 0.018), "open": (0.05, 0.3)},
               {"metal": 1}, "cutting loop_grasping tool hanging"),
    ObjectType("Saw", "saw", _saw, {"blade": (0.26, 0.36), "heel": (0.08, 0.12), "tip": (0.025, 0.045),
                                   "handle_len": (0.11, 0.14), "handle_h": (0.09, 0.12), "grip": (0.01, 0.014)},
               {"metal": 1}, "cutting handle_grasping hanging loop_grasping tool", second={"plastic": 2, "wood": 1}),
    ObjectType("Screwdriver", "screwdriver", _screwdriver, {"handle": (0.09, 0.12), "shaft": (0.08, 0.15),
                                                            "grip": (0.013, 0.018)},
               {"metal": 1}, "handle_grasping rolling tool"),
    ObjectType("Brush", "brush", _brush, {"handle": (0.1, 0.16), "head": (0.05, 0.08)},
               {"plastic": 1, "wood": 1}, "handle_grasping scraping tool", when={"hole": "hanging"},
               flags={"hole": 0.5}),
    ObjectType("Ball", "ball", _ball, {"radius": (0.03, 0.07)}, {"plastic": 1}, "playing rolling squeezing"),
    ObjectType("Duck", "toy", _duck, {"size": (0.07, 0.11)}, {"plastic": 1}, "playing squeezing"),
    ObjectType("Block", "toy_block", _block, {"size": (0.04, 0.07), "aspect": (1.0, 2.0)},
               {"wood": 2, "plastic": 1}, "playing stacking pounding"),
    ObjectType("RollingPin", "rolling_pin", _rolling_pin, {"length": (0.22, 0.3), "radius": (0.025, 0.035)},
               {"wood": 1}, "rolling pounding tool", second={"wood": 1}),
    ObjectType("Sponge", "sponge", _sponge, {"length": (0.09, 0.13), "width": (0.06, 0.08), "height": (0.025, 0.04)},
               {"plastic": 1}, "squeezing squeezing_out scraping"),
    ObjectType("FlowerPot", "flowerpot", _flowerpot, {"radius": (0.05, 0.08), "height": (0.07, 0.12)},
               {"porcelain": 2, "plastic": 1}, "putting stacking"),
    ObjectType("Pitcher", "pitcher", _pitcher, {"radius": (0.045, 0.06), "height": (0.14, 0.2)},
               {"glass": 1, "plastic": 1, "porcelain": 1}, "pouring putting loop_grasping"),
]

CATALOGUE: dict[str, ObjectType] = {t.name: t for t in _TYPES}


def _pick(weights: dict, rng: np.random.Generator) -> str:
    names = list(weights)
    w = np.array([weights[n] for n in names], float)
    return names[int(rng.choice(len(names), p=w / w.sum()))]


def _jitter(colour, rng: np.random.Generator) -> tuple:
    c = np.asarray(colour) * rng.uniform(0.88, 1.08, 3) * rng.uniform(0.9, 1.05)
    return tuple(float(x) for x in np.clip(c, 0.02, 1.0))


def sample_instance(type_name: str, rng: np.random.Generator, material: str | None = None) -> Instance:
    """Draw one object of a type: shape parameters, flags, materials, colours.

    ``material`` forces the main material (it must be one the type allows).
    """
    t = CATALOGUE[type_name]
    params = {k: float(rng.uniform(lo, hi)) for k, (lo, hi) in t.params.items()}
    flags = {k: bool(rng.random() < p) for k, p in t.flags.items()}
    material = _pick(t.materials, rng) if material is None else material
    if material not in t.materials:
        raise ValueError(f"{type_name} is never made of {material}")
    second = _pick(t.second, rng)
    pal = MATERIAL_TABLE[material].palette
    colour = _jitter(pal[int(rng.integers(len(pal)))], rng)
    all_colours = [c for m in ("plastic", "carton", "porcelain") for c in MATERIAL_TABLE[m].palette]
    accent = _jitter(all_colours[int(rng.integers(len(all_colours)))], rng)
    spal = MATERIAL_TABLE[second].palette
    second_colour = _jitter(spal[int(rng.integers(len(spal)))], rng)
    return Instance(type_name, params, flags, material, second, colour, accent, second_colour,
                    int(rng.integers(1, 2**31 - 1)))


def build_parts(instance: Instance) -> list[Part]:
    """The coloured meshes of an object, in its own frame (z up, resting on z = 0)."""
    parts = CATALOGUE[instance.type].build(instance)
    lo = np.min([p.mesh.vertices.min(axis=0) for p in parts], axis=0)
    hi = np.max([p.mesh.vertices.max(axis=0) for p in parts], axis=0)
    centre = np.array([(lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, lo[2]])
    return [Part(M.transform(p.mesh, None, -centre), p.material, p.texture, p.colour, p.accent, p.name) for p in parts]


def label_vector(labels: frozenset) -> np.ndarray:
    """0/1 vector over :data:`AFFORDANCES`."""
    return np.array([a in labels for a in AFFORDANCES], np.int64)
