//! `bench paper` and `bench search` as the library runs them: the Fig. 6 experiments,
//! and flights in parallel giving the rows a serial run gives.

mod support;

use skyframe::bench::{paper, search};
use skyframe::commands::setup::{self, SimFlight};
use skyframe::compose::Style;
use skyframe::config::settings::StrategyKind;
use skyframe::flight::headless::HeadlessOptions;
use skyframe::record::photos::PhotoStore;
use skyframe::sim::scene::Scene;
use skyframe::vision::Detector;
use skyframe::vision::PipelineConfig;

#[test]
fn the_printed_algorithm_reproduces_the_single_subject_run_and_the_servo_every_run() {
    let r = paper::run(Detector::Truth, 60.0, 2).unwrap();
    let exps = paper::experiments().unwrap();
    assert_eq!(r.rows.len(), exps.len() * paper::STRATEGIES.len());
    let row = |exp: &str, s: StrategyKind| {
        r.rows
            .iter()
            .find(|o| o.experiment.starts_with(exp) && o.strategy == s.name())
            .unwrap_or_else(|| panic!("no row {exp} {s:?}"))
    };
    // Each search starts where the paper's did: within 0.03 of its start E.
    for e in &exps {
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
    // Fig. 6's single subject: 0.739 -> 0.952; as printed, within 0.03.
    let one = row("one person, single-thirds", StrategyKind::Paper);
    assert!(one.complete, "{one:?}");
    assert!((one.captures_e[0] - 0.952).abs() < 0.03, "{one:?}");
    // The servo takes every photo, each above tau, and the group's second photo comes
    // after the third person has walked in.
    for e in &exps {
        let o = row(e.name, StrategyKind::Servo);
        assert!(o.complete, "{}: {o:?}", e.name);
        assert!(o.captures_e.iter().all(|&x| x > 0.95), "{}: {o:?}", e.name);
    }
    let group = row("two people", StrategyKind::Servo);
    assert_eq!(group.captures_e.len(), 2);
    assert!(group.captures_s[1] > 12.0, "{group:?}");
    // The printed lines cannot centre the circles (nothing sets the roll the balance
    // scales): no photo, as docs/paper.md says.
    assert!(!row("circles", StrategyKind::Paper).complete);
    let table = paper::table(&r, &exps);
    assert!(
        table.contains("| one person, single-thirds | 0.739 -> 0.952 |"),
        "{table}"
    );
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
        let f = SimFlight {
            style: Style::builtin(search::style_for(&scene.name)).unwrap(),
            scene,
            strategy: *strategy,
            detector: Detector::Truth,
            seed: 2,
            start: None,
            vision: PipelineConfig::default(),
            realtime: false,
            tuning: Default::default(),
            faults: Default::default(),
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
        let mut v = serde_json::to_value(&r).map_err(|e| e.to_string())?;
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
    // Six scenes x (four strategies with a gimbal + the servo with a body mount).
    assert_eq!(rows.len(), 30);
    assert!(rows.iter().all(|row| row["detector"] == "truth"));
    let servo: Vec<_> = rows
        .iter()
        .filter(|row| row["strategy"] == "servo")
        .collect();
    assert_eq!(servo.len(), 12);
    assert!(servo.iter().all(|row| row["captured"] == true), "{servo:?}");
    // The flights are handed out longest first; the rows keep the report's order, and
    // are those of a serial run.
    let order: Vec<_> = rows[..5]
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
