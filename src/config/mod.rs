//! Configuration files: where they live, how they are read, and how they are checked.
//!
//! Every file a user can hand us is TOML read with `deny_unknown_fields`, layered over
//! built-in defaults and the files shipped in `profiles/`; every error names the file,
//! the key and what is allowed. Styles, themes and profiles share one layered resolver
//! (`layers`) and one checker (`check`).
//!
//! Imports: drone, compose.

pub mod check;
mod error;
pub mod input_file;
pub mod layers;
pub mod paths;
pub mod profiles;
pub mod settings;
pub mod styles;
pub mod themes;
pub mod toml_file;

pub use error::ConfigError;
pub use toml_file::parse as parse_toml;
