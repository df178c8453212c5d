//! One actor process's books of its forward records: acknowledged by the current learner,
//! acknowledged by learners that have since been replaced, and lost — delivered to a learner
//! that died before acknowledging them, or sent while no learner was listening. With the
//! transport's own drop count and the last learner's receipts they must add up to what the
//! process published (the supervisor checks it).

use std::collections::VecDeque;

use transport::Delivery;

/// Where this process's forward records went, as far as it can know.
#[derive(Debug, Default)]
pub(crate) struct Books {
    /// Batches delivered to the current learner and not yet acknowledged: (seq, records).
    unacked: VecDeque<(u64, u64)>,
    /// Records the current learner acknowledged.
    acked: u64,
    /// Records acknowledged by learner processes that were replaced since.
    acked_earlier: u64,
    /// Records no learner will count: unacknowledged when their learner was replaced, or
    /// sent while no learner was subscribed.
    lost: u64,
    /// Batches unacknowledged when a learner was replaced.
    unacked_batches_at_restart: u64,
}

impl Books {
    /// A batch `seq` of `records` went out as `d` says.
    pub(crate) fn sent(&mut self, seq: u64, records: u64, d: &Delivery) {
        if d.delivered_to > 0 {
            self.unacked.push_back((seq, records));
        } else if d.subscribers == 0 {
            self.lost += records;
        }
        // Otherwise a full queue refused it: the transport counted it as dropped.
    }

    /// The current learner acknowledged every batch before `upto`.
    pub(crate) fn acked(&mut self, upto: u64) {
        while let Some(&(seq, records)) = self.unacked.front() {
            if seq >= upto {
                break;
            }
            self.acked += records;
            self.unacked.pop_front();
        }
    }

    /// A new learner process took over: what the old one had not acknowledged is lost.
    pub(crate) fn learner_replaced(&mut self) {
        self.unacked_batches_at_restart += self.unacked.len() as u64;
        self.lost += self.unacked.drain(..).map(|(_, r)| r).sum::<u64>();
        self.acked_earlier += std::mem::take(&mut self.acked);
    }

    /// Records acknowledged by replaced learners.
    pub(crate) fn acked_earlier(&self) -> u64 {
        self.acked_earlier
    }

    /// Records lost with a replaced learner or sent to none.
    pub(crate) fn lost(&self) -> u64 {
        self.lost
    }

    /// Batches unacknowledged when a learner was replaced.
    pub(crate) fn unacked_batches_at_restart(&self) -> u64 {
        self.unacked_batches_at_restart
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn delivered() -> Delivery {
        Delivery {
            delivered_to: 1,
            subscribers: 1,
            dropped_records: 0,
        }
    }

    #[test]
    fn records_move_from_unacked_to_acked_earlier_or_lost() {
        let mut b = Books::default();
        b.sent(0, 16, &delivered());
        b.sent(1, 16, &delivered());
        b.sent(2, 5, &delivered());
        b.acked(2);
        assert_eq!((b.acked, b.unacked.len()), (32, 1));
        b.learner_replaced();
        assert_eq!(
            (b.acked_earlier(), b.lost(), b.unacked_batches_at_restart()),
            (32, 5, 1)
        );
        // Sent while no learner listens: lost at once; refused by a full queue: the
        // transport's drop, not ours.
        let none = Delivery {
            delivered_to: 0,
            subscribers: 0,
            dropped_records: 0,
        };
        b.sent(3, 16, &none);
        let full = Delivery {
            delivered_to: 0,
            subscribers: 1,
            dropped_records: 16,
        };
        b.sent(4, 16, &full);
        b.sent(5, 7, &delivered());
        b.acked(6);
        assert_eq!((b.acked, b.lost(), b.acked_earlier()), (7, 21, 32));
        assert!(b.unacked.is_empty());
    }
}
