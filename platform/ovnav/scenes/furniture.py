"""Builders of the large furniture categories (see ``ovnav.scenes.objects`` for the object frame).

Each builder draws a shape variant, a realistic size (metres) and colours from ``rng``.
"""

import numpy as np

from ovnav.scenes.objects import (DARK, FABRICS, METALS, WALL, FLOOR, WHITES, WOODS, ObjectModel, Part,
                                  cylinder, legs, mesh, pick, shade, slab)
from ovnav.scenes.vocabulary import by_key


def _model(key: str, parts, placement: str, surface_z_m: float | None = None, surface_rect=None) -> ObjectModel:
    return ObjectModel(by_key(key), tuple(parts), placement, surface_z_m, surface_rect)


def chair(rng: np.random.Generator) -> ObjectModel:
    w, d, seat, top = rng.uniform(0.42, 0.5), rng.uniform(0.42, 0.5), rng.uniform(0.44, 0.48), rng.uniform(0.85, 0.95)
    colour = shade(pick(rng, WOODS + METALS), rng)
    parts = [slab(-w / 2, w / 2, -d / 2, d / 2, seat - 0.04, seat, shade(pick(rng, FABRICS + WOODS), rng)),
             slab(-w / 2, w / 2, d / 2 - 0.04, d / 2, seat, top, colour)]
    if rng.random() < 0.7:
        parts += legs(w / 2, d / 2, seat - 0.04, 0.04, colour)
    else:
        parts += [cylinder(0.03, 0.06, seat - 0.04, colour), cylinder(min(w, d) / 2, 0.0, 0.06, colour)]
    return _model("chair", parts, FLOOR)


def sofa(rng: np.random.Generator) -> ObjectModel:
    w, d, h = rng.uniform(1.6, 2.2), rng.uniform(0.85, 0.95), rng.uniform(0.8, 0.9)
    seat, arm = rng.uniform(0.42, 0.46), rng.uniform(0.12, 0.2)
    fabric = shade(pick(rng, FABRICS), rng)
    cushion = shade(np.asarray(fabric[:3]) * 1.1, rng, 0.03)
    parts = [slab(-w / 2, w / 2, -d / 2, d / 2, 0.08, seat - 0.1, fabric),
             slab(-w / 2, w / 2, d / 2 - 0.22, d / 2, seat - 0.1, h, fabric),
             slab(-w / 2, -w / 2 + arm, -d / 2, d / 2 - 0.22, seat - 0.1, seat + 0.2, fabric),
             slab(w / 2 - arm, w / 2, -d / 2, d / 2 - 0.22, seat - 0.1, seat + 0.2, fabric)]
    seats = 2 if w < 1.9 else 3
    inner = (w - 2 * arm) / seats
    for k in range(seats):
        x0 = -w / 2 + arm + k * inner
        parts.append(slab(x0 + 0.005, x0 + inner - 0.005, -d / 2 + 0.02, d / 2 - 0.22, seat - 0.1, seat, cushion))
    parts += legs(w / 2 - 0.05, d / 2 - 0.05, 0.08, 0.05, DARK)
    return _model("sofa", parts, WALL, surface_z_m=seat, surface_rect=(-w / 2 + arm, w / 2 - arm, -d / 2 + 0.02,
                                                                      d / 2 - 0.22))


def armchair(rng: np.random.Generator) -> ObjectModel:
    w, d, h, seat = rng.uniform(0.75, 0.9), rng.uniform(0.75, 0.9), rng.uniform(0.8, 0.95), rng.uniform(0.42, 0.46)
    fabric = shade(pick(rng, FABRICS), rng)
    arm = 0.14
    parts = [slab(-w / 2, w / 2, -d / 2, d / 2, 0.1, seat, fabric),
             slab(-w / 2, w / 2, d / 2 - 0.2, d / 2, seat, h, fabric),
             slab(-w / 2, -w / 2 + arm, -d / 2, d / 2 - 0.2, seat, seat + 0.2, fabric),
             slab(w / 2 - arm, w / 2, -d / 2, d / 2 - 0.2, seat, seat + 0.2, fabric)]
    parts += legs(w / 2 - 0.04, d / 2 - 0.04, 0.1, 0.05, shade(pick(rng, WOODS), rng))
    return _model("armchair", parts, FLOOR)


def bed(rng: np.random.Generator) -> ObjectModel:
    w, length = pick(rng, (0.95, 1.4, 1.6, 1.8)), rng.uniform(2.0, 2.15)
    frame, mattress = rng.uniform(0.25, 0.32), rng.uniform(0.18, 0.24)
    wood = shade(pick(rng, WOODS), rng)
    linen = shade(pick(rng, WHITES + FABRICS), rng)
    top = frame + mattress
    parts = [slab(-w / 2, w / 2, -length / 2, length / 2, 0.0, frame, wood),
             slab(-w / 2 + 0.02, w / 2 - 0.02, -length / 2 + 0.02, length / 2 - 0.06, frame, top, linen),
             slab(-w / 2, w / 2, length / 2 - 0.06, length / 2, 0.0, rng.uniform(0.9, 1.15), wood)]
    if rng.random() < 0.5:
        parts.append(slab(-w / 2, w / 2, -length / 2, -length / 2 + 0.05, 0.0, top + 0.05, wood))
    return _model("bed", parts, WALL, surface_z_m=top, surface_rect=(-w / 2 + 0.02, w / 2 - 0.02, -length / 2 + 0.06,
                                                                     length / 2 - 0.06))


def table(rng: np.random.Generator) -> ObjectModel:
    wood = shade(pick(rng, WOODS + WHITES), rng)
    height = rng.uniform(0.73, 0.77)
    if rng.random() < 0.65:
        w, d = rng.uniform(1.2, 1.8), rng.uniform(0.75, 0.95)
        parts = [slab(-w / 2, w / 2, -d / 2, d / 2, height - 0.04, height, wood)]
        parts += legs(w / 2 - 0.04, d / 2 - 0.04, height - 0.04, 0.06, wood)
    else:
        radius = rng.uniform(0.45, 0.6)
        parts = [cylinder(radius, height - 0.04, height, wood), cylinder(0.05, 0.04, height - 0.04, wood),
                 cylinder(0.3, 0.0, 0.04, wood)]
        inner = radius / np.sqrt(2)
        return _model("table", parts, FLOOR, surface_z_m=height, surface_rect=(-inner, inner, -inner, inner))
    return _model("table", parts, FLOOR, surface_z_m=height)


def desk(rng: np.random.Generator) -> ObjectModel:
    w, d, height = rng.uniform(1.0, 1.6), rng.uniform(0.6, 0.75), rng.uniform(0.73, 0.76)
    colour = shade(pick(rng, WOODS + WHITES), rng)
    parts = [slab(-w / 2, w / 2, -d / 2, d / 2, height - 0.03, height, colour)]
    if rng.random() < 0.5:
        parts += [slab(-w / 2, -w / 2 + 0.03, -d / 2, d / 2, 0.0, height - 0.03, colour),
                  slab(w / 2 - 0.03, w / 2, -d / 2, d / 2, 0.0, height - 0.03, colour)]
    else:
        parts += [slab(w / 2 - 0.42, w / 2, -d / 2, d / 2, 0.0, height - 0.03, colour)]
        parts += legs(w / 2, d / 2, height - 0.03, 0.04, colour)[:2]
    parts.append(slab(-w / 2 + 0.03, w / 2 - 0.03, d / 2 - 0.02, d / 2, 0.35, height - 0.03, colour))
    return _model("desk", parts, WALL, surface_z_m=height, surface_rect=(-w / 2, w / 2, -d / 2, d / 2))


def nightstand(rng: np.random.Generator) -> ObjectModel:
    w, d, h = rng.uniform(0.4, 0.5), rng.uniform(0.35, 0.42), rng.uniform(0.5, 0.6)
    wood = shade(pick(rng, WOODS + WHITES), rng)
    parts = [slab(-w / 2, w / 2, -d / 2, d / 2, 0.05, h, wood),
             slab(-w / 2 + 0.03, w / 2 - 0.03, -d / 2 - 0.01, -d / 2, h - 0.18, h - 0.04,
                  shade(np.asarray(wood[:3]) * 0.8, rng, 0.02), collide=False)]
    parts += legs(w / 2, d / 2, 0.05, 0.04, wood)
    return _model("nightstand", parts, WALL, surface_z_m=h, surface_rect=(-w / 2, w / 2, -d / 2, d / 2))


def _drawer_front(w: float, d: float, h: float, rows: int, colour, rng) -> list:
    face = shade(np.asarray(colour[:3]) * 0.85, rng, 0.02)
    step = (h - 0.12) / rows
    return [slab(-w / 2 + 0.03, w / 2 - 0.03, -d / 2 - 0.01, -d / 2, 0.1 + k * step + 0.01, 0.1 + (k + 1) * step - 0.01,
                 face, collide=False) for k in range(rows)]


def dresser(rng: np.random.Generator) -> ObjectModel:
    w, d, h = rng.uniform(0.8, 1.4), rng.uniform(0.45, 0.52), rng.uniform(0.8, 1.1)
    wood = shade(pick(rng, WOODS + WHITES), rng)
    parts = [slab(-w / 2, w / 2, -d / 2, d / 2, 0.06, h, wood)] + legs(w / 2, d / 2, 0.06, 0.05, wood)
    parts += _drawer_front(w, d, h, int(rng.integers(3, 5)), wood, rng)
    return _model("dresser", parts, WALL, surface_z_m=h, surface_rect=(-w / 2, w / 2, -d / 2, d / 2))


def cabinet(rng: np.random.Generator) -> ObjectModel:
    tall = rng.random() < 0.5
    w, d = rng.uniform(0.6, 1.2), rng.uniform(0.4, 0.6)
    h = rng.uniform(1.7, 2.0) if tall else rng.uniform(0.75, 0.95)
    wood = shade(pick(rng, WOODS + WHITES + METALS[:1]), rng)
    line = shade(np.asarray(wood[:3]) * 0.6, rng, 0.02)
    parts = [slab(-w / 2, w / 2, -d / 2, d / 2, 0.0, h, wood),
             slab(-0.005, 0.005, -d / 2 - 0.005, -d / 2, 0.05, h - 0.05, line, collide=False),
             slab(-0.06, -0.03, -d / 2 - 0.025, -d / 2, h * 0.45, h * 0.55, METALS[0] + (1.0,), collide=False),
             slab(0.03, 0.06, -d / 2 - 0.025, -d / 2, h * 0.45, h * 0.55, METALS[0] + (1.0,), collide=False)]
    return _model("cabinet", parts, WALL, None if tall else h, None if tall else (-w / 2, w / 2, -d / 2, d / 2))


def kitchen_counter(rng: np.random.Generator) -> ObjectModel:
    w, d, h = rng.uniform(1.2, 2.4), rng.uniform(0.6, 0.65), rng.uniform(0.88, 0.92)
    body = shade(pick(rng, WHITES + WOODS), rng)
    top = shade(pick(rng, ((0.1, 0.1, 0.1), (0.8, 0.78, 0.74), (0.45, 0.4, 0.36))), rng)
    parts = [slab(-w / 2, w / 2, -d / 2 + 0.03, d / 2, 0.1, h - 0.04, body),
             slab(-w / 2, w / 2, -d / 2 + 0.06, d / 2, 0.0, 0.1, DARK),
             slab(-w / 2, w / 2, -d / 2, d / 2, h - 0.04, h, top)]
    doors = max(2, int(w / 0.6))
    for k in range(1, doors):
        x = -w / 2 + k * w / doors
        parts.append(slab(x - 0.004, x + 0.004, -d / 2 + 0.02, -d / 2 + 0.03, 0.12, h - 0.06, DARK, collide=False))
    return _model("kitchen_counter", parts, WALL, surface_z_m=h, surface_rect=(-w / 2, w / 2, -d / 2, d / 2))


def refrigerator(rng: np.random.Generator) -> ObjectModel:
    w, d, h = rng.uniform(0.6, 0.8), rng.uniform(0.62, 0.7), rng.uniform(1.7, 1.9)
    body = shade(pick(rng, WHITES + METALS[:2]), rng)
    split = h * rng.uniform(0.55, 0.68)
    parts = [slab(-w / 2, w / 2, -d / 2 + 0.02, d / 2, 0.0, h, body),
             slab(-w / 2, w / 2, -d / 2, -d / 2 + 0.02, 0.02, split - 0.01, body),
             slab(-w / 2, w / 2, -d / 2, -d / 2 + 0.02, split + 0.01, h - 0.01, body),
             slab(w / 2 - 0.08, w / 2 - 0.05, -d / 2 - 0.04, -d / 2, split - 0.45, split - 0.1, METALS[1] + (1.0,),
                  collide=False)]
    return _model("refrigerator", parts, WALL)


def oven(rng: np.random.Generator) -> ObjectModel:
    w, d, h = pick(rng, (0.6, 0.6, 0.9)), rng.uniform(0.6, 0.64), rng.uniform(0.88, 0.92)
    body = shade(pick(rng, WHITES + METALS[:2]), rng)
    parts = [slab(-w / 2, w / 2, -d / 2, d / 2, 0.0, h, body),
             slab(-w / 2 + 0.06, w / 2 - 0.06, -d / 2 - 0.01, -d / 2, 0.15, h - 0.25, DARK, collide=False),
             slab(-w / 2 + 0.02, w / 2 - 0.02, -d / 2 + 0.02, d / 2 - 0.02, h, h + 0.01, DARK)]
    parts += [cylinder(0.09, h + 0.01, h + 0.02, METALS[2] + (1.0,), xy=(sx * w / 4, sy * d / 4), collide=False)
              for sx in (-1, 1) for sy in (-1, 1)]
    return _model("oven", parts, WALL)


def washing_machine(rng: np.random.Generator) -> ObjectModel:
    w, d, h = 0.6, rng.uniform(0.55, 0.62), rng.uniform(0.84, 0.88)
    body = shade(pick(rng, WHITES), rng, 0.03)
    door = Part("cylinder", (0.2, 0.012), (0.0, -d / 2 - 0.012, h * 0.45), (0.7, 0.72, 0.75, 1.0), (90.0, 0.0, 0.0),
                collide=False)
    parts = [slab(-w / 2, w / 2, -d / 2, d / 2, 0.0, h, body), door,
             slab(-w / 2 + 0.04, w / 2 - 0.04, -d / 2 - 0.01, -d / 2, h - 0.12, h - 0.03, METALS[1] + (1.0,),
                  collide=False)]
    return _model("washing_machine", parts, WALL)


def toilet(rng: np.random.Generator) -> ObjectModel:
    w, length, seat = rng.uniform(0.36, 0.42), rng.uniform(0.65, 0.72), rng.uniform(0.4, 0.44)
    white = shade(pick(rng, WHITES), rng, 0.02)
    tank_d = 0.2
    parts = [mesh("toilet_bowl", w, length - tank_d, seat, white, pos=(0.0, -tank_d / 2, 0.0)),
             slab(-w / 2 - 0.03, w / 2 + 0.03, length / 2 - tank_d, length / 2, 0.3, rng.uniform(0.75, 0.82), white)]
    return _model("toilet", parts, WALL)


def sink(rng: np.random.Generator) -> ObjectModel:
    w, d, h = rng.uniform(0.5, 0.8), rng.uniform(0.42, 0.52), rng.uniform(0.82, 0.88)
    white = shade(pick(rng, WHITES), rng, 0.02)
    parts = [slab(-w / 2, w / 2, -d / 2, d / 2, h - 0.16, h, white),
             slab(-w / 2 + 0.06, w / 2 - 0.06, -d / 2 + 0.06, d / 2 - 0.1, h - 0.005, h + 0.002,
                  (0.55, 0.6, 0.65, 1.0), collide=False),
             cylinder(0.02, h, h + 0.2, METALS[0] + (1.0,), xy=(0.0, d / 2 - 0.05))]
    if rng.random() < 0.5:
        parts.append(cylinder(0.09, 0.0, h - 0.16, white, xy=(0.0, 0.05)))
    else:
        parts.append(slab(-w / 2 + 0.02, w / 2 - 0.02, -d / 2 + 0.03, d / 2, 0.0, h - 0.16,
                          shade(pick(rng, WOODS + WHITES), rng)))
    return _model("sink", parts, WALL)


def bathtub(rng: np.random.Generator) -> ObjectModel:
    w, d, h = rng.uniform(1.5, 1.75), rng.uniform(0.7, 0.8), rng.uniform(0.55, 0.6)
    white = shade(pick(rng, WHITES), rng, 0.02)
    t = 0.06
    parts = [slab(-w / 2, w / 2, -d / 2, d / 2, 0.0, 0.12, white),
             slab(-w / 2, w / 2, -d / 2, -d / 2 + t, 0.12, h, white),
             slab(-w / 2, w / 2, d / 2 - t, d / 2, 0.12, h, white),
             slab(-w / 2, -w / 2 + t, -d / 2 + t, d / 2 - t, 0.12, h, white),
             slab(w / 2 - t, w / 2, -d / 2 + t, d / 2 - t, 0.12, h, white)]
    return _model("bathtub", parts, WALL)


def shower(rng: np.random.Generator) -> ObjectModel:
    side = rng.uniform(0.85, 1.0)
    h = rng.uniform(1.95, 2.05)
    glass = (0.75, 0.85, 0.9, 0.35)
    metal = METALS[0] + (1.0,)
    parts = [slab(-side / 2, side / 2, -side / 2, side / 2, 0.0, 0.08, shade(pick(rng, WHITES), rng, 0.02)),
             slab(-side / 2, side / 2, -side / 2, -side / 2 + 0.01, 0.08, h, glass),
             slab(-side / 2, -side / 2 + 0.01, -side / 2 + 0.01, side / 2, 0.08, h, glass),
             cylinder(0.015, 0.9, h - 0.05, metal, xy=(0.0, side / 2 - 0.04)),
             cylinder(0.1, h - 0.1, h - 0.08, metal, xy=(0.0, side / 2 - 0.14))]
    return _model("shower", parts, WALL)


def bookshelf(rng: np.random.Generator) -> ObjectModel:
    w, d, h = rng.uniform(0.8, 1.2), rng.uniform(0.3, 0.36), rng.uniform(1.6, 2.0)
    wood = shade(pick(rng, WOODS + WHITES), rng)
    shelves = int(rng.integers(4, 6))
    parts = [slab(-w / 2, -w / 2 + 0.025, -d / 2, d / 2, 0.0, h, wood),
             slab(w / 2 - 0.025, w / 2, -d / 2, d / 2, 0.0, h, wood),
             slab(-w / 2 + 0.025, w / 2 - 0.025, d / 2 - 0.01, d / 2, 0.0, h, wood)]
    step = (h - 0.05) / shelves
    for k in range(shelves + 1):
        z = k * step
        parts.append(slab(-w / 2 + 0.025, w / 2 - 0.025, -d / 2, d / 2 - 0.01, z, z + 0.025, wood))
        if k < shelves and rng.random() < 0.8:
            fill = rng.uniform(0.4, 0.95) * (w - 0.07)
            x0 = -w / 2 + 0.035 + rng.uniform(0, w - 0.07 - fill)
            parts.append(slab(x0, x0 + fill, -d / 2 + 0.04, d / 2 - 0.02, z + 0.026,
                              z + 0.026 + min(step - 0.06, rng.uniform(0.18, 0.28)), shade(pick(rng, FABRICS), rng)))
    return _model("bookshelf", parts, WALL)


def stool(rng: np.random.Generator) -> ObjectModel:
    colour = shade(pick(rng, WOODS + METALS), rng)
    if rng.random() < 0.5:
        h, r = rng.uniform(0.65, 0.78), rng.uniform(0.17, 0.2)
        parts = [cylinder(r, h - 0.05, h, shade(pick(rng, FABRICS), rng)), cylinder(0.03, 0.03, h - 0.05, colour),
                 cylinder(0.2, 0.0, 0.03, colour), cylinder(0.16, 0.28, 0.3, colour)]
    else:
        h, s = rng.uniform(0.44, 0.5), rng.uniform(0.34, 0.4)
        parts = [slab(-s / 2, s / 2, -s / 2, s / 2, h - 0.04, h, colour)] + legs(s / 2, s / 2, h - 0.04, 0.04, colour)
    return _model("stool", parts, FLOOR)


def bench(rng: np.random.Generator) -> ObjectModel:
    w, d, h = rng.uniform(1.0, 1.6), rng.uniform(0.35, 0.45), rng.uniform(0.44, 0.48)
    wood = shade(pick(rng, WOODS), rng)
    parts = [slab(-w / 2, w / 2, -d / 2, d / 2, h - 0.05, h, wood),
             slab(-w / 2 + 0.05, -w / 2 + 0.1, -d / 2 + 0.03, d / 2 - 0.03, 0.0, h - 0.05, wood),
             slab(w / 2 - 0.1, w / 2 - 0.05, -d / 2 + 0.03, d / 2 - 0.03, 0.0, h - 0.05, wood)]
    return _model("bench", parts, WALL, surface_z_m=h, surface_rect=(-w / 2, w / 2, -d / 2, d / 2))


def fireplace(rng: np.random.Generator) -> ObjectModel:
    w, d, h = rng.uniform(1.2, 1.6), rng.uniform(0.4, 0.5), rng.uniform(1.0, 1.2)
    stone = shade(pick(rng, ((0.6, 0.55, 0.5), (0.85, 0.83, 0.8), (0.45, 0.3, 0.25))), rng)
    opening = min(0.8, w - 0.4)
    parts = [slab(-w / 2, -opening / 2, -d / 2, d / 2, 0.0, h - 0.08, stone),
             slab(opening / 2, w / 2, -d / 2, d / 2, 0.0, h - 0.08, stone),
             slab(-opening / 2, opening / 2, -d / 2, d / 2, 0.65, h - 0.08, stone),
             slab(-opening / 2, opening / 2, -d / 2 + 0.15, d / 2, 0.0, 0.65, DARK),
             slab(-w / 2 - 0.05, w / 2 + 0.05, -d / 2 - 0.06, d / 2, h - 0.08, h, shade(pick(rng, WOODS), rng)),
             slab(-opening / 2 + 0.1, opening / 2 - 0.1, -d / 2 + 0.2, d / 2 - 0.1, 0.0, 0.12, (0.9, 0.35, 0.05, 1.0))]
    return _model("fireplace", parts, WALL)


def piano(rng: np.random.Generator) -> ObjectModel:
    w, d, h = rng.uniform(1.4, 1.55), rng.uniform(0.55, 0.62), rng.uniform(1.1, 1.3)
    body = shade(pick(rng, ((0.04, 0.04, 0.05), (0.35, 0.2, 0.12), (0.92, 0.92, 0.9))), rng, 0.02)
    parts = [slab(-w / 2, w / 2, -d / 2 + 0.28, d / 2, 0.0, h, body),
             slab(-w / 2, w / 2, -d / 2 + 0.05, -d / 2 + 0.28, 0.62, 0.72, body),
             slab(-w / 2 + 0.05, w / 2 - 0.05, -d / 2 + 0.06, -d / 2 + 0.22, 0.72, 0.74, (0.95, 0.95, 0.93, 1.0),
                  collide=False),
             slab(-w / 2, -w / 2 + 0.05, -d / 2, -d / 2 + 0.28, 0.0, 0.72, body),
             slab(w / 2 - 0.05, w / 2, -d / 2, -d / 2 + 0.28, 0.0, 0.72, body)]
    return _model("piano", parts, WALL)


def shoe_rack(rng: np.random.Generator) -> ObjectModel:
    w, d, h = rng.uniform(0.6, 1.0), rng.uniform(0.28, 0.34), rng.uniform(0.5, 0.9)
    wood = shade(pick(rng, WOODS + METALS), rng)
    tiers = 2 if h < 0.7 else 3
    parts = [slab(-w / 2, -w / 2 + 0.02, -d / 2, d / 2, 0.0, h, wood),
             slab(w / 2 - 0.02, w / 2, -d / 2, d / 2, 0.0, h, wood)]
    step = h / tiers
    for k in range(tiers):
        z = 0.03 + k * step
        parts.append(slab(-w / 2 + 0.02, w / 2 - 0.02, -d / 2, d / 2, z, z + 0.02, wood))
        parts.append(slab(-w / 2 + 0.06, -w / 2 + 0.06 + rng.uniform(0.2, w - 0.15), -d / 2 + 0.02, d / 2 - 0.02,
                          z + 0.021, z + 0.021 + min(0.12, step - 0.05), shade(pick(rng, FABRICS), rng)))
    return _model("shoe_rack", parts, WALL)


def radiator(rng: np.random.Generator) -> ObjectModel:
    w, h = rng.uniform(0.6, 1.2), rng.uniform(0.5, 0.7)
    white = shade(pick(rng, WHITES), rng, 0.02)
    parts = [slab(-w / 2, w / 2, -0.05, 0.05, 0.12, 0.12 + h, white),
             slab(-w / 2 + 0.05, -w / 2 + 0.08, -0.04, 0.04, 0.0, 0.12, white),
             slab(w / 2 - 0.08, w / 2 - 0.05, -0.04, 0.04, 0.0, 0.12, white)]
    fins = int(w / 0.1)
    parts += [slab(-w / 2 + (k + 0.45) * w / fins, -w / 2 + (k + 0.55) * w / fins, -0.056, -0.05, 0.14, 0.1 + h,
                   shade(np.asarray(white[:3]) * 0.85, rng, 0.0), collide=False) for k in range(0, fins, 2)]
    return _model("radiator", parts, WALL)


BUILDERS = {
    "chair": chair, "sofa": sofa, "armchair": armchair, "bed": bed, "table": table, "desk": desk,
    "nightstand": nightstand, "dresser": dresser, "cabinet": cabinet, "kitchen_counter": kitchen_counter,
    "refrigerator": refrigerator, "oven": oven, "washing_machine": washing_machine, "toilet": toilet, "sink": sink,
    "bathtub": bathtub, "shower": shower, "bookshelf": bookshelf, "stool": stool, "bench": bench,
    "fireplace": fireplace, "piano": piano, "shoe_rack": shoe_rack, "radiator": radiator,
}
