"""Builders of the smaller categories: things on the floor, on a surface or hung on a wall.

HUNG objects are built at their final height (their parts' z is above the floor); SURFACE objects
from z = 0 at their base (the placer lifts them onto the supporting top). See ``ovnav.scenes.objects``.
"""

import numpy as np

from ovnav.scenes.objects import (BRIGHTS, DARK, FABRICS, FLAT, FLOOR, HUNG, METALS, SURFACE, WALL, WHITES,
                                  WOODS, ObjectModel, Part, box, cylinder, mesh, pick, shade, slab)
from ovnav.scenes.vocabulary import by_key


def _model(key: str, parts, placement: str) -> ObjectModel:
    return ObjectModel(by_key(key), tuple(parts), placement)


def tv(rng: np.random.Generator) -> ObjectModel:
    w = rng.uniform(0.8, 1.3)
    h, screen = w * 0.58, (0.04, 0.05, 0.07, 1.0)
    frame = shade(pick(rng, ((0.05, 0.05, 0.05), (0.3, 0.3, 0.32))), rng, 0.02)
    variant = rng.random()
    if variant < 0.4:
        base = rng.uniform(1.0, 1.2)
        parts = [slab(-w / 2, w / 2, 0.0, 0.05, base, base + h, frame),
                 slab(-w / 2 + 0.02, w / 2 - 0.02, -0.002, 0.0, base + 0.02, base + h - 0.02, screen, collide=False)]
        return _model("tv", parts, HUNG)
    stand = 0.08 if variant < 0.8 else rng.uniform(0.6, 0.75)
    parts = [slab(-w / 2, w / 2, -0.03, 0.03, stand, stand + h, frame),
             slab(-w / 2 + 0.02, w / 2 - 0.02, -0.032, -0.03, stand + 0.02, stand + h - 0.02, screen, collide=False),
             slab(-0.05, 0.05, -0.01, 0.03, 0.02, stand, frame), slab(-0.2, 0.2, -0.12, 0.12, 0.0, 0.02, frame)]
    return _model("tv", parts, SURFACE if variant < 0.8 else WALL)


def plant(rng: np.random.Generator) -> ObjectModel:
    pot_r, pot_h = rng.uniform(0.13, 0.22), rng.uniform(0.22, 0.4)
    height = rng.uniform(0.6, 1.6)
    pot = shade(pick(rng, ((0.72, 0.38, 0.22), (0.9, 0.9, 0.88), (0.2, 0.2, 0.22))), rng)
    leaf = shade(pick(rng, ((0.18, 0.5, 0.2), (0.3, 0.55, 0.15), (0.12, 0.38, 0.22))), rng)
    crown = min(height - pot_h, rng.uniform(0.45, 0.8))
    width = rng.uniform(1.6, 2.6) * pot_r + 0.15
    parts = [mesh("pot", 2 * pot_r, 2 * pot_r, pot_h, pot),
             cylinder(0.02, pot_h, height - crown * 0.5, (0.35, 0.25, 0.15, 1.0)),
             mesh("foliage", width, width, crown, leaf, pos=(0.0, 0.0, height - crown))]
    return _model("plant", parts, FLOOR)


def mirror(rng: np.random.Generator) -> ObjectModel:
    glass = (0.78, 0.84, 0.88, 1.0)
    frame = shade(pick(rng, WOODS + METALS), rng)
    if rng.random() < 0.6:
        w, h, base = rng.uniform(0.45, 0.8), rng.uniform(0.6, 1.0), rng.uniform(0.95, 1.15)
        parts = [slab(-w / 2, w / 2, 0.0, 0.03, base, base + h, frame),
                 slab(-w / 2 + 0.03, w / 2 - 0.03, -0.003, 0.0, base + 0.03, base + h - 0.03, glass, collide=False)]
        return _model("mirror", parts, HUNG)
    w, h = rng.uniform(0.45, 0.6), rng.uniform(1.5, 1.7)
    parts = [slab(-w / 2, w / 2, 0.0, 0.04, 0.05, h, frame),
             slab(-w / 2 + 0.03, w / 2 - 0.03, -0.003, 0.0, 0.08, h - 0.03, glass, collide=False),
             slab(-w / 2, w / 2, -0.15, 0.1, 0.0, 0.05, frame)]
    return _model("mirror", parts, WALL)


def box_(rng: np.random.Generator) -> ObjectModel:
    brown = shade(pick(rng, ((0.65, 0.5, 0.32), (0.72, 0.58, 0.4), (0.85, 0.85, 0.82))), rng, 0.04)
    w, d, h = rng.uniform(0.3, 0.6), rng.uniform(0.3, 0.5), rng.uniform(0.25, 0.5)
    parts = [slab(-w / 2, w / 2, -d / 2, d / 2, 0.0, h, brown),
             slab(-0.03, 0.03, -d / 2 - 0.001, d / 2 + 0.001, h - 0.001, h + 0.001, (0.8, 0.75, 0.6, 1.0),
                  collide=False)]
    if rng.random() < 0.35:
        w2, d2 = w * rng.uniform(0.6, 0.9), d * rng.uniform(0.6, 0.9)
        parts.append(slab(-w2 / 2, w2 / 2, -d2 / 2, d2 / 2, h + 0.002, h + 0.002 + rng.uniform(0.2, 0.35),
                          shade(brown[:3], rng, 0.05)))
    return _model("box", parts, FLOOR)


def clothes(rng: np.random.Generator) -> ObjectModel:
    cloth = shade(pick(rng, FABRICS + BRIGHTS), rng)
    if rng.random() < 0.5:
        w, d = rng.uniform(0.45, 0.7), rng.uniform(0.35, 0.55)
        parts = [mesh("clothes_pile", w, d, rng.uniform(0.25, 0.35), cloth),
                 mesh("clothes_pile", w * 0.6, d * 0.6, 0.2, shade(pick(rng, FABRICS + BRIGHTS), rng),
                      pos=(0.05, 0.0, 0.12), euler_deg=(0.0, 0.0, 40.0))]
        return _model("clothes", parts, FLOOR)
    w, h = rng.uniform(0.8, 1.2), rng.uniform(1.5, 1.7)
    metal = METALS[0] + (1.0,)
    parts = [cylinder(0.015, 0.0, h, metal, xy=(-w / 2, 0.0)), cylinder(0.015, 0.0, h, metal, xy=(w / 2, 0.0)),
             Part("cylinder", (0.015, w / 2), (0.0, 0.0, h), metal, (0.0, 90.0, 0.0)),
             slab(-w / 2 - 0.02, -w / 2 + 0.02, -0.25, 0.25, 0.0, 0.03, metal),
             slab(w / 2 - 0.02, w / 2 + 0.02, -0.25, 0.25, 0.0, 0.03, metal)]
    count = int(rng.integers(3, 6))
    for k in range(count):
        x = -w / 2 + 0.12 + k * (w - 0.24) / max(count - 1, 1)
        parts.append(slab(x - 0.03, x + 0.03, -0.22, 0.22, h - rng.uniform(0.6, 1.0), h - 0.03,
                          shade(pick(rng, FABRICS + BRIGHTS), rng)))
    return _model("clothes", parts, WALL)


def microwave(rng: np.random.Generator) -> ObjectModel:
    w, d, h = rng.uniform(0.45, 0.55), rng.uniform(0.35, 0.42), rng.uniform(0.27, 0.32)
    body = shade(pick(rng, WHITES + METALS), rng)
    parts = [slab(-w / 2, w / 2, -d / 2, d / 2, 0.0, h, body),
             slab(-w / 2 + 0.03, w / 2 - 0.15, -d / 2 - 0.005, -d / 2, 0.04, h - 0.04, DARK, collide=False)]
    return _model("microwave", parts, SURFACE)


def lamp(rng: np.random.Generator) -> ObjectModel:
    shade_rgba = shade(pick(rng, WHITES + ((0.9, 0.8, 0.6),)), rng, 0.03)
    metal = shade(pick(rng, METALS + WOODS[:1]), rng)
    if rng.random() < 0.5:
        h, r = rng.uniform(1.45, 1.7), rng.uniform(0.18, 0.25)
        parts = [cylinder(0.15, 0.0, 0.03, metal), cylinder(0.015, 0.03, h - 0.3, metal),
                 mesh("lampshade", 2 * r, 2 * r, 0.32, shade_rgba, pos=(0.0, 0.0, h - 0.32))]
        return _model("lamp", parts, FLOOR)
    h, r = rng.uniform(0.4, 0.55), rng.uniform(0.12, 0.17)
    parts = [mesh("vase_round", 0.16, 0.16, h * 0.35, metal), cylinder(0.01, h * 0.35, h - 0.15, metal),
             mesh("lampshade", 2 * r, 2 * r, 0.2, shade_rgba, pos=(0.0, 0.0, h - 0.2))]
    return _model("lamp", parts, SURFACE)


def trash_can(rng: np.random.Generator) -> ObjectModel:
    colour = shade(pick(rng, METALS + BRIGHTS), rng)
    h = rng.uniform(0.4, 0.65)
    if rng.random() < 0.5:
        r = rng.uniform(0.14, 0.19)
        parts = [cylinder(r, 0.0, h, colour), cylinder(r + 0.01, h, h + 0.03, shade(colour[:3], rng, 0.1))]
    else:
        w, d = rng.uniform(0.28, 0.4), rng.uniform(0.25, 0.32)
        parts = [mesh("bucket", w, d, h, colour), slab(-w / 2, w / 2, -d / 2, d / 2, h, h + 0.03, DARK)]
    return _model("trash_can", parts, FLOOR)


def towel(rng: np.random.Generator) -> ObjectModel:
    cloth = shade(pick(rng, WHITES + FABRICS + BRIGHTS), rng)
    w, h, rail = rng.uniform(0.45, 0.7), rng.uniform(0.6, 0.9), rng.uniform(1.2, 1.4)
    parts = [Part("cylinder", (0.012, w / 2 + 0.08), (0.0, -0.05, rail), METALS[0] + (1.0,), (0.0, 90.0, 0.0)),
             slab(-w / 2, w / 2, -0.07, -0.03, rail - h, rail + 0.02, cloth),
             slab(-w / 2 - 0.1, -w / 2 - 0.08, -0.06, 0.0, rail - 0.02, rail + 0.02, METALS[0] + (1.0,)),
             slab(w / 2 + 0.08, w / 2 + 0.1, -0.06, 0.0, rail - 0.02, rail + 0.02, METALS[0] + (1.0,))]
    return _model("towel", parts, HUNG)


def pillow(rng: np.random.Generator) -> ObjectModel:
    w, d, h = rng.uniform(0.45, 0.65), rng.uniform(0.3, 0.45), rng.uniform(0.12, 0.18)
    cloth = shade(pick(rng, WHITES + FABRICS + BRIGHTS), rng)
    if rng.random() < 0.6:
        return _model("pillow", [Part("ellipsoid", (w / 2, d / 2, h / 2), (0.0, 0.0, h / 2), cloth)], SURFACE)
    return _model("pillow", [Part("ellipsoid", (w / 2, w / 2, 0.09), (0.0, 0.0, 0.09), cloth)], FLOOR)


def picture(rng: np.random.Generator) -> ObjectModel:
    w, h, base = rng.uniform(0.5, 1.0), rng.uniform(0.4, 0.8), rng.uniform(1.2, 1.45)
    frame = shade(pick(rng, WOODS + METALS[2:] + WHITES[:1]), rng)
    parts = [slab(-w / 2, w / 2, 0.0, 0.03, base, base + h, frame),
             slab(-w / 2 + 0.04, w / 2 - 0.04, -0.002, 0.0, base + 0.04, base + h / 2, shade(pick(rng, BRIGHTS), rng),
                  collide=False),
             slab(-w / 2 + 0.04, w / 2 - 0.04, -0.002, 0.0, base + h / 2, base + h - 0.04,
                  shade(pick(rng, FABRICS), rng), collide=False)]
    return _model("picture", parts, HUNG)


def rug(rng: np.random.Generator) -> ObjectModel:
    w, d = rng.uniform(1.4, 2.4), rng.uniform(1.0, 1.7)
    colour = shade(pick(rng, FABRICS + BRIGHTS), rng)
    border = shade(np.asarray(colour[:3]) * 0.6, rng, 0.02)
    parts = [slab(-w / 2, w / 2, -d / 2, d / 2, 0.004, 0.012, border, collide=False),
             slab(-w / 2 + 0.1, w / 2 - 0.1, -d / 2 + 0.1, d / 2 - 0.1, 0.012, 0.013, colour, collide=False)]
    return _model("rug", parts, FLAT)


def laptop(rng: np.random.Generator) -> ObjectModel:
    w, d = rng.uniform(0.33, 0.4), rng.uniform(0.23, 0.27)
    body = shade(pick(rng, METALS), rng, 0.03)
    tilt = rng.uniform(95.0, 115.0)
    lid = 0.24
    dy, dz = np.cos(np.radians(tilt)) * lid / 2, np.sin(np.radians(tilt)) * lid / 2
    parts = [slab(-w / 2, w / 2, -d / 2, d / 2, 0.0, 0.02, body),
             box((w / 2, 0.006, lid / 2), (0.0, d / 2 - dy, 0.02 + dz), body, True, (tilt - 90.0, 0.0, 0.0))]
    return _model("laptop", parts, SURFACE)


def backpack(rng: np.random.Generator) -> ObjectModel:
    w, d, h = rng.uniform(0.28, 0.35), rng.uniform(0.18, 0.25), rng.uniform(0.4, 0.5)
    cloth = shade(pick(rng, FABRICS + BRIGHTS), rng)
    parts = [mesh("rounded_box", w, d, h, cloth),
             slab(-w / 2 + 0.05, w / 2 - 0.05, -d / 2 - 0.05, -d / 2 + 0.02, 0.06, h * 0.5, shade(cloth[:3], rng, 0.1))]
    return _model("backpack", parts, FLOOR)


def vase(rng: np.random.Generator) -> ObjectModel:
    colour = shade(pick(rng, BRIGHTS + WHITES + ((0.2, 0.3, 0.5),)), rng)
    if rng.random() < 0.5:
        h, r = rng.uniform(0.5, 0.8), rng.uniform(0.13, 0.2)
        return _model("vase", [mesh("vase_tall", 2 * r, 2 * r, h, colour)], FLOOR)
    h, r = rng.uniform(0.28, 0.4), rng.uniform(0.09, 0.13)
    return _model("vase", [mesh("vase_round", 2 * r, 2 * r, h, colour)], SURFACE)


def suitcase(rng: np.random.Generator) -> ObjectModel:
    w, d, h = rng.uniform(0.4, 0.5), rng.uniform(0.22, 0.28), rng.uniform(0.55, 0.72)
    shell = shade(pick(rng, BRIGHTS + METALS), rng)
    parts = [slab(-w / 2, w / 2, -d / 2, d / 2, 0.05, h, shell),
             slab(-0.12, 0.12, d / 2 - 0.04, d / 2 - 0.02, h, h + 0.25, DARK),
             cylinder(0.03, 0.0, 0.05, DARK, xy=(-w / 2 + 0.05, 0.0)),
             cylinder(0.03, 0.0, 0.05, DARK, xy=(w / 2 - 0.05, 0.0))]
    return _model("suitcase", parts, FLOOR)


def basket(rng: np.random.Generator) -> ObjectModel:
    r, h = rng.uniform(0.17, 0.25), rng.uniform(0.28, 0.45)
    wicker = shade(pick(rng, ((0.72, 0.58, 0.35), (0.6, 0.45, 0.28), (0.85, 0.8, 0.7))), rng, 0.04)
    parts = [mesh("basket", 2 * r, 2 * r, h, wicker)]
    if rng.random() < 0.5:
        parts.append(Part("capsule", (0.012, r * 0.9), (0.0, 0.0, h + 0.12), wicker, (0.0, 90.0, 0.0)))
    return _model("basket", parts, FLOOR)


def fan(rng: np.random.Generator) -> ObjectModel:
    h, r = rng.uniform(1.0, 1.3), rng.uniform(0.2, 0.25)
    colour = shade(pick(rng, WHITES + METALS), rng)
    parts = [cylinder(0.17, 0.0, 0.04, colour), cylinder(0.02, 0.04, h - 0.1, colour),
             Part("cylinder", (0.08, 0.07), (0.0, 0.02, h), colour, (90.0, 0.0, 0.0)),
             mesh("fan_blades", 2 * r, 2 * r, 0.03, (0.8, 0.85, 0.9, 1.0), pos=(0.0, -0.06, h),
                  euler_deg=(90.0, 0.0, 0.0))]
    return _model("fan", parts, FLOOR)


def printer(rng: np.random.Generator) -> ObjectModel:
    w, d, h = rng.uniform(0.4, 0.5), rng.uniform(0.35, 0.45), rng.uniform(0.25, 0.35)
    body = shade(pick(rng, WHITES + METALS[1:]), rng, 0.03)
    parts = [slab(-w / 2, w / 2, -d / 2, d / 2, 0.0, h, body),
             slab(-w / 2 + 0.06, w / 2 - 0.06, -d / 2 - 0.08, -d / 2, h * 0.35, h * 0.4, body),
             slab(-w / 2 + 0.08, w / 2 - 0.08, d / 2 - 0.2, d / 2 - 0.05, h, h + 0.001, (0.2, 0.2, 0.22, 1.0),
                  collide=False)]
    return _model("printer", parts, SURFACE if rng.random() < 0.6 else FLOOR)


def bucket(rng: np.random.Generator) -> ObjectModel:
    r, h = rng.uniform(0.14, 0.18), rng.uniform(0.28, 0.36)
    colour = shade(pick(rng, BRIGHTS + METALS), rng)
    parts = [mesh("bucket", 2 * r, 2 * r, h, colour),
             Part("capsule", (0.006, r), (0.0, 0.0, h + 0.06), METALS[1] + (1.0,), (0.0, 90.0, 0.0))]
    return _model("bucket", parts, FLOOR)


def globe(rng: np.random.Generator) -> ObjectModel:
    sea = shade(pick(rng, ((0.15, 0.35, 0.65), (0.25, 0.45, 0.6), (0.6, 0.55, 0.4))), rng)
    wood = shade(pick(rng, WOODS + METALS), rng)
    if rng.random() < 0.5:
        r = rng.uniform(0.2, 0.26)
        h = rng.uniform(0.55, 0.65)
        parts = [cylinder(0.2, 0.0, 0.04, wood), cylinder(0.025, 0.04, h, wood),
                 mesh("globe", 2 * r, 2 * r, 2 * r, sea, pos=(0.0, 0.0, h))]
        return _model("globe", parts, FLOOR)
    r = rng.uniform(0.13, 0.16)
    parts = [cylinder(0.09, 0.0, 0.02, wood), cylinder(0.012, 0.02, 0.08, wood),
             mesh("globe", 2 * r, 2 * r, 2 * r, sea, pos=(0.0, 0.0, 0.08))]
    return _model("globe", parts, SURFACE)


def guitar(rng: np.random.Generator) -> ObjectModel:
    length = rng.uniform(0.95, 1.05)
    body_len = length * 0.48
    wood = shade(pick(rng, WOODS + ((0.7, 0.15, 0.1), (0.1, 0.1, 0.1))), rng)
    stand = METALS[2] + (1.0,)
    parts = [mesh("guitar_body", body_len * 0.75, body_len, 0.1, wood, pos=(0.0, -0.05, 0.12 + body_len / 2),
                  euler_deg=(90.0, 0.0, 0.0)),
             slab(-0.025, 0.025, -0.04, -0.01, 0.12 + body_len, 0.12 + length, shade(pick(rng, WOODS), rng)),
             slab(-0.2, 0.2, -0.18, 0.12, 0.0, 0.03, stand), slab(-0.015, 0.015, 0.0, 0.03, 0.03, 0.7, stand)]
    return _model("guitar", parts, FLOOR)


def teddy_bear(rng: np.random.Generator) -> ObjectModel:
    s = rng.uniform(0.9, 1.3)
    fur = shade(pick(rng, ((0.55, 0.38, 0.22), (0.8, 0.7, 0.55), (0.9, 0.9, 0.88), (0.4, 0.25, 0.15))), rng)
    parts = [Part("ellipsoid", (0.13 * s, 0.11 * s, 0.15 * s), (0.0, 0.0, 0.15 * s), fur),
             Part("sphere", (0.1 * s,), (0.0, -0.01 * s, 0.38 * s), fur),
             Part("sphere", (0.04 * s,), (-0.07 * s, 0.0, 0.47 * s), fur),
             Part("sphere", (0.04 * s,), (0.07 * s, 0.0, 0.47 * s), fur),
             Part("capsule", (0.04 * s, 0.06 * s), (-0.07 * s, -0.13 * s, 0.04 * s), fur, (90.0, 0.0, 0.0)),
             Part("capsule", (0.04 * s, 0.06 * s), (0.07 * s, -0.13 * s, 0.04 * s), fur, (90.0, 0.0, 0.0)),
             Part("sphere", (0.03 * s,), (0.0, -0.1 * s, 0.36 * s), (0.2, 0.12, 0.08, 1.0))]
    return _model("teddy_bear", parts, SURFACE if rng.random() < 0.4 else FLOOR)


def kettle(rng: np.random.Generator) -> ObjectModel:
    r, h = rng.uniform(0.1, 0.12), rng.uniform(0.24, 0.28)
    colour = shade(pick(rng, METALS + WHITES + BRIGHTS[:2]), rng)
    parts = [cylinder(r + 0.01, 0.0, 0.02, DARK), mesh("kettle", 2 * r, 2 * r, h - 0.02, colour, pos=(0.0, 0.0, 0.02)),
             slab(-0.015, 0.015, r * 0.6, r + 0.05, h * 0.35, h * 0.9, DARK),
             Part("capsule", (0.015, 0.05), (0.0, -r - 0.02, h * 0.65), colour, (45.0, 0.0, 0.0))]
    return _model("kettle", parts, SURFACE)


BUILDERS = {
    "tv": tv, "plant": plant, "mirror": mirror, "box": box_, "clothes": clothes, "microwave": microwave,
    "lamp": lamp, "trash_can": trash_can, "towel": towel, "pillow": pillow, "picture": picture, "rug": rug,
    "laptop": laptop, "backpack": backpack, "vase": vase, "suitcase": suitcase, "basket": basket, "fan": fan,
    "printer": printer, "bucket": bucket, "globe": globe, "guitar": guitar, "teddy_bear": teddy_bear,
    "kettle": kettle,
}
