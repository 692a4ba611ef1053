//! Themes and profiles as a user hands them to the binary: every shipped one loads, and
//! every broken fixture exits 2 with a message naming the file, the key and the fix
//! (before any terminal is needed).

use std::process::{Command, Output};

fn run(args: &[&str]) -> Output {
    let home = tempfile::tempdir().unwrap();
    Command::new(env!("CARGO_BIN_EXE_skyframe"))
        .args(args)
        .env("XDG_CONFIG_HOME", home.path().join(".config"))
        .env("HOME", home.path())
        .env_remove("NO_COLOR")
        .stdin(std::process::Stdio::null())
        .output()
        .expect("the binary runs")
}

fn fixture_dir(kind: &str) -> String {
    format!(
        "{}/tests/fixtures/invalid/{kind}",
        env!("CARGO_MANIFEST_DIR")
    )
}

fn check(kind: &str, flag: &str, cases: &[(&str, &str)]) {
    let dir = fixture_dir(kind);
    assert_eq!(
        std::fs::read_dir(&dir).unwrap().count(),
        cases.len(),
        "every {kind} fixture has a case"
    );
    for (file, want) in cases {
        let path = format!("{dir}/{file}");
        let out = run(&[flag, &path]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{file}: {err}");
        assert!(err.contains(want), "{file}: {err}");
        assert!(err.contains(&path), "{file} names the file: {err}");
        assert!(!err.contains("panicked"), "{file}: {err}");
        // A secret in a file is never repeated back.
        assert!(!err.contains("0123456789abcdef0123"), "{file}: {err}");
    }
}

#[test]
fn bad_theme_files_name_the_file_the_key_and_the_fix() {
    check(
        "themes",
        "--theme",
        &[
            (
                "bad-hex.toml",
                "`colors.text` = \"#12345\" is not allowed; use a colour: \"#rrggbb\"",
            ),
            ("unknown-key.toml", ":2:1: unknown field `glow`"),
            (
                "wrong-type.toml",
                ":2:8: invalid type: integer `7`, expected a string",
            ),
            (
                "unknown-base.toml",
                "no theme named `neon`; known: dark, light, sunlight, mono",
            ),
            ("not-toml.toml", ":"),
            (
                "unreadable-base.toml",
                "`base` = \"no/such/theme.toml\" is not allowed; use a base that can be read (No such file",
            ),
        ],
    );
}

#[test]
fn bad_profiles_name_the_file_the_key_and_the_fix() {
    check(
        "profiles",
        "--profile",
        &[
            (
                "stick-over-one.toml",
                "`limits.stick.pitch` = 1.5 is not allowed; use a number greater than 0 and at most 1",
            ),
            (
                "unknown-strategy.toml",
                "`search.strategy` = \"random\" is not allowed; use servo, simplex, paper, paper-alg1 or paper-tuned",
            ),
            ("three-intervals.toml", "`search.intervals` = [0.6, 0.8, 20.0] is not allowed"),
            ("unknown-action.toml", "`keys.bindings.fly_away`"),
            (
                "key-taken.toml",
                "`keys.bindings.capture` = \"w\" is not allowed; use a key that `pitch_forward` does not already use",
            ),
            ("bad-preview.toml", "`preview.mode` = \"vga\" is not allowed; use auto, sixel"),
            ("unknown-section.toml", ":1:2: unknown field `propellers`"),
            (
                "unknown-protocol.toml",
                "`link.protocol` = \"pigeon\" is not allowed; use sim, ardrone, tello, mavlink",
            ),
            (
                "negative-grace.toml",
                "`failsafe.operator_lost_grace_s` = -1 is not allowed; use a number from 0 to 600",
            ),
            (
                "land-above-warning.toml",
                "`failsafe.battery_land_pct` = 25 is not allowed; use a landing threshold below the warning",
            ),
            (
                "zero-distance.toml",
                "`limits.max_distance_m` = 0 is not allowed; use a number greater than 0 and at most 5000",
            ),
            (
                "instant-link-loss.toml",
                "`failsafe.link_lost_s` = 0.05 is not allowed; use a number from 0.2 to 10",
            ),
            (
                "unknown-mount.toml",
                "`camera.mount` = \"tripod\" is not allowed; use \"body\" (fixed to the airframe) or \"gimbal\" (stabilised)",
            ),
            (
                "signing-key-not-hex.toml",
                "`link.signing_key` = (not shown) is not allowed; use 64 hexadecimal digits (0-9, a-f)",
            ),
            (
                "signing-key-on-tello.toml",
                "`link.signing_key` = (not shown) is not allowed; use only with protocol = \"mavlink\": the AR.Drone and the Tello cannot sign",
            ),
            (
                "detilt-not-a-bool.toml",
                "`search.detilt` = \"yes\" is not allowed; use true (undo a body-mounted camera's tilt before scoring) or false",
            ),
            (
                "gimbal-rate-zero.toml",
                "`gimbal.rate_deg_s` = 0 is not allowed; use a number from 1 to 720",
            ),
            (
                "gimbal-simulated-not-a-bool.toml",
                "`gimbal.simulated` = \"on\" is not allowed; use true (the simulator flies a pitch gimbal the station points) or false",
            ),
        ],
    );
}

#[test]
fn shipped_themes_and_profiles_are_listed_and_load() {
    let out = run(&["list", "themes"]);
    let text = String::from_utf8_lossy(&out.stdout);
    for t in ["dark", "light", "sunlight", "mono"] {
        assert!(text.contains(t), "{text}");
    }
    assert!(!text.contains("broken"), "{text}");
    let out = run(&["list", "profiles"]);
    assert!(String::from_utf8_lossy(&out.stdout).contains("sim"));
    // Each shipped theme gets as far as asking for a terminal: the file itself is fine.
    for t in ["dark", "light", "sunlight", "mono"] {
        let out = run(&["--theme", t]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains("needs a terminal"), "{t}: {err}");
    }
}

#[test]
fn the_users_own_copy_of_the_default_profile_and_theme_layers_over_the_shipped_one() {
    // A file named like the default (`sim`, `dark`) once sent the resolver round in a
    // circle until the stack overflowed.
    let home = tempfile::tempdir().unwrap();
    let config = home.path().join(".config/skyframe");
    std::fs::create_dir_all(config.join("profiles")).unwrap();
    std::fs::create_dir_all(config.join("themes")).unwrap();
    std::fs::write(
        config.join("profiles/sim.toml"),
        "description = \"my field laptop\"\n[search]\ntau = 0.9\n",
    )
    .unwrap();
    std::fs::write(
        config.join("themes/dark.toml"),
        "description = \"darker\"\n[colors]\ntext = \"#ffffff\"\n",
    )
    .unwrap();
    let run_here = |args: &[&str]| {
        Command::new(env!("CARGO_BIN_EXE_skyframe"))
            .args(args)
            .env("XDG_CONFIG_HOME", home.path().join(".config"))
            .env("HOME", home.path())
            .stdin(std::process::Stdio::null())
            .output()
            .expect("the binary runs")
    };
    for (what, mine) in [("profiles", "my field laptop"), ("themes", "darker")] {
        let out = run_here(&["list", what]);
        let text = String::from_utf8_lossy(&out.stdout);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(0), "list {what}: {err}");
        assert!(text.contains(mine), "list {what}: {text}");
    }
    // A flight on the overridden default flies.
    let out = run_here(&[
        "fly",
        "--headless",
        "--auto",
        "--json",
        "--detector",
        "truth",
        "--max-time",
        "1",
        "--photos",
        home.path().join("p").to_str().unwrap(),
    ]);
    assert!(
        !String::from_utf8_lossy(&out.stderr).contains("overflow"),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        matches!(out.status.code(), Some(0 | 3)),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn no_arguments_is_the_ground_station_which_needs_a_terminal() {
    let out = run(&[]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("skyframe fly --headless --auto"), "{err}");
}

#[test]
fn input_files_that_are_not_regular_files_or_too_big_are_refused_at_once() {
    let dir = tempfile::tempdir().unwrap();
    let fifo = dir.path().join("scene.toml");
    assert!(Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .unwrap()
        .success());
    let big = dir.path().join("big.toml");
    std::fs::write(&big, vec![b'#'; 3 << 20]).unwrap();
    let cases = [
        (
            vec!["fly", "--headless", "--auto", "--profile", "/dev/zero"],
            "/dev/zero",
            "not a regular file",
        ),
        (
            vec![
                "fly",
                "--headless",
                "--auto",
                "--scene",
                fifo.to_str().unwrap(),
            ],
            fifo.to_str().unwrap(),
            "not a regular file",
        ),
        (
            vec!["--theme", big.to_str().unwrap()],
            big.to_str().unwrap(),
            "3.0 MiB, more than the 1.0 MiB",
        ),
        (
            vec!["score", "--layout", "/dev/zero"],
            "/dev/zero",
            "not a regular file",
        ),
    ];
    for (args, file, want) in cases {
        let t0 = std::time::Instant::now();
        let out = run(&args);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(file) && err.contains(want), "{args:?}: {err}");
        assert!(
            t0.elapsed().as_secs() < 10,
            "{args:?} took {:?}",
            t0.elapsed()
        );
    }
}

#[test]
fn a_scene_volume_beyond_a_photo_shoot_is_refused_with_its_limit() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("huge.toml");
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/profiles/scenes/portrait.toml"
    ))
    .unwrap()
    .replace("min = [-4.0, -6.0, 0.5]", "min = [-1000.0, -1000.0, 0.5]")
    .replace("max = [4.0, -1.2, 3.0]", "max = [1000.0, 1000.0, 3.0]");
    std::fs::write(&scene, text).unwrap();
    let out = run(&["oracle", "--scene", scene.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("volume.max[0]") && err.contains("up to 200 m"),
        "{err}"
    );
}
