//! `skyframe list` (its tables lined up, its JSON), `skyframe list paths`, and the
//! command line written out for shells and for `man`.

mod support;

use std::path::Path;
use std::process::{Command, Output};

/// `skyframe ARGS` with HOME and the XDG folders in `home`.
fn skyframe_in(home: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_skyframe"))
        .args(args)
        .env_clear()
        .envs(support::pty::station_env(home))
        .output()
        .expect("the binary runs")
}

fn stdout(out: &Output) -> String {
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout.clone()).unwrap()
}

/// The column each line's `word` starts at (the header's for the first line).
fn column_of(line: &str, word: &str) -> usize {
    line.find(word)
        .unwrap_or_else(|| panic!("{word:?} not in {line:?}"))
}

#[test]
fn every_list_lines_its_last_column_up_however_long_a_name_is() {
    let home = tempfile::tempdir().unwrap();
    // A user profile with a long name, beside the shipped mavlink-ardupilot.
    let profiles = home.path().join(".config/skyframe/profiles");
    std::fs::create_dir_all(&profiles).unwrap();
    std::fs::write(
        profiles.join("my-very-long-profile-name.toml"),
        "description = \"mine\"\n",
    )
    .unwrap();
    for (what, header, long) in [
        ("profiles", "description", "mavlink-ardupilot"),
        ("styles", "description", "single-thirds"),
        ("themes", "description", "sunlight"),
        ("scenes", "description", "two-friends"),
    ] {
        let text = stdout(&skyframe_in(home.path(), &["list", what]));
        let lines: Vec<&str> = text.lines().collect();
        let at = column_of(lines[0], header);
        assert!(lines.iter().any(|l| l.starts_with(long)), "{what}: {text}");
        for line in &lines[1..] {
            let (head, _) = line.split_at(at);
            assert!(
                head.ends_with("  ") && !line[at..].starts_with(' '),
                "list {what}: the description does not start at column {at}:\n{text}"
            );
        }
    }
    let text = stdout(&skyframe_in(home.path(), &["list", "profiles"]));
    assert!(
        text.lines()
            .any(|l| l.starts_with("my-very-long-profile-name  mine")),
        "{text}"
    );
}

#[test]
fn list_json_gives_the_names_and_descriptions_to_scripts() {
    let home = tempfile::tempdir().unwrap();
    for (what, name) in [
        ("profiles", "mavlink-px4"),
        ("styles", "single-thirds"),
        ("themes", "dark"),
        ("scenes", "portrait"),
    ] {
        let text = stdout(&skyframe_in(home.path(), &["list", what, "--json"]));
        let v: serde_json::Value = serde_json::from_str(&text).unwrap();
        let row = v
            .as_array()
            .unwrap()
            .iter()
            .find(|r| r["name"] == name)
            .unwrap_or_else(|| panic!("{what}: no {name} in {text}"));
        assert!(row["description"].as_str().is_some_and(|d| !d.is_empty()));
    }
    let text = stdout(&skyframe_in(home.path(), &["list", "styles", "--json"]));
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    let thirds = &v.as_array().unwrap()[0];
    assert_eq!(
        (thirds["w_RT"].as_f64(), thirds["source"].as_str()),
        (Some(1.0), Some("shipped"))
    );
}

#[test]
fn list_paths_names_the_folders_the_xdg_variables_give() {
    let home = tempfile::tempdir().unwrap();
    let h = home.path().display().to_string();
    let text = stdout(&skyframe_in(home.path(), &["list", "paths", "--json"]));
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    let want = [
        ("config", format!("{h}/.config/skyframe")),
        ("data", format!("{h}/.local/share/skyframe")),
        ("state", format!("{h}/.local/state/skyframe")),
        ("log", format!("{h}/.local/state/skyframe/skyframe.log")),
        ("models", format!("{h}/.local/share/skyframe/models")),
        (
            "recordings",
            format!("{h}/.local/share/skyframe/recordings"),
        ),
    ];
    for (key, path) in &want {
        assert_eq!(v[key].as_str(), Some(path.as_str()), "{key}: {text}");
    }
    // No XDG_PICTURES_DIR here: the data folder's photos/.
    assert_eq!(
        v["photos"].as_str(),
        Some(format!("{h}/.local/share/skyframe/photos").as_str())
    );
    let table = stdout(&skyframe_in(home.path(), &["list", "paths"]));
    for (key, path) in &want {
        assert!(
            table
                .lines()
                .any(|l| l.starts_with(key) && l.contains(path.as_str())),
            "{key}: {table}"
        );
    }
    // Listing creates nothing.
    assert!(!home
        .path()
        .join(".local/share/skyframe/recordings")
        .exists());
    assert!(!home.path().join(".local/share/skyframe/photos").exists());
}

#[test]
fn completions_cover_every_sub_command_and_the_bash_script_parses() {
    let home = tempfile::tempdir().unwrap();
    for shell in ["bash", "zsh", "fish"] {
        let text = stdout(&skyframe_in(home.path(), &["completions", shell]));
        for word in ["replay", "emulate", "completions", "--detector", "paths"] {
            assert!(text.contains(word), "{shell}: no {word}");
        }
    }
    let script = home.path().join("skyframe.bash");
    std::fs::write(
        &script,
        stdout(&skyframe_in(home.path(), &["completions", "bash"])),
    )
    .unwrap();
    // Sourced in a real bash, it registers the completion for `skyframe`.
    let out = Command::new("bash")
        .arg("-c")
        .arg(format!(
            "source {} && complete -p skyframe",
            script.display()
        ))
        .output()
        .unwrap();
    assert!(
        String::from_utf8_lossy(&out.stdout).contains("_skyframe"),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let out = skyframe_in(home.path(), &["completions", "tcsh"]);
    assert_eq!(out.status.code(), Some(2), "an unknown shell is bad usage");
    assert!(String::from_utf8_lossy(&out.stderr).contains("bash, zsh, fish"));
}

#[test]
fn man_prints_a_manual_page_that_man_reads() {
    let home = tempfile::tempdir().unwrap();
    let page = stdout(&skyframe_in(home.path(), &["man"]));
    assert!(page.contains(".TH skyframe 1"), "{page}");
    for section in [
        ".SH NAME",
        ".SH SYNOPSIS",
        ".SH OPTIONS",
        ".SH \"SKYFRAME REPLAY\"",
        ".SH \"SKYFRAME COMPLETIONS\"",
        ".SH \"SKYFRAME BENCH\"",
    ] {
        assert!(page.contains(section), "no {section}");
    }
    // One page holds it all: no page it points to is missing.
    assert!(!page.contains("(1)"), "refers to another page:\n{page}");
    // groff (man's formatter; scripts/setup installs groff-base) renders it without a
    // warning.
    let file = home.path().join("skyframe.1");
    std::fs::write(&file, &page).unwrap();
    let out = Command::new("groff")
        .args(["-man", "-Tutf8", "-ww", "-P-cbou"])
        .arg(&file)
        .output()
        .expect("groff runs: scripts/setup installs groff-base");
    let text = String::from_utf8_lossy(&out.stdout);
    // -P-cbou: plain text, no overstruck bold.
    for words in ["skyframe bench ui", "--speed", "completion script"] {
        assert!(text.contains(words), "no {words:?} in\n{text}");
    }
    assert!(
        out.stderr.is_empty(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn list_photos_shows_a_flight_s_photos_newest_first_with_their_scores() {
    let home = tempfile::tempdir().unwrap();
    let h = home.path().display().to_string();
    let text = stdout(&skyframe_in(home.path(), &["list", "photos"]));
    assert_eq!(
        text.trim(),
        format!("no photos in {h}/.local/share/skyframe/photos yet")
    );
    let mut flown = Vec::new();
    for strategy in ["servo", "paper"] {
        let out = skyframe_in(
            home.path(),
            &[
                "fly",
                "--headless",
                "--auto",
                "--json",
                "--detector",
                "truth",
                "--strategy",
                strategy,
            ],
        );
        let r: serde_json::Value = serde_json::from_str(&stdout(&out)).unwrap();
        assert_eq!(r["captured"], true, "{r}");
        flown.push(r);
    }
    let text = stdout(&skyframe_in(home.path(), &["list", "photos", "--json"]));
    let photos: Vec<serde_json::Value> = serde_json::from_str(&text).unwrap();
    assert!(photos.len() >= 2, "{text}");
    // Newest first: the paper flight's photo, then the servo's.
    let newest = &photos[0];
    assert_eq!(newest["strategy"], "paper", "{text}");
    assert_eq!(newest["detector"], "truth");
    assert_eq!(newest["style"], "single-thirds");
    assert_eq!(newest["source"], "sim:portrait");
    let times: Vec<&str> = photos.iter().map(|p| p["time"].as_str().unwrap()).collect();
    assert!(times.windows(2).all(|w| w[0] >= w[1]), "{times:?}");
    for r in &flown {
        let listed = photos
            .iter()
            .find(|p| p["photo"] == r["photo"])
            .unwrap_or_else(|| panic!("{} not listed in {text}", r["photo"]));
        let e = listed["E"].as_f64().unwrap();
        assert!(e > 0.5 && e <= 1.0, "{listed}");
        assert!(listed["E_RT"].as_f64().is_some() && listed["E_RS"].as_f64().is_some());
    }
    let table = stdout(&skyframe_in(home.path(), &["list", "photos"]));
    let lines: Vec<&str> = table.lines().collect();
    assert!(lines[0].starts_with("time (UTC)"), "{table}");
    assert!(
        lines[1].contains("paper") && lines[1].contains("truth"),
        "{table}"
    );
    assert_eq!(lines.len(), photos.len() + 1, "{table}");
}
