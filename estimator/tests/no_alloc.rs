//! The strapdown step allocates nothing: a counting global allocator in its own test binary
//! (so no other test's allocations are counted).

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

use ins_estimator::strapdown::{NavState, Strapdown};
use nalgebra::{UnitQuaternion, Vector3};

struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

// SAFETY: forwards to the system allocator unchanged; only counts the calls.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
        // SAFETY: the caller upholds `alloc`'s contract, which is passed on as is.
        unsafe { System.alloc(layout) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: `ptr` came from `System.alloc` with this layout.
        unsafe { System.dealloc(ptr, layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
        // SAFETY: the caller upholds `realloc`'s contract, which is passed on as is.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn steps_do_not_allocate() {
    let mut strapdown = Strapdown::new(NavState {
        lat_rad: 0.8,
        lon_rad: 0.1,
        height_m: 100.0,
        vel_ned_mps: Vector3::new(10.0, 5.0, 0.1),
        q_nav_from_body: UnitQuaternion::from_euler_angles(0.01, 0.02, 0.5),
    });
    let rate = Vector3::new(0.01, -0.02, 0.1);
    let force = Vector3::new(0.3, 0.5, -9.8);
    let before = ALLOCATIONS.load(Ordering::SeqCst);
    for k in 0..1_000 {
        let ok = if k < 500 {
            strapdown.step_rates(rate, force, 0.01)
        } else {
            strapdown.step_increments(rate * 0.01, force * 0.01, 0.01)
        };
        // An error path must not allocate either.
        let refused = strapdown.step_rates(rate, force, f64::NAN);
        assert!(ok.is_ok() && refused.is_err());
    }
    let after = ALLOCATIONS.load(Ordering::SeqCst);
    assert_eq!(after - before, 0);
    // The counter counts: an allocation here is seen.
    let boxed = std::hint::black_box(Box::new(1_u64));
    assert!(ALLOCATIONS.load(Ordering::SeqCst) > after, "{boxed}");
}
