//! Heap allocations per control tick, counted by a global allocator on the control
//! thread only (the simulator, the truth detector and the core all run on it in a
//! headless flight; other threads are not counted). `cargo bench --bench tick_allocs`.
//!
//! Rows: one `publish` with 60 events in the log; a reader taking the published
//! Snapshot from the watch channel (what the driver and every receiver do); a whole
//! Snapshot copy (what the screen makes of one it receives); and one tick of a headless
//! flight in auto view finding on the simulator (`Driver::step`, no sinks).

#[path = "../tests/support/allocs.rs"]
mod allocs;

use allocs::{counted, portrait_truth};
use skyframe::flight::drive::Driver;
use skyframe::flight::{Intent, Mode, Snapshot};
use skyframe::setup;
use std::hint::black_box;

/// Allocations per call of `f`, over `n` calls.
fn per_call(n: u64, mut f: impl FnMut()) -> f64 {
    counted(|| {
        for _ in 0..n {
            f();
        }
    }) as f64
        / n as f64
}

fn main() {
    let f = portrait_truth();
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
