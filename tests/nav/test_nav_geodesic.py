"""Geodesic distance on constructed grids with known answers."""

import math

import numpy as np
import pytest

from ovnav.nav.geodesic import GridGraph, descend, line_of_sight

RES = 0.05


def test_straight_line_and_diagonal():
    free = np.ones((5, 12), bool)
    graph = GridGraph(free, RES)
    field = graph.distance_field([(2, 0)])
    assert field[2, 10] == pytest.approx(10 * RES)
    assert field[0, 2] == pytest.approx(2 * math.sqrt(2) * RES)  # two diagonal steps
    assert field[0, 5] == pytest.approx((2 * math.sqrt(2) + 3) * RES)  # octile distance


def test_multi_source_takes_nearest():
    graph = GridGraph(np.ones((1, 21), bool), RES)
    field = graph.distance_field([(0, 0), (0, 20)])
    assert field[0, 10] == pytest.approx(10 * RES)
    assert field[0, 15] == pytest.approx(5 * RES)
    assert field[0, 20] == 0.0


def test_around_a_wall():
    # 7 x 7 free grid with a wall in column 3 from row 0 to row 4: the way round is through row 5.
    free = np.ones((7, 7), bool)
    free[0:5, 3] = False
    field = GridGraph(free, RES).distance_field([(0, 0)])
    # Shortest way from (0,0) to (0,4): down column 0 to row 3 (3 cells), two diagonals to (5,2)
    # (2 sqrt 2), along row 5 to (5,4) (2; cutting the wall's corner (4,3) diagonally is forbidden),
    # then up column 4 to row 0 (5).
    expected = (3 + 2 * math.sqrt(2) + 2 + 5) * RES
    assert field[0, 4] == pytest.approx(expected)
    assert np.isinf(field[0, 3])  # wall cells are unreachable
    path = descend(field, (0, 4))
    assert path[0] == (0, 4) and path[-1] == (0, 0)
    assert all(free[r, c] for r, c in path)


def test_unreachable_and_blocked_sources():
    free = np.ones((3, 7), bool)
    free[:, 3] = False
    graph = GridGraph(free, RES)
    field = graph.distance_field([(1, 0)])
    assert np.isinf(field[1, 6])
    assert np.isinf(graph.distance_field([(1, 3)])).all()  # a blocked source is ignored


def test_predecessor_path_and_line_of_sight():
    free = np.ones((6, 6), bool)
    free[2, 0:4] = False
    graph = GridGraph(free, RES)
    dist, pred = graph.distances_from((0, 0))
    path = graph.path_to(pred, (5, 0))
    assert path[0] == (0, 0) and path[-1] == (5, 0)
    length = sum(math.hypot(a[0] - b[0], a[1] - b[1]) for a, b in zip(path, path[1:])) * RES
    assert length == pytest.approx(dist[5, 0], abs=1e-6)
    assert not line_of_sight(free, (0, 0), (5, 0))
    assert line_of_sight(free, (0, 5), (5, 5))
