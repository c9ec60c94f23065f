//! Log-log line plots rendered to PNG without a plotting library: axes, grid
//! lines at powers of ten, one coloured polyline per series, and labels drawn
//! with a tiny built-in 3x5 pixel font.

/// One series: a name and its points (x, y), both > 0.
pub struct Series {
    /// Legend text.
    pub name: String,
    /// Points, x ascending.
    pub points: Vec<(f64, f64)>,
    /// Draw the points only, without joining them.
    pub scatter: bool,
}

const COLOURS: [[u8; 3]; 6] = [
    [31, 119, 180],
    [214, 39, 40],
    [44, 160, 44],
    [255, 127, 14],
    [148, 103, 189],
    [23, 190, 207],
];

fn glyph(c: char) -> [u8; 5] {
    // Rows of 3 bits, top to bottom.
    match c.to_ascii_uppercase() {
        '0' => [7, 5, 5, 5, 7],
        '1' => [2, 6, 2, 2, 7],
        '2' => [7, 1, 7, 4, 7],
        '3' => [7, 1, 7, 1, 7],
        '4' => [5, 5, 7, 1, 1],
        '5' => [7, 4, 7, 1, 7],
        '6' => [7, 4, 7, 5, 7],
        '7' => [7, 1, 1, 2, 2],
        '8' => [7, 5, 7, 5, 7],
        '9' => [7, 5, 7, 1, 7],
        '.' => [0, 0, 0, 0, 2],
        '-' => [0, 0, 7, 0, 0],
        '^' => [2, 5, 0, 0, 0],
        '*' => [0, 5, 2, 5, 0],
        '(' => [1, 2, 2, 2, 1],
        ')' => [4, 2, 2, 2, 4],
        '=' => [0, 7, 0, 7, 0],
        '[' => [3, 2, 2, 2, 3],
        ']' => [6, 2, 2, 2, 6],
        ':' => [0, 2, 0, 2, 0],
        '/' => [1, 1, 2, 4, 4],
        '\'' => [2, 2, 0, 0, 0],
        'A' => [2, 5, 7, 5, 5],
        'B' => [6, 5, 6, 5, 6],
        'C' => [7, 4, 4, 4, 7],
        'D' => [6, 5, 5, 5, 6],
        'E' => [7, 4, 6, 4, 7],
        'F' => [7, 4, 6, 4, 4],
        'G' => [7, 4, 5, 5, 7],
        'H' => [5, 5, 7, 5, 5],
        'I' => [7, 2, 2, 2, 7],
        'J' => [1, 1, 1, 5, 7],
        'K' => [5, 5, 6, 5, 5],
        'L' => [4, 4, 4, 4, 7],
        'M' => [5, 7, 7, 5, 5],
        'N' => [6, 5, 5, 5, 5],
        'O' => [7, 5, 5, 5, 7],
        'P' => [7, 5, 7, 4, 4],
        'Q' => [7, 5, 5, 7, 1],
        'R' => [6, 5, 6, 5, 5],
        'S' => [7, 4, 7, 1, 7],
        'T' => [7, 2, 2, 2, 2],
        'U' => [5, 5, 5, 5, 7],
        'V' => [5, 5, 5, 5, 2],
        'W' => [5, 5, 7, 7, 5],
        'X' => [5, 5, 2, 5, 5],
        'Y' => [5, 5, 2, 2, 2],
        'Z' => [7, 1, 2, 4, 7],
        _ => [0, 0, 0, 0, 0],
    }
}

struct Canvas {
    w: usize,
    h: usize,
    px: Vec<u8>,
}

impl Canvas {
    fn set(&mut self, x: i64, y: i64, c: [u8; 3]) {
        if x >= 0 && y >= 0 && (x as usize) < self.w && (y as usize) < self.h {
            let i = (y as usize * self.w + x as usize) * 3;
            self.px[i..i + 3].copy_from_slice(&c);
        }
    }
    fn line(&mut self, (x0, y0): (f64, f64), (x1, y1): (f64, f64), c: [u8; 3], thick: i64) {
        let n = ((x1 - x0).abs().max((y1 - y0).abs()) as usize).max(1);
        for k in 0..=n {
            let t = k as f64 / n as f64;
            let (x, y) = (x0 + (x1 - x0) * t, y0 + (y1 - y0) * t);
            for dx in 0..thick {
                for dy in 0..thick {
                    self.set(x as i64 + dx, y as i64 + dy, c);
                }
            }
        }
    }
    fn text(&mut self, x: i64, y: i64, s: &str, c: [u8; 3], scale: i64) {
        for (k, ch) in s.chars().enumerate() {
            let g = glyph(ch);
            for (row, bits) in g.iter().enumerate() {
                for col in 0..3 {
                    if bits & (4 >> col) != 0 {
                        for dx in 0..scale {
                            for dy in 0..scale {
                                self.set(
                                    x + (k as i64 * 4 + col) * scale + dx,
                                    y + row as i64 * scale + dy,
                                    c,
                                );
                            }
                        }
                    }
                }
            }
        }
    }
}

/// Renders a log-log plot of the series to PNG bytes.
pub fn loglog_png(
    title: &str,
    xlabel: &str,
    ylabel: &str,
    series: &[Series],
) -> Result<Vec<u8>, String> {
    let (w, h) = (900usize, 600usize);
    let mut cv = Canvas {
        w,
        h,
        px: vec![255; w * h * 3],
    };
    let pts = series
        .iter()
        .flat_map(|s| s.points.iter())
        .filter(|p| p.0 > 0.0 && p.1 > 0.0);
    let (mut x0, mut x1, mut y0, mut y1) = (f64::INFINITY, 0.0f64, f64::INFINITY, 0.0f64);
    for &(x, y) in pts {
        x0 = x0.min(x);
        x1 = x1.max(x);
        y0 = y0.min(y);
        y1 = y1.max(y);
    }
    if !x0.is_finite() {
        return Err("nothing to plot".into());
    }
    let (lx0, lx1) = (
        x0.log10().floor(),
        x1.log10().ceil().max(x0.log10().floor() + 1.0),
    );
    let (ly0, ly1) = (
        y0.log10().floor(),
        y1.log10().ceil().max(y0.log10().floor() + 1.0),
    );
    let (left, right, top, bottom) = (90.0, 260.0, 50.0, 60.0);
    let pw = w as f64 - left - right;
    let ph = h as f64 - top - bottom;
    let sx = |x: f64| left + (x.log10() - lx0) / (lx1 - lx0) * pw;
    let sy = |y: f64| top + ph - (y.log10() - ly0) / (ly1 - ly0) * ph;
    let grey = [210, 210, 210];
    let black = [0, 0, 0];
    let mut e = lx0;
    while e <= lx1 + 1e-9 {
        let x = sx(10f64.powf(e));
        cv.line((x, top), (x, top + ph), grey, 1);
        cv.text(
            x as i64 - 12,
            (top + ph + 8.0) as i64,
            &format!("1E{}", e as i64),
            black,
            2,
        );
        e += 1.0;
    }
    let mut e = ly0;
    while e <= ly1 + 1e-9 {
        let y = sy(10f64.powf(e));
        cv.line((left, y), (left + pw, y), grey, 1);
        cv.text(10, y as i64 - 5, &format!("1E{}", e as i64), black, 2);
        e += 1.0;
    }
    cv.line((left, top + ph), (left + pw, top + ph), black, 2);
    cv.line((left, top), (left, top + ph), black, 2);
    cv.text(left as i64, 15, title, black, 3);
    cv.text(
        (left + pw / 2.0) as i64 - 40,
        (h as f64 - 25.0) as i64,
        xlabel,
        black,
        2,
    );
    cv.text(10, (top - 20.0) as i64, ylabel, black, 2);
    for (k, s) in series.iter().enumerate() {
        let c = COLOURS[k % COLOURS.len()];
        let p: Vec<(f64, f64)> = s
            .points
            .iter()
            .filter(|p| p.0 > 0.0 && p.1 > 0.0)
            .map(|&(x, y)| (sx(x), sy(y)))
            .collect();
        for win in p.windows(2).filter(|_| !s.scatter) {
            cv.line(win[0], win[1], c, 2);
        }
        for &(x, y) in &p {
            for d in -3..=3 {
                cv.line((x - 3.0, y + d as f64), (x + 3.0, y + d as f64), c, 1);
            }
        }
        let ly = top + 10.0 + k as f64 * 22.0;
        cv.line(
            (left + pw + 15.0, ly + 4.0),
            (left + pw + 40.0, ly + 4.0),
            c,
            3,
        );
        cv.text((left + pw + 48.0) as i64, ly as i64, &s.name, black, 2);
    }
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, w as u32, h as u32);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let mut wr = enc.write_header().map_err(|e| e.to_string())?;
        wr.write_image_data(&cv.px).map_err(|e| e.to_string())?;
    }
    Ok(out)
}

/// Least-squares slope of log(y) against log(x): the exponent `a` in `y ~ x^a`.
pub fn fit_exponent(points: &[(f64, f64)]) -> Option<f64> {
    let p: Vec<(f64, f64)> = points
        .iter()
        .filter(|p| p.0 > 0.0 && p.1 > 0.0)
        .map(|p| (p.0.ln(), p.1.ln()))
        .collect();
    if p.len() < 2 {
        return None;
    }
    let n = p.len() as f64;
    let (mx, my) = (
        p.iter().map(|q| q.0).sum::<f64>() / n,
        p.iter().map(|q| q.1).sum::<f64>() / n,
    );
    let sxy: f64 = p.iter().map(|q| (q.0 - mx) * (q.1 - my)).sum();
    let sxx: f64 = p.iter().map(|q| (q.0 - mx).powi(2)).sum();
    (sxx > 0.0).then(|| sxy / sxx)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exponent_of_a_power_law() {
        let p: Vec<(f64, f64)> = (1..6)
            .map(|i| (i as f64 * 100.0, 3.0 * (i as f64 * 100.0).powf(1.5)))
            .collect();
        assert!((fit_exponent(&p).unwrap() - 1.5).abs() < 1e-9);
        let png = loglog_png(
            "T",
            "X",
            "Y",
            &[Series {
                name: "A".into(),
                points: p,
                scatter: false,
            }],
        )
        .unwrap();
        assert!(png.starts_with(b"\x89PNG"));
    }
}
