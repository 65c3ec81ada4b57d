"""What goes into each kind of room, and furnishing a floor plan with the placer.

A room plan is a list of ``(category key, probability, relation)``: each entry is drawn with its
probability, built by the object library and placed by its placement kind. Relations: ``beside``
(against the wall next to the previous object of the given key), ``seats`` (2-4 chairs around the
table just placed), ``seat`` (a chair in front of the desk just placed).
"""

import numpy as np

from ovnav.scenes.layout import FloorPlan
from ovnav.scenes.objects import SURFACE, build
from ovnav.scenes.placement import Placed, RoomPlacer

KITCHEN = [("kitchen_counter", 1.0, None), ("refrigerator", 1.0, None), ("oven", 0.9, None),
           ("microwave", 0.9, None), ("kettle", 0.8, None), ("trash_can", 0.8, None)]

ROOM_PLANS: dict[str, list[tuple[str, float, str | None]]] = {
    "living": [("sofa", 1.0, None), ("cabinet", 0.8, None), ("tv", 1.0, None), ("armchair", 0.7, None),
               ("bookshelf", 0.5, None), ("fireplace", 0.35, None), ("piano", 0.3, None), ("plant", 0.9, None),
               ("lamp", 0.7, None), ("rug", 0.6, None), ("picture", 0.8, None), ("pillow", 0.8, None),
               ("radiator", 0.5, None), ("shoe_rack", 0.4, None), ("bench", 0.4, None), ("table", 0.4, None),
               ("chair", 1.0, "seats"), ("fan", 0.3, None),
               ("guitar", 0.3, None), ("vase", 0.5, None), ("basket", 0.3, None), ("globe", 0.2, None)],
    "kitchen": KITCHEN + [("kitchen_counter", 0.4, "beside"), ("table", 0.8, None), ("chair", 1.0, "seats"),
                          ("sink", 0.4, None), ("stool", 0.4, None), ("washing_machine", 0.3, None),
                          ("bucket", 0.3, None), ("basket", 0.3, None), ("radiator", 0.3, None),
                          ("vase", 0.3, None)],
    "bedroom": [("bed", 1.0, None), ("nightstand", 0.9, "beside"), ("nightstand", 0.4, "beside"),
                ("lamp", 0.8, None), ("pillow", 1.0, None), ("dresser", 0.7, None), ("cabinet", 0.6, None),
                ("mirror", 0.6, None), ("clothes", 0.6, None), ("desk", 0.35, None), ("chair", 1.0, "seat"),
                ("laptop", 0.4, None), ("teddy_bear", 0.35, None), ("suitcase", 0.4, None),
                ("backpack", 0.4, None), ("rug", 0.4, None), ("picture", 0.6, None), ("radiator", 0.4, None),
                ("box", 0.3, None), ("tv", 0.2, None), ("bench", 0.3, None)],
    "bathroom": [("toilet", 1.0, None), ("sink", 1.0, None), ("bathtub", 0.55, None), ("shower", 0.5, None),
                 ("mirror", 0.8, None), ("towel", 0.9, None), ("trash_can", 0.5, None),
                 ("washing_machine", 0.4, None), ("basket", 0.4, None), ("bucket", 0.3, None),
                 ("radiator", 0.3, None)],
    "study": [("desk", 1.0, None), ("chair", 1.0, "seat"), ("laptop", 0.8, None), ("printer", 0.6, None),
              ("bookshelf", 0.8, None), ("lamp", 0.6, None), ("cabinet", 0.5, None), ("box", 0.5, None),
              ("backpack", 0.4, None), ("globe", 0.4, None), ("bench", 0.3, None), ("guitar", 0.3, None),
              ("suitcase", 0.3, None), ("plant", 0.5, None), ("picture", 0.5, None), ("armchair", 0.3, None),
              ("fan", 0.3, None), ("shoe_rack", 0.2, None), ("stool", 0.3, None)],
}
_REDRAWS = 3


def room_plan(kind: str, has_kitchen: bool) -> list[tuple[str, float, str | None]]:
    """The plan of a room kind; a living room takes the kitchen when the apartment has none."""
    plan = list(ROOM_PLANS[kind])
    if kind == "living" and not has_kitchen:
        plan = plan[:3] + KITCHEN + plan[3:]
    return plan


def _seats(placer: RoomPlacer, table: int, rng: np.random.Generator) -> None:
    sides = list(range(4))
    rng.shuffle(sides)
    for side in sides[: int(rng.integers(2, 5))]:
        for _ in range(_REDRAWS):
            if placer.facing(build("chair", rng), table, side) is not None:
                break


def _desk_seat(placer: RoomPlacer, desk: int, rng: np.random.Generator) -> None:
    for _ in range(_REDRAWS):
        if placer.facing(build("chair", rng), desk, 3) is not None:
            return


def furnish(plan: FloorPlan, rng: np.random.Generator) -> list[Placed]:
    """Place objects in every room of ``plan``; returns them in placement order."""
    placed: list[Placed] = []
    has_kitchen = any(room.kind == "kitchen" for room in plan.rooms)
    for index, room in enumerate(plan.rooms):
        placer = RoomPlacer(plan, index, placed, rng)
        last: dict[str, int] = {}
        for key, probability, relation in room_plan(room.kind, has_kitchen):
            if rng.random() >= probability:
                continue
            if relation == "seats":
                if "table" in last:
                    _seats(placer, last["table"], rng)
                continue
            if relation == "seat":
                if "desk" in last:
                    _desk_seat(placer, last["desk"], rng)
                continue
            near = last.get(_beside_anchor(key)) if relation == "beside" else None
            for _ in range(_REDRAWS):
                model = build(key, rng)
                found = placer.place(model, near=near)
                if found is not None:
                    last[key] = found
                    break
                if model.placement != SURFACE:
                    break
    return placed


def _beside_anchor(key: str) -> str:
    """Which object a ``beside`` entry goes next to."""
    return {"nightstand": "bed"}.get(key, key)
