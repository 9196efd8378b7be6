//! What an input may not do besides panicking: ask for an unbounded allocation. A length field read from
//! the input and trusted would allocate gigabytes (or abort the process); [`CappedAlloc`], installed as the
//! global allocator of the fuzz binary and test, saves the input being run as a finding before refusing
//! such a request while an input runs (the process then aborts, as it would have). Also catches panic
//! messages of fuzz inputs, which the default hook would print once per input.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::{Cell, RefCell};
use std::path::Path;

/// No input of a few kilobytes needs more in one piece: the largest buffer a valid input can ask for is a
/// bag record of farsight_bag's limit (256 MiB).
pub const ALLOCATION_LIMIT: usize = 1 << 30;

/// The system allocator, refusing single requests above the running input's limit.
pub struct CappedAlloc;

unsafe impl GlobalAlloc for CappedAlloc {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if refused(layout.size()) {
            return oversized(layout.size());
        }
        unsafe { System.alloc(layout) }
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        if refused(layout.size()) {
            return oversized(layout.size());
        }
        unsafe { System.alloc_zeroed(layout) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        if refused(new_size) {
            return oversized(new_size);
        }
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

/// The input this thread is running, for the allocator to save.
pub struct Running<'a> {
    pub target: &'a str,
    pub seed: u64,
    pub index: u64,
    pub input: &'a [u8],
    pub findings: &'a Path,
    /// The largest single allocation it may ask for.
    pub limit: usize,
}

thread_local! {
    static RUNNING: Cell<*const Running<'static>> = const { Cell::new(std::ptr::null()) };
    static PANIC: RefCell<Option<String>> = const { RefCell::new(None) };
}

/// Runs `f` with `running` as this thread's input: its panic message is kept (see [`take_panic`]) and an
/// oversized allocation saves it.
pub fn with_input<R>(running: &Running<'_>, f: impl FnOnce() -> R) -> R {
    /// Clears the input however `f` ends, unwinding included.
    struct Done;
    impl Drop for Done {
        fn drop(&mut self) {
            RUNNING.with(|r| r.set(std::ptr::null()));
        }
    }
    install_hook();
    let ptr = (running as *const Running<'_>).cast::<Running<'static>>();
    RUNNING.with(|r| r.set(ptr));
    let _done = Done;
    f()
}

/// The message (with its location) of the last panic of a fuzz input on this thread.
pub fn take_panic() -> Option<String> {
    PANIC.with(|p| p.borrow_mut().take())
}

fn install_hook() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            if RUNNING.with(|r| r.get().is_null()) {
                previous(info);
            } else {
                PANIC.with(|p| *p.borrow_mut() = Some(info.to_string()));
            }
        }));
    });
}

fn refused(size: usize) -> bool {
    let ptr = RUNNING.with(|r| r.get());
    // SAFETY: as in `oversized`.
    unsafe { ptr.as_ref() }.is_some_and(|running| size > running.limit)
}

/// Saves the running input (allocating is fine here: the small requests pass) and refuses the request.
fn oversized(size: usize) -> *mut u8 {
    let ptr = RUNNING.with(|r| r.replace(std::ptr::null()));
    // SAFETY: set by `with_input` from a reference that outlives the call it wraps, cleared after it.
    if let Some(running) = unsafe { ptr.as_ref() } {
        let file = crate::harness::save(running);
        eprintln!(
            "\nfarsight_fuzz: {} input {} (seed {}) asked for {size} bytes in one allocation (limit {}); saved to {}",
            running.target,
            running.index,
            running.seed,
            running.limit,
            file.display()
        );
    }
    std::ptr::null_mut()
}
