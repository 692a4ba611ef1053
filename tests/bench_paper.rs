//! `bench paper` and `bench search` as the library runs them: the Fig. 6 experiments,
//! and flights in parallel giving the rows a serial run gives.

mod support;

use skyframe::bench::{paper, search};
use skyframe::compose::Style;
use skyframe::config::settings::StrategyKind;
use skyframe::flight::headless::HeadlessOptions;
use skyframe::record::photos::PhotoStore;
use skyframe::setup::{self, SimFlight};
use skyframe::sim::scene::Scene;
use skyframe::vision::Detector;

#[test]
fn the_paper_as_described_reproduces_the_single_subject_and_validation_runs_and_the_servo_beats_it()
{
    let r = paper::run(Detector::Truth, 60.0, 2, None).unwrap();
    let exps = paper::experiments().unwrap();
    assert_eq!(r.rows.len(), exps.len() * paper::STRATEGIES.len());
    let row = |exp: &str, s: StrategyKind| {
        r.rows
            .iter()
            .find(|o| o.experiment.starts_with(exp) && o.strategy == s.name())
            .unwrap_or_else(|| panic!("no row {exp} {s:?}"))
    };
    // Each search starts where the paper's did: within 0.03 of its start E (the staged
    // group too: two people framed near its 0.952).
    for e in exps.iter().filter(|e| e.paper.same_start) {
        if let Some(want) = e.paper.start {
            for s in paper::STRATEGIES {
                let got = row(e.name, s).start_e;
                assert!(
                    (got - want).abs() < 0.03,
                    "{}: {s:?} starts at {got}",
                    e.name
                );
            }
        }
    }
    // Fig. 6's single subject (0.739 -> 0.952) and the validation run (0.486 -> 0.975):
    // `paper` as described ends within 0.03 of each; Algorithm 1 alone reproduces the
    // single subject, and cannot centre the circles (nothing sets the roll the balance
    // scales).
    for (exp, want) in [("one person, single-thirds", 0.952), ("circles", 0.975)] {
        let o = row(exp, StrategyKind::Paper);
        assert!(o.complete && (o.captures_e[0] - want).abs() < 0.03, "{o:?}");
    }
    let alg1 = row("one person, single-thirds", StrategyKind::PaperAlg1);
    assert!(
        alg1.complete && (alg1.captures_e[0] - 0.952).abs() < 0.03,
        "{alg1:?}"
    );
    assert!(!row("circles", StrategyKind::PaperAlg1).complete);
    // The servo takes every photo, each above tau, and ends higher than every reading
    // of the paper on every row.
    let last = |o: &paper::Outcome| o.captures_e.last().copied().unwrap_or(o.end_e);
    for e in &exps {
        let o = row(e.name, StrategyKind::Servo);
        assert!(o.complete, "{}: {o:?}", e.name);
        assert!(o.captures_e.iter().all(|&x| x > 0.95), "{}: {o:?}", e.name);
        for s in [
            StrategyKind::Paper,
            StrategyKind::PaperAlg1,
            StrategyKind::PaperTuned,
        ] {
            let other = row(e.name, s);
            assert!(
                last(o) > last(other),
                "{}: servo {o:?}, {s:?} {other:?}",
                e.name
            );
        }
    }
    // The group as staged: the servo's second photo, of all three, at 0.958 or more.
    let staged = row("two people, a third at the left edge", StrategyKind::Servo);
    assert_eq!(staged.captures_e.len(), 2);
    assert!(staged.captures_e[1] >= 0.958, "{staged:?}");
    // The walk-in: the second photo comes after the third person has walked in.
    let group = row("two people, a third walks in", StrategyKind::Servo);
    assert_eq!(group.captures_e.len(), 2);
    assert!(group.captures_s[1] > 12.0, "{group:?}");
    let table = paper::table(&r, &exps);
    assert!(
        table.contains("| one person, single-thirds | 0.739 -> 0.952 |"),
        "{table}"
    );
    assert!(
        table.contains("| 0.952 at the start, then 0.958 |"),
        "{table}"
    );
}

#[test]
fn bench_paper_plots_one_figure_per_experiment_and_strategy() {
    let dir = tempfile::tempdir().unwrap();
    let plots = dir.path().join("figures");
    let out = support::cli::skyframe(&[
        "bench",
        "paper",
        "--jobs",
        "2",
        "--plots",
        plots.to_str().unwrap(),
    ]);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let exps = paper::experiments().unwrap();
    let mut names: Vec<String> = std::fs::read_dir(&plots)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    let mut want: Vec<String> = exps
        .iter()
        .flat_map(|e| {
            paper::STRATEGIES.map(|s| {
                paper::figure_path(std::path::Path::new(""), e, s)
                    .to_string_lossy()
                    .into_owned()
            })
        })
        .collect();
    want.sort();
    assert_eq!(names, want);
    for n in &names {
        let bytes = std::fs::read(plots.join(n)).unwrap();
        assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "{n}");
    }
    // A folder that cannot be made is refused before any flight.
    let file = dir.path().join("a-file");
    std::fs::write(&file, b"x").unwrap();
    let out = support::cli::skyframe(&["bench", "paper", "--plots", file.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--plots"));
}

#[test]
fn flights_in_parallel_give_the_reports_a_serial_run_gives() {
    let dir = tempfile::tempdir().unwrap();
    let work: Vec<(&str, StrategyKind)> = vec![
        ("portrait", StrategyKind::Servo),
        ("group", StrategyKind::PaperTuned),
        ("circles", StrategyKind::Servo),
        ("walker", StrategyKind::Paper),
    ];
    let fly = |i: usize, (scene, strategy): &(&str, StrategyKind), tag: &str| {
        let scene = Scene::builtin(scene).unwrap().unwrap();
        let style = Style::builtin(search::style_for(&scene.name)).unwrap();
        let f = SimFlight {
            seed: 2,
            ..SimFlight::new(scene, style, *strategy, Detector::Truth)
        };
        let store = PhotoStore::open(&dir.path().join(format!("{tag}{i}"))).unwrap();
        let opts = HeadlessOptions {
            max_time: 30.0,
            trace: None,
            captures: 1,
            look_while_landing: false,
        };
        let r = setup::fly(&f, Some(store), &opts)?;
        // Everything but the photo's path (its folder, and a name that carries the
        // wall-clock time), here and in the event that reports it.
        let mut v = serde_json::to_value(&r)?;
        v["photo"] = serde_json::Value::Null;
        for e in v["events"].as_array_mut().unwrap() {
            if e["kind"] == "captured" {
                e["detail"] = serde_json::Value::Null;
            }
        }
        Ok(v)
    };
    let serial = search::parallel(&work, 1, |i, w| fly(i, w, "s"));
    let together = search::parallel(&work, 4, |i, w| fly(i, w, "p"));
    assert_eq!(serial.len(), 4);
    for (a, b) in serial.iter().zip(&together) {
        let (a, b) = (a.as_ref().unwrap(), b.as_ref().unwrap());
        assert_eq!(a, b);
    }
    assert_eq!(serial[0].as_ref().unwrap()["scene"], "portrait");
    assert_eq!(serial[3].as_ref().unwrap()["strategy"], "paper");
}

#[test]
fn bench_search_on_the_truth_rows_alone_runs_in_seconds_and_bench_paper_refuses_no_jobs() {
    let out = support::cli::skyframe(&[
        "bench",
        "search",
        "--detector",
        "truth",
        "--jobs",
        "2",
        "--json",
    ]);
    let r = support::cli::json_of(&out);
    let rows = r["rows"].as_array().unwrap();
    // Six scenes x (five strategies with a stabilised camera + the servo with a body
    // mount + the servo tilting the simulator's gimbal), then each scene started low and
    // high, off its own start and off the oracle's best pose, flown by the servo by
    // throttle alone and with the gimbal.
    assert_eq!(rows.len(), 6 * 7 + 6 * 2 * 2 * 2);
    assert!(rows.iter().all(|row| row["detector"] == "truth"));
    let servo: Vec<_> = rows
        .iter()
        .filter(|row| row["strategy"] == "servo")
        .collect();
    assert_eq!(servo.len(), 6 * 3 + 6 * 2 * 2 * 2);
    assert!(servo.iter().all(|row| row["captured"] == true), "{servo:?}");
    let vertical = rows.iter().filter(|row| row["vertical"] == true).count();
    assert_eq!(vertical, 48);
    let from_best = rows.iter().filter(|row| row["from_best"] == true).count();
    assert_eq!(from_best, 24);
    let tilt = r["tilt"].as_array().unwrap();
    let sets: Vec<_> = tilt.iter().map(|t| t["scenes"].as_str().unwrap()).collect();
    assert_eq!(
        sets,
        ["vertical", "vertical, from the best view", "rest"],
        "the vertical scenes (off the start, off the best view) and the rest"
    );
    assert!(
        tilt.iter().all(|t| t["tilt_captured"] == t["runs"]),
        "{tilt:?}"
    );
    // The flights are handed out longest first; the rows keep the report's order, and
    // are those of a serial run.
    let order: Vec<_> = rows[..6]
        .iter()
        .map(|r| {
            (
                r["scene"].clone(),
                r["strategy"].clone(),
                r["mount"].clone(),
            )
        })
        .collect();
    let want = [
        ("portrait", "servo", "gimbal"),
        ("portrait", "simplex", "gimbal"),
        ("portrait", "paper", "gimbal"),
        ("portrait", "paper-alg1", "gimbal"),
        ("portrait", "paper-tuned", "gimbal"),
        ("portrait", "servo", "body"),
    ]
    .map(|(a, b, c)| (a.into(), b.into(), c.into()));
    assert_eq!(order, want);
    let serial = support::cli::skyframe(&[
        "bench",
        "search",
        "--detector",
        "truth",
        "--jobs",
        "1",
        "--json",
    ]);
    assert_eq!(support::cli::json_of(&serial)["rows"], r["rows"]);
    let out = support::cli::skyframe(&["bench", "paper", "--jobs", "0"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--jobs 0: use 1 or more"));
}
