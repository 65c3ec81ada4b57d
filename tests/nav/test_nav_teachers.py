"""Teachers: the frontier explorer's field of view and occlusion, the expert (plain, tolerant,
sighted and view-stop) reaching a goal in the other room of the two-room scene, the forward
tolerance of a greedy step, the sighted explorer heading for the goal only once it has been in view,
the view-stop explorer's STOP, the scanning explorer's one-way turns, the close one's STOP within 0.1 m
and the inner one's goal a step inside the viewpoint region."""

import math

import numpy as np

from ovnav.nav.env import EnvConfig, ObjectNavEnv
from ovnav.nav.frontier import visible_cells
import pytest

from ovnav.nav.teachers import FORWARD_TOLERANT_DEG, TOLERANT_FORWARD_DEG, greedy_step, wrap_rad
from ovnav.sim.actions import Action


def test_visible_cells_respect_fov_range_and_walls():
    free = np.ones((41, 41), bool)
    free[:, 30] = False  # a wall at column 30
    rows, cols = visible_cells(free, 0.1, (20, 20), 0.0, hfov_deg=40.0, range_m=1.5)
    seen = np.zeros_like(free)
    seen[rows, cols] = True
    assert seen[20, 20] and seen[20, 29] and seen[20, 30]  # up to and including the wall
    assert not seen[20, 31:].any()  # nothing behind it
    assert not seen[20, :20].any()  # nothing behind the camera
    assert not seen[30, 22]  # 78 deg off the axis: outside the 40 deg FOV
    assert seen[23, 28] and not seen[27, 25]  # 20.6 deg is in, 54 deg is out
    far = np.hypot(rows - 20, cols - 20) * 0.1
    assert far.max() <= 1.5 + 0.05


@pytest.mark.parametrize("teacher", ["expert", "expert-tolerant", "expert-sighted", "expert-view-stop",
                                     "expert-forward", "expert-scan", "expert-scan-close",
                                     "expert-scan-inner", "expert-scan-ahead"])
def test_expert_explores_into_the_other_room(two_rooms_episodes, embeddings, teacher):
    path, episodes = two_rooms_episodes
    far = max(episodes, key=lambda e: e.geodesic_distance_m)
    env = ObjectNavEnv(EnvConfig(episodes=str(path), image_size_px=(45, 80), teacher=teacher),
                       episodes=[far], goal_embeddings=embeddings)
    try:
        obs, info = env.reset(seed=0)
        assert far.geodesic_distance_m > env.teacher.config.beeline_m  # it has to explore first
        actions, modes = [], []
        while True:
            actions.append(info["teacher_action"])
            modes.append(env.teacher.mode)
            obs, _, terminated, truncated, info = env.step(actions[-1])
            if terminated or truncated:
                break
        assert info["success"] and info["collisions"] == 0
        assert actions[-1] == Action.STOP and info["spl"] > 0.5
        assert modes[0] == "explore" and modes[-1] == "goal"
        if teacher.startswith("expert-scan"):  # the short way right is one step at most; farther, it scans left
            assert not any(modes[i - 1] == modes[i] == "explore" and actions[i - 1] == actions[i] == Action.TURN_RIGHT
                           for i in range(1, len(actions)))
        assert env.teacher.explored.sum() > 0
    finally:
        env.close()


def test_greedy_step_turns_the_short_way(start_state):
    state = start_state
    x, y, _ = state.pose
    waypoints = state.planning_field.path_from(x, y)
    ahead = waypoints[min(8, len(waypoints) - 1)]
    heading = math.atan2(ahead[1] - y, ahead[0] - x)
    assert greedy_step(state.planning_field, state.grid, (x, y, heading)) == Action.MOVE_FORWARD
    assert greedy_step(state.planning_field, state.grid, (x, y, wrap_rad(heading + 1.2))) == Action.TURN_RIGHT
    assert greedy_step(state.planning_field, state.grid, (x, y, wrap_rad(heading - 1.2))) == Action.TURN_LEFT


def test_forward_tolerance_drives_on_up_to_the_tolerance_off_the_best_heading(start_state):
    x, y = 1.4, 0.0  # the middle of the east room: every heading is clear for a move
    field, grid = start_state.planning_field, start_state.grid
    headings = np.radians(np.arange(0.0, 360.0, 5.0))
    ends = [field.at(x + 0.25 * math.cos(h), y + 0.25 * math.sin(h)) for h in headings]
    heading = float(headings[int(np.argmin(ends))])  # the steepest way down the field
    assert greedy_step(field, grid, (x, y, heading)) == Action.MOVE_FORWARD
    for off_deg, turn in ((30.0, Action.TURN_RIGHT), (-30.0, Action.TURN_LEFT)):
        pose = (x, y, wrap_rad(heading + math.radians(off_deg)))
        assert greedy_step(field, grid, pose) == turn  # the plain step turns to the best heading
        assert greedy_step(field, grid, pose, forward_tolerance_deg=TOLERANT_FORWARD_DEG) == Action.MOVE_FORWARD
    for off_deg, turn in ((60.0, Action.TURN_RIGHT), (-60.0, Action.TURN_LEFT)):
        pose = (x, y, wrap_rad(heading + math.radians(off_deg)))
        assert greedy_step(field, grid, pose, forward_tolerance_deg=TOLERANT_FORWARD_DEG) == turn
        assert greedy_step(field, grid, pose, forward_tolerance_deg=FORWARD_TOLERANT_DEG) == Action.MOVE_FORWARD
    for off_deg, turn in ((90.0, Action.TURN_RIGHT), (-90.0, Action.TURN_LEFT)):
        pose = (x, y, wrap_rad(heading + math.radians(off_deg)))
        assert greedy_step(field, grid, pose, forward_tolerance_deg=FORWARD_TOLERANT_DEG) == turn


def test_far_turn_scans_one_way_to_headings_out_of_view(start_state):
    x, y = 1.4, 0.0
    field, grid = start_state.planning_field, start_state.grid
    headings = np.radians(np.arange(0.0, 360.0, 5.0))
    ends = [field.at(x + 0.25 * math.cos(h), y + 0.25 * math.sin(h)) for h in headings]
    heading = float(headings[int(np.argmin(ends))])
    left = Action.TURN_LEFT
    for off_deg, short_way in ((30.0, Action.TURN_RIGHT), (-30.0, Action.TURN_LEFT)):
        pose = (x, y, wrap_rad(heading + math.radians(off_deg)))
        assert greedy_step(field, grid, pose, far_turn=left) == short_way  # at the edge of the view
    for off_deg in (60.0, 90.0, 150.0, -60.0, -150.0):
        pose = (x, y, wrap_rad(heading + math.radians(off_deg)))
        assert greedy_step(field, grid, pose, far_turn=left) == left  # out of view: always the scan turn
    pose = (x, y, wrap_rad(heading + math.radians(90.0)))
    turns = 0
    while (action := greedy_step(field, grid, pose, far_turn=left)) == left:
        pose, turns = (x, y, wrap_rad(pose[2] + math.radians(30.0))), turns + 1
    assert action == Action.MOVE_FORWARD and turns == 9  # the way on 90 deg to the right: 270 deg to the left


def test_tolerant_expert_stops_anywhere_0_2_m_from_a_viewpoint(start_state):
    from dataclasses import replace

    from ovnav.nav.teachers import TOLERANT_ARRIVED_M, build_teacher, nearest_viewpoint_m

    viewpoint, instance = start_state.viewpoints_xy_m[0], start_state.instance_xy_m[0]
    away = (viewpoint - instance) / np.linalg.norm(viewpoint - instance)
    xy = viewpoint + 0.17 * away  # 0.17 m further from the object than the viewpoint
    facing = math.atan2(*(instance - xy)[::-1])
    near = replace(start_state, pose=(float(xy[0]), float(xy[1]), facing))
    assert 0.1 < nearest_viewpoint_m(near) <= TOLERANT_ARRIVED_M
    plain, tolerant = build_teacher("expert"), build_teacher("expert-tolerant")
    plain.reset(near)
    tolerant.reset(near)
    assert tolerant.act(near) == Action.STOP
    assert plain.act(near) != Action.STOP  # it STOPs only within 0.1 m
    turned = replace(near, pose=(near.pose[0], near.pose[1], wrap_rad(facing + math.pi / 2)))
    assert tolerant.act(turned) == Action.TURN_RIGHT  # faces the object first


def test_close_scanning_expert_drives_on_into_the_region_and_stops_within_0_1_m(start_state):
    from dataclasses import replace

    from ovnav.nav.teachers import ARRIVED_M, build_teacher, nearest_viewpoint_m

    viewpoint, instance = start_state.viewpoints_xy_m[0], start_state.instance_xy_m[0]
    away = (viewpoint - instance) / np.linalg.norm(viewpoint - instance)
    scan, close = build_teacher("expert-scan"), build_teacher("expert-scan-close")
    for offset_m, close_action in ((0.17, Action.MOVE_FORWARD), (0.06, Action.STOP)):
        xy = viewpoint + offset_m * away
        facing = math.atan2(*(instance - xy)[::-1])
        near = replace(start_state, pose=(float(xy[0]), float(xy[1]), facing), goal_view_fraction=0.05)
        assert (nearest_viewpoint_m(near) <= ARRIVED_M) == (offset_m < ARRIVED_M)
        for teacher in (scan, close):
            teacher.reset(near)
        assert scan.act(near) == Action.STOP  # anywhere within 0.2 m
        assert close.act(near) == close_action


def test_inner_viewpoints_keep_cells_a_margin_inside_the_region_and_every_instances_deepest():
    from ovnav.nav.frontier import inner_viewpoints_xy_m
    from ovnav.scenes.occupancy import OccupancyGrid

    navigable = np.ones((20, 40), bool)
    grid = OccupancyGrid(origin_xy_m=np.zeros(2), resolution_m=0.05, free=navigable, navigable=navigable)
    band = np.array([grid.cell_to_world(r, c) for r in range(20) for c in range(10)])  # columns 0-9
    speck = np.array([grid.cell_to_world(10, c) for c in (30, 31)])  # two cells in open space
    inner = inner_viewpoints_xy_m(grid, (band, speck), margin_m=0.25)
    cols = np.array([grid.world_to_cell(*xy)[1] for xy in inner])
    # column c of the band lies (10 - c) cells from column 10, the nearest navigable non-viewpoint cell
    assert sorted(set(cols[cols < 10])) == [0, 1, 2, 3, 4, 5]
    assert len(cols[cols < 10]) == 6 * 20
    assert sorted(cols[cols >= 10]) == [30, 31]  # 0.05 m deep at most: the speck keeps its deepest cells
    assert inner_viewpoints_xy_m(grid, (band, speck), margin_m=0.0).shape == (202, 2)


def test_inner_scanning_expert_drives_past_the_region_edge_and_stops_inside(start_state):
    from dataclasses import replace

    from ovnav.nav.frontier import INNER_MARGIN_M, inner_viewpoints_xy_m
    from ovnav.nav.teachers import ARRIVED_M, build_teacher, nearest_viewpoint_m

    state = start_state
    inner_xy = inner_viewpoints_xy_m(state.grid, state.episode.goal_set.viewpoints_xy_m, INNER_MARGIN_M)
    edge = np.array([all(np.hypot(*(inner_xy - xy).T) > 0.2) for xy in state.viewpoints_xy_m])
    assert edge.any() and (~edge).any()
    close, inner = build_teacher("expert-scan-close"), build_teacher("expert-scan-inner")
    for xy, expect_stop in ((state.viewpoints_xy_m[edge][0], False), (inner_xy[0], True)):
        to_instances = state.instance_xy_m - xy
        nearest = to_instances[int(np.argmin((to_instances ** 2).sum(axis=1)))]
        near = replace(state, pose=(float(xy[0]), float(xy[1]), math.atan2(nearest[1], nearest[0])),
                       goal_view_fraction=0.05)
        assert nearest_viewpoint_m(near) <= ARRIVED_M
        for teacher in (close, inner):
            teacher.reset(near)
        assert close.act(near) == Action.STOP  # any viewpoint, the edge too
        assert (inner.act(near) == Action.STOP) == expect_stop
    assert inner.inner_state(state).planning_field.at(*inner_xy[0]) == 0.0


def test_ahead_expert_drives_on_towards_open_space_in_view_where_the_nearest_frontier_is_out_of_it(
        two_rooms_episodes, embeddings):
    from ovnav.nav.frontier import AHEAD_MIN_M
    from ovnav.nav.teachers import build_teacher

    path, episodes = two_rooms_episodes
    far = max(episodes, key=lambda e: e.geodesic_distance_m)
    env = ObjectNavEnv(EnvConfig(episodes=str(path), image_size_px=(45, 80), teacher="expert-scan-inner"),
                       episodes=[far], goal_embeddings=embeddings)
    ahead = build_teacher("expert-scan-ahead")
    labels = []  # (inner, ahead) on the inner explorer's own exploring states, with the same memory
    try:
        _, info = env.reset(seed=0)
        while env.teacher.mode == "explore":
            state = env.privileged_state()
            ahead.reset(state)
            ahead.set_state(env.teacher.get_state(), state)
            labels.append((info["teacher_action"], ahead.act(state)))
            if labels[-1] == (Action.TURN_LEFT, Action.MOVE_FORWARD):
                x, y, yaw = state.pose
                tx, ty = state.grid.cell_to_world(*ahead.target_cell)
                assert ahead.in_view[ahead.target_cell] and math.hypot(tx - x, ty - y) >= AHEAD_MIN_M
            _, _, terminated, truncated, info = env.step(info["teacher_action"])
            assert not (terminated or truncated)
    finally:
        env.close()
    forward = [sum(label[k] == Action.MOVE_FORWARD for label in labels) for k in (0, 1)]
    assert forward[1] > forward[0]
    assert (Action.TURN_LEFT, Action.MOVE_FORWARD) in labels


def test_ahead_expert_with_nothing_new_in_view_heads_for_the_nearest_frontier(start_state):
    from dataclasses import replace

    from ovnav.nav.teachers import build_teacher

    at_wall = replace(start_state, pose=(-0.45, -1.0, 0.0), goal_view_fraction=0.0)  # the divider 0.35 m ahead
    ahead, inner = build_teacher("expert-scan-ahead"), build_teacher("expert-scan-inner")
    for teacher in (ahead, inner):
        teacher.reset(at_wall)
    assert ahead.act(at_wall) == inner.act(at_wall)
    assert ahead.target_cell == inner.target_cell and not ahead.in_view[ahead.target_cell]


def test_view_stop_expert_stops_near_a_viewpoint_once_the_goal_shows_however_it_is_turned(start_state):
    from dataclasses import replace

    from ovnav.nav.teachers import SIGHTED_FRACTION, build_teacher

    viewpoint, instance = start_state.viewpoints_xy_m[0], start_state.instance_xy_m[0]
    away = (viewpoint - instance) / np.linalg.norm(viewpoint - instance)
    xy = viewpoint + 0.17 * away
    facing = math.atan2(*(instance - xy)[::-1])
    turned = replace(start_state, pose=(float(xy[0]), float(xy[1]), wrap_rad(facing + math.radians(45))))
    sighted, view_stop = build_teacher("expert-sighted"), build_teacher("expert-view-stop")
    for teacher in (sighted, view_stop):
        teacher.reset(turned)
    in_view = replace(turned, goal_view_fraction=SIGHTED_FRACTION)
    assert sighted.act(in_view) == Action.TURN_RIGHT  # 45 deg off: it faces the object first
    assert view_stop.act(in_view) == Action.STOP
    out_of_view = replace(turned, goal_view_fraction=SIGHTED_FRACTION / 2)
    assert view_stop.act(out_of_view) == Action.TURN_RIGHT  # it turns while the goal does not show
    far = replace(in_view, pose=(float(xy[0] + 3 * away[0]), float(xy[1] + 3 * away[1]), in_view.pose[2]))
    assert view_stop.act(far) != Action.STOP  # the goal in view 3 m away is no reason to STOP


def test_sighted_expert_heads_for_the_goal_only_once_it_was_in_view(start_state):
    from dataclasses import replace

    from ovnav.nav.teachers import SIGHTED_FRACTION, build_teacher

    x, y, _ = start_state.pose
    near = [p for p in start_state.planning_field.path_from(x, y)
            if 0.5 < start_state.goal_field.at(*p) < 3.0]  # well inside the 3.5 m beeline radius
    unseen = replace(start_state, pose=(float(near[0][0]), float(near[0][1]), 0.0), goal_view_fraction=0.0)
    tolerant, sighted = build_teacher("expert-tolerant"), build_teacher("expert-sighted")
    for teacher in (tolerant, sighted):
        teacher.reset(unseen)
        teacher.act(unseen)
    assert tolerant.mode == "goal"  # within beeline_m, seen or not
    assert sighted.mode == "explore" and not sighted.sighted
    glimpse = replace(unseen, goal_view_fraction=SIGHTED_FRACTION / 2)
    sighted.act(glimpse)
    assert sighted.mode == "explore"  # too few pixels to count as seen
    saved = sighted.get_state()
    sighted.act(replace(unseen, goal_view_fraction=SIGHTED_FRACTION))
    assert sighted.mode == "goal" and sighted.sighted
    sighted.set_state(saved, unseen)  # an exact resume restores "not yet seen"
    assert sighted.mode == "explore" and not sighted.sighted
    sighted.act(unseen)
    assert sighted.mode == "explore"
