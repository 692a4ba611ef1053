//! The simulator: scene files, the world at an instant, a pinhole camera and a software
//! renderer, quadrotor dynamics, ground truth, the oracle, and the protocol emulators
//! that serve the simulator over real sockets. Deterministic per seed (the emulators run
//! on the wall clock). The sim link is here too:
//! `link/` never imports the simulator.
//!
//! Imports: drone, compose, config, vision, proto, link, assets.

pub mod camera;
pub mod dynamics;
pub mod emulate;
pub mod faults;
pub mod gimbal;
pub mod link;
pub mod oracle;
pub mod render;
pub mod rng;
pub mod scene;
pub mod truth;
pub mod world;
