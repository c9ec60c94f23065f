"""Answers against the independent Dijkstra of oracle.py, every planner, costs,
clearance and inflation, the Replanner against planning from scratch."""

from __future__ import annotations

import math

import numpy as np
import pytest

import tomstar
from oracle import check_path, dijkstra, random_grid

# Every planner name the CLI's compare --planners takes.
PLANNERS = [
    "astar",
    "dijkstra",
    "euclidean",
    "manhattan",
    "octile",
    "jps",
    "theta",
    "hybrid",
    "tom",
    "tom-seed",
    "tom-euclidean",
]

# 4-connected moves have no corner rule (giving one is refused, as on the CLI).
RULES = [(8, "cut"), (8, "no-cut"), (4, None)]


def close(a, b, rel=1e-9):
    return a is not None and b is not None and math.isclose(a, b, rel_tol=rel, abs_tol=1e-9)


@pytest.mark.parametrize("connectivity,corners", RULES)
@pytest.mark.parametrize("seed", range(8))
def test_astar_and_dijkstra_are_optimal(seed, connectivity, corners):
    rng = np.random.default_rng(seed)
    grid, start, goal = random_grid(rng, 25 + seed, 35, 0.3)
    want = dijkstra(grid, start, goal, connectivity=connectivity, corners=corners)
    for name in ["astar", "dijkstra", "octile", "euclidean"]:
        p = tomstar.plan(grid, start, goal, planner=name, connectivity=connectivity, corners=corners)
        if want is None:
            assert not p.found and p.outcome == "no_path", (name, p)
            assert p.path.shape == (0, 2)
            assert p.message
            continue
        assert p.found and p.outcome == "found", (name, p)
        assert close(p.length, want[1]), (name, p.length, want)
        length = check_path(grid, p.path, start, goal, connectivity=connectivity, corners=corners)
        assert close(length, p.length)


def test_some_random_grids_have_no_path_and_some_do():
    # The optimality test above must see both answers to mean anything.
    answers = set()
    for seed in range(8):
        rng = np.random.default_rng(seed)
        grid, start, goal = random_grid(rng, 25 + seed, 35, 0.3)
        answers.add(dijkstra(grid, start, goal) is None)
    assert answers == {True, False}


def open_problem(seed=0, rows=30, cols=30):
    """A grid where every planner finds a path: scattered obstacles and a wall
    with a gap."""
    rng = np.random.default_rng(seed)
    grid = rng.random((rows, cols)) < 0.12
    grid[: rows * 2 // 3, cols // 2] = True
    start, goal = (rows // 2, 2), (rows // 2, cols - 3)
    grid[start] = grid[goal] = False
    return grid, start, goal


@pytest.mark.parametrize("name", PLANNERS)
@pytest.mark.parametrize("seed", range(1, 4))
def test_every_planner(name, seed):
    grid, start, goal = open_problem(seed)
    cut = dijkstra(grid, start, goal, corners="cut")
    nocut = dijkstra(grid, start, goal, corners="no-cut")
    assert cut is not None and nocut is not None
    p = tomstar.plan(grid, start, goal, planner=name)
    assert p.found, (name, p, p.message)
    assert p.outcome == "found" and p.message is None
    assert p.path.dtype == np.int64 and p.path.shape[1] == 2
    tol = 1e-9
    if name == "theta":
        # Any-angle waypoints: never longer than the 8-connected no-cut optimum.
        pts = p.path.astype(float)
        assert tuple(p.path[0]) == start and tuple(p.path[-1]) == goal
        assert not grid[tuple(p.path.T)].any()
        seg = np.sqrt((np.diff(pts, axis=0) ** 2).sum(axis=1)).sum()
        assert close(seg, p.length)
        assert p.length <= nocut[1] + tol
        return
    corners = "no-cut" if name == "jps" else "cut"
    length = check_path(grid, p.path, start, goal, corners=corners)
    assert close(length, p.length)
    best = nocut if name == "jps" else cut
    if name in ("astar", "dijkstra", "octile", "euclidean", "jps"):
        assert close(p.length, best[1]), (p.length, best)
        assert p.expanded is not None and p.expanded > 0
    else:
        # Manhattan (inadmissible 8-connected), the hybrid and TOM: valid, never shorter.
        assert p.length >= best[1] - tol
    if name.startswith("tom"):
        assert p.iterations is not None and p.iterations > 0
        assert p.expanded is None
        d = p.density
        assert d.shape == grid.shape and d.dtype == np.float64
        assert 0.0 <= d.min() and d.max() <= 1.0 + 1e-9
        assert 0.0 < p.mmin <= 1.0
    else:
        assert p.density is None and p.mmin is None


def test_tom_seed_can_fail_and_says_so():
    # The study's own mass rule does not always connect its field (seed 0's
    # map): the outcome says the planner failed, not that no path exists.
    grid, start, goal = open_problem(0)
    p = tomstar.plan(grid, start, goal, planner="tom-seed")
    assert p.outcome == "planner_failed" and not p.found
    assert "although a free path exists" in p.message
    assert p.path.shape == (0, 2) and p.length is None
    assert tomstar.plan(grid, start, goal, planner="tom").found


def test_stops_are_visited():
    grid, start, goal = open_problem(4)
    stops = [(3, 3), (25, 20)]
    for s in stops:
        grid[s] = False
    p = tomstar.plan(grid, start, goal, stops=stops)
    assert p.found
    cells = [tuple(c) for c in p.path.tolist()]
    assert all(s in cells for s in stops)
    # Each leg optimal: the path is at least as long as through the stops in the best order.
    via = [start, *stops, goal]
    legs = sum(dijkstra(grid, a, b)[1] for a, b in zip(via, via[1:]))
    other = [start, stops[1], stops[0], goal]
    legs2 = sum(dijkstra(grid, a, b)[1] for a, b in zip(other, other[1:]))
    assert close(p.length, min(legs, legs2))
    check_path(grid, p.path, start, goal)


@pytest.mark.parametrize("seed", range(5))
def test_costs(seed):
    rng = np.random.default_rng(100 + seed)
    grid, start, goal = random_grid(rng, 24, 30, 0.2)
    costs = 1.0 + 4.0 * rng.random(grid.shape)
    want = dijkstra(grid, start, goal, costs=costs)
    p = tomstar.plan(grid, start, goal, costs=costs)
    if want is None:
        assert not p.found
        return
    assert close(p.cost, want[0], rel=1e-6), (p.cost, want)
    # Costs are stored as float32: the path's cost recomputed from them.
    c32 = costs.astype(np.float32).astype(float)
    path = [tuple(x) for x in p.path.tolist()]
    recomputed = sum(
        (math.sqrt(2) if a[0] != b[0] and a[1] != b[1] else 1.0) * (c32[a] + c32[b]) / 2
        for a, b in zip(path, path[1:])
    )
    assert close(recomputed, p.cost, rel=1e-6)
    # Dearer ground: the cost is above the length.
    assert p.cost > p.length
    tom = tomstar.plan(grid, start, goal, planner="tom", costs=costs)
    if tom.found:
        check_path(grid, tom.path, start, goal)
        assert tom.cost >= want[0] * (1 - 1e-6)


@pytest.mark.parametrize("clearance", [0.5, 1.0, 1.5, 2.3])
def test_clearance(clearance):
    rng = np.random.default_rng(7)
    grid = rng.random((40, 40)) < 0.05
    start, goal = (20, 0), (20, 39)
    grid[18:23, 0:3] = False
    grid[18:23, 37:40] = False
    want = dijkstra(grid, start, goal, clearance=clearance)
    p = tomstar.plan(grid, start, goal, clearance=clearance)
    if want is None:
        assert not p.found and p.outcome == "no_path"
        return
    assert close(p.length, want[1]), (p.length, want)
    check_path(grid, p.path, start, goal, clearance=clearance)
    plain = tomstar.plan(grid, start, goal)
    assert p.length >= plain.length - 1e-9


def test_clearance_blocks_the_start():
    grid = np.zeros((10, 10), dtype=bool)
    grid[5, 1] = True
    p = tomstar.plan(grid, (5, 0), (5, 9), clearance=1.0)
    assert not p.found and p.outcome == "no_path"
    assert "clearance" in p.message


def test_inflation():
    rng = np.random.default_rng(3)
    grid, start, goal = random_grid(rng, 30, 30, 0.1)
    infl = (4.0, 0.8)
    want = dijkstra(grid, start, goal, inflation=infl, clearance=0.5)
    p = tomstar.plan(grid, start, goal, inflation=infl, clearance=0.5)
    assert want is not None and p.found
    assert close(p.cost, want[0], rel=1e-6), (p.cost, want)


def test_compare_rows_and_gaps():
    grid, start, goal = open_problem(1)
    rows = tomstar.compare(grid, start, goal, ["dijkstra", "octile", "manhattan", "jps", "tom"])
    assert [r.planner for r in rows] == ["astar", "astar", "astar", "jps", "tom"]
    assert [r.method for r in rows][:3] == ["A* Dijkstra", "A* Diagonal", "A* Manhattan"]
    cut = dijkstra(grid, start, goal)
    nocut = dijkstra(grid, start, goal, corners="no-cut")
    assert close(rows[0].optimal, cut[0]) and close(rows[3].optimal, nocut[0])
    assert rows[0].gap_pct == 0 and rows[1].gap_pct == 0 and rows[3].gap_pct == 0
    assert rows[2].gap_pct >= 0
    # The study's default set: the four heuristics and TOM.
    default = tomstar.compare(grid, start, goal)
    assert [r.planner for r in default] == ["astar"] * 4 + ["tom"]
    again = tomstar.compare(grid, start, goal, ["octile"], repeat=3)
    assert len(again[0].times_ms) == 3 and close(again[0].length, rows[1].length)


@pytest.mark.parametrize("connectivity,corners", RULES)
@pytest.mark.parametrize("seed", range(4))
def test_replanner_matches_planning_from_scratch(seed, connectivity, corners):
    rng = np.random.default_rng(200 + seed)
    grid, start, goal = random_grid(rng, 30, 30, 0.15)
    r = tomstar.Replanner(grid, start, goal, connectivity=connectivity, corners=corners)
    first = r.plan()
    want = dijkstra(grid, start, goal, connectivity=connectivity, corners=corners)
    assert first.found == (want is not None)
    if want is not None:
        assert close(first.length, want[1])
    for step in range(12):
        # A batch of random edits, never on the ends.
        cells = rng.integers(0, 30, size=(rng.integers(1, 25), 2))
        cells = [tuple(c) for c in cells.tolist() if tuple(c) not in (r.start, goal)]
        value = bool(rng.random() < 0.7)
        r.set_cells(cells, value)
        for c in cells:
            grid[c] = value
        got = r.plan()
        want = dijkstra(grid, r.start, goal, connectivity=connectivity, corners=corners)
        scratch = tomstar.plan(
            grid, r.start, goal, planner="dijkstra", connectivity=connectivity, corners=corners
        )
        assert got.found == (want is not None) == scratch.found, step
        if want is not None:
            assert close(got.cost, want[0]) and close(got.cost, scratch.cost), (got, want)
            check_path(grid, got.path, r.start, goal, connectivity=connectivity, corners=corners)
            # The robot drives a few cells along the path (short of the goal).
            k = min(3, len(got.path) - 3)
            if k > 0:
                r.move_start(tuple(got.path[k]))
    d = got.to_dict()
    assert set(d) == set(tomstar._replan_step_keys())
    assert d["scratch_length"] is None


def test_replanner_scratch_and_refusals():
    grid = np.zeros((8, 8), dtype=bool)
    r = tomstar.Replanner(grid, (0, 0), (7, 7))
    p = r.plan(scratch=True)
    d = p.to_dict()
    assert d["step"] == 0 and close(d["scratch_length"], p.length)
    with pytest.raises(tomstar.Error, match="goal"):
        r.set_cells([(7, 7)], 1)
    with pytest.raises(tomstar.Error, match="outside"):
        r.set_cells([(8, 0)], 1)
    with pytest.raises(tomstar.Error, match="outside"):
        r.set_cells([(-1, 0)], 1)
    # A refused batch changed nothing.
    assert close(r.plan().length, p.length)
    # A wall that cuts the goal off.
    r.set_cells([(6, c) for c in range(8)], True)
    q = r.plan()
    assert not q.found and q.outcome == "no_path" and q.message
    assert q.to_dict()["step"] == 2
