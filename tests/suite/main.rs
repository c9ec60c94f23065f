//! Every integration test in one binary, a module per subject (as cargo's
//! own test suite does): one link instead of one per file, which on two
//! cores was most of the test command's time. `cargo test --test suite NAME`
//! runs one module's tests (a module's path is its name, e.g. `tom_cancel::`).
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests may panic

mod common;

mod bench_replan;
mod cases;
mod cli;
mod cli_options;
mod cli_replan;
mod cli_schema;
mod hybrid;
mod jps_theta;
mod pipes;
mod properties;
mod readme;
mod readme_bench;
mod readme_examples;
mod readme_figures;
mod replan;
mod scen;
mod terrain;
mod tom_auto_vs_direct;
mod tom_cancel;
mod tom_cases;
mod tom_default_solver;
mod tom_reference;
mod tom_replan;
mod tom_solvers;
