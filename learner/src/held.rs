//! The forward states the predictor has not been shown yet: with a hold-back of `K` steps, a
//! state is learned only once the car has driven `K` more forward steps, or its drive to the
//! goal ended without a manual reset. The states of the last `K` steps before a manual reset
//! are dropped, so what led the car into a crash stays novel and the next approach to it
//! aborts sooner (a deviation from the paper, whose predictor learns every forward state;
//! `learner.predictor.hold-back`, off by default).

/// A preallocated ring of up to `cap` masks of `len` bytes, oldest first.
#[derive(Debug)]
pub(crate) struct HeldStates {
    buf: Vec<u8>,
    len: usize,
    cap: usize,
    start: usize,
    count: usize,
}

impl HeldStates {
    /// Room for `cap` masks of `len` bytes (`cap` 0: nothing is held).
    pub(crate) fn new(cap: usize, len: usize) -> Self {
        Self {
            buf: vec![0; cap * len],
            len,
            cap,
            start: 0,
            count: 0,
        }
    }

    /// Whether states are held at all.
    pub(crate) fn holds(&self) -> bool {
        self.cap > 0
    }

    /// Masks held now.
    pub(crate) fn count(&self) -> usize {
        self.count
    }

    /// Holds `mask`; when the ring is full the oldest mask is handed to `release` first.
    pub(crate) fn hold<E>(
        &mut self,
        mask: &[u8],
        release: impl FnOnce(&[u8]) -> Result<(), E>,
    ) -> Result<(), E> {
        debug_assert!(self.holds() && mask.len() == self.len);
        if self.count == self.cap {
            let r = self.start * self.len..(self.start + 1) * self.len;
            release(&self.buf[r.clone()])?;
            self.buf[r].copy_from_slice(mask);
            self.start = (self.start + 1) % self.cap;
        } else {
            let slot = (self.start + self.count) % self.cap;
            self.buf[slot * self.len..(slot + 1) * self.len].copy_from_slice(mask);
            self.count += 1;
        }
        Ok(())
    }

    /// Hands every held mask to `release`, oldest first, and empties the ring.
    pub(crate) fn release_all<E>(
        &mut self,
        mut release: impl FnMut(&[u8]) -> Result<(), E>,
    ) -> Result<(), E> {
        while self.count > 0 {
            let r = self.start * self.len..(self.start + 1) * self.len;
            release(&self.buf[r])?;
            self.start = (self.start + 1) % self.cap;
            self.count -= 1;
        }
        self.start = 0;
        Ok(())
    }

    /// Drops every held mask.
    pub(crate) fn forget(&mut self) {
        self.start = 0;
        self.count = 0;
    }
}

#[cfg(test)]
mod tests {
    use super::HeldStates;

    fn released(h: &mut HeldStates, masks: &[u8]) -> Vec<u8> {
        let mut out = Vec::new();
        for &m in masks {
            h.hold::<()>(&[m, m], |x| {
                out.push(x[0]);
                Ok(())
            })
            .unwrap();
        }
        out
    }

    #[test]
    fn a_full_ring_releases_its_oldest_mask_and_forget_drops_the_rest() {
        let mut h = HeldStates::new(3, 2);
        assert_eq!(released(&mut h, &[1, 2, 3]), Vec::<u8>::new());
        assert_eq!(released(&mut h, &[4, 5]), vec![1, 2]);
        assert_eq!(h.count(), 3);
        h.forget();
        assert_eq!(h.count(), 0);
        assert_eq!(released(&mut h, &[6, 7, 8, 9]), vec![6]);
        let mut rest = Vec::new();
        h.release_all::<()>(|x| {
            rest.push(x[0]);
            Ok(())
        })
        .unwrap();
        assert_eq!(rest, vec![7, 8, 9]);
        assert_eq!(h.count(), 0);
    }
}
