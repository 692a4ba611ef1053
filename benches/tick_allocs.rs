//! Heap allocations per control tick, counted by a global allocator on the control
//! thread only (the simulator, the truth detector and the core all run on it in a
//! headless flight; other threads are not counted). `cargo bench --bench tick_allocs`.
//!
//! Rows: one `publish` with 60 events in the log; a reader taking the published
//! Snapshot from the watch channel (what the driver and every receiver do); a whole
//! Snapshot copy (what the screen makes of one it receives); and one tick of a headless
//! flight in auto view finding on the simulator (`Driver::step`, no sinks).

use skyframe::commands::setup::{self, SimFlight};
use skyframe::compose::Style;
use skyframe::config::settings::StrategyKind;
use skyframe::flight::drive::Driver;
use skyframe::flight::{Intent, Mode, Snapshot};
use skyframe::sim::scene::Scene;
use skyframe::vision::{Detector, PipelineConfig};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::hint::black_box;

thread_local! {
    static ALLOCATIONS: Cell<u64> = const { Cell::new(0) };
}

/// The system allocator, counting the allocations (and reallocations) of each thread.
struct Counting;

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static COUNTING: Counting = Counting;

fn allocations() -> u64 {
    ALLOCATIONS.with(Cell::get)
}

/// Allocations per call of `f`, over `n` calls.
fn per_call(n: u64, mut f: impl FnMut()) -> f64 {
    let before = allocations();
    for _ in 0..n {
        f();
    }
    (allocations() - before) as f64 / n as f64
}

fn flight() -> SimFlight {
    SimFlight {
        scene: Scene::builtin("portrait").unwrap().unwrap(),
        style: Style::builtin("single-thirds").unwrap(),
        strategy: StrategyKind::Servo,
        detector: Detector::Truth,
        seed: 1,
        start: None,
        vision: PipelineConfig::default(),
        realtime: false,
        tuning: Default::default(),
        faults: Default::default(),
    }
}

fn main() {
    let f = flight();
    let mut core = setup::sim_core(&f).expect("a simulated core");
    for i in 0..60 {
        core.report_warning(&format!("event {i} of a long flight"));
    }
    let rx = core.subscribe();
    let publish = per_call(300, || core.publish());
    let take = per_call(300, || {
        black_box(rx.borrow().clone());
    });
    let copy = per_call(300, || {
        black_box(Snapshot::clone(&rx.borrow()));
    });

    let mut core = setup::sim_core(&f).expect("a simulated core");
    let mut driver = Driver::new(&mut core, None, Vec::new());
    let dt = 1.0 / 30.0;
    driver.give(Intent::Arm);
    driver.give(Intent::TakeOff);
    while driver.snapshot().mode != Mode::Manual {
        driver.step(dt).expect("the simulator steps");
    }
    driver.give(Intent::StartAuto);
    for _ in 0..30 {
        driver.step(dt).expect("the simulator steps");
    }
    let mode = driver.snapshot().mode;
    let tick = per_call(150, || {
        black_box(driver.step(dt).expect("the simulator steps"));
    });
    println!("heap allocations on the control thread (portrait, truth detector)");
    println!("publish, 60 events logged          {publish:8.1}");
    println!("a reader takes the Snapshot        {take:8.1}");
    println!("a whole Snapshot copied            {copy:8.1}");
    println!("one tick in auto ({mode:?}), no sinks  {tick:8.1}");
}
