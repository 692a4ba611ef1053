//! Helpers shared by the integration tests.
#![allow(dead_code)]

pub mod cli;
pub mod emulator;
pub mod exif;
pub mod process;
pub mod pty;
pub mod screens;
pub mod spy;
pub mod sshd;
