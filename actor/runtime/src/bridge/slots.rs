//! The learner host's table of remote actor slots: which actor host runs which slot, which
//! slots are vacant (never taken, or left by a lost host) and since when, and which the
//! learner host has taken back to run itself.

use std::time::{Duration, Instant};

/// Who runs a slot.
#[derive(Clone, Debug, PartialEq, Eq)]
pub(crate) enum Holder {
    /// Nobody yet, or its host was lost at that instant.
    Vacant(Instant),
    /// An actor host.
    Host(String),
    /// The learner host, after the slot was vacant for the grace period.
    Local,
}

/// One remote slot.
#[derive(Clone, Debug)]
pub(crate) struct Slot {
    pub(crate) actor: u16,
    pub(crate) holder: Holder,
    /// The newest process of it that was started anywhere (0: none yet).
    pub(crate) incarnation: u16,
}

/// The remote slots of a run.
#[derive(Debug)]
pub(crate) struct Slots {
    slots: Vec<Slot>,
    grace: Duration,
}

impl Slots {
    /// Slots `ids`, vacant from `now`; a slot vacant for `grace` goes to the learner host.
    pub(crate) fn new(ids: impl IntoIterator<Item = u16>, now: Instant, grace: Duration) -> Self {
        Slots {
            slots: ids
                .into_iter()
                .map(|actor| Slot {
                    actor,
                    holder: Holder::Vacant(now),
                    incarnation: 0,
                })
                .collect(),
            grace,
        }
    }

    pub(crate) fn get(&self, actor: u16) -> Option<&Slot> {
        self.slots.iter().find(|s| s.actor == actor)
    }

    pub(crate) fn iter(&self) -> impl Iterator<Item = &Slot> {
        self.slots.iter()
    }

    /// Whether `host` runs slot `actor` now.
    pub(crate) fn held_by(&self, actor: u16, host: &str) -> bool {
        self.get(actor)
            .is_some_and(|s| matches!(&s.holder, Holder::Host(h) if h == host))
    }

    /// The slots `host` runs.
    pub(crate) fn of_host(&self, host: &str) -> Vec<u16> {
        self.slots
            .iter()
            .filter(|s| matches!(&s.holder, Holder::Host(h) if h == host))
            .map(|s| s.actor)
            .collect()
    }

    /// Gives `host` up to `want` vacant slots (lowest ids first), or says why not.
    pub(crate) fn grant(&mut self, host: &str, want: u16) -> Result<Vec<u16>, String> {
        if !self.of_host(host).is_empty() {
            return Err(format!(
                "a host named {host:?} is already in this run (give each actor host its own name)"
            ));
        }
        let ids: Vec<u16> = self
            .slots
            .iter()
            .filter(|s| matches!(s.holder, Holder::Vacant(_)))
            .map(|s| s.actor)
            .take(usize::from(want))
            .collect();
        if ids.is_empty() {
            return Err("no actor slot is free in this run".into());
        }
        for s in self.slots.iter_mut().filter(|s| ids.contains(&s.actor)) {
            s.holder = Holder::Host(host.to_owned());
        }
        Ok(ids)
    }

    /// Notes that process `incarnation` of `actor` is starting.
    pub(crate) fn started(&mut self, actor: u16, incarnation: u16) {
        if let Some(s) = self.slots.iter_mut().find(|s| s.actor == actor) {
            s.incarnation = s.incarnation.max(incarnation);
        }
    }

    /// `host` is gone: its slots are vacant from `now`; returns them.
    pub(crate) fn host_lost(&mut self, host: &str, now: Instant) -> Vec<u16> {
        let ids = self.of_host(host);
        for s in self.slots.iter_mut().filter(|s| ids.contains(&s.actor)) {
            s.holder = Holder::Vacant(now);
        }
        ids
    }

    /// `host` finished: its slots are done, nobody else takes them.
    pub(crate) fn host_finished(&mut self, host: &str) {
        for s in self
            .slots
            .iter_mut()
            .filter(|s| matches!(&s.holder, Holder::Host(h) if h == host))
        {
            s.holder = Holder::Local;
        }
    }

    /// Slots vacant for the grace period at `now`: they go to the learner host (returned).
    pub(crate) fn take_expired(&mut self, now: Instant) -> Vec<u16> {
        let mut out = Vec::new();
        for s in &mut self.slots {
            if let Holder::Vacant(since) = s.holder
                && now.duration_since(since) >= self.grace
            {
                s.holder = Holder::Local;
                out.push(s.actor);
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slots_go_to_hosts_come_back_when_lost_and_fall_to_the_learner_host() {
        let t0 = Instant::now();
        let mut s = Slots::new([2, 3, 4], t0, Duration::from_secs(10));
        assert_eq!(s.grant("a", 2).unwrap(), [2, 3]);
        assert!(s.grant("a", 1).unwrap_err().contains("already"));
        assert_eq!(s.grant("b", 5).unwrap(), [4]);
        assert!(s.grant("c", 1).unwrap_err().contains("no actor slot"));
        s.started(2, 1);
        s.started(2, 3);
        assert_eq!(s.get(2).unwrap().incarnation, 3);
        assert_eq!(s.host_lost("a", t0 + Duration::from_secs(1)), [2, 3]);
        assert!(!s.held_by(2, "a"));
        // A host that rejoins within the grace takes them back.
        assert_eq!(s.grant("a", 8).unwrap(), [2, 3]);
        assert_eq!(s.host_lost("a", t0 + Duration::from_secs(2)), [2, 3]);
        assert!(s.take_expired(t0 + Duration::from_secs(5)).is_empty());
        assert_eq!(s.take_expired(t0 + Duration::from_secs(12)), [2, 3]);
        assert_eq!(s.get(2).unwrap().holder, Holder::Local);
        s.host_finished("b");
        assert_eq!(s.get(4).unwrap().holder, Holder::Local);
        assert!(s.take_expired(t0 + Duration::from_secs(100)).is_empty());
    }
}
