//! `tomstar gui --go --screenshot OUT.png [--results OUT.csv]`: wait for the
//! run and its replay to end, write the results table and a screenshot, print
//! the frame statistics, close. Also the frame statistics themselves.

use std::path::PathBuf;
use std::time::Instant;

/// What to write when the run has ended.
pub struct Shot {
    /// The screenshot (PNG).
    pub image: Option<PathBuf>,
    /// The results table (CSV, as `tomstar compare --format csv`).
    pub results: Option<PathBuf>,
    /// Frames drawn since the run ended (a few, so the last one is complete).
    pub frames_after: u32,
}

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
}

impl FrameStats {
    /// Records one frame that started at `t0`; `busy` when the window is
    /// redrawing continuously (running or replaying).
    pub fn record(&mut self, t0: Instant, busy: bool) {
        let build = t0.elapsed().as_secs_f32();
        self.last_build = Some(build);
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

    /// A one-line summary.
    pub fn summary(&self) -> String {
        let frames = &self.frames;
        if frames.is_empty() {
            return "frames while busy: none".into();
        }
        let pct = |mut v: Vec<f32>, q: f64| {
            v.sort_by(f32::total_cmp);
            v.get(((v.len().max(1) - 1) as f64 * q) as usize)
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
