//! Cancel latency of TOM on big maps: a run on a worker thread is cancelled
//! at several moments and the time until `plan` returns is measured. The
//! ignored benchmark reports the latencies and fails above 100 ms
//! (`cargo test --release --test suite tom_cancel:: -- --ignored --nocapture`).
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests may panic

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};
use tomstar::map::{Cell, Map};
use tomstar::planner::tom::fe::LinearSolver;
use tomstar::planner::tom::{MassMode, TomIteration, TomParams};
use tomstar::planner::{Flow, Observer, PlanError, PlannerSpec, plan};

/// Cancels when the flag is set, as the editor's Stop button does.
struct Stop(Arc<AtomicBool>);

impl Observer for Stop {
    fn tom_iteration(&mut self, _: &TomIteration<'_>) -> Flow {
        if self.cancelled() {
            Flow::Stop
        } else {
            Flow::Continue
        }
    }
    fn cancelled(&self) -> bool {
        self.0.load(Ordering::Relaxed)
    }
}

/// A `side x side` map whose lower 60 % is walled off (so `auto` picks the
/// direct solver), with rooms along the free band.
fn walled_off(side: usize) -> Map {
    let mut m = Map::new(side, side);
    let band = side * 2 / 5;
    for r in 0..side {
        for c in 0..side {
            let wall = r >= band || (c % 50 == 25 && r % 60 > 8);
            if wall {
                m.set((r, c), Cell::Obstacle);
            }
        }
    }
    m.set((3, 3), Cell::Start);
    m.set((band - 4, side - 4), Cell::Goal);
    m
}

/// The refined case 2 at `side` (multigrid in either mode).
fn refined(side: usize) -> Map {
    let m = tomstar::io::study::parse(include_bytes!("../../maps/ryu2_multipath.map")).unwrap();
    m.refine(side / m.rows()).unwrap()
}

/// Starts `params` on `map`, cancels after `after`, returns the latency
/// (cancel to return) and whether the run was cancelled (not finished first).
fn latency(map: &Map, params: &TomParams, after: Duration) -> (Duration, bool) {
    let problem = map.problem().unwrap();
    let flag = Arc::new(AtomicBool::new(false));
    let spec = PlannerSpec::Tom(params.clone());
    let worker_flag = flag.clone();
    let worker = std::thread::spawn(move || {
        let out = plan(&problem, &spec, &mut Stop(worker_flag));
        (Instant::now(), matches!(out, Err(PlanError::Cancelled)))
    });
    std::thread::sleep(after);
    let t = Instant::now();
    flag.store(true, Ordering::Relaxed);
    let (returned, cancelled) = worker.join().unwrap();
    (returned.saturating_duration_since(t), cancelled)
}

#[test]
#[ignore = "benchmark: run in release with --nocapture"]
fn cancel_is_honoured_within_100_ms_on_big_maps() {
    let auto = TomParams::default();
    let seed = TomParams {
        mass: MassMode::Seed,
        ..TomParams::default()
    };
    let direct = TomParams {
        solver: LinearSolver::Direct,
        ..TomParams::default()
    };
    let cases: [(&str, Map, &TomParams); 4] = [
        (
            "walled-off 1000x1000, auto (direct)",
            walled_off(1000),
            &auto,
        ),
        ("960x960 auto (multigrid)", refined(960), &auto),
        ("960x960 seed (multigrid)", refined(960), &seed),
        ("960x960 auto --solver direct", refined(960), &direct),
    ];
    let mut worst = Duration::ZERO;
    for (name, map, params) in &cases {
        let mut line = Vec::new();
        for ms in [30u64, 250, 700, 1500] {
            let (l, cancelled) = latency(map, params, Duration::from_millis(ms));
            if cancelled {
                worst = worst.max(l);
            }
            line.push(format!(
                "after {ms} ms: {:.1} ms{}",
                l.as_secs_f64() * 1e3,
                if cancelled { "" } else { " (finished first)" }
            ));
        }
        println!("{name}: {}", line.join(", "));
    }
    println!("worst cancel latency {:.1} ms", worst.as_secs_f64() * 1e3);
    assert!(worst <= Duration::from_millis(100), "{worst:?}");
}

/// Never cancels; records the longest stretch of a run between two cancel
/// checks, and when it ended.
struct Stretches {
    last: std::cell::Cell<Instant>,
    longest: std::cell::Cell<(Duration, Duration)>,
    t0: Instant,
}

impl Observer for Stretches {
    fn cancelled(&self) -> bool {
        let now = Instant::now();
        let stretch = now - self.last.get();
        if stretch > self.longest.get().0 {
            self.longest.set((stretch, now - self.t0));
        }
        self.last.set(now);
        false
    }
}

/// Case 2 refined to 2040x2040 and 4080x4080 (4 GB): the longest stretch
/// between two cancel checks over a whole run (at most 100 ms; run it
/// alone, as a loaded machine doubles it), and cancels at a quarter, a
/// half and three quarters of the run, timed until `plan` returns (the
/// leg's memory is freed aside, so its unmapping is not waited for).
#[test]
#[ignore = "benchmark: 4 GB, ~1 minute; run in release with --nocapture"]
fn cancel_is_honoured_within_100_ms_on_the_biggest_maps() {
    let mut worst = Duration::ZERO;
    let mut longest_anywhere = Duration::ZERO;
    for side in [2040, 4080] {
        let map = refined(side);
        let problem = map.problem().unwrap();
        let t0 = Instant::now();
        let observer = Stretches {
            last: std::cell::Cell::new(t0),
            longest: std::cell::Cell::new((Duration::ZERO, Duration::ZERO)),
            t0,
        };
        let mut observer = observer;
        let out = plan(
            &problem,
            &PlannerSpec::Tom(TomParams::default()),
            &mut observer,
        );
        let run = t0.elapsed();
        assert!(out.unwrap().found);
        let (longest, at) = observer.longest.get();
        let mut line = Vec::new();
        for quarter in 1..=3 {
            let after = run * quarter / 4;
            let (l, cancelled) = latency(&map, &TomParams::default(), after);
            if cancelled {
                worst = worst.max(l);
            }
            line.push(format!(
                "after {:.1} s: {:.1} ms{}",
                after.as_secs_f64(),
                l.as_secs_f64() * 1e3,
                if cancelled { "" } else { " (finished first)" }
            ));
        }
        println!(
            "{side}x{side}: run {:.1} s, longest stretch between checks {:.1} ms (ending at {:.1} s); cancelled {}",
            run.as_secs_f64(),
            longest.as_secs_f64() * 1e3,
            at.as_secs_f64(),
            line.join(", ")
        );
        // A cancel that comes in the longest stretch waits for its end (a
        // design's first page faults once made one of 0.4 s at 4080x4080).
        longest_anywhere = longest_anywhere.max(longest);
    }
    assert!(
        longest_anywhere <= Duration::from_millis(100),
        "a stretch of {longest_anywhere:?} without a cancel check"
    );
    println!("worst cancel latency {:.1} ms", worst.as_secs_f64() * 1e3);
    assert!(worst <= Duration::from_millis(100), "{worst:?}");
}
