"""The procedural apartment generator: determinism, connectivity, reachability, no interpenetration."""

import numpy as np
import pytest

from ovnav.scenes.checks import penetrations
from ovnav.scenes.generator import REACH_M, compile_bytes, generate, write_scene
from ovnav.scenes.labels import label_model
from ovnav.scenes.layout import floor_plan
from ovnav.scenes.occupancy import object_reach_m, occupancy_grid


def test_same_seed_same_bytes_other_seed_differs():
    first, again, other = generate(11, rooms=3), generate(11, rooms=3), generate(12, rooms=3)
    assert first.xml == again.xml and first.files == again.files
    assert other.xml != first.xml


def test_written_files_are_byte_identical(tmp_path):
    scene = generate(5, rooms=4)
    write_scene(scene, tmp_path / "a")
    write_scene(generate(5, rooms=4), tmp_path / "b")
    files_a = sorted(p.relative_to(tmp_path / "a") for p in (tmp_path / "a").rglob("*") if p.is_file())
    files_b = sorted(p.relative_to(tmp_path / "b") for p in (tmp_path / "b").rglob("*") if p.is_file())
    assert files_a == files_b and len(files_a) >= 2
    for relative in files_a:
        assert (tmp_path / "a" / relative).read_bytes() == (tmp_path / "b" / relative).read_bytes()


@pytest.mark.parametrize("seed,rooms", [(21, 3), (22, 5)])
def test_rooms_connected_and_objects_reachable(seed, rooms, tmp_path):
    scene = generate(seed, rooms=rooms)
    assert len(scene.rooms) == rooms
    model = compile_bytes(scene.xml, scene.files)
    labels = label_model(model)
    assert len(labels.instances) == scene.objects >= 3 * rooms
    grid = occupancy_grid(model)
    main = grid.largest_component()
    # Every room has navigable floor in the one main component (the doorways connect them).
    for room in scene.plan.rooms:
        (r0, c0), (r1, c1) = (grid.world_to_cell(room.interior.x0, room.interior.y0),
                              grid.world_to_cell(room.interior.x1, room.interior.y1))
        assert main[r0:r1, c0:c1].any(), room.kind
    # The main component is nearly all navigable space (no sizeable islands).
    assert main.sum() >= 0.95 * grid.navigable.sum()
    reach = object_reach_m(grid, model, labels, main)
    assert max(reach.values()) <= REACH_M
    path = write_scene(scene, tmp_path)
    assert penetrations(path) == []


def test_floor_plan_doorways_are_wide_enough():
    for seed in range(10):
        plan = floor_plan(np.random.default_rng(seed), 3 + seed % 4)
        doors = [b - a for wall in plan.walls for a, b in wall.openings]
        assert len(doors) == len(plan.rooms) - 1
        assert min(doors) >= 0.8
