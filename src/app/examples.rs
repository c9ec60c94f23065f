//! The maps compiled into the binary: the default map and the study's cases
//! (the editor needs no files to start).

/// The embedded default map: the study's case 2.
pub const DEFAULT_MAP: &str = include_str!("../../maps/ryu2_multipath.map");

/// The study's cases, for the Examples menu.
pub const EXAMPLES: [(&str, &str); 12] = [
    (
        "ryu1_symmetric",
        include_str!("../../maps/ryu1_symmetric.map"),
    ),
    (
        "ryu2_multipath",
        include_str!("../../maps/ryu2_multipath.map"),
    ),
    (
        "astar_challenge",
        include_str!("../../maps/astar_challenge.map"),
    ),
    ("maze", include_str!("../../maps/maze.map")),
    (
        "ryu1_stopover",
        include_str!("../../maps/ryu1_stopover.map"),
    ),
    (
        "ryu2_stopover",
        include_str!("../../maps/ryu2_stopover.map"),
    ),
    ("unreachable", include_str!("../../maps/unreachable.map")),
    (
        "ryu2_refined_80",
        include_str!("../../maps/ryu2_refined_80.map"),
    ),
    (
        "ryu2_refined_120",
        include_str!("../../maps/ryu2_refined_120.map"),
    ),
    (
        "ryu2_refined_160",
        include_str!("../../maps/ryu2_refined_160.map"),
    ),
    (
        "ryu2_refined_200",
        include_str!("../../maps/ryu2_refined_200.map"),
    ),
    (
        "ryu2_refined_240",
        include_str!("../../maps/ryu2_refined_240.map"),
    ),
];
