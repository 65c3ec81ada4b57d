"""The episode file format: round trip (plain and gzipped) and clear errors."""

import gzip
import json

import numpy as np
import pytest

from ovnav.errors import UserError
from ovnav.nav import episodes as ep


def _episodes():
    gs = ep.GoalSet("apartment_x", "vase", ("obj:vase:0", "obj:vase:1"),
                    (np.array([[1.0, 2.0], [1.05, 2.0]]), np.array([[4.0, -1.5]])))
    return [
        ep.Episode("val_unseen-000000", gs, "vase", (0.5, 0.25), 1.25, 3.5, "val_unseen"),
        ep.Episode("val_unseen-000001", gs, "flower vase", (2.0, 0.0), -0.5, 2.25, "val_unseen"),
    ]


@pytest.mark.parametrize("name", ["eps.json", "eps.json.gz"])
def test_round_trip(tmp_path, name):
    path = ep.save(tmp_path / name, _episodes(), "val_unseen", {"seed": 3})
    loaded, split, info = ep.load_with_info(path)
    assert split == "val_unseen" and info == {"seed": 3}
    original = _episodes()
    assert [e.episode_id for e in loaded] == [e.episode_id for e in original]
    for a, b in zip(loaded, original):
        assert (a.goal_text, a.start_xy_m, a.start_yaw_rad, a.geodesic_distance_m, a.split) == (
            b.goal_text, b.start_xy_m, b.start_yaw_rad, b.geodesic_distance_m, b.split)
        assert a.goal_instances == b.goal_instances and a.scene == b.scene
        assert a.goal_category.name == "vase"
        np.testing.assert_allclose(a.goal_set.all_viewpoints_xy_m(), b.goal_set.all_viewpoints_xy_m())
    assert loaded[0].goal_set is loaded[1].goal_set  # stored once, shared
    if name.endswith(".gz"):
        assert path.read_bytes()[:2] == b"\x1f\x8b"


def test_wrong_version_and_fields(tmp_path):
    doc = ep.to_dict(_episodes(), "val_unseen")
    doc["version"] = 99
    path = tmp_path / "v.json"
    path.write_text(json.dumps(doc))
    with pytest.raises(UserError, match="version 99 is not supported"):
        ep.load(path)
    doc = ep.to_dict(_episodes(), "val_unseen")
    del doc["episodes"][1]["start_yaw_rad"]
    path.write_bytes(gzip.compress(json.dumps(doc).encode()))
    with pytest.raises(UserError, match=r"episode #1: missing field 'start_yaw_rad'"):
        ep.load(path)
    doc = ep.to_dict(_episodes(), "val_unseen")
    doc["goal_sets"]["apartment_x/vase"]["category"] = "unicorn"
    path.write_text(json.dumps(doc))
    with pytest.raises(UserError, match="unknown category 'unicorn'"):
        ep.load(path)
    path.write_text(json.dumps({"format": "something-else"}))
    with pytest.raises(UserError, match="not an ovnav episode file"):
        ep.load(path)
    with pytest.raises(UserError, match="does not exist"):
        ep.load(tmp_path / "missing.json")
    with pytest.raises(UserError, match="unknown split"):
        ep.save(tmp_path / "x.json", _episodes(), "test")
