//! `tomstar bench`: the study's tables, the other planners, re-planning, terrain, the hybrid.

use super::Failure;
use anyhow::anyhow;
use clap::ValueEnum;
use std::path::PathBuf;

/// Arguments of `tomstar bench`.
#[derive(Debug, Clone, clap::Args)]
pub(super) struct BenchArgs {
    /// A folder with the study's maps to use instead of the compiled-in ones.
    #[arg(long)]
    maps: Option<PathBuf>,
    /// Runs per measurement, at least 1 (the study averaged 10) [default: 10, 2 with --quick].
    #[arg(long, value_parser = super::options::parse_repeat)]
    repeat: Option<usize>,
    /// Side lengths of the refinement series, multiples of 40 (default 40,80,...,240,480,960).
    #[arg(long, value_delimiter = ',')]
    sizes: Option<Vec<usize>>,
    /// Output folder.
    #[arg(long, default_value = "bench-out")]
    out: PathBuf,
    /// Fewer repeats (2, unless --repeat says), sizes up to 240 (unless --sizes says), and
    /// no "TOM on every map" (unless --only or --tom-maps asks for it).
    #[arg(long)]
    quick: bool,
    /// A folder of ROS maps (a YAML and its image, in the folder or its subfolders).
    #[arg(long, conflicts_with = "no_realmaps")]
    realmaps: Option<PathBuf>,
    /// Leave out Tables 4.8-4.9 (the real maps).
    #[arg(long)]
    no_realmaps: bool,
    /// Run only these sections of the report (comma-separated; default: all).
    #[arg(long, value_enum, value_delimiter = ',')]
    only: Vec<BenchSectionArg>,
    /// Folders of maps for the "TOM on every map" section (any format plan
    /// reads; ROS maps in subfolders), at full resolution [default: the shipped maps].
    #[arg(long = "tom-maps", value_name = "DIR")]
    tom_maps: Vec<PathBuf>,
    /// The same as `--only hybrid` (kept for older scripts).
    #[arg(long, hide = true)]
    only_hybrid: bool,
}

/// A section of `tomstar bench`'s report.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum BenchSectionArg {
    /// The study's Tables 4.1-4.9: its cases, the refinement series, the real maps.
    Study,
    /// JPS and Theta* against A* ("More planners").
    Planners,
    /// D* Lite repairs against A* from scratch.
    Replan,
    /// Terrain costs and clearance.
    Terrain,
    /// The hybrid TOM -> A* against A*.
    Hybrid,
    /// TOM on every map at full resolution, start and goal far apart.
    Tom,
}

impl From<BenchSectionArg> for tomstar::bench::BenchSection {
    fn from(s: BenchSectionArg) -> Self {
        use tomstar::bench::BenchSection as S;
        match s {
            BenchSectionArg::Study => S::Study,
            BenchSectionArg::Planners => S::Planners,
            BenchSectionArg::Replan => S::Replan,
            BenchSectionArg::Terrain => S::Terrain,
            BenchSectionArg::Hybrid => S::Hybrid,
            BenchSectionArg::Tom => S::Tom,
        }
    }
}

impl BenchArgs {
    fn config(&self) -> tomstar::bench::BenchConfig {
        let base = if self.quick {
            tomstar::bench::BenchConfig::quick()
        } else {
            tomstar::bench::BenchConfig::full()
        };
        tomstar::bench::BenchConfig {
            maps: self.maps.clone(),
            repeat: self.repeat.unwrap_or(base.repeat),
            sizes: self.sizes.clone().unwrap_or(base.sizes),
            out: self.out.clone(),
            realmaps: self.realmaps.clone(),
            skip_realmaps: self.no_realmaps,
            tom_maps: self.tom_maps.clone(),
            // --tom-maps asks for the section even in a quick run.
            tom_section: base.tom_section || !self.tom_maps.is_empty(),
            only: self
                .only
                .iter()
                .map(|&s| s.into())
                .chain(
                    self.only_hybrid
                        .then_some(tomstar::bench::BenchSection::Hybrid),
                )
                .collect(),
        }
    }
}

impl BenchArgs {
    /// Refuses an option that no section of this run reads, which would
    /// otherwise be ignored without a word (`--only planners --sizes 80`).
    fn refuse_unread(&self, config: &tomstar::bench::BenchConfig) -> Result<(), Failure> {
        use BenchSectionArg as S;
        let real = [S::Study, S::Planners, S::Replan, S::Terrain, S::Hybrid];
        let options: [(&str, bool, &[S]); 4] = [
            (
                "--sizes",
                self.sizes.is_some(),
                &[S::Study, S::Hybrid, S::Tom],
            ),
            ("--tom-maps", !self.tom_maps.is_empty(), &[S::Tom]),
            ("--realmaps", self.realmaps.is_some(), &real),
            (
                "--no-realmaps",
                self.no_realmaps,
                &[
                    S::Study,
                    S::Planners,
                    S::Replan,
                    S::Terrain,
                    S::Hybrid,
                    S::Tom,
                ],
            ),
        ];
        for (flag, given, readers) in options {
            if given && !readers.iter().any(|&s| config.runs(s.into())) {
                let names: Vec<String> = readers
                    .iter()
                    .filter_map(|s| s.to_possible_value())
                    .map(|v| v.get_name().to_string())
                    .collect();
                return Err(anyhow!(
                    "{flag} is read only by the section{} {}, which this --only leaves out",
                    if names.len() == 1 { "" } else { "s" },
                    names.join(", ")
                )
                .into());
            }
        }
        Ok(())
    }
}

pub(super) fn exec(args: &BenchArgs) -> Result<u8, Failure> {
    let config = args.config();
    args.refuse_unread(&config)?;
    if args.out.exists() && !args.out.is_dir() {
        return Err(anyhow!(
            "--out {}: a file, not a folder (give a folder; a missing one is created)",
            args.out.display()
        )
        .into());
    }
    let bar = indicatif::ProgressBar::new(0);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{elapsed_precise} [{bar:30}] {pos}/{len} {msg} (eta {eta})",
        )
        .map_err(|e| anyhow!("{e}"))?
        .progress_chars("=> "),
    );
    let outcome = tomstar::bench::run_bench(&config, &mut |p| {
        bar.set_length(p.total);
        bar.set_position(p.done);
        bar.set_message(p.label.clone());
    });
    bar.finish_and_clear();
    let outcome = outcome.map_err(|e| anyhow!(e))?;
    for s in &outcome.skipped {
        statusln!("tomstar: skipped: {s}");
    }
    outln!("wrote {}", outcome.report.display());
    Ok(0)
}
