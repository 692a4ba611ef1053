//! The Snapshot is shared, and events are not in it: a regression guard on the heap
//! allocations of publishing and reading it, counted on this thread by a global
//! allocator (deterministic: no timing). The figures are in docs/PERFORMANCE.md
//! (`cargo bench --bench tick_allocs`).

use skyframe::commands::setup::{self, SimFlight};
use skyframe::compose::Style;
use skyframe::config::settings::StrategyKind;
use skyframe::sim::scene::Scene;
use skyframe::vision::{Detector, PipelineConfig};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

thread_local! {
    static ALLOCATIONS: Cell<u64> = const { Cell::new(0) };
}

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

fn counted(f: impl FnOnce()) -> u64 {
    let before = ALLOCATIONS.with(Cell::get);
    f();
    ALLOCATIONS.with(Cell::get) - before
}

#[test]
fn publishing_does_not_copy_the_events_and_reading_the_snapshot_allocates_nothing() {
    let f = SimFlight {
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
    };
    let mut core = setup::sim_core(&f).expect("a simulated core");
    let rx = core.subscribe();
    let few = counted(|| core.publish());
    for i in 0..60 {
        core.report_warning(&format!("event {i}"));
    }
    let many = counted(|| core.publish());
    assert_eq!(few, many, "publishing costs the same with 60 events logged");
    assert!(many <= 8, "{many} allocations to publish one Snapshot");
    let read = counted(|| drop(rx.borrow().clone()));
    assert_eq!(read, 0, "a reader shares the Snapshot");
    // Every event is on the stream, however many there are.
    let mut reader = core.event_log().reader();
    assert_eq!(reader.read().len(), core.events().len());
    assert!(reader.read().is_empty());
}
