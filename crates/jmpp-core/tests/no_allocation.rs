//! The filter's hot loop allocates nothing: a counting global allocator sees zero allocations
//! while `run_track` filters a whole track with the axis-separated and the dense filter.

use jmpp_core::filter::kalman::{AxisKalman, DenseKalman};
use jmpp_core::filter::tracking::run_track;
use jmpp_core::sim::cv3d::{cv3d_model, cv3d_workload};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

struct Counting;

thread_local! {
    // Per thread, so the test harness's own threads do not count.
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.with(|c| c.set(c.get() + 1));
        System.alloc(layout)
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        System.dealloc(ptr, layout)
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn filtering_a_track_allocates_nothing() {
    let w = cv3d_workload(4, 500, 0.2, 3);
    let model = cv3d_model();
    let axis = AxisKalman::new(model).unwrap();
    let dense = DenseKalman::new(model);
    let mut checksum = 0.0;
    let before = ALLOCATIONS.with(Cell::get);
    for t in 0..w.tracks {
        run_track(&axis, w.track(t), |_, s| checksum += s.mean[0]);
        run_track(&dense, w.track(t), |_, s| checksum += s.mean[0]);
    }
    let after = ALLOCATIONS.with(Cell::get);
    assert!(checksum.is_finite());
    assert_eq!(after - before, 0, "allocations during filtering");
}
