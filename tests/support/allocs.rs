//! Heap allocations counted per thread by a global allocator (the system's, counting),
//! and the flight they are counted on: shared by `tests/snapshot_allocs.rs` and
//! `benches/tick_allocs.rs`, each including it with `#[path]` (a global allocator is one
//! per binary, so no other test includes it).

use skyframe::compose::Style;
use skyframe::config::settings::StrategyKind;
use skyframe::setup::SimFlight;
use skyframe::sim::scene::Scene;
use skyframe::vision::Detector;
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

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

/// Allocations made on this thread by `f`.
pub fn counted(f: impl FnOnce()) -> u64 {
    let before = ALLOCATIONS.with(Cell::get);
    f();
    ALLOCATIONS.with(Cell::get) - before
}

/// The portrait scene with the truth detector (no OpenCV on the counted thread).
pub fn portrait_truth() -> SimFlight {
    SimFlight::new(
        Scene::builtin("portrait").unwrap().unwrap(),
        Style::builtin("single-thirds").unwrap(),
        StrategyKind::Servo,
        Detector::Truth,
    )
}
