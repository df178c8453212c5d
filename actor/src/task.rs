//! The simulator's task and the records' ([`proto::Task`]) are one list of names kept in two
//! crates (the simulator depends on nothing of ours); these exhaustive matches convert, and a
//! test checks both lists agree name by name.

/// The records' name of a simulator task.
pub fn to_proto(t: sim::Task) -> proto::Task {
    match t {
        sim::Task::Detour => proto::Task::Detour,
        sim::Task::ThreeWay => proto::Task::ThreeWay,
        sim::Task::FourWay => proto::Task::FourWay,
        sim::Task::FiveWay => proto::Task::FiveWay,
        sim::Task::Roundabout => proto::Task::Roundabout,
    }
}

/// The simulator task a record names.
pub fn to_sim(t: proto::Task) -> sim::Task {
    match t {
        proto::Task::Detour => sim::Task::Detour,
        proto::Task::ThreeWay => sim::Task::ThreeWay,
        proto::Task::FourWay => sim::Task::FourWay,
        proto::Task::FiveWay => sim::Task::FiveWay,
        proto::Task::Roundabout => sim::Task::Roundabout,
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn both_lists_name_the_same_tasks_in_the_same_order() {
        assert_eq!(sim::Task::ALL.len(), proto::Task::ALL.len());
        for (s, p) in sim::Task::ALL.into_iter().zip(proto::Task::ALL) {
            assert_eq!(s.name(), p.name());
            assert_eq!(super::to_proto(s), p);
            assert_eq!(super::to_sim(p), s);
        }
    }
}
