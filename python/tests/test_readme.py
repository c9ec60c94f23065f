"""The README's Python figures against fresh runs: its example prints what
its comments say, and the speed tables' lengths (tomstar's own, and the
optimal ones that tomstar's A* must equal) are what tomstar gives now. Times
are the benchmark's (python/bench/bench.py) and are not compared."""

from __future__ import annotations

import contextlib
import importlib.util
import io
import re
from pathlib import Path

import tomstar

REPO = Path(__file__).resolve().parents[2]
README = (REPO / "README.md").read_text()


def section(title: str) -> str:
    start = README.index(title)
    end = README.find("\n## ", start + 1)
    return README[start:end]


def test_the_readme_example_prints_what_its_comments_say():
    text = section("## From Python")
    code = re.search(r"```python\n(.*?)```", text, re.S).group(1)
    # The plot needs matplotlib, which is not a dependency: the lines from
    # its import on are left out.
    code = code.split("import matplotlib")[0]
    expected = []
    for line in code.splitlines():
        if line.startswith("print(") and "#" in line:
            expected.append(line.split("#", 1)[1].split())
    assert len(expected) == 3, code
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        exec(compile(code, "README.md", "exec"), {})
    printed = [l.split() for l in out.getvalue().splitlines()]
    # The second print shows the path's first rows: the comment describes
    # them instead of giving their values.
    for said, got in zip([expected[0], expected[2]], [printed[0], printed[-1]]):
        # "(and the ms)" stands for the last value printed, a time, which
        # is not compared.
        if said[-3:] == ["(and", "the", "ms)"]:
            said, got = said[:-3], got[:-1]
        assert len(said) == len(got), (said, got)
        for s, g in zip(said, got):
            if s.endswith("..."):
                assert g.startswith(s[:-3]), (said, got)
            else:
                assert s == g, (said, got)


def table(header: str):
    lines = README.splitlines()
    at = next(i for i, l in enumerate(lines) if l.startswith(header))
    rows = []
    for l in lines[at + 2 :]:
        if not l.startswith("|"):
            break
        rows.append([c.strip() for c in l.strip().strip("|").split("|")])
    return rows


def test_the_overhead_table_lengths_hold():
    grid, start, goal, _ = tomstar.read_map(REPO / "maps/ryu2_refined_240.map")
    rows = table("| planner | runs | planner's time_ms |")
    assert [r[0] for r in rows] == ["astar", "tom"]
    for r in rows:
        p = tomstar.plan(grid, start, goal, planner=r[0])
        assert f"{p.length:.3f}" == r[5], r


def bench_module():
    spec = importlib.util.spec_from_file_location("bench", REPO / "python/bench/bench.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_the_side_by_side_lengths_hold():
    """tomstar's rows, and the optimal packages' rows (scipy's Dijkstra with
    corner cutting, python-pathfinding without) against tomstar's A* under
    the same rule, on the benchmark's own problems (the MovingAI maps when
    the data folder is beside the clone)."""
    bench = bench_module()
    data = REPO.parent / "shared" / "data"
    rows = table("| map | package | ms | length | rules |")
    fresh = {}
    with contextlib.redirect_stdout(io.StringIO()):
        for label, grid, start, goal in bench.problems(data):
            for corners in ("cut", "no-cut"):
                fresh[(label, corners)] = tomstar.plan(grid, start, goal, corners=corners).length
    checked = 0
    for label, package, _ms, length, rules, _speed in rows:
        if package == "tomstar":
            corners = rules.split("corners=")[1]
        elif package == "scipy csgraph.dijkstra":
            corners = "cut"
        elif package == "python-pathfinding":
            corners = "no-cut"
        else:
            continue  # pyastar2d is not optimal: its length is its own
        if (label, corners) not in fresh:
            assert label.startswith("MovingAI") and not (data / "movingai").is_dir(), label
            continue
        assert f"{fresh[(label, corners)]:.3f}" == length, (label, package)
        checked += 1
    assert checked >= 4
