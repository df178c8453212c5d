//! A global allocator that counts what it hands out, so benchmarks can report allocations
//! per hot-path call and tests can assert there are none. Install it in a binary or an
//! integration test with `#[global_allocator] static A: CountingAlloc = CountingAlloc;`.
//!
//! Two counts: a process-wide one ([`CountingAlloc::total`], every thread, for benchmarks
//! whose work spans a thread pool) and one for the calling thread inside
//! [`CountingAlloc::count_on_this_thread`] (for tests that run beside other threads).

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

static TOTAL: AtomicU64 = AtomicU64::new(0);
static INSTALLED: AtomicBool = AtomicBool::new(false);

thread_local! {
    static SCOPED: Cell<bool> = const { Cell::new(false) };
    static SCOPED_COUNT: Cell<u64> = const { Cell::new(0) };
}

/// Counts allocations (`alloc`, `alloc_zeroed`, `realloc`) and forwards every call to the
/// system allocator.
#[derive(Debug)]
pub struct CountingAlloc;

fn count() {
    TOTAL.fetch_add(1, Ordering::Relaxed);
    // `try_with`: during thread teardown the thread-locals may be gone.
    let _ = SCOPED.try_with(|on| {
        if on.get() {
            let _ = SCOPED_COUNT.try_with(|c| c.set(c.get() + 1));
        }
    });
}

// SAFETY: every method forwards to the system allocator unchanged; counting is a relaxed
// atomic increment and const-initialised thread-local `Cell`s without destructors, so it
// never allocates and has no effect on the memory handed out.
unsafe impl GlobalAlloc for CountingAlloc {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count();
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        count();
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count();
        // SAFETY: same contract as the caller's.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as the caller's.
        unsafe { System.dealloc(ptr, layout) }
    }
}

impl CountingAlloc {
    /// Marks the allocator as installed (call once from `main`): until then
    /// [`CountingAlloc::total`] answers `None`, so a library cannot report counts from an
    /// allocator that is not the global one.
    pub fn enable(&self) {
        INSTALLED.store(true, Ordering::Relaxed);
    }

    /// Allocations so far in the whole process, if [`CountingAlloc::enable`] was called.
    pub fn total() -> Option<u64> {
        INSTALLED
            .load(Ordering::Relaxed)
            .then(|| TOTAL.load(Ordering::Relaxed))
    }

    /// Runs `f` and returns how many allocations the calling thread made meanwhile (other
    /// threads are not counted). Zero unless this allocator is the global one.
    pub fn count_on_this_thread(f: impl FnOnce()) -> u64 {
        SCOPED_COUNT.with(|c| c.set(0));
        SCOPED.with(|s| s.set(true));
        f();
        SCOPED.with(|s| s.set(false));
        SCOPED_COUNT.with(Cell::get)
    }
}
