//! The simulator's building blocks. For now: deterministic randomness, shared by the
//! synthetic benchmark sequences; the world, camera and dynamics join it later.

pub mod rng;
