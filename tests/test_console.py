"""JSON output: strict JSON, with non-finite floats as null (an eval record of a robot that ended in a pocket)."""

import json
import math

import numpy as np

from ovnav.console import to_json
from ovnav.nav.metrics import EpisodeResult


def strict_loads(text: str):
    def refuse(name: str):
        raise ValueError(f"non-standard JSON constant {name}")

    return json.loads(text, parse_constant=refuse)


def test_non_finite_floats_become_null_and_the_rest_is_kept():
    doc = {"inf": math.inf, "nan": math.nan, "f32": np.float32(-np.inf), "ok": np.float64(0.25),
           "arr": np.array([1.5, np.nan]), "nested": [(2, math.inf)], "i": np.int64(3), "s": "x"}
    assert strict_loads(to_json(doc)) == {"inf": None, "nan": None, "f32": None, "ok": 0.25, "arr": [1.5, None],
                                          "nested": [[2, None]], "i": 3, "s": "x"}


def test_an_unreachable_final_distance_is_null_in_the_record():
    result = EpisodeResult(episode_id="e", scene="s", category="guitar", goal_text="guitar", success=False, spl=0.0,
                           collisions=6, steps=254, path_m=5.97, geodesic_distance_m=1.73, final_distance_m=math.inf,
                           seed=0, stopped=True, closest_distance_m=0.0, goal_first_seen_step=0)
    record = strict_loads(to_json(result.to_dict()))
    assert record["final_distance_m"] is None and record["closest_distance_m"] == 0.0
