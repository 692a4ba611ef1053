//! A camera that takes every trigger and never answers holds nothing up in the flight
//! core: on the simulator, through the driver and the photo queue, the walker is
//! photographed, searched again and photographed again while the first still has not
//! come; an abort hovers in the same call; a landing starts at once. The core triggers
//! a still with each photo, and only where the link has a camera.

use skyframe::compose::Style;
use skyframe::config::settings::StrategyKind;
use skyframe::drone::{Frame, Stick, StillResult, Telemetry};
use skyframe::flight::drive::Driver;
use skyframe::flight::{EventKind, Intent, Mode};
use skyframe::link::{Link, LinkError};
use skyframe::record::photo_queue::PhotoQueue;
use skyframe::record::photos::PhotoStore;
use skyframe::setup::{self, SimFlight};
use skyframe::sim::link::SimLink;
use skyframe::sim::scene::Scene;
use skyframe::vision::{Detector, PipelineConfig};
use std::sync::atomic::{AtomicU32, Ordering};
use std::sync::Arc;

/// The simulator with a camera that takes every trigger and never answers.
struct SilentCamera {
    inner: SimLink,
    triggers: Arc<AtomicU32>,
}

impl Link for SilentCamera {
    fn describe(&self) -> String {
        self.inner.describe()
    }
    fn takeoff(&mut self) -> Result<(), LinkError> {
        self.inner.takeoff()
    }
    fn land(&mut self) -> Result<(), LinkError> {
        self.inner.land()
    }
    fn emergency(&mut self) -> Result<(), LinkError> {
        self.inner.emergency()
    }
    fn send(&mut self, stick: Stick) -> Result<(), LinkError> {
        self.inner.send(stick)
    }
    fn telemetry(&mut self) -> Option<Telemetry> {
        self.inner.telemetry()
    }
    fn frame(&mut self) -> Option<Frame> {
        self.inner.frame()
    }
    fn advance(&mut self, dt: f64) -> Result<(), LinkError> {
        self.inner.advance(dt)
    }
    fn now(&self) -> f64 {
        self.inner.now()
    }
    fn trigger_still(&mut self) -> Result<Option<u32>, LinkError> {
        Ok(Some(self.triggers.fetch_add(1, Ordering::SeqCst) + 1))
    }
    fn take_still(&mut self) -> Option<StillResult> {
        None
    }
}

#[test]
fn a_camera_that_never_answers_holds_up_neither_the_next_search_nor_the_abort_nor_the_landing() {
    let f = SimFlight {
        scene: Scene::builtin("walker").unwrap().unwrap(),
        style: Style::builtin("single-thirds").unwrap(),
        strategy: StrategyKind::Servo,
        detector: Detector::Truth,
        seed: 1,
        start: None,
        vision: PipelineConfig::default(),
        realtime: false,
        tuning: Default::default(),
        faults: Default::default(),
    };
    let sim = SimLink::new(f.scene.clone(), setup::sim_options(&f)).unwrap();
    let truth = sim.truth_source();
    let triggers = Arc::new(AtomicU32::new(0));
    let link = SilentCamera {
        inner: sim,
        triggers: triggers.clone(),
    };
    let mut core = setup::core_on(&f, Box::new(link), truth).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let mut store = PhotoQueue::start(PhotoStore::open(dir.path()).unwrap(), true).unwrap();
    let mut driver = Driver::new(&mut core, Some(&mut store), Vec::new());
    driver.give(Intent::Arm);
    driver.give(Intent::TakeOff);
    let mut photos = 0;
    for _ in 0..(60 * 30) {
        let snap = driver.step(1.0 / 30.0).unwrap();
        if snap.mode == Mode::Manual {
            driver.give(Intent::StartAuto);
        }
        photos = snap.photos;
        if photos >= 2 {
            break;
        }
    }
    assert!(photos >= 2, "the search went on to a second photo");
    assert_eq!(
        triggers.load(Ordering::SeqCst),
        photos as u32,
        "a still asked for with each photo"
    );
    assert!(driver.core().stills_pending(), "neither still ever came");
    // A new search, then an abort in the same call, then a landing at once.
    driver.give(Intent::StartAuto);
    for _ in 0..30 {
        driver.step(1.0 / 30.0).unwrap();
    }
    assert_eq!(driver.core().mode(), Mode::Auto, "searching again");
    driver.give(Intent::Abort);
    assert_eq!(driver.core().mode(), Mode::Manual);
    assert!(driver.core().last_stick().is_hover());
    driver.give(Intent::Land);
    assert_eq!(
        driver.core().mode(),
        Mode::Landing,
        "the landing starts in the same call"
    );
    let mut landed = false;
    for _ in 0..(20 * 30) {
        driver.step(1.0 / 30.0).unwrap();
        if matches!(driver.core().mode(), Mode::Disarmed | Mode::Armed) {
            landed = true;
            break;
        }
    }
    assert!(landed, "landed with the stills still out");
    drop(driver);
    let kinds: Vec<EventKind> = core.events().iter().map(|e| e.kind).collect();
    assert!(kinds.contains(&EventKind::SearchRestarted), "{kinds:?}");
    assert!(kinds.contains(&EventKind::Landed), "{kinds:?}");
    // Each photo kept whole, with no still beside it.
    let names: Vec<String> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names.iter().filter(|n| n.ends_with(".jpg")).count(), photos);
    assert!(!names.iter().any(|n| n.contains(".still.")), "{names:?}");
}
