"""The occupancy grid on hand-made rooms whose free and navigable cells are known exactly."""

import mujoco
import numpy as np
import pytest

from ovnav.scenes.labels import label_model
from ovnav.scenes.occupancy import OccupancyGrid, draw_topdown, object_reach_m, occupancy_grid

# A 4 m x 3 m room (inner wall faces at x = +-2, y = +-1.5), walls 0.1 m thick and 2 m high.
WALLS = """
<geom name="floor" type="plane" size="0 0 0.05"/>
<geom type="box" size="2.1 .05 1" pos="0 -1.55 1"/>
<geom type="box" size="2.1 .05 1" pos="0 1.55 1"/>
<geom type="box" size=".05 1.5 1" pos="-2.05 0 1"/>
<geom type="box" size=".05 1.5 1" pos="2.05 0 1"/>
"""


def room(extra: str = "") -> mujoco.MjModel:
    return mujoco.MjModel.from_xml_string(f"<mujoco><worldbody>{WALLS}{extra}</worldbody></mujoco>")


def interior(grid: OccupancyGrid) -> tuple[slice, slice]:
    r0, c0 = grid.world_to_cell(-2.0 + 1e-6, -1.5 + 1e-6)
    r1, c1 = grid.world_to_cell(2.0 - 1e-6, 1.5 - 1e-6)
    return slice(r0, r1 + 1), slice(c0, c1 + 1)


def test_empty_box_room_is_exact():
    grid = occupancy_grid(room())
    rows, cols = interior(grid)
    assert grid.free[rows, cols].shape == (60, 80)
    assert grid.free[rows, cols].all()
    # Every cell outside the interior is a wall or the padding ring outside the walls.
    inside = np.zeros(grid.shape, bool)
    inside[rows, cols] = True
    assert not grid.navigable[~inside].any()
    # The robot centre must stay 0.17 m from the wall faces: cells 3..76 x 3..56 of the interior.
    assert grid.navigable[rows, cols].sum() == 74 * 54
    assert grid.navigable[rows, cols][3:57, 3:77].all()
    assert grid.largest_component().sum() == 74 * 54


def test_cell_conventions_round_trip():
    grid = occupancy_grid(room())
    assert grid.resolution_m == pytest.approx(0.05)
    row, col = grid.world_to_cell(0.26, -0.74)
    x, y = grid.cell_to_world(row, col)
    assert (x, y) == (pytest.approx(0.275), pytest.approx(-0.725))
    assert grid.world_to_cell(x, y) == (row, col)
    # rows follow y, columns follow x
    assert grid.world_to_cell(0.26 + 0.05, -0.74) == (row, col + 1)
    assert grid.world_to_cell(0.26, -0.74 + 0.05) == (row + 1, col)
    assert grid.is_navigable(0.0, 0.0)
    assert not grid.is_navigable(1.9, 0.0)
    assert not grid.is_navigable(50.0, 0.0)


def test_heights_table_top_blocks_lintel_and_rug_do_not():
    model = room("""
      <geom name="table_top" type="box" size=".5 .25 .02" pos="-1 0 .74"/>
      <geom name="lintel" type="box" size=".5 .25 .2" pos="1 0 2.2"/>
      <geom name="rug" type="box" size=".5 .5 .005" pos="0 1 .005"/>
      <geom name="ghost" type="box" size=".3 .3 .5" pos="1 -1 .5" contype="0" conaffinity="0"/>
    """)
    grid = occupancy_grid(model)
    rows, cols = interior(grid)
    blocked = ~grid.free[rows, cols]
    assert blocked.sum() == 20 * 10  # only the 1.0 x 0.5 m table top
    r, c = grid.world_to_cell(-1.0, 0.0)
    assert not grid.free[r, c]
    assert grid.free[grid.world_to_cell(1.0, 0.0)]
    assert grid.free[grid.world_to_cell(0.0, 1.0)]
    assert grid.free[grid.world_to_cell(1.0, -1.0)]


def test_aligned_box_blocks_exactly_its_cells_and_exclusion_works():
    model = room('<geom name="crate" type="box" size=".25 .25 .3" pos="0.5 0.5 .3"/>')
    grid = occupancy_grid(model)
    rows, cols = interior(grid)
    assert (~grid.free[rows, cols]).sum() == 100
    crate = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "crate")
    assert (~occupancy_grid(model, exclude_geoms=[crate]).free[rows, cols]).sum() == 0


def test_rotated_box_and_cylinder_cover_their_true_footprint():
    model = room("""
      <geom name="slanted" type="box" size=".4 .1 .3" pos="-1 0 .3" euler="0 0 45"/>
      <geom name="drum" type="cylinder" size=".2 .3" pos="1 0 .3"/>
    """)
    grid = occupancy_grid(model)
    rng = np.random.default_rng(0)
    for _ in range(500):  # points inside the shapes lie in blocked cells
        u, v = rng.uniform(-1, 1, 2)
        angle = np.pi / 4
        px = -1 + 0.4 * u * np.cos(angle) - 0.1 * v * np.sin(angle)
        py = 0.4 * u * np.sin(angle) + 0.1 * v * np.cos(angle)
        assert not grid.free[grid.world_to_cell(px, py)]
        r, a = 0.2 * np.sqrt(rng.uniform()), rng.uniform(0, 2 * np.pi)
        assert not grid.free[grid.world_to_cell(1 + r * np.cos(a), r * np.sin(a))]


def test_cylinder_blocks_the_cells_its_disc_overlaps():
    grid = occupancy_grid(room('<geom type="cylinder" size=".2 .3" pos="1.01 0.02 .3"/>'))
    rows, cols = interior(grid)
    blocked = ~grid.free[rows, cols]

    def overlapping(radius_m):
        centres_x = -2.0 + (np.arange(80) + 0.5) * 0.05
        centres_y = -1.5 + (np.arange(60) + 0.5) * 0.05
        dx = np.maximum(np.abs(centres_x[None, :] - 1.01) - 0.025, 0)
        dy = np.maximum(np.abs(centres_y[:, None] - 0.02) - 0.025, 0)
        return np.hypot(dx, dy) < radius_m

    assert not (overlapping(0.2) & ~blocked).any()  # never misses a cell of the true disc
    assert not (blocked & ~overlapping(0.2 * 1.01)).any()  # the 24-gon is at most 1 % larger


def test_wall_splits_components_and_door_joins_them():
    wall = '<geom type="box" size=".05 1.5 1" pos="0 0 1"/>'
    closed = occupancy_grid(room(wall))
    assert closed.largest_component().sum() < closed.navigable.sum()
    door = ('<geom type="box" size=".05 .5 1" pos="0 -1 1"/>'
            '<geom type="box" size=".05 .55 1" pos="0 .95 1"/>')  # a 0.9 m doorway at y = -0.5 .. 0.4
    opened = occupancy_grid(room(door))
    assert opened.largest_component().sum() == opened.navigable.sum()
    assert opened.is_navigable(0.0, 0.0)


def test_save_load_round_trip(tmp_path):
    grid = occupancy_grid(room('<geom type="sphere" size=".3" pos="0 0 .3"/>'))
    path = tmp_path / "grid.npz"
    grid.save(path)
    again = OccupancyGrid.load(path)
    assert np.array_equal(again.free, grid.free) and np.array_equal(again.navigable, grid.navigable)
    assert np.allclose(again.origin_xy_m, grid.origin_xy_m) and again.resolution_m == grid.resolution_m


def test_object_reach_and_topdown_picture():
    model = room('<body name="obj:chair:0" pos="1 0.5 0"><geom type="box" size=".22 .22 .45" pos="0 0 .45"/></body>'
                 '<body name="obj:box:stuck" pos="1.9 -1.4 0"><geom type="box" size=".08 .08 .2" pos="0 0 .2"/></body>')
    labels = label_model(model)
    grid = occupancy_grid(model)
    reach = object_reach_m(grid, model, labels)
    assert reach["obj:chair:0"] == pytest.approx(0.2, abs=0.06)
    assert 0.1 < reach["obj:box:stuck"] < 0.3
    picture = draw_topdown(grid, model, labels, robot_xy_yaw=(-1.0, -0.5, 0.0), path_xy=[(-1, -0.5), (0.5, -0.5)],
                           scale=3)
    assert picture.shape == (grid.shape[0] * 3, grid.shape[1] * 3, 3) and picture.dtype == np.uint8
    r, c = grid.world_to_cell(-1.0, -0.5)
    robot = picture[(grid.shape[0] - 1 - r) * 3 + 1, c * 3 + 1]
    assert robot[0] > 150 and robot[1] < 80  # red disc, drawn with +y up
    r, c = grid.world_to_cell(1.0, 0.5)
    assert tuple(picture[(grid.shape[0] - 1 - r) * 3 + 1, c * 3 + 1]) not in ((255, 255, 255), (200, 200, 200))


def _probe_model(scene_path, probe):
    """The scene plus a free body holding one probe geom (kind, size) spanning 0.02 .. 1.41 m."""
    spec = mujoco.MjSpec.from_file(str(scene_path))
    body = spec.worldbody.add_body(name="probe", pos=[0, 0, 0.715])
    body.add_freejoint()
    body.add_geom(type=probe[0], size=probe[1])
    return spec.compile()


def _deepest_contact_m(model, data, xy):
    data.qpos[:3] = (xy[0], xy[1], 0.715)
    data.qpos[3:7] = (1, 0, 0, 0)
    mujoco.mj_forward(model, data)
    probe = model.body("probe").id
    depths = [-c.dist for c in data.contact[: data.ncon] if probe in model.geom_bodyid[c.geom]]
    return max(depths, default=-np.inf)


def test_grid_agrees_with_mujoco_collisions_in_a_shipped_apartment():
    """A robot-sized cylinder on any navigable cell touches nothing; a cell-sized box on any blocked cell
    overlaps a geom (MuJoCo's own collision detection as the reference)."""
    from ovnav.paths import SCENES_DIR

    path = SCENES_DIR / "apartment_0.xml"
    grid = occupancy_grid(mujoco.MjModel.from_xml_path(str(path)))
    rng = np.random.default_rng(0)
    robot = _probe_model(path, (mujoco.mjtGeom.mjGEOM_CYLINDER, [0.17, 0.695, 0]))
    data = mujoco.MjData(robot)
    cells = np.argwhere(grid.navigable)
    for row, col in cells[rng.choice(len(cells), 200, replace=False)]:
        assert _deepest_contact_m(robot, data, grid.cell_to_world(row, col)) < 1e-4, (row, col)
    square = _probe_model(path, (mujoco.mjtGeom.mjGEOM_BOX, [0.025, 0.025, 0.695]))
    data = mujoco.MjData(square)
    cells = np.argwhere(~grid.free)
    hits = [_deepest_contact_m(square, data, grid.cell_to_world(row, col)) > -0.005
            for row, col in cells[rng.choice(len(cells), 200, replace=False)]]
    assert all(hits)
