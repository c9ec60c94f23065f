"""tomstar: 2D robot path planning on NumPy occupancy grids.

A*, Dijkstra, Jump Point Search, Theta*, D* Lite re-planning, the TOM->A*
hybrid and the Topology Optimization Method (TOM), from the tomstar Rust
library. A grid is any 2-D array, non-zero (True) = obstacle; cells are
(row, col), row 0 at the top.

>>> import numpy as np, tomstar
>>> grid = np.zeros((20, 30), dtype=bool); grid[5:15, 10] = True
>>> p = tomstar.plan(grid, (10, 2), (10, 25))
>>> p.found, round(p.length, 3)
(True, 27.142)
"""

from tomstar._tomstar import Error, Plan, Replanner, compare, plan, read_map
from tomstar._tomstar import _plan_record_keys, _replan_step_keys  # for the tests

__all__ = ["Error", "Plan", "Replanner", "compare", "plan", "read_map"]
