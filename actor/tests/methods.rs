//! Strategy wiring of every method, on short local runs with small networks.

use actor::{LocalConfig, Method, train_local};
use sim::Task;

fn small() -> LocalConfig {
    let mut c = LocalConfig::default();
    c.env.max_steps = 300;
    c.learner.sac.net.hidden = 32;
    c.learner.sac.batch_size = 16;
    c.learner.sac.threads = 1;
    c.learner.warmup = 32;
    c.learner.replay.capacity = 2_000;
    c.rnd.threads = 1;
    c.rnd_train.batch_size = 8;
    c.rnd_train.forward_buffer_capacity = 2_000;
    c.curriculum.reset_buffer_capacity = 50;
    c.sync_every = 10;
    c.eval_episodes = 2;
    c
}

#[test]
fn teleport_methods_reset_after_every_episode_and_never_drive_back() {
    for m in [Method::Random, Method::Oracle] {
        let s = train_local(Task::ThreeWay, m, 4, 1, &small(), |_| {}).unwrap();
        assert_eq!(s.counters.episodes, 4);
        assert_eq!(s.counters.manual_resets, 4, "{m}: one teleport per episode");
        assert_eq!(s.counters.reset_steps, 0, "{m}: no rule-based driving");
        assert_eq!(s.counters.aborts, 0);
        assert_eq!(s.counters.visits.iter().sum::<u64>(), 4);
    }
    let oracle = train_local(Task::ThreeWay, Method::Oracle, 4, 1, &small(), |_| {}).unwrap();
    assert!(oracle.updates > 0, "SAC trained");
    assert_eq!(oracle.rnd_updates, 0, "no RND without novelty aborts");
}

#[test]
fn rule_based_methods_drive_back_and_reset_only_on_failures() {
    for m in [Method::OursWoCurr, Method::Ours] {
        let s = train_local(Task::ThreeWay, m, 6, 2, &small(), |_| {}).unwrap();
        let c = &s.counters;
        assert_eq!(c.episodes, 6);
        assert!(c.reset_steps > 0, "{m}: the rule-based agent drove back");
        assert_eq!(
            c.manual_resets,
            c.mr_collisions + c.mr_goal_failures + c.mr_return_failures,
            "{m}: never a plain teleport"
        );
        assert!(c.manual_resets < c.episodes, "{m}: {c:?}");
        if m == Method::OursWoCurr {
            assert_eq!(c.aborts, 0);
            assert_eq!(s.rnd_updates, 0);
        } else {
            assert!(
                s.rnd_updates > 0,
                "ours trains the RND predictor on forward states"
            );
        }
    }
}
