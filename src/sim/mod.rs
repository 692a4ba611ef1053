//! The simulator: scene files, the world at an instant, a pinhole camera and a software
//! renderer, quadrotor dynamics, ground truth, and the oracle. Deterministic per seed.
//! This room may use `compose`, `config` and `vision` (for image types), never `flight`.

pub mod camera;
pub mod dynamics;
pub mod emulate;
pub mod oracle;
pub mod render;
pub mod rng;
pub mod scene;
pub mod truth;
pub mod world;
