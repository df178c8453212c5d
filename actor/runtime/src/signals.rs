//! Termination requests (SIGINT, SIGTERM) as a flag the process loops poll between bounded
//! waits. iceoryx2's own signal handling is switched off in runtime processes so this is the
//! one place that decides what a signal means.
//!
//! A supervisor may ask a child to stop at any moment, even before the child has reached
//! `install`: children are therefore started with both signals blocked (`block_in_child`,
//! inherited across `exec`), and `install` unblocks them only once the handlers are in
//! place — a request that came early is pending, not fatal, and is seen as a stop.

use std::sync::atomic::{AtomicBool, Ordering};

static STOP: AtomicBool = AtomicBool::new(false);

extern "C" fn on_signal(_: libc::c_int) {
    STOP.store(true, Ordering::SeqCst);
}

fn stop_signals() -> libc::sigset_t {
    // SAFETY: `sigemptyset`/`sigaddset` initialise the local set they are given.
    unsafe {
        let mut set: libc::sigset_t = std::mem::zeroed();
        libc::sigemptyset(&mut set);
        libc::sigaddset(&mut set, libc::SIGINT);
        libc::sigaddset(&mut set, libc::SIGTERM);
        set
    }
}

/// Blocks SIGINT and SIGTERM in the calling thread. Meant for a forked child before
/// `exec` (the mask survives `exec`): only async-signal-safe calls, no allocation.
///
/// # Safety
/// Callable from a `pre_exec` hook; it changes this thread's signal mask only.
pub unsafe fn block_in_child() {
    let set = stop_signals();
    // SAFETY: `sigprocmask` is async-signal-safe and `set` is initialised.
    unsafe {
        libc::sigprocmask(libc::SIG_BLOCK, &set, std::ptr::null_mut());
    }
}

/// Installs the handlers, then unblocks the two signals (idempotent). A request that
/// arrived while they were blocked is delivered now and sets the flag.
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
        let set = stop_signals();
        libc::pthread_sigmask(libc::SIG_UNBLOCK, &set, std::ptr::null_mut());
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
