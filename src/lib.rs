//! tomstar: a lab for 2D robot path planning that compares A* with the Topology
//! Optimization Method (TOM), after the 2012 study "Topology Optimization versus
//! A*: a comparison for 2D robot path planning".
//!
//! The library is the headless core: it knows nothing of the GUI or the
//! command line and never prints.
//! - [`map`]: the occupancy grid, validation, refinement, generators;
//! - [`terrain`]: cell costs, the robot's clearance and inflation;
//! - [`io`]: file formats (the study's `.map`, MovingAI, ROS map_server, PNG);
//! - [`planner`]: A* (and Dijkstra), TOM, stopovers, one interface for all;
//! - [`compare`]: running several planners and tabulating them ([`table`]);
//! - [`palette`]: the colours of every picture;
//! - [`bench`](mod@bench): the study's tables regenerated, MovingAI scenarios;
//! - [`run`]: worker threads, progress channels and cancellation for front ends.

pub mod bench;
pub mod compare;
pub mod io;
pub mod map;
pub mod palette;
pub mod planner;
pub mod run;
pub mod schema;
pub mod table;
pub mod terrain;
pub mod world;
