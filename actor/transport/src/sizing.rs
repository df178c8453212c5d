//! Service sizing from the number of actors. iceoryx2's defaults (2 publishers, 8
//! subscribers, 20 nodes, subscriber buffer 2) would refuse the third actor or drop data at
//! the first hiccup, so every service is sized here, in one place.

/// Participants and queue depths of one run's services.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TransportSizing {
    /// Actor processes.
    pub actors: usize,
    /// Transition consumers (learner, curriculum daemon, a monitor).
    pub consumers: usize,
    /// Most records per transition batch.
    pub max_batch_records: usize,
    /// Batches each actor may have in flight to a transition consumer (its credit window).
    pub window_batches: usize,
    /// Batches a transition subscriber queues per publisher before that publisher drops
    /// (and counts) more: the actor's window, so a credit-respecting actor never overflows
    /// it (iceoryx2 queues per publisher–subscriber connection).
    pub subscriber_buffer_batches: usize,
    /// Largest weight blob in bytes.
    pub max_weight_bytes: usize,
}

impl TransportSizing {
    /// Sizing for `actors` actors with the default batch, queue and blob sizes.
    pub fn for_actors(actors: usize) -> TransportSizing {
        TransportSizing::new(actors, proto::BATCH_K, 4, 4 << 20)
    }

    /// Sizing for `actors` actors, `batch` records per batch, `window` batches in flight per
    /// actor and weight blobs up to `max_weight_bytes`.
    pub fn new(
        actors: usize,
        batch: usize,
        window: usize,
        max_weight_bytes: usize,
    ) -> TransportSizing {
        let actors = actors.max(1);
        let window = window.max(1);
        TransportSizing {
            actors,
            consumers: 3,
            max_batch_records: batch.max(1),
            window_batches: window,
            subscriber_buffer_batches: window,
            max_weight_bytes,
        }
    }

    /// Sizing from a run configuration.
    pub fn from_config(c: &proto::RunConfig) -> TransportSizing {
        TransportSizing::new(
            usize::from(c.actors),
            c.batch_records as usize,
            c.window_batches as usize,
            c.max_weight_bytes as usize,
        )
    }

    /// Publishers of the transition (and episode, status) services: every actor twice over,
    /// so a restarted actor can open its port while its dead predecessor's is still counted.
    pub fn actor_publishers(&self) -> usize {
        2 * self.actors
    }

    /// Subscribers of actor-published services.
    pub fn actor_subscribers(&self) -> usize {
        self.consumers
    }

    /// Subscribers of latest-value services (weights, initial states): every actor (twice,
    /// for restarts) plus the consumers.
    pub fn broadcast_subscribers(&self) -> usize {
        2 * self.actors + self.consumers
    }

    /// Publishers of a latest-value service (one writer plus a restarted one).
    pub fn broadcast_publishers(&self) -> usize {
        2
    }

    /// Nodes that may open any one service: all actors (twice), consumers, the supervisor.
    pub fn max_nodes(&self) -> usize {
        2 * self.actors + self.consumers + 1
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grows_with_the_actor_count() {
        let s = TransportSizing::for_actors(8);
        assert_eq!(s.actor_publishers(), 16);
        assert!(s.max_nodes() >= s.actor_publishers() + s.actor_subscribers());
        assert!(s.broadcast_subscribers() > s.actors);
        assert_eq!(TransportSizing::for_actors(0).actors, 1);
    }
}
