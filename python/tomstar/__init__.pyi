"""tomstar: 2D robot path planning on NumPy occupancy grids (type stubs)."""

from collections.abc import Iterable, Sequence
from os import PathLike
from typing import Any, Literal, SupportsIndex, overload

import numpy as np
import numpy.typing as npt

Cell = tuple[SupportsIndex, SupportsIndex] | Sequence[SupportsIndex] | npt.NDArray[np.integer]
"""A cell (row, col), 0-based, row 0 at the top."""

PlannerName = Literal[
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
Heuristic = Literal["octile", "euclidean", "manhattan", "dijkstra"]
Corners = Literal["cut", "no-cut"]
Mass = Literal["auto", "seed", "euclidean"]
Solver = Literal["auto", "direct", "recycled", "mg"]

class Error(ValueError):
    """Bad input (a shape mismatch, a start on an obstacle or outside the
    grid, a cost below 1, NaN, an unknown planner, an option the planner
    does not read): the one-line reason the CLI gives."""

class Plan:
    """The result of a plan. Lengths count 1 per straight step and sqrt 2
    per diagonal; times are in milliseconds."""

    @property
    def found(self) -> bool:
        """Whether a complete path start -> stops -> goal was found."""
    @property
    def outcome(self) -> Literal["found", "no_path", "planner_failed"]:
        """"no_path": no free path exists; "planner_failed": one exists,
        but this planner did not find it (TOM's field did not connect)."""
    @property
    def length(self) -> float | None:
        """The path's length in cells, or None."""
    @property
    def cost(self) -> float | None:
        """The path's cost (per step its length times the mean of its two
        cells' costs; the length on uniform ground), or None."""
    @property
    def path(self) -> npt.NDArray[np.int64]:
        """An (N, 2) array of (row, col), start first; Theta*'s waypoints;
        (0, 2) when not found."""
    @property
    def expanded(self) -> int | None:
        """Nodes expanded (A*, JPS, Theta*, the hybrid, D* Lite), or None (TOM)."""
    @property
    def iterations(self) -> int | None:
        """TOM's optimisation iterations summed over the legs, or None."""
    @property
    def time_ms(self) -> float:
        """The planner's own time (the median over `repeat` runs)."""
    @property
    def times_ms(self) -> list[float]:
        """Every run's time."""
    @property
    def message(self) -> str | None:
        """Why there is no path (None when found)."""
    @property
    def density(self) -> npt.NDArray[np.float64] | None:
        """TOM's final material density (0 void .. 1 solid), shaped like the
        grid (the last leg's), or None for other planners."""
    @property
    def mmin(self) -> float | None:
        """TOM's final mass bound (a fraction of the cells), or None."""
    @property
    def method(self) -> str:
        """The label: "A* Diagonal", "TOM (auto)", "JPS", "D* Lite", ..."""
    @property
    def planner(self) -> Literal["astar", "tom", "jps", "theta", "hybrid", "dstar"]:
        """Which planner ran."""
    @property
    def optimal(self) -> float | None:
        """compare(): Dijkstra's cost under this planner's move rules."""
    @property
    def gap_pct(self) -> float | None:
        """compare(): how much dearer than `optimal`, in percent."""
    def to_dict(self) -> dict[str, Any]:
        """Exactly the object `tomstar plan --json` prints (a Replanner's
        plan: `tomstar replan --json`'s step; its scratch_* keys are None
        unless plan(scratch=True))."""

def plan(
    grid: npt.ArrayLike,
    start: Cell,
    goal: Cell,
    *,
    planner: PlannerName | str = "astar",
    heuristic: Heuristic | str | None = None,
    corners: Corners | None = None,
    connectivity: Literal[8, 4] | None = None,
    stops: Iterable[Cell] = (),
    costs: npt.ArrayLike | None = None,
    clearance: float = 0.0,
    inflation: tuple[float, float] | None = None,
    mass: Mass | None = None,
    mmin: float | None = None,
    mass_factor: float | None = None,
    max_iter: int | None = None,
    solver: Solver | None = None,
    repeat: int = 1,
) -> Plan:
    """Plans a path on an occupancy grid.

    grid: any 2-D array (bool, int or float, any memory layout), non-zero
    (True) = obstacle. start, goal, stops: (row, col); the planner chooses
    the stops' visiting order. planner: "astar" (with `heuristic`),
    "dijkstra", "euclidean", "manhattan", "octile", "jps", "theta" (both
    8-connected without corner cutting), "hybrid", "tom" (auto mass),
    "tom-seed", "tom-euclidean". corners: "cut" (a diagonal needs its target
    free, the study's rule) or "no-cut" (both side cells free too).
    costs: per-cell costs >= 1, the grid's shape (ignored on obstacles).
    clearance: the robot's radius in cells (cells within it of an obstacle
    are blocked). inflation: (radius, scale), Nav2-style soft costs near
    obstacles. mass, mmin, mass_factor, max_iter, solver: TOM's settings.
    repeat: runs (times are the median).

    heuristic, corners, connectivity, mass, solver: None takes the default
    ("octile", "cut", 8, "auto", "auto") without giving the option. An
    option given (even with its default's value) that the chosen planner
    does not read is refused, never ignored (corners="cut" with JPS, which
    plans without corner cutting; corners with connectivity=4).
    Raises tomstar.Error on bad input. The GIL is released while the
    planner runs; Ctrl+C stops it (KeyboardInterrupt).
    """

def compare(
    grid: npt.ArrayLike,
    start: Cell,
    goal: Cell,
    planners: Sequence[PlannerName | str] | None = None,
    *,
    repeat: int = 1,
    corners: Corners | None = None,
    connectivity: Literal[8, 4] | None = None,
    stops: Iterable[Cell] = (),
    costs: npt.ArrayLike | None = None,
    clearance: float = 0.0,
    inflation: tuple[float, float] | None = None,
    mass: Mass | None = None,
    mmin: float | None = None,
    mass_factor: float | None = None,
    max_iter: int | None = None,
    solver: Solver | None = None,
) -> list[Plan]:
    """Runs several planners on one problem, as `tomstar compare`: one Plan
    per name, in order, each with `optimal` and `gap_pct` (its cost against
    Dijkstra's under its own move rules). planners: names as for plan()
    (default: every A* heuristic and TOM). Options as for plan()."""

@overload
def read_map(
    path: str | PathLike[str],
    *,
    terrain: Literal[False] = False,
    unknown_free: bool = False,
    grey_costs: float | None = None,
) -> tuple[npt.NDArray[np.bool_], tuple[int, int] | None, tuple[int, int] | None, list[tuple[int, int]]]:
    """Reads any map file the CLI reads (the study's .map, MovingAI .map,
    ROS map_server YAML + PGM, PGM, PNG, tomstar terrain maps), by content.

    Returns (grid, start, goal, stops): a bool array (True = obstacle), the
    start and goal (None where the file has none, as ROS maps and
    pictures), and the stopovers. A map with terrain (costs, clearance,
    inflation) is refused unless terrain=True. unknown_free, grey_costs:
    ROS maps and PGMs only, as the CLI's --unknown-free and --grey-costs.
    """

@overload
def read_map(
    path: str | PathLike[str],
    *,
    terrain: Literal[True],
    unknown_free: bool = False,
    grey_costs: float | None = None,
) -> tuple[
    npt.NDArray[np.bool_],
    tuple[int, int] | None,
    tuple[int, int] | None,
    list[tuple[int, int]],
    dict[str, Any],
]:
    """As above, with a fifth item: the terrain as plan()'s keywords,
    {"costs": array or None, "clearance": float, "inflation": (radius,
    scale) or None}, for plan(grid, start, goal, **terrain)."""

class Replanner:
    """D* Lite re-planning for simulation loops: plan, change cells, move the
    start as the robot drives, repair (one D* Lite search per leg)."""

    def __init__(
        self,
        grid: npt.ArrayLike,
        start: Cell,
        goal: Cell,
        *,
        stops: Iterable[Cell] = (),
        connectivity: Literal[8, 4] | None = None,
        corners: Corners | None = None,
        costs: npt.ArrayLike | None = None,
        clearance: float = 0.0,
        inflation: tuple[float, float] | None = None,
    ) -> None:
        """Grid, cells and options as for plan()."""
    def set_cells(self, cells: Iterable[Cell] | npt.ArrayLike, value: object) -> None:
        """Changes cells at once: value truthy = obstacle, falsy = free. A
        refused batch (a cell outside, or blocking the start, a stop or the
        goal) changes nothing. The next plan() repairs the path."""
    def move_start(self, cell: Cell) -> None:
        """Moves the start (the robot drove there); reaching a stop ends its leg."""
    @property
    def start(self) -> tuple[int, int]:
        """The current start."""
    def plan(self, *, scratch: bool = False) -> Plan:
        """Plans (the first time) or repairs the path after the edits since.
        scratch=True also runs A* from scratch on the same map (to_dict's
        scratch_* keys)."""

def _plan_record_keys() -> list[str]: ...
def _replan_step_keys() -> list[str]: ...
