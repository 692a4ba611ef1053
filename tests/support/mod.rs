//! Helpers shared by the integration tests.
#![allow(dead_code)]

pub mod pty;
pub mod emulator;
pub mod screens;
pub mod spy;
