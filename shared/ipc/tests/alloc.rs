//! What the per-sample path costs in heap allocations once the ports exist: receiving and
//! draining nothing; publishing one, and that one is iceoryx2's (0.10 allocates a small shared
//! state for every loaned sample, `ChunkMutSharedState`), not this crate's.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, missing_docs)] // test code

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use ins_config::Iceoryx2Config;
use ins_ipc::{Receiver, Sender, ServiceLimits, create_node, iceoryx2_config, unique_test_prefix};
use ins_messages::RawImuSample;

struct Counting;

thread_local! {
    static COUNTING: Cell<bool> = const { Cell::new(false) };
    static ALLOCATIONS: Cell<u64> = const { Cell::new(0) };
}

// SAFETY: forwards to the system allocator; the counters are const-initialised thread-locals
// that never allocate.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if COUNTING.with(Cell::get) {
            ALLOCATIONS.with(|a| a.set(a.get() + 1));
        }
        // SAFETY: same contract as ours.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as ours.
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations(f: impl FnOnce()) -> u64 {
    let before = ALLOCATIONS.with(Cell::get);
    COUNTING.with(|c| c.set(true));
    f();
    COUNTING.with(|c| c.set(false));
    ALLOCATIONS.with(Cell::get) - before
}

#[test]
fn receiving_does_not_allocate_and_publishing_only_in_iceoryx2() {
    let prefix = unique_test_prefix("alloc");
    let config = iceoryx2_config(&Iceoryx2Config::default(), Some(&prefix)).unwrap();
    let node = create_node(&config, "alloc").unwrap();
    let rx =
        Receiver::<RawImuSample>::open_or_create(&node, "t/raw", ServiceLimits::STREAM).unwrap();
    let mut tx = Sender::<RawImuSample>::create(&node, "t/raw", ServiceLimits::STREAM).unwrap();
    let sample = RawImuSample {
        channel_count: 1,
        ..RawImuSample::default()
    };
    let mut received = 0_usize;
    // Warm up: the first send connects the subscriber.
    tx.publish(sample).unwrap();
    rx.drain(|_| received += 1).unwrap();
    let (mut publishing, mut receiving, mut raw_send) = (0, 0, 0);
    for _ in 0..1_000 {
        publishing += allocations(|| {
            tx.publish(sample).unwrap();
        });
        receiving += allocations(|| {
            rx.drain_valid(|_| received += 1, |_, _| panic!("invalid"))
                .unwrap();
        });
        // The plain send (no stamping): what iceoryx2's send and notify cost alone.
        raw_send += allocations(|| {
            tx.send_copy(sample).unwrap();
        });
        rx.drain(|_| received += 1).unwrap();
    }
    assert_eq!(received, 2_001);
    assert_eq!(receiving, 0);
    assert!(publishing <= raw_send, "{publishing} > {raw_send}");
    assert!(
        publishing <= 1_000,
        "at most iceoryx2's one per sample: {publishing}"
    );
}
