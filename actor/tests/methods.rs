//! Strategy wiring of every method, on short local runs with small networks.

#![allow(clippy::unwrap_used, clippy::expect_used)] // tests fail loudly by design

use actor::{
    ActorError, Brain, EpisodeOutcome, EpisodeRunner, LocalBrain, LocalConfig, ManualReset, Method,
    MethodStrategies, ResetDriveLearning, ResetStep, Step, train_local,
};
use sim::{Action, Task};

fn small() -> LocalConfig {
    let mut c = LocalConfig::default();
    c.env.max_steps = Some(300);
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

/// An episode runner over THREE-WAY for `m`, set up as `train_local` sets it up.
fn three_way_runner(
    cfg: &LocalConfig,
    m: Method,
    seed: u64,
    brain: &mut dyn Brain,
) -> EpisodeRunner {
    let mut runner =
        EpisodeRunner::new(Task::ThreeWay, cfg.env.clone(), m.strategies(), seed, brain).unwrap();
    runner.check_handovers(cfg.curves.check_handovers);
    runner
}

#[test]
fn teleport_methods_reset_after_every_episode_and_never_drive_back() {
    for m in [Method::Random, Method::Oracle] {
        let s = train_local(Task::ThreeWay, m, 4, 1, &small(), |_| {}).unwrap();
        if m == Method::Random {
            assert_eq!(s.updates, 0, "a random driver trains nothing");
        }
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
    // Early `ours` episodes may all abort at their first state: one predictor update per
    // state they leave makes sure the predictor is trained within these six episodes.
    let mut cfg = small();
    cfg.learner.predictor.updates_per_insert = 1.0;
    for m in [Method::OursWoCurr, Method::Ours] {
        let s = train_local(Task::ThreeWay, m, 6, 2, &cfg, |_| {}).unwrap();
        let c = &s.counters;
        assert_eq!(c.episodes, 6);
        assert!(c.reset_steps > 0, "{m}: the rule-based agent drove back");
        assert_eq!(
            c.manual_resets,
            c.mr_collisions + c.mr_goal_failures + c.mr_return_failures,
            "{m}: never a plain teleport"
        );
        assert!(c.manual_resets < c.episodes, "{m}: {c:?}");
        // Episode by episode: no manual reset means the rule-based agent drove the car to
        // the goal and on to the next start (and its steps are counted); a manual reset is
        // one of the rule-based way's failures, never a plain teleport nor a lost process.
        let judge = (m == Method::Ours).then_some((cfg.rnd.units, cfg.rnd.lambda0));
        let inner = LocalBrain::new(Task::ThreeWay, m.strategies(), &cfg, 2).unwrap();
        let mut brain = Counting::new(inner, judge);
        let mut runner = three_way_runner(&cfg, m, 2, &mut brain);
        for _ in 0..6 {
            let o = runner.run_episode(&mut brain).unwrap();
            match o.manual_reset {
                None => assert!(o.reset_steps > 0, "{m}: {o:?}"),
                Some(ManualReset::ReturnFailure) => assert!(o.reset_steps > 0, "{m}: {o:?}"),
                Some(ManualReset::Collision | ManualReset::GoalFailure) => {}
                Some(other) => panic!("{m}: {other:?} is not a rule-based failure"),
            }
        }
        if m == Method::OursWoCurr {
            assert_eq!(c.aborts, 0);
            assert_eq!(s.rnd_updates, 0);
        } else {
            assert!(
                s.rnd_updates > 0,
                "ours trains the RND predictor on forward states (and abort states)"
            );
        }
    }
}

/// Guards the novelty abort of both methods that use it (ours-uniform once never aborted: its
/// scale came from reset states it did not collect; and a policy that never timed out was
/// never aborted, for want of reset states): with a low λ₀ both abort.
#[test]
fn novelty_methods_abort() {
    let mut cfg = small();
    cfg.rnd.lambda0 = 0.05;
    for m in [Method::Ours, Method::OursUniform] {
        let s = train_local(Task::ThreeWay, m, 8, 3, &cfg, |_| {}).unwrap();
        assert!(s.counters.aborts > 0, "{m}: {:?}", s.counters);
        // Every decision is the rule's: abort exactly when the state's novelty, in the
        // configured units, is at least λ₀. A first pass that never aborts records the
        // novelty of every state in order; runs are deterministic, so with λ₀ at the first
        // state more novel than the first one, the second pass keeps the states before it and
        // aborts there.
        let judge = |lambda0: f32| {
            let mut c = cfg.clone();
            c.rnd.lambda0 = lambda0;
            let inner = LocalBrain::new(Task::ThreeWay, m.strategies(), &c, 3).unwrap();
            let mut brain = Counting::new(inner, Some((c.rnd.units, lambda0)));
            let mut runner = three_way_runner(&c, m, 3, &mut brain);
            let n = usize::from(runner.run_episode(&mut brain).unwrap().aborted);
            assert_eq!(
                brain.aborted.len(),
                n,
                "{m}: one abort per aborting judgement"
            );
            assert!(brain.aborted.iter().all(|&x| x >= lambda0), "{m}");
            assert!(brain.kept.iter().all(|&x| x < lambda0), "{m}");
            (brain.aborted, brain.kept)
        };
        let (none, seen) = judge(f32::MAX);
        assert!(none.is_empty() && !seen.is_empty(), "{m}");
        let above = *seen
            .iter()
            .find(|&&x| x > seen[0])
            .expect("a state above the first");
        let (aborted, kept) = judge(above);
        assert!(
            !aborted.is_empty() && !kept.is_empty(),
            "{m}: {aborted:?} / {}",
            kept.len()
        );
        assert_eq!(aborted[0], above, "{m}: the abort is at that state");
    }
}

/// `small()` with a small reset agent for LNT.
/// Guards the initial states' priming (`rnd.start-updates`): an untrained predictor finds
/// every start novel, so without it an `ours` run's first episodes abort before their first
/// action (40–80 of them in the cpu-profile runs, until enough single abort states trained
/// the predictor); with it, the first episode of every seed gets past its start.
#[test]
fn ours_first_episodes_get_past_their_start() {
    let starts_aborted = |start_updates: u64| {
        let mut cfg = small();
        cfg.rnd.start_updates = start_updates;
        let judge = Some((cfg.rnd.units, cfg.rnd.lambda0));
        (0..3u64)
            .map(|seed| {
                let m = Method::Ours;
                let inner = LocalBrain::new(Task::ThreeWay, m.strategies(), &cfg, seed).unwrap();
                let mut brain = Counting::new(inner, judge);
                let mut runner = three_way_runner(&cfg, m, seed, &mut brain);
                let o = runner.run_episode(&mut brain).unwrap();
                let at_start = o.aborted && o.forward_steps == 0;
                // Counting checked every decision against the state's novelty; the first
                // state is the start.
                let first = if at_start {
                    brain.aborted[0]
                } else {
                    brain.kept[0]
                };
                assert_eq!(at_start, first >= cfg.rnd.lambda0, "seed {seed}: {first}");
                at_start
            })
            .filter(|&a| a)
            .count()
    };
    assert_eq!(starts_aborted(200), 0, "primed starts are not aborted");
    assert_eq!(
        starts_aborted(0),
        3,
        "untaught starts are (the test can fail)"
    );
}

fn small_lnt(q_min: f32) -> LocalConfig {
    let mut c = small();
    c.lnt.reset.sac.net.hidden = 32;
    c.lnt.reset.sac.batch_size = 16;
    c.lnt.reset.sac.threads = 1;
    c.lnt.reset.warmup = 32;
    c.lnt.reset.replay.capacity = 2_000;
    c.lnt.q_min = q_min;
    c
}

/// Counts the calls a runner makes into the brain, passing them on to a `LocalBrain`. Without
/// a `judge` it stands for LNT, which never asks the novelty rule nor fills reset buffers; with
/// one it checks every abort decision against the novelty of the state it judged.
struct Counting {
    inner: LocalBrain,
    reset_acts: u64,
    reset_transitions: u64,
    q_checks: u64,
    /// The novelty units and λ₀ abort decisions are checked against.
    judge: Option<(novelty::Units, f32)>,
    aborted: Vec<f32>,
    kept: Vec<f32>,
}

impl Counting {
    fn new(inner: LocalBrain, judge: Option<(novelty::Units, f32)>) -> Self {
        Self {
            inner,
            reset_acts: 0,
            reset_transitions: 0,
            q_checks: 0,
            judge,
            aborted: Vec::new(),
            kept: Vec::new(),
        }
    }
}

impl Brain for Counting {
    fn act(&mut self, obs: &[f32]) -> Result<Action, ActorError> {
        self.inner.act(obs)
    }
    fn forward_bev(&mut self) -> Result<&mut [u8], ActorError> {
        self.inner.forward_bev()
    }
    fn aborted_state(&mut self, s: &actor::AbortedState<'_>) -> Result<(), ActorError> {
        self.inner.aborted_state(s)
    }
    fn should_abort(&mut self) -> Result<bool, ActorError> {
        let (units, lambda0) = self.judge.expect("LNT never asks for the novelty rule");
        let abort = self.inner.should_abort()?;
        let bev = self.inner.forward_bev()?.to_vec();
        let rnd = self.inner.rnd().expect("novelty methods keep an RND");
        let n = rnd.novelty(&bev)?.get(units);
        assert_eq!(abort, n >= lambda0, "novelty {n} against λ₀ {lambda0}");
        if abort {
            self.aborted.push(n);
        } else {
            self.kept.push(n);
        }
        Ok(abort)
    }
    fn forward_transition(&mut self, t: &Step<'_>) -> Result<(), ActorError> {
        self.inner.forward_transition(t)
    }
    fn reset_bev(&mut self) -> Result<&mut [u8], ActorError> {
        assert!(self.judge.is_some(), "LNT renders no reset states");
        self.inner.reset_bev()
    }
    fn reset_state(&mut self, i: usize) -> Result<(), ActorError> {
        assert!(self.judge.is_some(), "LNT fills no reset buffers");
        self.inner.reset_state(i)
    }
    fn next_initial_state(&mut self, n: usize) -> Result<usize, ActorError> {
        self.inner.next_initial_state(n)
    }
    fn reset_q_abort(&mut self, obs: &[f32], a: Action) -> Result<bool, ActorError> {
        self.q_checks += 1;
        self.inner.reset_q_abort(obs, a)
    }
    fn reset_act(&mut self, obs: &[f32]) -> Result<Action, ActorError> {
        self.reset_acts += 1;
        self.inner.reset_act(obs)
    }
    fn reset_transition(&mut self, t: &ResetStep<'_>) -> Result<(), ActorError> {
        self.reset_transitions += 1;
        self.inner.reset_transition(t)
    }
}

fn run_lnt(
    cfg: &LocalConfig,
    episodes: usize,
    seed: u64,
) -> Result<(Counting, Vec<EpisodeOutcome>), ActorError> {
    let inner = LocalBrain::new(Task::ThreeWay, Method::Lnt.strategies(), cfg, seed)?;
    let mut brain = Counting::new(inner, None);
    let mut runner = EpisodeRunner::new(
        Task::ThreeWay,
        cfg.env.clone(),
        Method::Lnt.strategies(),
        seed,
        &mut brain,
    )?;
    let outs = (0..episodes)
        .map(|_| runner.run_episode(&mut brain))
        .collect::<Result<_, _>>()?;
    Ok((brain, outs))
}

/// Every manual reset has a failure cause; otherwise the car arrived where the next episode
/// starts, driven there by the reset policy alone.
fn check_way_back(brain: &Counting, outs: &[EpisodeOutcome]) {
    let reset_steps: u64 = outs.iter().map(|o| u64::from(o.reset_steps)).sum();
    assert!(reset_steps > 0);
    assert_eq!(
        brain.reset_acts, reset_steps,
        "every reset step is the reset policy's"
    );
    assert_eq!(brain.reset_transitions, reset_steps);
    for o in outs {
        assert_ne!(o.manual_reset, Some(ManualReset::Teleport), "{o:?}");
    }
}

#[test]
fn lnt_trains_both_agents_and_drives_back_with_the_reset_policy() {
    let s = train_local(Task::ThreeWay, Method::Lnt, 6, 3, &small_lnt(0.0), |_| {}).unwrap();
    let c = &s.counters;
    assert_eq!(c.episodes, 6);
    assert!(s.updates > 0, "forward SAC trained");
    let lnt = s.lnt.as_ref().unwrap();
    assert!(lnt.reset_updates > 0, "reset SAC trained: {lnt:?}");
    assert_eq!(lnt.reset_transitions, c.reset_steps);
    assert_eq!(s.rnd_updates, 0, "no RND under LNT");
    assert_eq!(
        c.manual_resets,
        c.mr_collisions + c.mr_goal_failures + c.mr_return_failures,
        "never a plain teleport"
    );
    assert_eq!(lnt.q_below, c.aborts, "aborts only through the Q rule");
    assert_eq!(
        c.episodes - c.manual_resets,
        lnt.arrivals,
        "every episode without a manual reset ends in exactly one arrival"
    );
    let (brain, outs) = run_lnt(&small_lnt(0.0), 4, 3).unwrap();
    check_way_back(&brain, &outs);
    let forward: u64 = outs.iter().map(|o| u64::from(o.forward_steps)).sum();
    let aborts = outs.iter().filter(|o| o.aborted).count() as u64;
    assert_eq!(
        brain.q_checks,
        forward + aborts,
        "one Q check per forward action"
    );
    // Other methods never touch the reset agent.
    let o = train_local(Task::ThreeWay, Method::OursWoCurr, 2, 3, &small(), |_| {}).unwrap();
    assert!(o.lnt.is_none());
}

#[test]
fn lnt_aborts_only_by_the_q_rule() {
    // Q below +inf always: every episode aborts before its first forward action.
    let (brain, outs) = run_lnt(&small_lnt(f32::INFINITY), 4, 4).unwrap();
    for o in &outs {
        assert!(o.aborted, "{o:?}");
        assert_eq!(o.forward_steps, 0);
        assert!(!o.reached_goal);
    }
    assert_eq!(brain.q_checks, 4);
    check_way_back(&brain, &outs);
    // Q below -inf never: no aborts, one check per forward step.
    let (brain, outs) = run_lnt(&small_lnt(f32::NEG_INFINITY), 4, 4).unwrap();
    assert!(outs.iter().all(|o| !o.aborted));
    let forward: u64 = outs.iter().map(|o| u64::from(o.forward_steps)).sum();
    assert_eq!(brain.q_checks, forward);
    assert!(forward > 0);
    // The counters agree.
    let cfg = small_lnt(f32::INFINITY);
    let s = train_local(Task::ThreeWay, Method::Lnt, 2, 4, &cfg, |_| {}).unwrap();
    assert_eq!(s.counters.aborts, 2);
    assert_eq!(s.counters.forward_steps, 0);
    assert_eq!(s.lnt.map(|l| l.q_below), Some(2));
}

#[test]
fn lnt_failed_resets_are_manual_resets() {
    // A reset budget too short to reach the goal: every reset drive is a goal failure.
    let mut cfg = small_lnt(f32::INFINITY);
    cfg.env.reset_max_steps = 5;
    let (brain, outs) = run_lnt(&cfg, 3, 5).unwrap();
    for o in &outs {
        assert_eq!(o.manual_reset, Some(ManualReset::GoalFailure), "{o:?}");
        assert_eq!(o.reset_steps, 5);
    }
    check_way_back(&brain, &outs);
}

#[test]
fn deploy_profiles_configure_lnt() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../deploy");
    let cpu = LocalConfig::from_file(&dir.join("profile-cpu.toml")).unwrap();
    assert_eq!(cpu.lnt.q_min, -1.0);
    assert_eq!(cpu.lnt.reset.sac.net.hidden, cpu.learner.sac.net.hidden);
    assert_eq!(cpu.lnt.reset.sac.alpha, cpu.learner.sac.alpha);
    assert_eq!(
        cpu.lnt.reset.updates_per_insert,
        cpu.learner.updates_per_insert
    );
    // The ablation and smoke profiles are the cpu profile (`extends`) plus their own keys.
    let mut ablation = LocalConfig::from_file(&dir.join("profile-ablation.toml")).unwrap();
    assert_eq!(ablation.env.non_informative, [0, 2, 4, 6]);
    ablation.env.non_informative.clear();
    assert_eq!(ablation.rnd.unit_pooling, novelty::UnitPooling::PerStart);
    ablation.rnd.unit_pooling = cpu.rnd.unit_pooling;
    assert_eq!(ablation.curriculum.empty_band, novelty::EmptyBand::Familiar);
    ablation.curriculum.empty_band = cpu.curriculum.empty_band;
    assert_eq!(
        ablation, cpu,
        "profile-ablation.toml drifted from profile-cpu.toml"
    );
    let mut smoke = LocalConfig::from_file(&dir.join("profile-smoke.toml")).unwrap();
    assert_eq!(smoke.curves.eval_every, 10);
    smoke.curves = cpu.curves.clone();
    smoke.eval_episodes = cpu.eval_episodes;
    assert_eq!(
        smoke, cpu,
        "profile-smoke.toml drifted from profile-cpu.toml"
    );
    let paper = LocalConfig::from_file(&dir.join("profile-paper.toml")).unwrap();
    assert_eq!(
        paper,
        LocalConfig::default(),
        "the paper profile is every default"
    );
}

/// An evaluation episode that reaches the goal on the step it collides is not a success
/// (the paper: the goal reached without a collision). A stationary vehicle is placed on a
/// traffic route through the goal; the ego drives `go` into it. Among placements around the
/// goal, one makes GOAL and COLLISION fire on the same step; that episode must count as
/// a failure, and a placement far enough past the goal as a success.
#[test]
fn collision_on_the_goal_step_is_not_a_success() {
    use actor::episode::record_evaluation;
    use actor::{Evaluation, evaluation_episode};
    use sim::{Env, EnvConfig, Events, POLICY_OBS_LEN};
    let task = Task::FourWay;
    let mut env = Env::new(task, EnvConfig::default());
    env.reset(0, 1).unwrap();
    let (s0, _) = env.ego_progress();
    let goal_s = s0 + env.distance_to_target();
    let goal = env.paths()[0].point_at(goal_s);
    // The traffic route passing closest to the goal, and its arc length there.
    let (route, s_goal) = (2..env.paths().len())
        .flat_map(|p| {
            let path = &env.paths()[p];
            let n = (path.length() / 0.1) as usize;
            (0..n).map(move |k| (p, k as f32 * 0.1))
        })
        .min_by(|a, b| {
            let da = (env.paths()[a.0].point_at(a.1) - goal).norm();
            let db = (env.paths()[b.0].point_at(b.1) - goal).norm();
            da.total_cmp(&db)
        })
        .unwrap();
    assert!((env.paths()[route].point_at(s_goal) - goal).norm() < 0.5);
    let mut obs = vec![0.0f32; POLICY_OBS_LEN];
    let mut go = |_: &[f32]| Ok(Action::Go);
    let mut both_on_one_step = 0;
    for k in 0..160 {
        let offset = -8.0 + k as f32 * 0.1;
        env.reset(0, 1).unwrap();
        env.clear_traffic();
        env.place_traffic(route - 2, s_goal + offset, 0.0).unwrap();
        // Drive the same episode step by step to see the last step's events.
        let last = loop {
            let r = env.step(Action::Go);
            if r.done || r.truncated {
                break r.events;
            }
        };
        if last.contains(Events::GOAL) && last.contains(Events::COLLISION) {
            both_on_one_step += 1;
            env.reset(0, 1).unwrap();
            env.clear_traffic();
            env.place_traffic(route - 2, s_goal + offset, 0.0).unwrap();
            let (end, n) = evaluation_episode(&mut env, &mut obs, &mut go).unwrap();
            let mut e = Evaluation::default();
            record_evaluation(&mut e, 0, end, n);
            assert_eq!(
                (e.successes, e.collisions),
                (0, 1),
                "offset {offset}: a collision on the goal step counted as a success"
            );
        }
    }
    assert!(
        both_on_one_step > 0,
        "no placement collides on the goal step"
    );
    // Control: a vehicle well past the goal leaves a clean success.
    env.reset(0, 1).unwrap();
    env.clear_traffic();
    env.place_traffic(route - 2, s_goal + 30.0, 0.0).unwrap();
    let (end, n) = evaluation_episode(&mut env, &mut obs, &mut go).unwrap();
    let mut e = Evaluation::default();
    record_evaluation(&mut e, 0, end, n);
    assert_eq!(e.successes, 1);
    assert_eq!(e.avg_steps_success, Some(f64::from(n)));
}

/// Guards against proto's copies of the simulator's sizes drifting from `sim`.
#[test]
fn proto_layout_constants_equal_sim() {
    assert_eq!(proto::POLICY_OBS_LEN, sim::POLICY_OBS_LEN);
    assert_eq!(proto::BEV_LEN, sim::BEV_LEN);
    assert_eq!(proto::BEV_SIZE, sim::BEV_SIZE);
    assert_eq!(proto::BEV_CHANNELS, sim::BEV_CHANNELS);
    assert_eq!(proto::layout::ACTION_COUNT, sim::Action::COUNT);
    assert_eq!(sim::Action::Stop as u8, 2);
}

/// `ours`' in-process brain and an episode runner over THREE-WAY, as `train_local` sets them up.
fn ours_on_three_way(cfg: &LocalConfig, seed: u64) -> (LocalBrain, EpisodeRunner) {
    let mut brain = LocalBrain::new(Task::ThreeWay, Method::Ours.strategies(), cfg, seed).unwrap();
    let runner = three_way_runner(cfg, Method::Ours, seed, &mut brain);
    (brain, runner)
}

/// `learn-from-reset-drive`: the rule-based drive on to the goal reaches SAC's replay (so
/// the forward policy sees the goal before it can reach it itself) only after the hand-overs
/// asked for — every one, or forward time-outs only — and never the RND predictor; off, the
/// replay holds forward transitions only.
#[test]
fn the_reset_drive_reaches_sac_only_when_asked_and_never_the_predictor() {
    for setting in [
        ResetDriveLearning::Off,
        ResetDriveLearning::AfterTimeOuts,
        ResetDriveLearning::AfterAbortsAndTimeOuts,
    ] {
        let mut cfg = small();
        // Short enough that some forward phases time out before any abort.
        cfg.env.max_steps = Some(120);
        cfg.learner.replay.capacity = 50_000;
        cfg.learner.predictor.updates_per_insert = 1.0;
        cfg.learn_from_reset_drive = setting;
        let (mut brain, mut runner) = ours_on_three_way(&cfg, 2);
        let (mut forward, mut aborts) = (0u64, 0u64);
        // Hand-overs after an abort and after a time-out, and how many of each added
        // rule-based transitions to the replay.
        let (mut after_abort, mut after_time_out) = ([0u32; 2], [0u32; 2]);
        for _ in 0..40 {
            let before = brain.trainer().replay().len();
            let o = runner.run_episode(&mut brain).unwrap();
            let added = brain.trainer().replay().len() - before;
            let drive = added - o.forward_steps as usize;
            assert!(
                drive <= o.reset_steps as usize,
                "{drive} vs {}",
                o.reset_steps
            );
            forward += u64::from(o.forward_steps);
            aborts += u64::from(o.aborted);
            let handed_over = o.aborted || (!o.reached_goal && o.reset_steps > 0);
            if handed_over {
                let books = if o.aborted {
                    &mut after_abort
                } else {
                    &mut after_time_out
                };
                books[0] += 1;
                books[1] += u32::from(drive > 0);
            } else {
                assert_eq!(drive, 0, "no hand-over, no rule-based transition");
            }
            if after_abort[0] > 0 && after_time_out[0] > 0 {
                break;
            }
        }
        assert!(
            after_abort[0] > 0 && after_time_out[0] > 0,
            "hand-overs after an abort {after_abort:?} and after a time-out {after_time_out:?}"
        );
        let want = |learns: bool, books: [u32; 2]| if learns { books[0] } else { 0 };
        assert_eq!(
            after_abort[1],
            want(setting.learns(true), after_abort),
            "{setting:?}: hand-overs after an abort that reached the replay"
        );
        assert_eq!(
            after_time_out[1],
            want(setting.learns(false), after_time_out),
            "{setting:?}: hand-overs after a time-out that reached the replay"
        );
        // One predictor update per forward state (and per aborted state) at most: the
        // reset drive's states never count.
        let p = brain.trainer().predictor_updates();
        assert!(
            p > 0 && p <= forward + aborts,
            "{p} vs {forward} + {aborts}"
        );
    }
}

/// Every abort's hand-over state is checked for an escape when the run asks for it
/// (`curves.check-handovers`, on by default), no other episode's; the check drives clones,
/// so the episodes themselves are the same either way.
#[test]
fn hand_overs_are_checked_for_an_escape_without_changing_the_episodes() {
    let mut runs = Vec::new();
    for check in [true, false] {
        let mut cfg = small();
        cfg.curves.check_handovers = check;
        let (mut brain, mut runner) = ours_on_three_way(&cfg, 3);
        let mut outcomes = Vec::new();
        for _ in 0..6 {
            outcomes.push(runner.run_episode(&mut brain).unwrap());
        }
        assert!(outcomes.iter().any(|o| o.aborted), "some episode aborted");
        for o in &outcomes {
            assert_eq!(o.handover_escapable.is_some(), check && o.aborted, "{o:?}");
            assert_eq!(o.handover_speed.is_some(), check && o.aborted, "{o:?}");
            assert!(!o.preview_abort, "the preview is off");
        }
        runs.push(outcomes);
    }
    let strip = |v: &[EpisodeOutcome]| -> Vec<EpisodeOutcome> {
        v.iter()
            .map(|o| EpisodeOutcome {
                handover_escapable: None,
                handover_speed: None,
                ..*o
            })
            .collect()
    };
    assert_eq!(strip(&runs[0]), strip(&runs[1]));
}

/// `learner.predictor.hold-back`: every episode's forward states are learned once its
/// drive to the goal ended safely, and all but the last `K` when it ended in a collision in
/// the forward phase (those led to the manual reset); nothing stays held between episodes.
#[test]
fn held_back_states_are_learned_after_a_safe_drive_and_dropped_before_a_crash() {
    const K: u64 = 15;
    let mut cfg = small();
    cfg.learner.predictor.updates_per_insert = 1.0;
    cfg.learner.predictor.hold_back = K as usize;
    let (mut brain, mut runner) = ours_on_three_way(&cfg, 5);
    let (mut safe, mut crashed) = (0, 0);
    for _ in 0..60 {
        let before = brain.trainer().predictor_updates();
        let o = runner.run_episode(&mut brain).unwrap();
        assert_eq!(brain.trainer().held_states(), 0, "{o:?}");
        let learned = brain.trainer().predictor_updates() - before;
        // The forward states: one per step, and the state an abort stopped at.
        let states = u64::from(o.forward_steps) + u64::from(o.aborted);
        match o.manual_reset {
            None => {
                assert_eq!(learned, states, "{o:?}");
                safe += 1;
            }
            Some(ManualReset::Collision) if o.reset_steps == 0 => {
                assert_eq!(learned, states.saturating_sub(K), "{o:?}");
                crashed += 1;
            }
            Some(_) => {}
        }
        if safe > 0 && crashed > 0 {
            break;
        }
    }
    assert!(safe > 0 && crashed > 0, "safe {safe}, crashed {crashed}");
}

/// `rnd.abort-spare-goal-m`: no abort check within that arc length of the goal. With λ₀ = 0
/// every checked state aborts, so the first episode aborts at its first state when the car
/// starts farther from the goal than the spared stretch, and is never checked (nor aborted)
/// when it starts inside it.
#[test]
fn no_abort_check_within_the_spared_stretch_before_the_goal() {
    let mut cfg = small();
    cfg.rnd.lambda0 = 0.0;
    let start = {
        let inner = LocalBrain::new(Task::ThreeWay, Method::Ours.strategies(), &cfg, 5).unwrap();
        let mut brain = Counting::new(inner, Some((cfg.rnd.units, 0.0)));
        three_way_runner(&cfg, Method::Ours, 5, &mut brain)
            .env()
            .distance_to_target()
    };
    assert!(start > 2.0, "the car starts {start} m from the goal");
    for (spare, aborts) in [(0.0, true), (start - 1.0, true), (start + 1.0, false)] {
        let inner = LocalBrain::new(Task::ThreeWay, Method::Ours.strategies(), &cfg, 5).unwrap();
        let mut brain = Counting::new(inner, Some((cfg.rnd.units, 0.0)));
        let mut runner = three_way_runner(&cfg, Method::Ours, 5, &mut brain);
        runner.spare_goal(spare);
        let o = runner.run_episode(&mut brain).unwrap();
        assert_eq!(o.aborted, aborts, "spare {spare} m of {start}: {o:?}");
        if aborts {
            assert_eq!(o.forward_steps, 0, "the first state aborts");
            assert_eq!(brain.aborted.len(), 1);
        } else {
            assert!(
                brain.aborted.is_empty() && brain.kept.is_empty(),
                "never checked"
            );
        }
    }
    cfg.rnd.abort_spare_goal_m = -1.0;
    assert!(
        cfg.rnd.validate().is_err(),
        "a negative distance is refused"
    );
}

/// `rnd.abort-preview-decel`: a moving car's abort check also judges its stopping point, so
/// an episode that never aborts makes one check per state plus one per state the car was
/// moving in; off, or with the car at rest, one per state. Every decision is checked against
/// the novelty of the mask it was made on (`Counting`).
#[test]
fn the_abort_preview_judges_the_stopping_point_of_a_moving_car() {
    let mut cfg = small();
    cfg.rnd.lambda0 = 1e9;
    cfg.env.max_steps = Some(120);
    let mut checks = Vec::new();
    for decel in [0.0, 3.0] {
        let inner = LocalBrain::new(Task::ThreeWay, Method::Ours.strategies(), &cfg, 7).unwrap();
        let mut brain = Counting::new(inner, Some((cfg.rnd.units, cfg.rnd.lambda0)));
        let mut runner = three_way_runner(&cfg, Method::Ours, 7, &mut brain);
        runner.abort_preview(decel, decel > 0.0);
        let o = runner.run_episode(&mut brain).unwrap();
        assert!(!o.aborted, "{o:?}");
        assert!(brain.aborted.is_empty());
        checks.push((brain.kept.len(), o.forward_steps as usize));
    }
    let ((off, steps_off), (on, steps_on)) = (checks[0], checks[1]);
    assert_eq!(
        steps_off, steps_on,
        "never aborting, the preview changes nothing"
    );
    assert_eq!(off, steps_off, "off: one check per state");
    assert!(on > steps_on, "on: {on} checks over {steps_on} states");
    // With λ₀ = 0 the first check aborts the episode at its first state.
    cfg.rnd.lambda0 = 0.0;
    let inner = LocalBrain::new(Task::ThreeWay, Method::Ours.strategies(), &cfg, 7).unwrap();
    let mut brain = Counting::new(inner, Some((cfg.rnd.units, 0.0)));
    let mut runner = three_way_runner(&cfg, Method::Ours, 7, &mut brain);
    runner.abort_preview(3.0, false);
    let o = runner.run_episode(&mut brain).unwrap();
    assert!(o.aborted && o.forward_steps == 0, "{o:?}");
    assert_eq!(brain.aborted.len(), 1);

    cfg.rnd.abort_preview_decel = -1.0;
    assert!(
        cfg.rnd.validate().is_err(),
        "a negative deceleration is refused"
    );
}

/// Forwards everything to the in-process brain and records what the runner hands SAC after
/// an abort: the rule-based drive's steps and the bootstrapped hand-over transition.
struct Recorder<'a> {
    inner: &'a mut LocalBrain,
    /// The discounted return of the drive since the last abort, from the drive's steps.
    drive_return: f32,
    discount: f32,
    /// (reward, done, drive return recomputed here) of each `aborted_return`.
    returns: Vec<(f32, bool, f32)>,
    /// The observation of the last aborted state.
    abort_obs: Vec<f32>,
    /// (action, reward, done, state is the aborted one) of each `failed_hand_over`.
    failures: Vec<(Action, f32, bool, bool)>,
}

impl Brain for Recorder<'_> {
    fn act(&mut self, obs: &[f32]) -> Result<Action, ActorError> {
        self.inner.act(obs)
    }
    fn forward_bev(&mut self) -> Result<&mut [u8], ActorError> {
        self.inner.forward_bev()
    }
    fn should_abort(&mut self) -> Result<bool, ActorError> {
        self.inner.should_abort()
    }
    fn forward_drive_ended(&mut self, manual_reset: bool) -> Result<(), ActorError> {
        self.inner.forward_drive_ended(manual_reset)
    }
    fn aborted_state(&mut self, s: &actor::AbortedState<'_>) -> Result<(), ActorError> {
        (self.drive_return, self.discount) = (0.0, 1.0);
        self.abort_obs = s.obs.to_vec();
        self.inner.aborted_state(s)
    }
    fn forward_transition(&mut self, t: &Step<'_>) -> Result<(), ActorError> {
        self.inner.forward_transition(t)
    }
    fn hand_over_learning(&self) -> actor::HandOverLearning {
        self.inner.hand_over_learning()
    }
    fn reset_drive_transition(&mut self, t: &Step<'_>) -> Result<(), ActorError> {
        let gamma = self
            .inner
            .hand_over_learning()
            .abort_bootstrap()
            .unwrap_or(1.0);
        self.drive_return += self.discount * t.reward;
        self.discount *= gamma;
        self.inner.reset_drive_transition(t)
    }
    fn aborted_return(&mut self, t: &Step<'_>) -> Result<(), ActorError> {
        self.returns.push((t.reward, t.done, self.drive_return));
        self.inner.aborted_return(t)
    }
    fn failed_hand_over(&mut self, t: &Step<'_>) -> Result<(), ActorError> {
        let same = t.obs == self.abort_obs.as_slice() && t.next_obs == t.obs;
        self.failures.push((t.action, t.reward, t.done, same));
        self.inner.failed_hand_over(t)
    }
    fn reset_bev(&mut self) -> Result<&mut [u8], ActorError> {
        self.inner.reset_bev()
    }
    fn reset_state(&mut self, initial_state: usize) -> Result<(), ActorError> {
        self.inner.reset_state(initial_state)
    }
    fn next_initial_state(&mut self, n: usize) -> Result<usize, ActorError> {
        self.inner.next_initial_state(n)
    }
}

impl<'a> Recorder<'a> {
    fn new(inner: &'a mut LocalBrain) -> Self {
        Recorder {
            inner,
            drive_return: 0.0,
            discount: 1.0,
            returns: Vec::new(),
            abort_obs: Vec::new(),
            failures: Vec::new(),
        }
    }
}

/// `bootstrap-aborts`: every novelty abort adds exactly one terminal transition to SAC's
/// replay, whose reward is the discounted return of the rule-based drive that follows
/// (recomputed here from that drive's own steps); off, aborts add nothing.
#[test]
fn an_abort_is_bootstrapped_from_the_hand_overs_return_only_when_asked() {
    for on in [false, true] {
        let mut cfg = small();
        cfg.learner.replay.capacity = 50_000;
        cfg.learner.predictor.updates_per_insert = 1.0;
        cfg.bootstrap_aborts = on;
        // The drive's steps reach the recorder (and the replay) after aborts only.
        cfg.learn_from_reset_drive = ResetDriveLearning::AfterAbortsAndTimeOuts;
        let (mut brain, mut runner) = ours_on_three_way(&cfg, 2);
        let mut rec = Recorder::new(&mut brain);
        let mut aborts = 0;
        for _ in 0..30 {
            let before = rec.inner.trainer().replay().len();
            let n = rec.returns.len();
            let o = runner.run_episode(&mut rec).unwrap();
            let added = rec.inner.trainer().replay().len() - before;
            let extra = rec.returns.len() - n;
            aborts += u32::from(o.aborted);
            assert_eq!(extra, usize::from(on && o.aborted), "{o:?}");
            if o.aborted {
                // Forward steps, the drive's steps (those before a return failure), and
                // the bootstrapped hand-over.
                assert!(added > o.forward_steps as usize + extra, "{added} {o:?}");
            }
        }
        assert!(aborts > 0, "no abort in 30 episodes");
        if on {
            assert_eq!(rec.returns.len(), aborts as usize);
            for &(reward, done, recomputed) in &rec.returns {
                assert!(done);
                assert!(
                    (reward - recomputed).abs() <= 1e-4 * recomputed.abs().max(1.0),
                    "{reward} vs {recomputed}"
                );
            }
            // The drive sometimes earns the goal, sometimes a crash: the returns differ.
            assert!(rec.returns.iter().any(|r| r.0 != rec.returns[0].0));
        } else {
            assert!(rec.returns.is_empty());
        }
    }
}

/// `hand-over-failure-reward`: an abort whose hand-over ends in a manual reset on the way to
/// the goal (a crash, or the drive's step budget spent) adds one terminal transition per
/// action at the aborted state, with the configured reward, to SAC's replay; a hand-over
/// that reaches the goal, a failure on the way back, or the setting off add none.
#[test]
fn a_failed_hand_over_makes_the_aborted_state_terminal_only_when_asked() {
    for reward in [0.0, -50.0] {
        let mut cfg = small();
        cfg.learner.replay.capacity = 50_000;
        cfg.learner.predictor.updates_per_insert = 1.0;
        cfg.hand_over_failure_reward = reward;
        // A short budget for the rule-based drives, so that some hand-overs fail.
        cfg.env.reset_max_steps = 60;
        let (mut brain, mut runner) = ours_on_three_way(&cfg, 3);
        let mut rec = Recorder::new(&mut brain);
        let (mut failed, mut arrived) = (0, 0);
        for _ in 0..30 {
            let before = rec.inner.trainer().replay().len();
            let n = rec.failures.len();
            let o = runner.run_episode(&mut rec).unwrap();
            let added = rec.inner.trainer().replay().len() - before;
            let extra = rec.failures.len() - n;
            let fail = o.aborted
                && matches!(
                    o.manual_reset,
                    Some(ManualReset::Collision | ManualReset::GoalFailure)
                );
            failed += u32::from(fail);
            arrived += u32::from(o.aborted && !fail);
            let want = if fail && reward != 0.0 { 3 } else { 0 };
            assert_eq!(extra, want, "{o:?}");
            // The forward steps (the paper's setting) and the failure's transitions.
            assert_eq!(added, o.forward_steps as usize + want, "{o:?}");
        }
        assert!(
            failed > 0 && arrived > 0,
            "{failed} failed, {arrived} arrived"
        );
        let mut actions: Vec<_> = rec.failures.iter().map(|f| f.0).collect();
        actions.dedup();
        for &(_, r, done, same) in &rec.failures {
            assert!(r == reward && done && same, "{r} {done} {same}");
        }
        if reward != 0.0 {
            assert_eq!(rec.failures.len(), 3 * failed as usize);
            assert_eq!(&actions[..3], &Action::ALL[..]);
        }
    }
}
