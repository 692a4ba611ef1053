//! Benchmarks a user can run (`skyframe bench`), and the synthetic footage they run on.

pub mod footage;
pub mod paper;
pub mod photos;
pub mod range;
pub mod search;
pub mod sequence;
pub mod still;
pub mod ui;
pub mod video;
pub mod vision;
