//! Event-based wake-up: a WaitSet over the listeners paired with pub/sub services, so a
//! consumer sleeps until a publisher notifies (or a tick passes) instead of polling.

use std::ops::ControlFlow;
use std::time::Duration;

use iceoryx2::port::listener::Listener;
use iceoryx2::prelude::*;
use iceoryx2::waitset::WaitSetRunResult;

use crate::error::{TransportError, cause};

/// Why the loop called back.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Wake {
    /// Listener `i` (index into the slice given to [`EventLoop::run`]) was notified.
    Source(usize),
    /// The tick passed without a notification.
    Tick,
}

/// A WaitSet-driven loop.
#[derive(Debug)]
pub struct EventLoop<S: iceoryx2::service::Service> {
    waitset: WaitSet<S>,
}

impl<S: iceoryx2::service::Service> EventLoop<S>
where
    Listener<S>: SynchronousMultiplexing,
{
    /// A loop that also ends on SIGINT/SIGTERM.
    pub fn new() -> Result<Self, TransportError> {
        let waitset = WaitSetBuilder::new()
            .signal_handling_mode(SignalHandlingMode::HandleTerminationRequests)
            .create::<S>()
            .map_err(|e| TransportError::Port {
                port: "waitset",
                service: String::new(),
                source: cause(e),
            })?;
        Ok(EventLoop { waitset })
    }

    /// Sleeps until one of `listeners` is notified or `tick` passes, consumes the
    /// notifications and calls `on_wake`, until it returns `Break` or a termination signal
    /// arrives. The caller drains its subscribers in `on_wake`.
    pub fn run<F>(
        &self,
        listeners: &[&Listener<S>],
        tick: Duration,
        mut on_wake: F,
    ) -> Result<(), TransportError>
    where
        F: FnMut(Wake) -> ControlFlow<()>,
    {
        let err = |op, e: crate::error::Cause| TransportError::Receive {
            op,
            service: String::new(),
            source: e,
        };
        let mut guards = Vec::with_capacity(listeners.len());
        for l in listeners {
            guards.push(
                self.waitset
                    .attach_notification(*l)
                    .map_err(|e| err("waitset attach", cause(e)))?,
            );
        }
        loop {
            let mut woke = false;
            let mut stop = false;
            let mut failure = None;
            let result = self.waitset.wait_and_process_once_with_timeout(
                |id| {
                    for (i, g) in guards.iter().enumerate() {
                        if id.has_event_from(g) {
                            woke = true;
                            if let Err(e) = listeners[i].try_wait(|_| {}) {
                                failure = Some(err("listener wait", cause(e)));
                                return CallbackProgression::Stop;
                            }
                            if on_wake(Wake::Source(i)).is_break() {
                                stop = true;
                                return CallbackProgression::Stop;
                            }
                        }
                    }
                    CallbackProgression::Continue
                },
                tick,
            );
            if let Some(e) = failure {
                return Err(e);
            }
            match result.map_err(|e| err("waitset wait", cause(e)))? {
                WaitSetRunResult::TerminationRequest
                | WaitSetRunResult::Interrupt
                | WaitSetRunResult::StopRequest => return Ok(()),
                WaitSetRunResult::AllEventsHandled => {}
            }
            if stop || (!woke && on_wake(Wake::Tick).is_break()) {
                return Ok(());
            }
        }
    }
}
