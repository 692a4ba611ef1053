//! The house keeps its shape: each room's `mod.rs` says which rooms it may import
//! (`//! Imports: a, b.` or `//! Imports: none.`), and this test reads every `crate::`
//! path in the room's sources and fails on one its `mod.rs` does not allow, and on any
//! cycle between rooms. The edge (`cli`, `commands`, `bench`, `setup`, `main.rs`) may
//! import any room; no room imports the edge, and within the edge `bench` does not import
//! `commands` (which runs it): what both need (`setup`) is a part of the edge of its own.
//! Inside the flight core's rooms (`flight`, `finder`) no file is over `MAX_FILE_LINES`
//! and no function over `MAX_FN_LINES`, and nothing outside `flight` holds the core
//! mutably (a sink gets a narrow context). In `ui`, only the runner the live station
//! and the replay share sets up a screen (signals, keys, the terminal guard, the
//! encoder).

use std::collections::{BTreeMap, BTreeSet};
use std::fs;
use std::path::{Path, PathBuf};

const ROOMS: [&str; 13] = [
    "assets", "compose", "config", "drone", "finder", "flight", "link", "plot", "proto", "record",
    "sim", "ui", "vision",
];
const EDGE: [&str; 4] = ["cli", "commands", "bench", "setup"];

fn src() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("src")
}

fn sources(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            sources(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// The rooms a `mod.rs` allows, from its `//! Imports:` line.
fn allowed(room: &str) -> BTreeSet<String> {
    let path = src().join(room).join("mod.rs");
    let text = fs::read_to_string(&path).unwrap();
    let line = text
        .lines()
        .take_while(|l| l.starts_with("//!"))
        .find_map(|l| l.strip_prefix("//! Imports:"))
        .unwrap_or_else(|| panic!("{} has no `//! Imports:` line", path.display()));
    let list = line.split('.').next().unwrap().trim();
    if list == "none" {
        return BTreeSet::new();
    }
    list.split(',').map(|r| r.trim().to_string()).collect()
}

/// Every room a source file names as `crate::room`, with the line it is on.
fn imports(text: &str) -> Vec<(String, usize)> {
    let mut out = Vec::new();
    for (n, line) in text.lines().enumerate() {
        let code = line.split("//").next().unwrap();
        let mut rest = code;
        while let Some(i) = rest.find("crate::") {
            let after = &rest[i + "crate::".len()..];
            let name: String = after
                .chars()
                .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
                .collect();
            out.push((name, n + 1));
            rest = after;
        }
    }
    out
}

/// The import graph between rooms, and every import its room's `mod.rs` forbids.
fn graph() -> (BTreeMap<String, BTreeSet<String>>, Vec<String>) {
    let mut edges: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    let mut forbidden = Vec::new();
    for room in ROOMS {
        let ok = allowed(room);
        for r in &ok {
            assert!(
                ROOMS.contains(&r.as_str()),
                "src/{room}/mod.rs allows `{r}`, which is not a room"
            );
        }
        let mut files = Vec::new();
        sources(&src().join(room), &mut files);
        for f in files {
            let text = fs::read_to_string(&f).unwrap();
            for (to, line) in imports(&text) {
                if to == room || to.is_empty() {
                    continue;
                }
                edges
                    .entry(room.to_string())
                    .or_default()
                    .insert(to.clone());
                if !ok.contains(&to) {
                    forbidden.push(format!(
                        "{}:{line} imports `{to}`, which src/{room}/mod.rs does not allow",
                        f.strip_prefix(src()).unwrap().display()
                    ));
                }
            }
        }
    }
    (edges, forbidden)
}

/// A cycle in the graph, if there is one, as the rooms along it.
fn cycle(edges: &BTreeMap<String, BTreeSet<String>>) -> Option<Vec<String>> {
    fn visit(
        at: &str,
        edges: &BTreeMap<String, BTreeSet<String>>,
        path: &mut Vec<String>,
        done: &mut BTreeSet<String>,
    ) -> Option<Vec<String>> {
        if let Some(i) = path.iter().position(|p| p == at) {
            let mut c = path[i..].to_vec();
            c.push(at.to_string());
            return Some(c);
        }
        if done.contains(at) {
            return None;
        }
        path.push(at.to_string());
        for next in edges.get(at).into_iter().flatten() {
            if let Some(c) = visit(next, edges, path, done) {
                return Some(c);
            }
        }
        path.pop();
        done.insert(at.to_string());
        None
    }
    let mut done = BTreeSet::new();
    for room in edges.keys() {
        if let Some(c) = visit(room, edges, &mut Vec::new(), &mut done) {
            return Some(c);
        }
    }
    None
}

#[test]
fn every_room_imports_only_what_its_mod_rs_allows() {
    let (_, forbidden) = graph();
    assert!(forbidden.is_empty(), "\n{}", forbidden.join("\n"));
}

#[test]
fn no_room_imports_the_edge() {
    let (edges, _) = graph();
    for (room, to) in &edges {
        for e in EDGE {
            assert!(!to.contains(e), "src/{room} imports the edge `{e}`");
        }
    }
}

/// Every room or edge part a part of the edge names as `crate::x`, with the file and
/// line (`part` is a folder, `src/part/`, or a file, `src/part.rs`).
fn edge_imports(part: &str) -> Vec<(String, String)> {
    let mut files = Vec::new();
    let dir = src().join(part);
    if dir.is_dir() {
        sources(&dir, &mut files);
    } else {
        files.push(src().join(format!("{part}.rs")));
    }
    let mut out = Vec::new();
    for f in files {
        let text = fs::read_to_string(&f).unwrap();
        for (to, line) in imports(&text) {
            let at = format!("{}:{line}", f.strip_prefix(src()).unwrap().display());
            out.push((to, at));
        }
    }
    out
}

#[test]
fn bench_does_not_import_commands_and_setup_imports_neither() {
    // `commands bench` runs the benchmarks, so commands imports bench; never the other
    // way round.
    for (from, never) in [
        ("bench", ["commands"].as_slice()),
        ("setup", ["commands", "bench", "cli"].as_slice()),
    ] {
        let found = edge_imports(from);
        assert!(!found.is_empty(), "src/{from} imports no room at all?");
        let bad: Vec<String> = found
            .iter()
            .filter(|(to, _)| never.contains(&to.as_str()))
            .map(|(to, at)| format!("{at} imports `{to}`"))
            .collect();
        assert!(bad.is_empty(), "\n{}", bad.join("\n"));
    }
}

/// The error type of every `Result<T, E>` written in `code` (`E` as written).
fn result_errors(code: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut rest = code;
    while let Some(i) = rest.find("Result<") {
        let after = &rest[i + "Result<".len()..];
        // The arguments up to the `>` that closes this `Result<`, split at the top-level
        // commas.
        let (mut depth, mut args, mut arg) = (0usize, Vec::new(), String::new());
        for c in after.chars() {
            match c {
                '<' | '(' | '[' => depth += 1,
                '>' | ')' | ']' if depth == 0 => break,
                '>' | ')' | ']' => depth -= 1,
                ',' if depth == 0 => {
                    args.push(std::mem::take(&mut arg));
                    continue;
                }
                _ => {}
            }
            arg.push(c);
        }
        args.push(arg);
        if args.len() == 2 {
            out.push(args[1].split_whitespace().collect::<Vec<_>>().join(" "));
        }
        rest = after;
    }
    out
}

/// Each library source's code before its unit tests (`#[cfg(test)]`), comments cut.
fn library_code() -> Vec<(PathBuf, String)> {
    let mut files = Vec::new();
    sources(&src(), &mut files);
    files
        .into_iter()
        .map(|f| {
            let text = fs::read_to_string(&f).unwrap();
            let code: Vec<&str> = text
                .lines()
                .take_while(|l| l.trim() != "#[cfg(test)]")
                .map(|l| l.split("//").next().unwrap())
                .collect();
            (f, code.join("\n"))
        })
        .collect()
}

#[test]
fn errors_are_types_that_keep_their_cause_not_strings() {
    let mut found = Vec::new();
    for (f, code) in library_code() {
        let shown = f.strip_prefix(src()).unwrap().display().to_string();
        for e in result_errors(&code) {
            if e == "String" || e == "&str" || e == "&'static str" {
                found.push(format!("{shown}: a Result<_, {e}>"));
            }
        }
        for cut in ["map_err(|e| e.to_string())", "map_err(|x| x.to_string())"] {
            if code.contains(cut) {
                found.push(format!("{shown}: {cut} drops the cause"));
            }
        }
    }
    assert!(found.is_empty(), "\n{}", found.join("\n"));
    // The reader sees through nesting and line breaks.
    assert_eq!(
        result_errors("fn f() -> Result<(Vec<u8>, Option<i32>),\n String> {}"),
        vec!["String".to_string()]
    );
    assert_eq!(
        result_errors("-> Result<HashMap<String, u8>, ConfigError>; std::io::Result<()>"),
        vec!["ConfigError".to_string()]
    );
}

#[test]
fn the_rooms_import_each_other_without_cycles() {
    let (edges, _) = graph();
    assert_eq!(cycle(&edges), None, "a cycle between rooms");
}

#[test]
fn subjects_reach_the_core_only_through_vision() {
    let (edges, _) = graph();
    let imports = |room: &str, to: &str| edges.get(room).is_some_and(|e| e.contains(to));
    // A link carries frames and telemetry, never what a frame shows: the simulator hands
    // its truth to vision at set-up, so the links need nothing of the scorer's words.
    assert!(!allowed("link").contains("compose"));
    assert!(!imports("link", "compose"));
    // The vision worker is vision's own, and vision knows nothing of the flight core that
    // holds it: no circle between the core and the worker.
    assert!(src().join("vision/worker.rs").is_file());
    assert!(!src().join("flight/vision_worker.rs").exists());
    assert!(!allowed("vision").contains("flight"));
    assert!(!imports("vision", "flight"));
}

#[test]
fn the_checks_catch_a_forbidden_import_and_a_cycle() {
    // The reader sees paths in `use` lines and inline, and skips comments.
    let found = imports("use crate::sim::x;\nlet a = crate::link::Stick; // crate::ui\n");
    assert_eq!(found, vec![("sim".into(), 1), ("link".into(), 2)]);
    let mut edges = BTreeMap::new();
    edges.insert("a".to_string(), BTreeSet::from(["b".to_string()]));
    edges.insert("b".to_string(), BTreeSet::from(["c".to_string()]));
    assert_eq!(cycle(&edges), None);
    edges.insert("c".to_string(), BTreeSet::from(["a".to_string()]));
    assert_eq!(
        cycle(&edges),
        Some(vec!["a".into(), "b".into(), "c".into(), "a".into()])
    );
}

#[test]
fn every_room_in_lib_rs_is_checked_or_is_the_edge() {
    let lib = fs::read_to_string(src().join("lib.rs")).unwrap();
    for m in lib.lines().filter_map(|l| l.strip_prefix("pub mod ")) {
        let m = m.trim_end_matches(';');
        assert!(
            ROOMS.contains(&m) || EDGE.contains(&m),
            "`{m}` in lib.rs is neither a checked room nor the edge"
        );
    }
}

/// Most lines of a file in `flight/` or `finder/`, its tests included.
const MAX_FILE_LINES: usize = 400;
/// Most lines of a function there, from its `fn` line to its closing brace.
const MAX_FN_LINES: usize = 80;
/// The rooms the size rules hold in.
const SIZED: [&str; 2] = ["flight", "finder"];

/// `text` with its comments, strings and character literals blanked (newlines kept), so
/// that the braces left are the code's own.
fn code_only(text: &str) -> String {
    let c: Vec<char> = text.chars().collect();
    let mut out = String::with_capacity(text.len());
    let blank = |out: &mut String, s: &[char]| {
        out.extend(s.iter().map(|ch| if *ch == '\n' { '\n' } else { ' ' }));
    };
    let mut i = 0;
    while i < c.len() {
        let rest = &c[i..];
        let word_before = i > 0 && (c[i - 1].is_alphanumeric() || c[i - 1] == '_');
        let end = if rest.starts_with(&['/', '/']) {
            rest.iter().position(|ch| *ch == '\n').unwrap_or(rest.len())
        } else if rest.starts_with(&['/', '*']) {
            (2..rest.len())
                .find(|k| rest[k - 1] == '*' && rest[*k] == '/')
                .map_or(rest.len(), |k| k + 1)
        } else if !word_before && (rest.starts_with(&['r', '"']) || rest.starts_with(&['r', '#'])) {
            let hashes = rest[1..].iter().take_while(|ch| **ch == '#').count();
            if rest.get(1 + hashes) == Some(&'"') {
                let close: Vec<char> = std::iter::once('"')
                    .chain(std::iter::repeat_n('#', hashes))
                    .collect();
                (2 + hashes..rest.len())
                    .find(|k| rest[*k..].starts_with(&close))
                    .map_or(rest.len(), |k| k + close.len())
            } else {
                0
            }
        } else if rest[0] == '"' {
            let mut k = 1;
            while k < rest.len() && rest[k] != '"' {
                k += if rest[k] == '\\' { 2 } else { 1 };
            }
            (k + 1).min(rest.len())
        } else if rest[0] == '\'' && rest.get(1) == Some(&'\\') {
            (3..rest.len())
                .find(|k| rest[*k] == '\'')
                .map_or(rest.len(), |k| k + 1)
        } else if rest[0] == '\'' && rest.get(2) == Some(&'\'') {
            3
        } else {
            0
        };
        if end == 0 {
            out.push(c[i]);
            i += 1;
        } else {
            blank(&mut out, &rest[..end]);
            i += end;
        }
    }
    out
}

/// Every function with a body in `text`: its name, first line, and length in lines.
fn functions(text: &str) -> Vec<(String, usize, usize)> {
    let code = code_only(text);
    let b = code.as_bytes();
    let line_of = |at: usize| code[..at].matches('\n').count() + 1;
    let mut found = Vec::new();
    let mut at = 0;
    while let Some(k) = code[at..].find("fn ") {
        let start = at + k;
        at = start + 3;
        if start > 0 && (b[start - 1].is_ascii_alphanumeric() || b[start - 1] == b'_') {
            continue;
        }
        let name: String = code[at..]
            .trim_start()
            .chars()
            .take_while(|ch| ch.is_alphanumeric() || *ch == '_')
            .collect();
        if name.is_empty() {
            continue;
        }
        let Some(open) = code[at..].find(['{', ';']).map(|k| at + k) else {
            break;
        };
        if b[open] == b';' {
            continue;
        }
        let mut depth = 0;
        let mut close = open;
        for (k, ch) in code[open..].char_indices() {
            match ch {
                '{' => depth += 1,
                '}' => depth -= 1,
                _ => {}
            }
            if depth == 0 {
                close = open + k;
                break;
            }
        }
        let first = line_of(start);
        found.push((name, first, line_of(close) - first + 1));
    }
    found
}

/// What breaks the size rules in the file `name` with `text`.
fn size_faults(name: &str, text: &str) -> Vec<String> {
    let mut faults = Vec::new();
    let lines = text.lines().count();
    if lines > MAX_FILE_LINES {
        faults.push(format!("{name}: {lines} lines (at most {MAX_FILE_LINES})"));
    }
    for (f, first, len) in functions(text) {
        if len > MAX_FN_LINES {
            faults.push(format!(
                "{name}:{first}: fn {f} is {len} lines (at most {MAX_FN_LINES})"
            ));
        }
    }
    faults
}

#[test]
fn files_and_functions_of_the_flight_core_are_short() {
    let mut faults = Vec::new();
    for room in SIZED {
        let mut files = Vec::new();
        sources(&src().join(room), &mut files);
        assert!(files.len() > 5, "{room} has its sources");
        for f in files {
            let text = fs::read_to_string(&f).unwrap();
            faults.extend(size_faults(&f.display().to_string(), &text));
        }
    }
    assert!(faults.is_empty(), "{}", faults.join("\n"));
}

#[test]
fn the_size_check_catches_a_long_function_and_a_long_file() {
    let body = |n: usize| "    let x = 1;\n".repeat(n);
    // 80 lines in all: the signature, 78 of body, the closing brace. Braces in strings,
    // characters and comments do not count.
    let short = format!(
        "fn fits() {{\n    let s = \"}}}}\";\n    let c = '}}';\n    // }}\n{}}}\n",
        body(75)
    );
    assert_eq!(functions(&short), vec![("fits".to_string(), 1, 80)]);
    assert!(size_faults("short.rs", &short).is_empty());
    let long = format!(
        "/// A long one.\nfn too_long(a: u8) -> u8 {{\n    if a > 0 {{\n{}    }}\n    a\n}}\nfn next() {{}}\n",
        body(77)
    );
    let faults = size_faults("long.rs", &long);
    assert_eq!(faults.len(), 1, "{faults:?}");
    assert!(faults[0].contains("fn too_long is 82 lines"), "{faults:?}");
    let raw = "fn a() {\n    let s = r#\"{ \"quoted\" {\"#;\n}\nfn b() {}\n";
    assert_eq!(functions(raw), vec![("a".into(), 1, 3), ("b".into(), 4, 1)]);
    let lifetimes = "fn c<'a>(x: &'a str) -> &'a str {\n    x\n}\n";
    assert_eq!(functions(lifetimes), vec![("c".into(), 1, 3)]);
    let big = "// a line\n".repeat(MAX_FILE_LINES + 1);
    assert_eq!(size_faults("big.rs", &big).len(), 1);
}

#[test]
fn nothing_outside_flight_holds_the_core_mutably() {
    let mut files = Vec::new();
    sources(&src(), &mut files);
    let flight = src().join("flight");
    let mut holders = Vec::new();
    for f in files.iter().filter(|f| !f.starts_with(&flight)) {
        let code = code_only(&fs::read_to_string(f).unwrap());
        let squeezed: String = code.split_whitespace().collect::<Vec<_>>().join(" ");
        if squeezed.contains("&mut FlightCore") || squeezed.contains("&'_ mut FlightCore") {
            holders.push(f.display().to_string());
        }
    }
    assert!(
        holders.is_empty(),
        "&mut FlightCore outside src/flight: {holders:?}"
    );
    assert!(
        code_only("// &mut FlightCore\nlet s = \"&mut FlightCore\";")
            .trim()
            .starts_with("let s")
    );
}

/// What sets up a terminal screen: the signal watcher, the key thread, the terminal
/// guard and the preview's encoder.
const SCREEN_SET_UP: [&str; 4] = [
    "spawn_signals",
    "spawn_keys",
    "TerminalGuard::enter",
    "Encoder::spawn",
];

/// How many times `code` calls `name` (`name(`, not its definition `fn name(`).
fn calls(code: &str, name: &str) -> usize {
    let call = format!("{name}(");
    code.match_indices(&call)
        .filter(|(at, _)| {
            let before = code[..*at].trim_end();
            let word_before = code[..*at]
                .chars()
                .next_back()
                .is_some_and(|c| c.is_alphanumeric() || c == '_');
            !word_before && !before.ends_with("fn")
        })
        .count()
}

#[test]
fn only_the_runner_sets_up_a_screen_in_ui() {
    // The live ground station and the replay share one runner: a second copy of the
    // terminal's set-up in `src/ui` is the duplication coming back.
    let ui = src().join("ui");
    let mut callers: BTreeMap<&str, Vec<String>> = BTreeMap::new();
    for (f, code) in library_code() {
        if !f.starts_with(&ui) {
            continue;
        }
        let code = code_only(&code);
        for name in SCREEN_SET_UP {
            if calls(&code, name) > 0 {
                let shown = f.strip_prefix(src()).unwrap().display().to_string();
                callers.entry(name).or_default().push(shown);
            }
        }
    }
    for name in SCREEN_SET_UP {
        assert_eq!(
            callers.get(name).map(Vec::as_slice),
            Some(["ui/runner.rs".to_string()].as_slice()),
            "`{name}` is called from {:?}, not from ui/runner.rs alone",
            callers.get(name)
        );
    }
    // A definition is not a call; a call through a path is; a longer name is not.
    let text = "pub fn spawn_keys(tx: T) {}\nfn a() { input::spawn_keys(tx); x.respawn_keys(); }";
    assert_eq!(calls(text, "spawn_keys"), 1);
    assert_eq!(calls("let e = Encoder::spawn(p);", "Encoder::spawn"), 1);
}
