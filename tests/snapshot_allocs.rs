//! The Snapshot is shared, and events are not in it: a regression guard on the heap
//! allocations of publishing and reading it, counted on this thread by a global
//! allocator (deterministic: no timing). The figures are in docs/PERFORMANCE.md
//! (`cargo bench --bench tick_allocs`).

#[path = "support/allocs.rs"]
mod allocs;

use allocs::{counted, portrait_truth};
use skyframe::setup;

#[test]
fn publishing_does_not_copy_the_events_and_reading_the_snapshot_allocates_nothing() {
    let f = portrait_truth();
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
