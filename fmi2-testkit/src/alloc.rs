//! A counting global allocator for allocation tests: it counts the allocations and the
//! bytes requested by the current thread, so the test harness's other threads cannot
//! disturb a measurement. Install it in the test crate:
//!
//! ```ignore
//! #[global_allocator]
//! static GLOBAL: fmi2_testkit::alloc::CountingAllocator = fmi2_testkit::alloc::CountingAllocator;
//! ```

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

/// Forwards to the system allocator and counts per thread.
pub struct CountingAllocator;

thread_local! {
    static COUNT: Cell<usize> = const { Cell::new(0) };
    static BYTES: Cell<usize> = const { Cell::new(0) };
}

fn bump(bytes: usize) {
    // `try_with`: allocations during thread teardown must not panic.
    let _ = COUNT.try_with(|c| c.set(c.get() + 1));
    let _ = BYTES.try_with(|c| c.set(c.get() + bytes));
}

// SAFETY: forwards every call to the system allocator; counting has no effect on memory.
unsafe impl GlobalAlloc for CountingAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        bump(layout.size());
        // SAFETY: forwarded contract.
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        bump(layout.size());
        // SAFETY: forwarded contract.
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        bump(new_size);
        // SAFETY: forwarded contract.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: forwarded contract.
        unsafe { System.dealloc(ptr, layout) }
    }
}

/// Allocations and bytes of this thread so far.
pub fn counters() -> (usize, usize) {
    (COUNT.with(Cell::get), BYTES.with(Cell::get))
}

/// Allocations of this thread so far.
pub fn allocations() -> usize {
    COUNT.with(Cell::get)
}

/// `f()` with the number of allocations and bytes it made on this thread.
pub fn counted<T>(f: impl FnOnce() -> T) -> (T, usize, usize) {
    let (c0, b0) = counters();
    let out = f();
    let (c1, b1) = counters();
    (out, c1 - c0, b1 - b0)
}
