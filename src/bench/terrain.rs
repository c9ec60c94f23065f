//! Terrain: A* and TOM on costly ground and with a robot's clearance. The
//! study's case 2 with a band of rough ground across its short route (the
//! shipped `maps/ryu2_terrain.tmap`), and a real map with clearance and
//! inflation; cost, length and time of both planners, and a picture of both
//! paths over the terrain (A* red, TOM blue).

use super::{Bench, BenchError, cases, realmap, study};
use crate::compare::{self, TableFormat};
use crate::io::image::{self, Overlay};
use crate::map::{Map, Pos};
use crate::palette;
use crate::planner::tom::TomParams;
use crate::planner::{AStarParams, PlannerSpec};
use crate::terrain::{Inflation, Terrain};

/// Measurements: two maps, two planners.
pub const MEASUREMENTS: u64 = 4;

/// The band across case 2's short route: rows, columns (inclusive), cost.
pub const BAND: ((usize, usize), (usize, usize), f32) = ((18, 23), (0, 9), 6.0);

/// The real map's robot: clearance 2 cells, inflation radius 6 and scale 0.8.
pub const REAL_ROBOT: (f64, Inflation) = (
    2.0,
    Inflation {
        radius: 6.0,
        scale: 0.8,
    },
);

/// Case 2 with [`BAND`] of rough ground.
pub fn banded(map: &Map) -> Map {
    let mut m = map.clone();
    let ((r0, r1), (c0, c1), cost) = BAND;
    for r in r0..=r1.min(m.rows().saturating_sub(1)) {
        for c in c0..=c1.min(m.cols().saturating_sub(1)) {
            m.set_cost((r, c), f64::from(cost));
        }
    }
    m
}

/// Both planners on the terrain cases: a table, `terrain.csv`, a picture per map.
pub(super) fn section(
    b: &mut Bench,
    config: &super::BenchConfig,
    real: &[(String, Map)],
) -> Result<(), BenchError> {
    let case2 = cases::load(config, &study::CASES[1])?;
    let mut maps = vec![(
        "case 2 with a band of cost 6".to_string(),
        "terrain_case2.png",
        banded(&case2),
    )];
    if let Some((name, m)) = real.first() {
        let mut m = m.clone();
        m.set_terrain(Terrain {
            clearance: REAL_ROBOT.0,
            inflation: Some(REAL_ROBOT.1),
            ..Terrain::default()
        })
        .map_err(|e| BenchError::Run(format!("{name}: {e}")))?;
        // Placed after the clearance, so both ends are where the robot fits.
        if let Some(placed) = realmap::place_far_apart(&m) {
            maps.push((
                format!("{name}, clearance 2, inflation 6,0.8"),
                "terrain_real.png",
                placed,
            ));
        }
    }
    b.report += "## Terrain: costly ground and a robot's clearance\n\n\
        A step costs its length times the mean of its two cells' costs; clearance blocks free cells within \
        its radius of an obstacle; inflation adds `4 exp(-scale (d - R))` within its radius (README, \
        *Terrain, clearance and inflation*). `optimal` and `gap` are on cost. Pictures: A* red, TOM blue, \
        terrain brown, the cleared zone grey-blue.\n\n";
    let specs = [
        PlannerSpec::AStar(AStarParams::default()),
        PlannerSpec::Tom(TomParams::default()),
    ];
    let mut csv = String::new();
    for (label, png, map) in &maps {
        let problem = map
            .problem()
            .map_err(|e| BenchError::Run(format!("{label}: {e}")))?;
        let optima = compare::Optima::of(&problem, &specs);
        let mut rows = Vec::new();
        for spec in &specs {
            let mut row = b.measure(
                &format!("{label}: {}", spec.label()),
                &problem,
                spec,
                b.repeat,
                None,
            )?;
            row.optimal = optima.length(spec);
            rows.push(row);
        }
        b.report += &format!("### {label}\n\n");
        b.report += &compare::format_table(&rows, TableFormat::Markdown);
        b.report += &format!("\n![A* and TOM on {label}]({png})\n\n");
        let table = compare::format_table(&rows, TableFormat::Csv);
        if csv.is_empty() {
            csv += "map,";
            csv += table.lines().next().unwrap_or("");
            csv.push('\n');
        }
        for line in table.lines().skip(1) {
            csv += &format!("\"{label}\",{line}\n");
        }
        let bytes = picture(map, &rows[0].result.path, &rows[1].result.path)
            .map_err(|e| BenchError::Run(format!("{png}: {e}")))?;
        b.write(png, &bytes)?;
    }
    b.write("terrain.csv", csv.as_bytes())?;
    Ok(())
}

/// The map over its terrain with two paths: the first red (the path colour),
/// the second blue and narrower, so both show where they share cells.
pub fn picture(map: &Map, first: &[Pos], second: &[Pos]) -> Result<Vec<u8>, String> {
    let scale = image::png_scale(map);
    let overlay = Overlay {
        path: first,
        ..Overlay::default()
    };
    let (w, h, mut px) = image::render(map, &overlay, scale);
    let inset = scale / 4;
    for &(r, c) in second {
        for y in r * scale + inset..(r + 1) * scale - inset {
            for x in c * scale + inset..(c + 1) * scale - inset {
                if x < w && y < h {
                    px[(y * w + x) * 3..(y * w + x) * 3 + 3].copy_from_slice(&palette::PATH_SECOND);
                }
            }
        }
    }
    image::encode_rgb(w, h, &px)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_band_is_the_shipped_terrain_map() {
        let case2 = crate::io::study::parse(study::CASES[1].map.as_bytes()).unwrap();
        let shipped = crate::io::terrain::parse(include_bytes!("../../maps/ryu2_terrain.tmap"));
        assert_eq!(banded(&case2), shipped.unwrap());
    }
}
