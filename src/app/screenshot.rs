//! `tomstar gui --go --screenshot OUT.png [--results OUT.csv]`: wait for the
//! run to end, skip its replay to the end, write the results table and a screenshot, print
//! the frame statistics, close. Also the frame statistics themselves.

use super::TomstarApp;
use super::action::Action;
use std::path::PathBuf;
use std::time::Instant;

/// What to write when the run has ended.
pub struct Shot {
    /// The screenshot (PNG).
    pub image: Option<PathBuf>,
    /// The results table (CSV, as `tomstar compare --format csv`).
    pub results: Option<PathBuf>,
    /// A figure (File > Export figure) and its PNG scale.
    pub figure: Option<(PathBuf, u32)>,
    /// Frames drawn since the run ended (a few, so the last one is complete).
    pub frames_after: u32,
}

/// How far back [`FrameStats::slowest_recent`] looks.
const RECENT: std::time::Duration = std::time::Duration::from_secs(2);

/// Build times of frames, and intervals between frames drawn back to back
/// (while a run or a replay keeps the window busy), in seconds. Idle time
/// between frames is not a frame.
#[derive(Default)]
pub struct FrameStats {
    /// (build time, interval since the previous busy frame or 0).
    pub frames: Vec<(f32, f32)>,
    last_busy: Option<Instant>,
    /// The last frame's build time.
    pub last_build: Option<f32>,
    /// Frames of the last two seconds: (start, build time), oldest first.
    recent: std::collections::VecDeque<(Instant, f32)>,
}

impl FrameStats {
    /// Records one frame that started at `t0`; `busy` when the window is
    /// redrawing continuously (running or replaying).
    pub fn record(&mut self, t0: Instant, busy: bool) {
        let build = t0.elapsed().as_secs_f32();
        self.last_build = Some(build);
        while self
            .recent
            .front()
            .is_some_and(|&(t, _)| t0.duration_since(t) > RECENT)
        {
            self.recent.pop_front();
        }
        self.recent.push_back((t0, build));
        if busy {
            let interval = self
                .last_busy
                .map_or(0.0, |t| t0.duration_since(t).as_secs_f32());
            self.frames.push((build, interval));
            self.last_busy = Some(t0);
        } else {
            self.last_busy = None;
        }
    }

    /// The longest build time of the frames of the last two seconds (a
    /// replay's slow frames are a few among many fast ones).
    pub fn slowest_recent(&self) -> Option<f32> {
        self.recent.iter().map(|&(_, b)| b).reduce(f32::max)
    }

    /// A one-line summary.
    pub fn summary(&self) -> String {
        let frames = &self.frames;
        if frames.is_empty() {
            return "frames while busy: none".into();
        }
        // Nearest rank: the least value with a share q of them at or below
        // it (of two frames the p95 is the slower, not the faster).
        let pct = |mut v: Vec<f32>, q: f64| {
            v.sort_by(f32::total_cmp);
            v.get(((v.len() as f64 * q).ceil() as usize).saturating_sub(1))
                .copied()
                .unwrap_or(0.0)
                * 1e3
        };
        let build: Vec<f32> = frames.iter().map(|f| f.0).collect();
        let interval: Vec<f32> = frames.iter().map(|f| f.1).filter(|&i| i > 0.0).collect();
        let mean = build.iter().sum::<f32>() / build.len() as f32 * 1e3;
        format!(
            "frames while busy: {}; UI build time per frame mean {:.2} ms, p95 {:.2} ms, max {:.2} ms; frame interval median {:.1} ms, p95 {:.1} ms",
            frames.len(),
            mean,
            pct(build.clone(), 0.95),
            pct(build, 1.0),
            pct(interval.clone(), 0.5),
            pct(interval, 0.95),
        )
    }
}

impl TomstarApp {
    /// After a run (with `--results` / `--screenshot`): writes the table now.
    pub(super) fn finish_shot(&mut self) {
        let Some(shot) = &mut self.shot else { return };
        if let Some(path) = shot.results.take() {
            let rows = self.session.rows();
            let csv = tomstar::compare::format_table(&rows, tomstar::compare::TableFormat::Csv);
            match tomstar::io::write_atomic(&path, csv.as_bytes()) {
                Ok(()) => {}
                Err(e) => eprintln!("tomstar: {e}"),
            }
        }
    }

    /// With `--screenshot`/`--results`: once the run has ended, the replay
    /// skipped to its end and a few frames drawn, the picture; then close
    /// (as `--help` says: the replay is not waited for).
    pub(super) fn shot_step(&mut self, ctx: &egui::Context) {
        if self.shot.is_none() {
            return;
        }
        let ended = !self.running() && !self.session.jobs.is_empty();
        if ended && !self.session.jobs.iter().all(|j| j.at_end()) {
            // The picture shows the results, not a replay frame.
            self.handle(Action::ToEnd);
        }
        let done = ended && !self.busy();
        let running = self.running();
        let Some(shot) = &mut self.shot else { return };
        if !done {
            if running {
                ctx.request_repaint_after(super::COMPUTING_FRAME);
            } else {
                ctx.request_repaint();
            }
            return;
        }
        shot.frames_after += 1;
        ctx.request_repaint();
        if shot.frames_after == 5 {
            if let Some((path, scale)) = shot.figure.take()
                && let Err(e) = self.export_figure(&path, scale)
            {
                eprintln!("tomstar: no figure written to {}: {e}", path.display());
            }
            let Some(shot) = &mut self.shot else { return };
            let stats = self.frames.summary();
            match shot.image.clone() {
                Some(path) => {
                    let ctx2 = ctx.clone();
                    ctx.request_screenshot(move |image| {
                        match png_bytes(&image) {
                            Some(bytes) => {
                                if let Err(e) = tomstar::io::write_atomic(&path, &bytes) {
                                    eprintln!("tomstar: {e}");
                                }
                            }
                            None => eprintln!("tomstar: could not encode the screenshot"),
                        }
                        eprintln!("{stats}");
                        ctx2.send_viewport_cmd(egui::ViewportCommand::Close);
                    });
                }
                None => {
                    eprintln!("{stats}");
                    self.allow_close = true;
                    ctx.send_viewport_cmd(egui::ViewportCommand::Close);
                }
            }
        }
    }
}

/// Encodes an egui screenshot as PNG bytes.
pub fn png_bytes(image: &egui::ColorImage) -> Option<Vec<u8>> {
    let [w, h] = image.size;
    let mut rgba = Vec::with_capacity(w * h * 4);
    for p in &image.pixels {
        rgba.extend_from_slice(&p.to_srgba_unmultiplied());
    }
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, w as u32, h as u32);
        enc.set_color(png::ColorType::Rgba);
        enc.set_depth(png::BitDepth::Eight);
        let mut wr = enc.write_header().ok()?;
        wr.write_image_data(&rgba).ok()?;
    }
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::FrameStats;

    /// The summary's percentiles are of the frames drawn: of two frames, the
    /// p95 is the slower one and the mean lies between them.
    #[test]
    fn a_percentile_of_two_frames_is_the_slower() {
        let stats = FrameStats {
            frames: vec![(0.004, 0.0), (0.001, 0.020)],
            ..Default::default()
        };
        let s = stats.summary();
        assert!(s.contains("mean 2.50 ms, p95 4.00 ms, max 4.00 ms"), "{s}");
        assert!(s.contains("median 20.0 ms, p95 20.0 ms"), "{s}");
    }
}
