"""Benchmarks of the Python package (not a test; CI does not run it).

(a) The cost of calling from Python: the wall time of tomstar.plan(...) on a
    NumPy grid (its conversion included) against the planner's own time_ms,
    on maps/ryu2_refined_240.map, for A* and TOM.
(b) Side by side with what a Python user would pick instead, each called
    from Python on the same grids, best of 5: python-pathfinding (A*, no
    corner cutting), pyastar2d (diagonals on), scipy.sparse.csgraph.dijkstra
    on the grid graph, and tomstar's A*. The grids: case 2 refined to
    240x240, and two MovingAI maps from ../shared/data/movingai (skipped when
    absent). Packages that are not installed are skipped.

Run it in a release build (pip install ./python), with the competitors in
the same virtual environment:

    pip install ./python pathfinding pyastar2d scipy
    python python/bench/bench.py            # prints Markdown tables
"""

from __future__ import annotations

import argparse
import math
import os
import platform
import statistics
import time
from pathlib import Path

import numpy as np

import tomstar

REPO = Path(__file__).resolve().parents[2]
SQRT2 = math.sqrt(2.0)


def path_length(cells) -> float:
    cells = np.asarray(cells, dtype=np.int64)
    if len(cells) < 2:
        return 0.0
    d = np.abs(np.diff(cells, axis=0))
    return float(np.where((d[:, 0] > 0) & (d[:, 1] > 0), SQRT2, 1.0).sum())


def best_of(fn, n=5):
    """(best wall seconds, last result)."""
    best, out = math.inf, None
    for _ in range(n):
        t = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t)
    return best, out


# --- (a) overhead -----------------------------------------------------------


def overhead(runs_astar=200, runs_tom=5):
    grid, start, goal, _ = tomstar.read_map(REPO / "maps/ryu2_refined_240.map")
    rows = []
    for planner, runs in (("astar", runs_astar), ("tom", runs_tom)):
        tomstar.plan(grid, start, goal, planner=planner)  # warm up
        walls, owns = [], []
        for _ in range(runs):
            t = time.perf_counter()
            p = tomstar.plan(grid, start, goal, planner=planner)
            walls.append((time.perf_counter() - t) * 1e3)
            owns.append(p.time_ms)
        wall, own = statistics.median(walls), statistics.median(owns)
        rows.append((planner, runs, own, wall, (wall / own - 1) * 100, p.length))
    print("\n(a) Calling from Python: ryu2_refined_240.map (240x240), medians")
    print("| planner | runs | planner's time_ms | Python call, ms | overhead | length |")
    print("|---|---:|---:|---:|---:|---:|")
    for planner, runs, own, wall, pct, length in rows:
        print(f"| {planner} | {runs} | {own:.3f} | {wall:.3f} | {pct:+.1f} % | {length:.3f} |")


# --- (b) side by side --------------------------------------------------------


def far_apart(grid):
    """Two free cells far apart in one connected region: the ends of a double
    sweep of breadth-first searches (as the CLI's --far-apart does)."""
    free = ~grid
    rows, cols = grid.shape

    def bfs(src):
        dist = np.full(grid.shape, -1, dtype=np.int64)
        dist[src] = 0
        frontier = [src]
        while frontier:
            nxt = []
            for r, c in frontier:
                for dr, dc in ((1, 0), (-1, 0), (0, 1), (0, -1)):
                    rr, cc = r + dr, c + dc
                    if 0 <= rr < rows and 0 <= cc < cols and free[rr, cc] and dist[rr, cc] < 0:
                        dist[rr, cc] = dist[r, c] + 1
                        nxt.append((rr, cc))
            frontier = nxt
        return dist

    # The largest region's cell nearest the top-left corner, swept twice.
    seed = tuple(np.argwhere(free)[0])
    d = bfs(seed)
    a = tuple(int(x) for x in np.unravel_index(np.argmax(d), d.shape))
    d = bfs(a)
    b = tuple(int(x) for x in np.unravel_index(np.argmax(d), d.shape))
    return a, b


def problems(data: Path):
    grid, start, goal, _ = tomstar.read_map(REPO / "maps/ryu2_refined_240.map")
    yield "case 2 refined 240x240", grid, start, goal
    for name in ("den520d.map", "Berlin_1_256.map"):
        f = data / "movingai" / name
        if not f.exists():
            print(f"(skipped {name}: not in {data / 'movingai'})")
            continue
        grid, *_ = tomstar.read_map(f)
        s, g = far_apart(grid)
        yield f"MovingAI {name[:-4]} {grid.shape[0]}x{grid.shape[1]}", grid, s, g


def bench_pathfinding(grid, start, goal):
    try:
        from pathfinding.core.diagonal_movement import DiagonalMovement
        from pathfinding.core.grid import Grid
        from pathfinding.finder.a_star import AStarFinder
    except ImportError:
        return None
    matrix = (~grid).astype(np.int64).tolist()  # python-pathfinding: >0 walkable
    pf_grid = Grid(matrix=matrix)
    finder = AStarFinder(diagonal_movement=DiagonalMovement.only_when_no_obstacle)

    def run():
        pf_grid.cleanup()
        s = pf_grid.node(start[1], start[0])  # python-pathfinding's nodes are (x, y)
        g = pf_grid.node(goal[1], goal[0])
        path, _ = finder.find_path(s, g, pf_grid)
        return [(n.y, n.x) for n in path]

    t, path = best_of(run)
    return t, path_length(path), "A*, no corner cutting"


def bench_pyastar2d(grid, start, goal):
    try:
        import pyastar2d
    except ImportError:
        return None
    weights = np.where(grid, np.inf, 1.0).astype(np.float32)

    def run():
        return pyastar2d.astar_path(weights, start, goal, allow_diagonal=True)

    t, path = best_of(run)
    return t, path_length(path), "A*, diagonals"


def grid_graph(grid, corners="cut"):
    """The 8-connected grid graph as a CSR matrix (edge weights 1 and sqrt 2)."""
    from scipy.sparse import csr_matrix

    rows, cols = grid.shape
    free = ~grid
    idx = np.arange(rows * cols).reshape(rows, cols)
    src, dst, w = [], [], []
    for dr, dc in ((0, 1), (1, 0), (1, 1), (1, -1), (0, -1), (-1, 0), (-1, -1), (-1, 1)):
        r0, r1 = max(0, -dr), rows - max(0, dr)
        c0, c1 = max(0, -dc), cols - max(0, dc)
        a = free[r0:r1, c0:c1]
        b = free[r0 + dr : r1 + dr, c0 + dc : c1 + dc]
        ok = a & b
        if dr and dc and corners == "no-cut":
            ok &= free[r0 + dr : r1 + dr, c0:c1] & free[r0:r1, c0 + dc : c1 + dc]
        src.append(idx[r0:r1, c0:c1][ok])
        dst.append(idx[r0 + dr : r1 + dr, c0 + dc : c1 + dc][ok])
        w.append(np.full(ok.sum(), SQRT2 if dr and dc else 1.0))
    src, dst, w = np.concatenate(src), np.concatenate(dst), np.concatenate(w)
    return csr_matrix((w, (src, dst)), shape=(rows * cols, rows * cols))


def bench_scipy(grid, start, goal):
    try:
        from scipy.sparse.csgraph import dijkstra
    except ImportError:
        return None
    graph = grid_graph(grid)
    cols = grid.shape[1]
    s, g = start[0] * cols + start[1], goal[0] * cols + goal[1]

    def run():
        return dijkstra(graph, indices=s)[g]

    t, length = best_of(run)
    return t, float(length), "Dijkstra, corner cutting (graph built beforehand)"


def bench_tomstar(grid, start, goal, corners):
    def run():
        return tomstar.plan(grid, start, goal, corners=corners)

    t, p = best_of(run)
    return t, p.length, f"A*, corners={corners}"


def side_by_side(data: Path):
    print("\n(b) Side by side, each called from Python, best of 5 (wall time, ms)")
    print("| map | package | ms | length | rules | tomstar A* faster by |")
    print("|---|---|---:|---:|---|---:|")
    for label, grid, start, goal in problems(data):
        nocut = bench_tomstar(grid, start, goal, "no-cut")
        cut = bench_tomstar(grid, start, goal, "cut")
        rows = [
            ("python-pathfinding", bench_pathfinding(grid, start, goal), nocut),
            ("pyastar2d", bench_pyastar2d(grid, start, goal), cut),
            ("scipy csgraph.dijkstra", bench_scipy(grid, start, goal), cut),
            ("tomstar", nocut, None),
            ("tomstar", cut, None),
        ]
        for name, res, against in rows:
            if res is None:
                print(f"| {label} | {name} | not installed | | | |")
                continue
            t, length, rules = res
            speed = f"{t / against[0]:.0f}x" if against else ""
            if against and t / against[0] < 10:
                speed = f"{t / against[0]:.1f}x"
            print(f"| {label} | {name} | {t * 1e3:.3f} | {length:.3f} | {rules} | {speed} |")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--data", type=Path, default=REPO.parent / "shared" / "data")
    ap.add_argument("--only", choices=["overhead", "side"], default=None)
    a = ap.parse_args()
    print(
        f"tomstar Python benchmark, {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}, "
        f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
        f"Python {platform.python_version()}, NumPy {np.__version__}"
    )
    if a.only in (None, "overhead"):
        overhead()
    if a.only in (None, "side"):
        side_by_side(a.data)


if __name__ == "__main__":
    main()
