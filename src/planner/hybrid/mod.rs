//! The hybrid TOM -> A* planner the study proposed: a short, rough TOM run
//! narrows A*'s search to a corridor.
//!
//! Per leg: TOM runs a few iterations with a generous mass on the map (on
//! maps above [`HybridParams::tom_cells`] cells, on a copy coarsened by the
//! smallest factor `k` that brings it under). The copy keeps doors narrower
//! than a block open and never joins two rooms through a wall
//! ([`crate::planner::coarse`]). Where it loses the leg's way all the same
//! (rooms under two blocks wide), the blocks of the shortest chain over the
//! map's pieces are opened in it; only if TOM then has nothing to say does it
//! run at half the factor. Meanwhile another core builds the piece graph
//! ([`corridor::PieceGraph`]: connected free cells inside blocks of TOM's
//! size, at most [`COARSE_MARGIN_CELLS`] a side: [`graph_blocks`]). The
//! corridor ([`corridor::Corridor`]) is, in those blocks: the ones where
//! TOM's density exceeds [`HybridParams::threshold`] (on blocks under
//! [`FIELD_BLOCKS_BELOW`] cells a side; on bigger ones only once the
//! corridor is widened), TOM's channel made whole (the cheapest
//! chain of pieces through its field from one end to the other, by steps the
//! fine grid takes too: [`corridor::PieceGraph::chain`]), the shortest such
//! chain whatever the field says, and the leg's ends, dilated by
//! [`HybridParams::margin`] blocks (on a coarsened map, the fewest blocks
//! that cover [`COARSE_MARGIN_CELLS`] fine cells).
//! So it joins the leg's ends by construction, and A* searches only its
//! free cells. Should it still find no path there (TOM had nothing to say,
//! or clutter the copy opened blocks the chain), the threshold is halved and
//! the margin doubled, and A* tries again, at most
//! [`HybridParams::max_widenings`] times; then A* searches the whole map. So
//! the hybrid is complete: it reports "no path" only when the whole-map A*
//! finds none, i.e. exactly when none exists. Its paths are legal on the map
//! (the corridor grid allows a subset of the map's moves under the same
//! rules) but may be longer than the optimum when the corridor misses the
//! shortest way. Each result says whether it is proven optimal: when every
//! move out of the corridor, from the cells A* closed, costs at least the
//! path found ([`corridor::exit_bound`]), no path through the rest of the map
//! can be cheaper.
//!
//! ```
//! use tomstar::planner::hybrid::HybridParams;
//! use tomstar::planner::{NoObserver, PlannerKind, PlannerSpec, plan};
//!
//! let map = tomstar::io::study::parse(include_bytes!("../../../maps/ryu2_multipath.map"))?;
//! let problem = map.problem()?;
//! let r = plan(&problem, &PlannerSpec::Hybrid(HybridParams::default()), &mut NoObserver)?;
//! assert_eq!(r.planner, PlannerKind::Hybrid);
//! assert!(r.found);
//! let report = r.hybrid.as_ref().unwrap();
//! // A* searched a corridor, not the whole 40x40 map.
//! assert!(report.corridor_cells < 40 * 40);
//! assert!(r.length.unwrap() >= 61.2132);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod corridor;

use super::astar::{Step, with_state};
use super::grid::{Connectivity, Corners, Grid};
use super::leg::{Leg, LegOutcome, LegPlanner};
use super::search::Expand;
use super::tom::{MassMode, TomParams};
use super::{CancelOnly, Observer, PlanError, PlanResult, PlannerKind, PlannerSpec};
use crate::map::{Cell, Map, Problem};
use crate::planner::coarse::Coarse;
use corridor::Corridor;
use serde::{Deserialize, Serialize};
use std::time::Instant;

/// The search mark of a corridor cell A* did not reach, beside
/// [`super::astar::OPEN`] and [`super::astar::CLOSED`] (the editor draws the
/// corridor under A*'s sets, see [`crate::palette::CORRIDOR_CELL`]).
pub const CORRIDOR: u8 = 4;

/// How strongly TOM's chain ([`corridor::PieceGraph::chain`]) keeps to dense cells: a
/// step into an empty cell costs twice one into a full cell.
const CHAIN_BIAS: f64 = 1.0;

/// The corridor's margin in TOM's cells for a margin of `margin` and a
/// coarsening by `k`: `margin` on a map TOM sees whole; on a coarsened map
/// exactly the fewest blocks that cover [`COARSE_MARGIN_CELLS`] fine cells,
/// whatever `margin` says (a door a few blocks from the chain's stays in
/// reach where blocks are small, and big blocks are not doubled).
fn margin_blocks(margin: usize, k: usize) -> usize {
    if k > 1 {
        COARSE_MARGIN_CELLS.div_ceil(k)
    } else {
        margin
    }
}

/// The margin, in fine cells, of a corridor on a coarsened map, rounded up
/// to whole blocks: 32 found the optimum on the depot and the small offices,
/// where 2 blocks of 4 or 8 cells were 1.5-3.6 % short of it (a door farther
/// from the chain's). Where blocks are 32 cells or more, one block: two
/// (64-128 cells) made A* expand 1-63 % more (median 30 %) on the 27 such
/// legs of 2400x2400 to 4080x4080 that were tried (offices; case 2 and three
/// other study cases refined; ends as given and far apart) for paths at
/// most 0.023 % shorter; of the bench's rows, the 2040x2040 office with
/// rooms of 60 (blocks of 32) lost 0.12 % by it.
pub const COARSE_MARGIN_CELLS: usize = 32;

/// Below this coarsening factor (blocks of fewer than 16 x 16 cells) the
/// blocks where TOM's field is dense join the first corridor beside its
/// chains; from it up only the chains do, and the dense blocks wait for a
/// widening. A field 15 iterations in, with 4 times TOM's mass, is a
/// channel many blocks wide, and on a copy of big blocks each costs A*
/// thousands of cells: without them A* expanded up to 56 % fewer cells on
/// the bench rows with blocks of 16 cells or more (case 2 refined to
/// 4080x4080: 1.50 -> 0.74 M; the 4080x4080 office with rooms of 120: 1.89
/// -> 0.83 M), with the same lengths on every row. On smaller blocks they
/// cost little and find doors the chains miss (an office of 480x480 with
/// rooms of 40, blocks of 8: 0.24 % longer without them) and carry the
/// certificate (the maze, case 2 at 80x80 and one scanned map are proven
/// optimal with them and not without). A field made on a copy opened along
/// the shortest chain (see the module) may run through the walls it opened:
/// only its chain, made on the real pieces, is used.
pub const FIELD_BLOCKS_BELOW: usize = 16;

/// TOM's iteration cap on a copy of blocks of [`FIELD_BLOCKS_BELOW`] cells
/// or more, where the first corridor takes only TOM's chain from its field
/// and the chain follows where the field runs, not how far it has
/// condensed. On the twelve legs tried (the 3000x3000 and 4080x4080 offices
/// with rooms of 60 and 120, case 2 refined to 2040 and 4080; ends as given
/// and far apart) 8 iterations gave the very lengths 15 did, with A*'s
/// expansions from 1.2 % fewer to 3.4 % more (case 2 at 4080 far apart),
/// and TOM's part of the time nearly halved.
pub const CHAIN_ITERATIONS: usize = 8;

/// Multigrid CG's relative stop in the hybrid's TOM where only its chain is
/// read ([`FIELD_BLOCKS_BELOW`]; [`TomParams::cg_tolerance`], TOM's own: 1e-8).
pub const HYBRID_CG_TOLERANCE: f64 = 1e-2;

/// The blocks of the piece graph and the corridor for TOM's factor `k`:
/// TOM's, at most [`COARSE_MARGIN_CELLS`] cells a side, so that the
/// corridor's margin is one block. A piece of a bigger block is most of a
/// room, and the chains over such pieces, with links as long as their
/// centres are apart, choose doors poorly: on the 4080x4080 office with
/// rooms of 60, TOM on blocks of 64 and its chains on the same blocks led
/// A* 0.52 % past the optimum, on blocks of 32 0.12 %, and A* expanded 42 %
/// fewer cells; on the 3000x3000 offices (TOM's blocks of 47) blocks of 32
/// took A* 18-26 % fewer expansions than blocks of 24 (a margin of two). Blocks
/// of 16 cost the graph more than A* saved.
pub fn graph_blocks(k: usize) -> usize {
    k.clamp(1, COARSE_MARGIN_CELLS)
}

/// The hybrid's settings. The defaults were chosen on the study's maps: a
/// field that has only started to condense already marks the channels worth
/// searching, and a wide margin costs A* little.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct HybridParams {
    /// TOM's iteration cap (default 15: the penalty is still 1 to 1.5, the
    /// field grey but placed), at most [`CHAIN_ITERATIONS`] on a copy of
    /// blocks of [`FIELD_BLOCKS_BELOW`] cells or more.
    pub tom_iterations: usize,
    /// TOM's mass: this times the geodesic start-goal distance over the cell
    /// count (default 4, against TOM's own 1.5: a wider channel).
    pub mass_factor: f64,
    /// A cell is in the corridor when its density exceeds this (default 0.3).
    pub threshold: f64,
    /// The corridor's dilation in TOM cells on a map TOM sees whole (at most
    /// [`HybridParams::tom_cells`] cells; Chebyshev radius; default 2: with
    /// TOM's chain in it the corridor already joins the leg's ends, and the
    /// margin lets A* straighten the way; 1 lost 0.6 % on a MovingAI random
    /// map). On a coarsened map the fewest blocks that cover
    /// [`COARSE_MARGIN_CELLS`] fine cells, whatever this says.
    pub margin: usize,
    /// How often the corridor is widened (threshold halved, margin doubled)
    /// before A* searches the whole map
    /// (default 2).
    pub max_widenings: usize,
    /// TOM runs on a coarsened copy when the map has more cells than this
    /// (default 4096, i.e. 64 x 64).
    pub tom_cells: usize,
    /// A*'s moves (default 8-connected).
    pub connectivity: Connectivity,
    /// A*'s corner rule (default corner cutting, the study's rule).
    pub corners: Corners,
}

impl Default for HybridParams {
    fn default() -> Self {
        HybridParams {
            tom_iterations: 15,
            mass_factor: 4.0,
            threshold: 0.3,
            margin: 2,
            max_widenings: 2,
            tom_cells: 4096,
            connectivity: Connectivity::Eight,
            corners: Corners::Cut,
        }
    }
}

impl HybridParams {
    /// The coarsening factor for a `rows x cols` map: the smallest `k` with
    /// `ceil(rows/k) * ceil(cols/k) <= tom_cells` (1 on small maps).
    ///
    /// ```
    /// use tomstar::planner::hybrid::HybridParams;
    /// let p = HybridParams::default();
    /// assert_eq!(p.coarsening(40, 40), 1);
    /// assert_eq!(p.coarsening(240, 240), 4); // 60 x 60
    /// ```
    pub fn coarsening(&self, rows: usize, cols: usize) -> usize {
        let limit = self.tom_cells.max(1);
        (1..=rows.max(cols).max(1))
            .find(|&k| rows.div_ceil(k) * cols.div_ceil(k) <= limit)
            .unwrap_or(1)
    }

    /// The TOM settings of the hybrid's first phase on a copy coarsened by
    /// `k` (1: the map itself).
    pub fn tom_params(&self, k: usize) -> TomParams {
        // Where the first corridor takes only TOM's chain, which follows
        // where the field runs, not its digits (a widening, rare, seeds the
        // corridor with the field's dense blocks too, as solved).
        let chain_only = k >= FIELD_BLOCKS_BELOW;
        let iterations = if chain_only {
            self.tom_iterations.min(CHAIN_ITERATIONS)
        } else {
            self.tom_iterations
        };
        let defaults = TomParams::default();
        TomParams {
            max_iterations: iterations,
            auto_mass_factor: self.mass_factor,
            mass: MassMode::Auto,
            max_rounds: 0,
            // On the 3000x3000 and 4080x4080 offices, case 2 refined to 2040
            // and 4080 and a 1600x1600 office, ends as given and far apart,
            // CG stopped at 1e-2 with the operator's interpolation from the
            // first solve gave the very corridors, paths and expansions that
            // 1e-8 did, and TOM's part of a 3000x3000 office's plan fell by
            // a fifth (CG iterations 198 -> 129 from the interpolation alone).
            cg_tolerance: if chain_only {
                HYBRID_CG_TOLERANCE
            } else {
                defaults.cg_tolerance
            },
            operator_on_thin_walls: chain_only,
            ..defaults
        }
    }
}

/// The hybrid's own numbers (JSON: `tom_ms`, `astar_ms`, `corridor_cells`,
/// `widenings`, `fallback`, `coarsening`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
pub struct HybridReport {
    /// Time in TOM (building its map, and the piece graph and the chains
    /// over it, included), summed over the legs.
    pub tom_ms: f64,
    /// Time building corridors, summed over the legs.
    pub corridor_ms: f64,
    /// Time in A* (every attempt), summed over the legs.
    pub astar_ms: f64,
    /// Free cells of the corridor A* last searched on each leg, summed (the
    /// whole map's free cells for a leg that fell back).
    pub corridor_cells: usize,
    /// Times a corridor was widened, summed over the legs.
    pub widenings: usize,
    /// Whether some leg fell back to A* on the whole map after its corridors
    /// found no path (a first corridor that is already the whole map, on a
    /// small map or a maze, is searched as the corridor: no fallback).
    pub fallback: bool,
    /// The coarsening factor of TOM's map, the largest over the legs (1: TOM
    /// ran on the map itself). When the coarse copy does not connect a leg's
    /// ends, TOM runs once more at half the factor.
    pub coarsening: usize,
    /// TOM's iterations, summed over the legs.
    pub tom_iterations: u64,
    /// The copy TOM ran on: `pieces` when some leg's TOM ran coarsened,
    /// `blocks` when every leg's ran on the map itself.
    pub coarse_copy: CoarseCopy,
    /// Whether the path is proven a cheapest one for its order of stops: on
    /// every leg, each way out of the corridor A* searched costs at least the
    /// leg found (see [`corridor::exit_bound`]), or the leg searched the
    /// whole map. Otherwise the path is only bounded, by `lower_bound`.
    pub proven_optimal: bool,
    /// A lower bound on the cost of any path visiting the stops in this order
    /// (on uniform ground, its length), summed over the legs: the path's cost
    /// itself when proven optimal.
    pub lower_bound: f64,
    /// The corridors A* last searched, all legs together, row-major (for
    /// drawing; the whole map where a leg fell back).
    #[serde(skip)]
    pub corridor: Vec<bool>,
}

/// The hybrid under the multi-leg driver.
pub struct HybridLegs {
    params: HybridParams,
    report: HybridReport,
    expanded: u64,
    generated: u64,
}

impl HybridLegs {
    /// The hybrid with these settings.
    pub fn new(params: HybridParams) -> HybridLegs {
        HybridLegs {
            params,
            report: HybridReport {
                proven_optimal: true,
                ..HybridReport::default()
            },
            expanded: 0,
            generated: 0,
        }
    }
}

/// Which coarse copy of the map TOM ran on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum CoarseCopy {
    /// The map itself (no coarsening).
    #[default]
    Blocks,
    /// Blocks standing for their main piece of free cells, doors kept
    /// ([`crate::planner::coarse`]): every map TOM runs coarsened on.
    Pieces,
}

/// TOM's map for a leg on the piece copy of `grid` by `k` (see [`crate::planner::coarse`]),
/// with closed doorways reopened until the leg's ends join and its ends
/// marked ([`Coarse::end_far`]); whether they could be marked (the copy
/// holds them).
fn pieces_map(grid: &Grid, leg: Leg, k: usize) -> (Map, bool) {
    let mut coarse = Coarse::new(grid, k);
    let ends = coarse
        .end_far(grid, leg.from)
        .zip(coarse.end_far(grid, leg.to));
    if let Some((s, g)) = ends {
        coarse.reconnect(grid, s, g);
        coarse.map.set(s, Cell::Start);
        coarse.map.set(g, Cell::Goal);
    }
    (coarse.map, ends.is_some())
}

/// `map` (TOM's, by `k`) with the blocks of `chain` (a chain of pieces
/// joining the leg's ends, goal first: [`corridor::PieceGraph::chain`])
/// conducting and the leg's ends marked in their own blocks: a copy that
/// lost the leg's way (rooms under two blocks wide give their cells to the
/// walls' larger sides) then holds it. Such a block may conduct into a
/// neighbour through a wall in TOM's mesh; TOM's chain is still made on the
/// fine pieces, so the corridor only follows real steps.
fn open_chain(map: &mut Map, chain: &[usize], kg: usize, fine: (usize, usize), leg: Leg, k: usize) {
    let gcols = fine.1.div_ceil(kg);
    map.clear_special();
    for &b in chain {
        let (r0, c0) = ((b / gcols) * kg, (b % gcols) * kg);
        let (r1, c1) = ((r0 + kg).min(fine.0) - 1, (c0 + kg).min(fine.1) - 1);
        for (r, c) in [(r0, c0), (r0, c1), (r1, c0), (r1, c1)] {
            map.set((r / k, c / k), Cell::Free);
        }
    }
    map.set((leg.from.0 / k, leg.from.1 / k), Cell::Start);
    map.set((leg.to.0 / k, leg.to.1 / k), Cell::Goal);
}

/// TOM's density on `tom_map` and its iterations, or `None` when TOM had
/// nothing to say (its map does not join the leg's ends, its numerics
/// failed).
fn tom_density<O: Observer + ?Sized>(
    tom_map: Option<Map>,
    params: TomParams,
    observer: &O,
) -> Result<Option<(Vec<f64>, u64)>, PlanError> {
    let Some(tom_map) = tom_map else {
        return Ok(None);
    };
    // Both ends in one coarse block: nothing for TOM to do.
    let Ok(problem) = tom_map.problem() else {
        return Ok(None);
    };
    let check = || observer.cancelled();
    let spec = PlannerSpec::Tom(params);
    // TOM reads its path off its small map with A*: on fresh memory, while
    // this thread's is held, so that the thread's keeps the whole map's size
    // for the A* that follows (a smaller grid gives the memory back, and
    // taking 266 MB again cost 0.1 s a leg at 4080x4080).
    let planned = with_state(|_held| super::plan(&problem, &spec, &mut CancelOnly(&check)));
    match planned {
        Ok(r) => {
            let iterations = r.iterations.unwrap_or(0);
            Ok(r.tom
                .map(|t| t.density)
                .filter(|d| d.len() == tom_map.rows() * tom_map.cols())
                .map(|d| (d, iterations)))
        }
        Err(PlanError::Cancelled) => Err(PlanError::Cancelled),
        // A numerical failure only costs the corridor: A* still plans.
        Err(PlanError::Numerical(_) | PlanError::Unsupported(_)) => Ok(None),
    }
}

/// A leg's path from one A* search, and the lower bound that search proves
/// on the whole map (see [`corridor::exit_bound`]; its own cost when it
/// searched the whole map).
struct Found {
    path: Vec<crate::map::Pos>,
    length: f64,
    cost: f64,
    bound: f64,
}

/// One A* search from `leg.from` to `leg.to` on `grid` (a corridor of
/// `full`, or `full` itself): the path, or `None`; counts its expansions.
fn search<O: Observer + ?Sized>(
    grid: &Grid,
    full: &Grid,
    rim: &[usize],
    leg: Leg,
    observer: &mut O,
    counts: (&mut u64, &mut u64),
) -> Result<Option<Found>, PlanError> {
    let (a, b) = (grid.index(leg.from), grid.index(leg.to));
    let whole = std::ptr::eq(grid, full);
    with_state(|state| {
        let mut s = grid.search(state, a, b, grid.heuristic());
        let end = s.run(observer).ok_or(PlanError::Cancelled)?;
        *counts.0 += s.state().expanded;
        *counts.1 += s.state().generated;
        // The path and its length as every A* leg has them; the search's g
        // is the cost.
        let found = (end == Step::Found).then(|| s.route(grid).zip(s.cost()));
        let Some(((cells, length), cost)) = found.flatten() else {
            return Ok(None);
        };
        let bound = if whole {
            cost
        } else {
            corridor::exit_bound(full, grid, s.state(), leg, rim).min(cost)
        };
        Ok(Some(Found {
            path: cells,
            length,
            cost,
            bound,
        }))
    })
}

impl LegPlanner for HybridLegs {
    fn kind(&self) -> PlannerKind {
        PlannerKind::Hybrid
    }

    fn complete(&self) -> bool {
        true
    }

    fn plan_leg<O: Observer + ?Sized>(
        &mut self,
        problem: &Problem,
        grid: &Grid,
        leg: Leg,
        observer: &mut O,
    ) -> Result<LegOutcome, PlanError> {
        let p = self.params;
        let (rows, cols) = (grid.rows(), grid.cols());
        let mut k = p.coarsening(rows, cols);

        let t = Instant::now();
        let mut copy = CoarseCopy::Blocks;
        let mut tom = None;
        // Whether TOM's field was made on a copy opened along the shortest chain.
        let mut opened = false;
        // The piece graph does not depend on TOM: it is built on another
        // core while the copy and TOM run on this one (at each factor tried;
        // a graph of a factor given up is left to finish unread).
        let graph = std::thread::scope(|scope| -> Result<corridor::PieceGraph, PlanError> {
            let spawn = |k: usize| {
                scope.spawn(move || corridor::PieceGraph::new(grid, graph_blocks(k), leg))
            };
            // A graph whose thread failed is made again here.
            let join = |h: std::thread::ScopedJoinHandle<'_, corridor::PieceGraph>, k: usize| {
                h.join()
                    .unwrap_or_else(|_| corridor::PieceGraph::new(grid, graph_blocks(k), leg))
            };
            let mut pending = spawn(k);
            if k == 1 {
                // The map as the grid sees it (clearance blocked, costs the grid's).
                let mut map = super::tom::as_seen(&problem.map, grid);
                map.clear_special();
                map.set(leg.from, Cell::Start);
                map.set(leg.to, Cell::Goal);
                tom = tom_density(Some(map), p.tom_params(k), observer)?;
                return Ok(join(pending, k));
            }
            // The piece copy, which keeps doors narrower than a block (the
            // block copy, "a block with any obstacle is an obstacle", closes
            // them, and erodes open space by up to a block, so that on case 2
            // refined its channel took the longer way round: +1.2 %).
            copy = CoarseCopy::Pieces;
            let (mut map, held) = pieces_map(grid, leg, k);
            if held {
                tom = tom_density(Some(map.clone()), p.tom_params(k), observer)?;
            }
            if tom.is_some() {
                return Ok(join(pending, k));
            }
            // The copy lost the leg: it holds the shortest chain over the
            // pieces (from the graph, which is needed now) ...
            let graph = join(pending, k);
            if let Some(chain) = &graph.shortest {
                open_chain(&mut map, chain, graph_blocks(k), (rows, cols), leg, k);
                tom = tom_density(Some(map), p.tom_params(k), observer)?;
                if tom.is_some() {
                    opened = true;
                    return Ok(graph);
                }
            }
            // ... or, when TOM still has nothing to say, the copy at half
            // the factor.
            k = k.div_ceil(2);
            pending = spawn(k);
            let (map, held) = pieces_map(grid, leg, k);
            if held {
                tom = tom_density(Some(map), p.tom_params(k), observer)?;
            }
            Ok(join(pending, k))
        })?;
        // The chains join the leg's ends whatever TOM said: TOM's, through
        // its field, and the shortest over the pieces. Both, because a field
        // 15 iterations in can favour the wrong doors: on an office of
        // 3000x3000 with rooms of 120 and its ends far apart TOM's chain
        // alone led A* 7.4 % past the optimum, the shortest chain to it.
        let field = tom.as_ref().map(|t| corridor::Field {
            density: &t.0,
            k,
            cols: cols.div_ceil(k),
        });
        // Without a field TOM's chain is the shortest one.
        let mut chain = match field {
            Some(_) => graph.chain(field, CHAIN_BIAS),
            None => graph.shortest.clone(),
        }
        .unwrap_or_default();
        if field.is_some() {
            chain.extend(graph.shortest.iter().flatten());
        }
        let kg = graph_blocks(k);
        if copy == CoarseCopy::Pieces {
            self.report.coarse_copy = copy;
        }
        self.report.coarsening = self.report.coarsening.max(k);
        self.report.tom_ms += t.elapsed().as_secs_f64() * 1e3;
        self.report.tom_iterations += tom.as_ref().map_or(0, |t| t.1);

        let free = graph.free;
        let before = self.expanded;
        let mut previous_cells = 0;
        let mut whole_at_once = false;
        for attempt in 0..=p.max_widenings {
            let t = Instant::now();
            // Widening: half the threshold (a grey, broken channel joins up)
            // and twice the margin.
            // TOM's dense blocks join a first corridor only where they are
            // small; on coarser copies its chain says where its field runs.
            let seeds = if (k < FIELD_BLOCKS_BELOW && !opened) || attempt > 0 {
                field
            } else {
                None
            };
            let corridor = Corridor::new(
                grid,
                seeds,
                &chain,
                kg,
                p.threshold / f64::from(1u32 << attempt.min(31)),
                margin_blocks(p.margin, kg) << attempt.min(16),
                leg,
            );
            let cells = corridor.cells;
            // A corridor as large as the map, or no larger than the last one,
            // would repeat a search: go on to the next step at once.
            if cells == free {
                // The first corridor already holds the whole map (a small
                // map, a maze): A* on the whole map is the corridor's
                // search, not a fallback from it.
                whole_at_once = attempt == 0;
                self.report.corridor_ms += t.elapsed().as_secs_f64() * 1e3;
                break;
            }
            if attempt > 0 {
                self.report.widenings += 1;
            }
            if cells == previous_cells {
                self.report.corridor_ms += t.elapsed().as_secs_f64() * 1e3;
                continue;
            }
            previous_cells = cells;
            let rim = corridor.rim();
            // The corridor keeps the map's cell costs: A* in it plans cost, not length.
            let mut blocks = corridor;
            let corridor = Grid::from_mask_costs(
                rows,
                cols,
                std::mem::take(&mut blocks.mask),
                grid.costs().map(<[f32]>::to_vec),
                grid.connectivity(),
                grid.corners(),
            );
            self.report.corridor_ms += t.elapsed().as_secs_f64() * 1e3;
            let t = Instant::now();
            let found = search(
                &corridor,
                grid,
                &rim,
                leg,
                observer,
                (&mut self.expanded, &mut self.generated),
            )?;
            self.report.astar_ms += t.elapsed().as_secs_f64() * 1e3;
            if let Some(Found {
                path,
                length,
                cost,
                bound,
            }) = found
            {
                self.report.proven_optimal &= bound >= cost * (1.0 - 1e-12);
                self.report.lower_bound += bound;
                self.report.corridor_cells += cells;
                if self.report.corridor.len() == rows * cols {
                    blocks.mark(&mut self.report.corridor, corridor.passable());
                } else {
                    // The first leg's corridor is the drawn one as it is:
                    // marking it cell by cell into a fresh mask of the map's
                    // size cost 8 ms a leg on a 3000x3000 map.
                    self.report.corridor = corridor.into_passable();
                }
                return Ok(LegOutcome {
                    path: Some(path),
                    length,
                    work: self.expanded - before,
                    detail: None,
                });
            }
        }
        // The whole map: what decides, exactly, whether a path exists.
        self.report.fallback |= !whole_at_once;
        self.report.corridor_cells += free;
        if self.report.corridor.len() == rows * cols {
            for (all, &m) in self.report.corridor.iter_mut().zip(grid.passable()) {
                *all |= m;
            }
        } else {
            self.report.corridor = grid.passable().to_vec();
        }
        let t = Instant::now();
        let found = search(
            grid,
            grid,
            &[],
            leg,
            observer,
            (&mut self.expanded, &mut self.generated),
        )?;
        self.report.astar_ms += t.elapsed().as_secs_f64() * 1e3;
        let (path, length) = match found {
            Some(f) => {
                self.report.lower_bound += f.bound;
                (Some(f.path), f.length)
            }
            None => (None, 0.0),
        };
        Ok(LegOutcome {
            path,
            length,
            work: self.expanded - before,
            detail: None,
        })
    }

    fn finish(self, result: &mut PlanResult) {
        result.expanded = Some(self.expanded);
        result.generated = Some(self.generated);
        result.iterations = Some(self.report.tom_iterations);
        // The hybrid guarantees nothing by itself; a run whose certificate
        // holds is optimal all the same, and says so where every planner does.
        result.admissible = result.found && self.report.proven_optimal;
        result.hybrid = Some(self.report);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tom_is_cut_short_only_where_only_its_chain_is_used() {
        let p = HybridParams::default();
        // The map itself and copies of small blocks: the user's cap.
        // TOM's own solver settings there, as the field itself seeds the
        // corridor.
        let own = TomParams::default();
        for k in [1, 2, FIELD_BLOCKS_BELOW - 1] {
            let t = p.tom_params(k);
            assert_eq!(t.max_iterations, p.tom_iterations, "k {k}");
            assert_eq!(
                (t.cg_tolerance, t.operator_on_thin_walls),
                (own.cg_tolerance, false)
            );
        }
        // Copies of big blocks: at most CHAIN_ITERATIONS, never more than
        // asked, and a solve only as exact as the chain needs.
        for k in [FIELD_BLOCKS_BELOW, 47, 64] {
            let t = p.tom_params(k);
            assert_eq!(t.max_iterations, CHAIN_ITERATIONS, "k {k}");
            assert_eq!(
                (t.cg_tolerance, t.operator_on_thin_walls),
                (HYBRID_CG_TOLERANCE, true)
            );
        }
        let few = HybridParams {
            tom_iterations: 3,
            ..p
        };
        assert_eq!(few.tom_params(64).max_iterations, 3);
    }

    #[test]
    fn coarsening_brings_the_map_under_the_limit() {
        let p = HybridParams::default();
        for (r, c) in [(1, 1), (64, 64), (65, 64), (240, 240), (1000, 17)] {
            let k = p.coarsening(r, c);
            assert!(r.div_ceil(k) * c.div_ceil(k) <= p.tom_cells, "{r}x{c}: {k}");
            assert!(k == 1 || r.div_ceil(k - 1) * c.div_ceil(k - 1) > p.tom_cells);
        }
    }
}
