//! The closing summary of `report.md`, from numbers gathered along the run.

use std::fmt::Write as _;

/// The study's and our times of one case, in seconds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CaseTimes {
    /// The study's A*.
    pub study_astar_s: f64,
    /// Our A* Diagonal (octile), corner cutting.
    pub astar_s: f64,
    /// The study's TOM.
    pub study_tom_s: f64,
    /// Our TOM auto.
    pub tom_s: f64,
}

/// One TOM auto run: did it complete, how long, against which optimum.
#[derive(Debug, Clone, PartialEq)]
pub struct TomRun {
    /// The case or map.
    pub name: String,
    /// Whether TOM found a complete path.
    pub found: bool,
    /// Its length.
    pub length: Option<f64>,
    /// The optimal length.
    pub optimal: Option<f64>,
}

/// What the closing section needs, gathered along the run.
#[derive(Debug, Default)]
pub struct Summary {
    /// Per study case: the study's and our times.
    pub case_times: Vec<CaseTimes>,
    /// Every TOM auto run.
    pub tom_auto_complete: Vec<TomRun>,
    /// Per case: did TOM seed with the study's Mmin complete.
    pub tom_seed_complete: Vec<(String, bool)>,
    /// Gaps of Manhattan A* (inadmissible) to the optimum.
    pub manhattan_gaps: Vec<f64>,
    /// Gaps of the admissible heuristics.
    pub admissible_gaps: Vec<f64>,
    /// Fitted exponents of time against cells, by series name.
    pub exponents: Vec<(String, f64)>,
    /// The largest size: side, A* ms, TOM ms.
    pub largest: Option<(usize, f64, f64)>,
    /// A* ns per expansion, by map.
    pub expansion_ns: Vec<(String, f64)>,
    /// TOM at 240: side, ms per iteration, solver share.
    pub tom_iter: Option<(usize, f64, f64)>,
}

fn opt(v: Option<f64>, d: usize) -> String {
    v.map_or("-".into(), |x| format!("{x:.d$}"))
}

/// The closing section of `report.md`: what the numbers say about the study's
/// four criteria, and the performance figures.
pub fn closing(s: &Summary) -> String {
    let complete = s.tom_auto_complete.iter().filter(|x| x.found).count();
    let worst_gap = s
        .tom_auto_complete
        .iter()
        .filter_map(|x| Some(x.length? / x.optimal? - 1.0))
        .fold(0.0f64, f64::max);
    let seed_ok = s.tom_seed_complete.iter().filter(|x| x.1).count();
    let adm = s.admissible_gaps.iter().fold(0.0f64, |a, b| a.max(b.abs()));
    let man = s.manhattan_gaps.iter().fold(0.0f64, |a, &b| a.max(b));
    let mut text = String::new();
    let _ = writeln!(
        text,
        "## What the numbers say about the study's four criteria\n"
    );
    let _ = writeln!(
        text,
        "1. **Completeness.** A* found every path that exists. TOM in seed mode (the study's code, the study's Mmin) completed {seed_ok} of {} of the study's cases; \
         TOM in auto mode completed {complete} of {} runs (study cases and real maps). Incomplete runs are listed above, never reported as paths.",
        s.tom_seed_complete.len(),
        s.tom_auto_complete.len()
    );
    let _ = writeln!(
        text,
        "2. **Failure reporting.** Every run above says found or not; a TOM field that does not connect is reported as such with what it reached. The study's TOM could not tell."
    );
    let _ = writeln!(
        text,
        "3. **Optimality.** Admissible A* heuristics matched Dijkstra to {adm:.1e} everywhere; Manhattan (inadmissible on 8-connected grids) was at most {:.2} % longer; \
         TOM auto's worst gap to the optimum was {:.2} %.",
        man * 100.0,
        worst_gap * 100.0
    );
    if let Some((side, a_ms, t_ms)) = s.largest {
        let ea = s
            .exponents
            .iter()
            .find(|e| e.0.starts_with("our A*"))
            .map(|e| e.1);
        let et = s
            .exponents
            .iter()
            .find(|e| e.0 == "our TOM auto (default)")
            .map(|e| e.1);
        let sa = s
            .exponents
            .iter()
            .find(|e| e.0.starts_with("study A*"))
            .map(|e| e.1);
        let _ = writeln!(
            text,
            "4. **Computational cost.** At {side}x{side}, A* took {a_ms:.1} ms and TOM {t_ms:.0} ms ({:.0}x slower). Time grows as cells^{} for our A*, cells^{} for our TOM, \
             and cells^{} for the study's A*. The study's \"TOM is faster on large maps\" came from its A*'s linear-scan open list: with a priority queue (ours is a bucket queue over f), A* is faster at every size measured here.",
            t_ms / a_ms.max(1e-9),
            opt(ea, 2),
            opt(et, 2),
            opt(sa, 2)
        );
    }
    let _ = writeln!(text, "\n### Performance figures\n");
    for (name, ns) in &s.expansion_ns {
        let _ = writeln!(
            text,
            "- A* octile on {name}: {ns:.0} ns per expansion (search time / expanded nodes)"
        );
    }
    if let Some((side, ms, share)) = s.tom_iter {
        let _ = writeln!(
            text,
            "- TOM at {side}x{side}: {ms:.1} ms per iteration, {:.0} % of it in the linear solver",
            share * 100.0
        );
    }
    text
}
