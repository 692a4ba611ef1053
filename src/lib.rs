//! skyframe: a terminal ground station that flies a camera drone to the best-composed
//! view and takes the photo there (Xiong et al. 2017, and beyond).
//!
//! The rooms follow `DESIGN.md`: `compose` scores a frame, `config` reads the files a
//! user hands us, `commands` carries out what `cli` parsed, `setup` puts a flight core
//! together for `commands` and `bench` alike.

pub mod assets;
pub mod bench;
pub mod cli;
pub mod commands;
pub mod compose;
pub mod config;
pub mod drone;
pub mod finder;
pub mod flight;
pub mod link;
pub mod plot;
pub mod proto;
pub mod record;
pub mod setup;
pub mod sim;
pub mod ui;
pub mod vision;
