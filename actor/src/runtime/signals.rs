//! Termination requests (SIGINT, SIGTERM) as a flag the process loops poll between bounded
//! waits. iceoryx2's own signal handling is switched off in runtime processes so this is the
//! one place that decides what a signal means.

use std::sync::atomic::{AtomicBool, Ordering};

static STOP: AtomicBool = AtomicBool::new(false);

extern "C" fn on_signal(_: libc::c_int) {
    STOP.store(true, Ordering::SeqCst);
}

/// Installs the handlers (idempotent).
pub fn install() {
    let handler: extern "C" fn(libc::c_int) = on_signal;
    // SAFETY: `on_signal` only stores to an atomic, which is async-signal-safe; the
    // `sigaction` struct is fully initialised (zeroed, then handler and empty mask set).
    unsafe {
        let mut sa: libc::sigaction = std::mem::zeroed();
        sa.sa_sigaction = handler as usize;
        libc::sigemptyset(&mut sa.sa_mask);
        sa.sa_flags = 0;
        libc::sigaction(libc::SIGINT, &sa, std::ptr::null_mut());
        libc::sigaction(libc::SIGTERM, &sa, std::ptr::null_mut());
    }
}

/// Whether SIGINT or SIGTERM arrived.
pub fn stop_requested() -> bool {
    STOP.load(Ordering::SeqCst)
}

/// Sets the flag (tests, and a process that decides to stop itself).
pub fn request_stop() {
    STOP.store(true, Ordering::SeqCst);
}
