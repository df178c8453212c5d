//! Removing what crashed processes left behind, so a stale node never blocks the next run.

use iceoryx2::prelude::*;

/// Removes the resources of every dead node on this host; returns how many were removed.
/// Live nodes also clean up dead ones when opening services (iceoryx2's default); call this
/// once at process start to be independent of that.
pub fn remove_dead_nodes<S: iceoryx2::service::Service>() -> usize {
    let mut removed = 0;
    let _ = Node::<S>::list(Config::global_config(), |state| {
        if let NodeState::Dead(view) = state
            && view.try_remove_stale_resources().is_ok()
        {
            removed += 1;
        }
        CallbackProgression::Continue
    });
    removed
}
