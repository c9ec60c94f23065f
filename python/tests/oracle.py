"""An independent Dijkstra and path checks for the tests: written from the
rules as the library documents them (src/planner/grid.rs, src/terrain.rs),
sharing no code with it.

Moves: 4-connected (up, down, left, right, cost 1) or 8-connected (plus the
diagonals, cost sqrt 2). With corner cutting ("cut") a diagonal needs only
its target free; without ("no-cut") both side cells must be free too. A step
from a to b costs its length times (cost(a) + cost(b)) / 2. Clearance R
blocks every cell whose centre is within Euclidean distance <= R of an
obstacle cell's centre. Inflation (radius, scale) adds
4 * exp(-scale * max(d - R, 0)) to a free cell at distance d <= radius.
"""

from __future__ import annotations

import heapq
import math

import numpy as np

SQRT2 = math.sqrt(2.0)


def moves(connectivity: int = 8):
    """(dr, dc, length) of every move."""
    straight = [(-1, 0, 1.0), (1, 0, 1.0), (0, -1, 1.0), (0, 1, 1.0)]
    if connectivity == 4:
        return straight
    return straight + [(-1, -1, SQRT2), (-1, 1, SQRT2), (1, -1, SQRT2), (1, 1, SQRT2)]


def step_ok(free: np.ndarray, a, b, corners: str) -> bool:
    """Whether the single step a -> b is legal on `free` (bool, True = passable)."""
    rows, cols = free.shape
    (r, c), (r2, c2) = a, b
    dr, dc = r2 - r, c2 - c
    if max(abs(dr), abs(dc)) != 1:
        return False
    if not (0 <= r2 < rows and 0 <= c2 < cols) or not free[r2, c2]:
        return False
    if dr != 0 and dc != 0 and corners == "no-cut":
        return bool(free[r + dr, c] and free[r, c + dc])
    return True


def blocked_by_clearance(obstacle: np.ndarray, clearance: float) -> np.ndarray:
    """Obstacles plus every cell within `clearance` of an obstacle centre."""
    blocked = obstacle.copy()
    if clearance <= 0:
        return blocked
    rows, cols = obstacle.shape
    obs = np.argwhere(obstacle)
    if len(obs) == 0:
        return blocked
    rr, cc = np.mgrid[0:rows, 0:cols]
    for r, c in obs:
        blocked |= (rr - r) ** 2 + (cc - c) ** 2 <= clearance * clearance
    return blocked


def inflated_costs(obstacle, costs, clearance, inflation):
    """Per-cell costs with inflation, as float32 like the library stores them."""
    rows, cols = obstacle.shape
    base = np.ones((rows, cols)) if costs is None else np.asarray(costs, dtype=float)
    if inflation is None:
        return base.astype(np.float32).astype(float)
    radius, scale = inflation
    obs = np.argwhere(obstacle)
    rr, cc = np.mgrid[0:rows, 0:cols]
    d2 = np.full((rows, cols), np.inf)
    for r, c in obs:
        d2 = np.minimum(d2, (rr - r) ** 2 + (cc - c) ** 2)
    d = np.sqrt(d2)
    extra = np.where(d <= radius, 4.0 * np.exp(-scale * np.maximum(d - clearance, 0.0)), 0.0)
    base32 = base.astype(np.float32).astype(float)
    out = np.where(extra > 0, (base32 + extra).astype(np.float32).astype(float), base32)
    return out


def dijkstra(
    obstacle,
    start,
    goal,
    *,
    connectivity: int = 8,
    corners: str = "cut",
    costs=None,
    clearance: float = 0.0,
    inflation=None,
):
    """(cost, length) of the cheapest path, or None. Ties in cost keep the
    first length found; callers compare costs (and lengths on uniform ground,
    where they are the same)."""
    obstacle = np.asarray(obstacle) != 0
    blocked = blocked_by_clearance(obstacle, clearance)
    free = ~blocked
    start, goal = tuple(start), tuple(goal)
    if not free[start] or not free[goal]:
        return None
    cost_of = inflated_costs(obstacle, costs, clearance, inflation)
    rows, cols = obstacle.shape
    best = {start: 0.0}
    length = {start: 0.0}
    heap = [(0.0, start)]
    done = set()
    while heap:
        d, a = heapq.heappop(heap)
        if a in done:
            continue
        done.add(a)
        if a == goal:
            return d, length[a]
        for dr, dc, step in moves(connectivity):
            b = (a[0] + dr, a[1] + dc)
            if not (0 <= b[0] < rows and 0 <= b[1] < cols):
                continue
            if not step_ok(free, a, b, corners):
                continue
            nd = d + step * (cost_of[a] + cost_of[b]) / 2.0
            if nd < best.get(b, math.inf) - 1e-12:
                best[b] = nd
                length[b] = length[a] + step
                heapq.heappush(heap, (nd, b))
    return None


def check_path(obstacle, path, start, goal, *, connectivity=8, corners="cut", clearance=0.0):
    """Asserts that `path` runs from start to goal through free cells by legal
    moves; returns its length."""
    obstacle = np.asarray(obstacle) != 0
    free = ~blocked_by_clearance(obstacle, clearance)
    path = [tuple(int(x) for x in p) for p in path]
    assert path, "empty path"
    assert path[0] == tuple(start), f"path starts at {path[0]}, not {start}"
    assert path[-1] == tuple(goal), f"path ends at {path[-1]}, not {goal}"
    total = 0.0
    for a, b in zip(path, path[1:]):
        assert free[a], f"{a} is not free"
        if connectivity == 4:
            assert abs(a[0] - b[0]) + abs(a[1] - b[1]) == 1, f"{a} -> {b} is not a 4-connected step"
        assert step_ok(free, a, b, corners), f"{a} -> {b} is not a legal step ({corners})"
        total += SQRT2 if a[0] != b[0] and a[1] != b[1] else 1.0
    assert free[path[-1]]
    return total


def random_grid(rng: np.random.Generator, rows: int, cols: int, density: float):
    """A random grid with a free start (top-left area) and goal (bottom-right)."""
    grid = rng.random((rows, cols)) < density
    start, goal = (0, 0), (rows - 1, cols - 1)
    grid[start] = grid[goal] = False
    return grid, start, goal
