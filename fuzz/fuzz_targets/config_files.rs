//! Every TOML file a user can hand us: scene, style, theme and profile, one input as
//! each. Never a panic: valid, or an error that names the file.
#![no_main]

use libfuzzer_sys::fuzz_target;
use skyframe::config::{profiles, styles, themes};
use skyframe::sim::scene::Scene;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    if let Err(e) = Scene::parse("fuzz.toml", text) {
        assert!(e.to_string().contains("fuzz.toml"), "{e}");
    }
    let dir = tempfile::tempdir().expect("a temp folder");
    let path = dir.path().join("fuzz.toml");
    std::fs::write(&path, text).expect("written");
    let arg = path.to_str().expect("a UTF-8 path");
    for err in [
        styles::load(arg).err(),
        themes::load(arg, false).err(),
        profiles::load(arg).err(),
    ]
    .into_iter()
    .flatten()
    {
        assert!(err.to_string().contains("fuzz.toml"), "{err}");
    }
});
