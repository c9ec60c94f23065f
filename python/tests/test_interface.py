"""The package's edges: input types and bad input, the JSON record's keys, map
files, the GIL released, Ctrl+C."""

from __future__ import annotations

import json
import os
import struct
import subprocess
import sys
import textwrap
import threading
import time
import zlib
from pathlib import Path

import numpy as np
import pytest

import tomstar
from oracle import dijkstra

REPO = Path(__file__).resolve().parents[2]
MAPS = REPO / "maps"


def small():
    grid = np.zeros((6, 8), dtype=bool)
    grid[1:5, 4] = True
    return grid, (3, 0), (3, 7)


@pytest.mark.parametrize(
    "convert",
    [
        lambda g: g,
        lambda g: g.astype(np.uint8),
        lambda g: g.astype(np.int64) * 7,
        lambda g: g.astype(np.int16),
        lambda g: g.astype(np.float32) * 0.5,
        lambda g: g.astype(np.float64),
        lambda g: g.astype(np.float16),
        lambda g: g.astype(">i4"),
        lambda g: np.asfortranarray(g),
        lambda g: g.tolist(),
    ],
)
def test_any_array_type_and_layout(convert):
    grid, s, g = small()
    want = tomstar.plan(grid, s, g)
    got = tomstar.plan(convert(grid), s, g)
    assert got.found and got.length == want.length
    assert (got.path == want.path).all()


def test_strided_views():
    rng = np.random.default_rng(1)
    big = rng.random((40, 60)) < 0.2
    view = big[::2, ::-3]  # neither contiguous nor forward
    copy = np.ascontiguousarray(view)
    copy[0, 0] = copy[-1, -1] = False
    view = view.copy()
    view[0, 0] = view[-1, -1] = False
    view = np.asarray(view)[:, ::-1][:, ::-1]
    end = (copy.shape[0] - 1, copy.shape[1] - 1)
    a = tomstar.plan(view, (0, 0), end)
    b = tomstar.plan(copy, (0, 0), end)
    assert a.found == b.found and a.length == b.length


def test_cells_of_any_integer_kind():
    grid, s, g = small()
    a = tomstar.plan(grid, np.array([3, 0]), [np.int32(3), np.uint8(7)])
    assert a.found and tuple(a.path[0]) == s and tuple(a.path[-1]) == g


BAD = [
    (dict(grid=np.zeros((4, 4, 2))), "2-D"),
    (dict(grid=np.zeros((0, 5))), "empty"),
    (dict(grid=np.zeros((9000, 2), dtype=bool)), "over the limit"),
    (dict(grid=np.full((6, 8), np.nan)), "NaN at (0, 0)"),
    (dict(start=(1, 4)), "start (1, 4) is on an obstacle"),
    (dict(goal=(2, 4)), "goal (2, 4) is on an obstacle"),
    (dict(start=(6, 0)), "start (6, 0) is outside the 6x8 map"),
    (dict(start=(-1, 0)), "start (-1, 0) is outside the 6x8 map"),
    (dict(goal=(3, 0)), "same cell"),
    (dict(start=(1.0, 2.0)), "not a cell"),
    (dict(start="ab"), "not a cell"),
    (dict(start=(1, 2, 3)), "not a cell"),
    (dict(costs=np.ones((5, 8))), "costs have shape (5, 8), the grid (6, 8)"),
    (dict(costs=np.full((6, 8), 0.5)), "cost 0.5 at (0, 0) is not a number from 1"),
    (dict(costs=np.full((6, 8), np.nan)), "cost NaN at (0, 0)"),
    (dict(costs=np.full((6, 8), 0.99999999)), "cost 0.99999999"),
    (dict(clearance=-1.0), "clearance"),
    (dict(clearance=float("nan")), "clearance"),
    (dict(inflation=(1.0, -2.0)), "inflation"),
    (dict(planner="dstar"), "unknown planner 'dstar'"),
    (dict(planner="astar,tom"), "one name"),
    (dict(heuristic="chebyshev"), "heuristic"),
    (dict(corners="maybe"), "corners"),
    (dict(connectivity=6), "connectivity=6 is not 8 or 4"),
    (dict(planner="tom", connectivity=4), "connectivity=4 is read by none"),
    (dict(planner="tom", heuristic="manhattan"), "heuristic=\"manhattan\" is read by none"),
    (dict(planner="astar", mmin=0.1), "mmin=0.1 is read by none"),
    (dict(planner="dijkstra", mass="seed"), "mass=\"seed\" is read by none"),
    (dict(planner="dijkstra", heuristic="octile"), "the planner's name fixes it"),
    (dict(planner="jps", corners="cut"), "JPS always plans with corners no-cut"),
    (dict(planner="tom", solver="auto", connectivity=8, corners="cut", heuristic="octile"), "heuristic"),
    (dict(connectivity=4, corners="no-cut"), "no diagonals"),
    (dict(planner="tom", mmin=1.5), "mmin=1.5 is not a mass fraction"),
    (dict(planner="tom", max_iter=0), "max_iter=0"),
    (dict(repeat=0), "repeat=0"),
    (dict(stops=[(1, 4)]), "stop (1, 4) is on an obstacle"),
    (dict(stops=[(0, 0), (0, 0)]), "given twice"),
    (dict(stops=[(3, 0)]), "is the start"),
    (dict(planner="jps", costs=np.full((6, 8), 2.0)), "uniform cost only"),
]


@pytest.mark.parametrize("kwargs,message", BAD, ids=[m for _, m in BAD])
def test_bad_input_raises_one_line(kwargs, message):
    grid, s, g = small()
    args = dict(grid=grid, start=s, goal=g)
    args.update(kwargs)
    grid, s, g = args.pop("grid"), args.pop("start"), args.pop("goal")
    with pytest.raises(tomstar.Error) as e:
        tomstar.plan(grid, s, g, **args)
    text = str(e.value)
    assert message in text, text
    assert "\n" not in text
    assert isinstance(e.value, ValueError)


def test_options_given_with_their_fixed_value_are_accepted():
    grid, s, g = small()
    assert tomstar.plan(grid, s, g, planner="jps", corners="no-cut", connectivity=8).found
    assert tomstar.plan(grid, s, g, planner="tom", connectivity=8, corners="cut").found


def test_compare_refusals():
    grid, s, g = small()
    with pytest.raises(tomstar.Error, match="same planner"):
        tomstar.compare(grid, s, g, ["octile", "astar"])
    with pytest.raises(tomstar.Error, match="no planners"):
        tomstar.compare(grid, s, g, [])
    with pytest.raises(tomstar.Error, match="unknown planner 'x'"):
        tomstar.compare(grid, s, g, ["astar", "x"])
    with pytest.raises(tomstar.Error, match="mmin=0.2 is read by none"):
        tomstar.compare(grid, s, g, ["astar", "jps"], mmin=0.2)
    # Read by one of them: accepted.
    rows = tomstar.compare(grid, s, g, ["astar", "tom"], mmin=0.2)
    assert rows[1].mmin >= 0.2


def cli_binary():
    """The most recently built tomstar binary (CI: cargo test's, in debug)."""
    built = [REPO / "target" / p / "tomstar" for p in ("debug", "release")]
    built = [exe for exe in built if exe.exists()]
    return max(built, key=lambda exe: exe.stat().st_mtime, default=None)


def test_to_dict_has_plan_json_keys():
    grid, start, goal, stops = tomstar.read_map(MAPS / "ryu2_multipath.map")
    p = tomstar.plan(grid, start, goal, stops=stops)
    d = p.to_dict()
    assert list(d) == tomstar._plan_record_keys()
    assert d["length"] == p.length and d["found"] is True and d["outcome"] == "found"
    assert d["path"] == p.path.tolist()
    assert d["map"] == {"file": "<array>", "rows": grid.shape[0], "cols": grid.shape[1]}
    tom = tomstar.plan(grid, start, goal, planner="tom").to_dict()
    assert list(tom) == list(d) and tom["mmin"] is not None and tom["timing"] is not None
    json.dumps(d)  # plain JSON types


def test_to_dict_equals_the_cli():
    exe = cli_binary()
    if exe is None:
        pytest.skip("the tomstar binary is not built (cargo build)")
    path = MAPS / "ryu2_multipath.map"
    for planner in ["astar", "tom", "theta"]:
        out = subprocess.run(
            [str(exe), "plan", str(path), "--planner", planner, "--json"],
            capture_output=True,
            text=True,
            check=True,
        )
        cli = json.loads(out.stdout)
        grid, start, goal, stops = tomstar.read_map(path)
        mine = tomstar.plan(grid, start, goal, stops=stops, planner=planner).to_dict()
        assert list(mine) == list(cli)
        # Everything but the file name and the times agrees.
        timed = {k for k in cli if "ms" in k or k == "timing"}
        for k in set(cli) - timed - {"map"}:
            assert mine[k] == cli[k], k


def write_png(path, gray):
    """A minimal 8-bit greyscale PNG."""
    rows, cols = gray.shape
    raw = b"".join(b"\x00" + bytes(row) for row in gray.astype(np.uint8))

    def chunk(kind, data):
        body = kind + data
        return struct.pack(">I", len(data)) + body + struct.pack(">I", zlib.crc32(body))

    png = b"\x89PNG\r\n\x1a\n"
    png += chunk(b"IHDR", struct.pack(">IIBBBBB", cols, rows, 8, 0, 0, 0, 0))
    png += chunk(b"IDAT", zlib.compress(raw))
    png += chunk(b"IEND", b"")
    path.write_bytes(png)


def test_read_map_every_format(tmp_path):
    # The study's format.
    grid, start, goal, stops = tomstar.read_map(MAPS / "ryu2_multipath.map")
    assert grid.dtype == np.bool_ and grid.ndim == 2
    assert start is not None and goal is not None and not grid[start] and not grid[goal]
    grid, start, goal, stops = tomstar.read_map(str(MAPS / "ryu1_stopover.map"))
    assert len(stops) >= 1
    # MovingAI.
    grid, start, goal, _ = tomstar.read_map(REPO / "tests/fixtures/movingai/maze-32-32-4.map")
    assert grid.shape == (32, 32) and start is None and goal is None and grid.any()
    # Terrain maps: the terrain comes as plan()'s keywords, or the read is refused.
    with pytest.raises(tomstar.Error, match="terrain=True"):
        tomstar.read_map(MAPS / "ryu2_terrain.tmap")
    grid, start, goal, stops, terrain = tomstar.read_map(MAPS / "ryu2_terrain.tmap", terrain=True)
    assert set(terrain) == {"costs", "clearance", "inflation"}
    assert terrain["costs"].shape == grid.shape and terrain["costs"].min() >= 1
    p = tomstar.plan(grid, start, goal, stops=stops, **terrain)
    want = dijkstra(grid, start, goal, **terrain) if not stops else None
    if want is not None:
        assert p.found and abs(p.cost - want[0]) < 1e-6 * want[0]
    plain = tomstar.read_map(MAPS / "ryu2_multipath.map", terrain=True)[4]
    assert plain == {"costs": None, "clearance": 0.0, "inflation": None}
    # PGM and ROS map_server YAML + PGM: 254 free, 0 occupied, 205 unknown.
    img = np.full((5, 7), 254, dtype=np.uint8)
    img[2, 3] = 0
    img[0, 0] = 205
    pgm = b"P5\n7 5\n255\n" + img.tobytes()
    (tmp_path / "m.pgm").write_bytes(pgm)
    grid, start, goal, _ = tomstar.read_map(tmp_path / "m.pgm")
    assert grid.shape == (5, 7) and grid[2, 3] and grid[0, 0] and grid.sum() == 2
    grid, *_ = tomstar.read_map(tmp_path / "m.pgm", unknown_free=True)
    assert not grid[0, 0] and grid.sum() == 1
    (tmp_path / "m.yaml").write_text(
        "image: m.pgm\nresolution: 0.05\norigin: [0.0, 0.0, 0.0]\nnegate: 0\n"
        "occupied_thresh: 0.65\nfree_thresh: 0.196\n"
    )
    grid, start, goal, _ = tomstar.read_map(tmp_path / "m.yaml")
    assert grid.shape == (5, 7) and grid[2, 3] and start is None
    # PNG: dark pixels are obstacles.
    gray = np.full((4, 6), 255)
    gray[1, 2] = 0
    write_png(tmp_path / "m.png", gray)
    grid, *_ = tomstar.read_map(tmp_path / "m.png")
    assert grid.shape == (4, 6) and grid[1, 2] and grid.sum() == 1


def test_read_map_errors(tmp_path):
    with pytest.raises(tomstar.Error, match="nope.map"):
        tomstar.read_map(tmp_path / "nope.map")
    (tmp_path / "bad.map").write_text("0,0,7\n")
    with pytest.raises(tomstar.Error, match="bad.map:1"):
        tomstar.read_map(tmp_path / "bad.map")
    with pytest.raises(tomstar.Error, match="unknown_free applies to ROS maps"):
        tomstar.read_map(MAPS / "maze.map", unknown_free=True)


def big_problem():
    grid, start, goal, _ = tomstar.read_map(MAPS / "ryu2_refined_240.map")
    return grid, start, goal


def timed(fn):
    t = time.perf_counter()
    fn()
    return time.perf_counter() - t


@pytest.mark.skipif((os.cpu_count() or 1) < 2, reason="needs two cores")
def test_threads_plan_in_parallel():
    grid, start, goal = big_problem()
    # A* on a 4x refined copy: long enough (about 50-100 ms) to time.
    big = np.kron(grid, np.ones((4, 4), dtype=bool))
    s, g = (start[0] * 4, start[1] * 4), (goal[0] * 4, goal[1] * 4)

    def work():
        for _ in range(3):
            assert tomstar.plan(big, s, g, planner="dijkstra").found

    work()  # warm the workers
    ratios = []
    # Up to five tries: other processes may share the cores for a while.
    while len(ratios) < 5 and (not ratios or min(ratios) >= 1.6):
        one = timed(work)
        threads = [threading.Thread(target=work) for _ in range(2)]

        def both():
            for t in threads:
                t.start()
            for t in threads:
                t.join()

        two = timed(both)
        ratios.append(two / one)
    assert min(ratios) < 1.6, ratios


def test_python_runs_while_a_planner_runs():
    # Whatever the cores: with the GIL held, the main thread could not run a
    # single bytecode while the planner thread is inside Rust.
    grid, start, goal = big_problem()
    big = np.kron(grid, np.ones((4, 4), dtype=bool))
    s, g = (start[0] * 4, start[1] * 4), (goal[0] * 4, goal[1] * 4)
    done = []
    t = threading.Thread(target=lambda: done.append(tomstar.plan(big, s, g, planner="dijkstra")))
    ticks = 0
    t.start()
    while t.is_alive():
        ticks += 1
        time.sleep(0.001)
    t.join()
    assert done and done[0].found
    assert done[0].time_ms > 20, "the plan must take long enough to watch"
    # About one tick per millisecond; a held GIL would allow one or two.
    assert ticks >= max(5, 0.1 * done[0].time_ms), (ticks, done[0].time_ms)


def test_ctrl_c_stops_a_long_tom_run():
    # In a child process, so that the signal cannot reach the test runner.
    script = textwrap.dedent(
        """
        import json, os, signal, threading, time
        import numpy as np
        import tomstar
        rng = np.random.default_rng(5)
        grid = rng.random((400, 400)) < 0.3
        grid[0, 0] = grid[-1, -1] = False
        t0 = time.perf_counter()
        def fire():
            time.sleep(0.5)
            fire.at = time.perf_counter()
            os.kill(os.getpid(), signal.SIGINT)
        fire.at = None
        threading.Thread(target=fire, daemon=True).start()
        try:
            tomstar.plan(grid, (0, 0), (399, 399), planner="tom", mass="seed", max_iter=100000)
            out = {"interrupted": False, "elapsed": time.perf_counter() - t0}
        except KeyboardInterrupt:
            now = time.perf_counter()
            out = {"interrupted": True, "after_signal": now - fire.at}
        # The package still plans after an interrupt.
        out["then"] = tomstar.plan(np.zeros((5, 5)), (0, 0), (4, 4)).found
        print(json.dumps(out))
        """
    )
    run = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, timeout=120
    )
    assert run.returncode == 0, run.stderr
    out = json.loads(run.stdout)
    assert out["interrupted"], out
    assert out["after_signal"] < 1.5, out
    assert out["then"] is True


def test_the_package_docstring_example_runs():
    import doctest

    failed, tried = doctest.testmod(tomstar, verbose=False)
    assert tried > 0 and failed == 0


def test_the_stubs_match_the_module():
    import ast
    import inspect

    stub = ast.parse((REPO / "python/tomstar/__init__.pyi").read_text())

    def params(fn: ast.FunctionDef):
        a = fn.args
        return [p.arg for p in a.posonlyargs + a.args + a.kwonlyargs if p.arg != "self"]

    checked = 0
    for node in stub.body:
        if isinstance(node, ast.FunctionDef):
            runtime = inspect.signature(getattr(tomstar, node.name))
            if params(node) != list(runtime.parameters) and not any(
                isinstance(d, ast.Name) and d.id == "overload" for d in node.decorator_list
            ):
                raise AssertionError(f"{node.name}: stub {params(node)} != {list(runtime.parameters)}")
            if any(isinstance(d, ast.Name) and d.id == "overload" for d in node.decorator_list):
                assert set(params(node)) == set(runtime.parameters), node.name
            checked += 1
        if isinstance(node, ast.ClassDef):
            cls = getattr(tomstar, node.name)
            for item in node.body:
                if isinstance(item, ast.FunctionDef):
                    assert hasattr(cls, item.name), f"{node.name}.{item.name}"
                    checked += 1
    assert checked >= 20
    assert set(tomstar.__all__) <= {n.name for n in stub.body if hasattr(n, "name")}
