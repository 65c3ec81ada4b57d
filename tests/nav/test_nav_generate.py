"""Episode generation: seeded determinism, solvability, the categories and texts of each split."""

import math

import numpy as np
import pytest

from ovnav.cli import main
from ovnav.nav import episodes as episode_io
from ovnav.nav.generate import GenerateConfig, generate, scene_grid
from ovnav.nav.geodesic import cells_of_points
from ovnav.scenes import vocabulary


def test_same_seed_same_episodes(two_rooms):
    a = generate([str(two_rooms)], GenerateConfig(split="val_unseen", n=5, seed=7))
    b = generate([str(two_rooms)], GenerateConfig(split="val_unseen", n=5, seed=7))
    c = generate([str(two_rooms)], GenerateConfig(split="val_unseen", n=5, seed=8))
    assert episode_io.to_dict(a, "val_unseen") == episode_io.to_dict(b, "val_unseen")
    assert episode_io.to_dict(a, "val_unseen") != episode_io.to_dict(c, "val_unseen")


def test_every_episode_is_solvable(two_rooms_episodes):
    _, episodes = two_rooms_episodes
    scene = episodes[0].scene
    grid, graph = scene_grid(scene)
    for ep in episodes:
        assert grid.is_navigable(*ep.start_xy_m)
        viewpoints = ep.goal_set.all_viewpoints_xy_m()
        assert all(grid.is_navigable(x, y) for x, y in viewpoints)
        field = graph.distance_field(cells_of_points(grid, viewpoints))
        d = field[grid.world_to_cell(*ep.start_xy_m)]
        assert math.isfinite(d) and d == pytest.approx(ep.geodesic_distance_m, abs=1e-3)
        assert ep.geodesic_distance_m >= 2.5  # the fixture's minimum
    # the goals sit in the east room: every path goes through the doorway, so it is longer than straight
    ep = episodes[0]
    straight = np.hypot(*(ep.goal_set.all_viewpoints_xy_m() - ep.start_xy_m).T).min()
    assert ep.geodesic_distance_m >= straight - 1e-6


def test_split_categories_and_texts(two_rooms):
    unseen = generate([str(two_rooms)], GenerateConfig(split="val_unseen", n=8, seed=1))
    assert {e.goal_set.category for e in unseen} <= {"vase", "fan"}
    assert all(vocabulary.by_key(e.goal_set.category).split == "unseen" for e in unseen)
    assert all(e.goal_text == e.goal_set.category for e in unseen)
    train = generate([str(two_rooms)], GenerateConfig(split="train", n=8, seed=1))
    assert {e.goal_set.category for e in train} <= {"sofa", "chair"}
    synonyms = generate([str(two_rooms)], GenerateConfig(split="val_seen_synonyms", n=8, seed=1))
    for e in synonyms:
        category = vocabulary.by_key(e.goal_set.category)
        assert e.goal_text in category.synonyms and e.goal_text != category.name
        assert vocabulary.resolve(e.goal_text) == category


def test_cli_generate_and_disjoint_scenes(two_rooms, tmp_path, capsys):
    out = tmp_path / "train.json.gz"
    assert main(["episodes", "generate", "--scenes", str(two_rooms), "--split", "train", "--n", "3",
                 "--out", str(out)]) == 0
    assert len(episode_io.load(out)) == 3
    assert main(["episodes", "generate", "--scenes", str(two_rooms), "--split", "val_seen", "--n", "3",
                 "--out", str(tmp_path / "val.json"), "--disjoint-from", str(out)]) == 2
    assert "are used there too" in capsys.readouterr().err
    assert not (tmp_path / "val.json").exists()


def test_shipped_training_episodes_never_use_an_evaluation_dev_or_test_scene():
    from ovnav.paths import SCENES_DIR

    folder = SCENES_DIR / "episodes"
    held_out = {e.scene for split in ("val_seen", "val_seen_synonyms", "val_unseen")
                for e in episode_io.load(folder / f"{split}.json.gz")}
    assert held_out == {"apartment_4", "apartment_5"}
    train = {name: {e.scene for e in episode_io.load(folder / name)}
             for name in ("train.json.gz", "train_28.json.gz", "train_60.json.gz")}
    dev = episode_io.load(folder / "dev_unseen.json.gz")
    test = episode_io.load(folder / "test_unseen.json.gz")
    test2 = episode_io.load(folder / "test2_unseen.json.gz")
    test3 = episode_io.load(folder / "test3_unseen.json.gz")
    test4 = episode_io.load(folder / "test4_unseen.json.gz")
    test5 = episode_io.load(folder / "test5_unseen.json.gz")
    for name, scenes in train.items():
        assert not scenes & (held_out | {e.scene for e in (*dev, *test, *test2, *test3, *test4, *test5)}), name
    assert [len(train[f"{name}.json.gz"]) for name in ("train", "train_28", "train_60")] == [4, 28, 60]
    assert train["train_28.json.gz"] < train["train_60.json.gz"]
    assert {e.scene for e in dev} == {f"dev/apartment_{seed}" for seed in range(30, 34)}
    assert {e.split for e in dev} == {"val_unseen"} and len(dev) == 40
    assert {e.scene for e in test} == {f"test/apartment_{seed}" for seed in range(66, 72)}
    assert {e.split for e in test} == {"val_unseen"} and len(test) == 80
    assert {e.scene for e in test2} == {f"test2/apartment_{seed}" for seed in range(72, 78)}
    assert {e.split for e in test2} == {"val_unseen"} and len(test2) == 60
    assert {e.scene for e in test3} == {f"test3/apartment_{seed}" for seed in range(78, 84)}
    assert {e.split for e in test3} == {"val_unseen"} and len(test3) == 80
    assert {e.scene for e in test4} == {f"test4/apartment_{seed}" for seed in range(84, 90)}
    assert {e.split for e in test4} == {"val_unseen"} and len(test4) == 80
    assert {e.scene for e in test5} == {f"test5/apartment_{seed}" for seed in range(90, 96)}
    assert {e.split for e in test5} == {"val_unseen"} and len(test5) == 80
