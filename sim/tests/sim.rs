//! Integration tests of the simulator through its public API.

use sim::eval::{AgentKind, Outcome, drive, drive_phase, roundtrip};
use sim::math::Point2;
use sim::{Action, BEV_LEN, Env, EnvConfig, Events, POLICY_OBS_LEN, Task};

#[test]
fn rule_based_agent_reaches_the_goal_on_every_task_without_collisions() {
    for task in Task::ALL {
        let r = drive(task, AgentKind::RuleBased, 16, 11, EnvConfig::default()).unwrap();
        assert_eq!(r.collisions, 0, "{task}: {r:?}");
        assert!(r.successes >= 15, "{task}: {r:?}");
    }
}

#[test]
fn rule_based_agent_returns_to_drawn_initial_states() {
    for task in Task::ALL {
        let r = roundtrip(task, 4, 5, EnvConfig::default()).unwrap();
        assert_eq!(r.collisions, 0, "{task}: {r:?}");
        assert!(r.returned >= 3, "{task}: {r:?}");
    }
}

#[test]
fn always_stop_never_reaches_the_goal_and_always_go_collides_at_junctions() {
    let stop = drive(
        Task::FourWay,
        AgentKind::AlwaysStop,
        3,
        1,
        EnvConfig {
            max_steps: Some(200),
            ..EnvConfig::default()
        },
    )
    .unwrap();
    assert_eq!(stop.successes, 0);
    assert_eq!(stop.timeouts, 3);
    let go = drive(
        Task::FourWay,
        AgentKind::AlwaysGo,
        24,
        1,
        EnvConfig::default(),
    )
    .unwrap();
    assert!(go.collisions >= 7, "{go:?}");
}

/// Guards against any hidden state (global randomness, clock, iteration order): the same
/// seed and actions give the same trajectory bit for bit, and another seed does not.
#[test]
fn same_seed_same_trajectory_bit_for_bit() {
    let run = |seed: u64| {
        let mut env = Env::new(Task::Roundabout, EnvConfig::default());
        let mut rule_based = sim::RuleBasedAgent::new(&env);
        env.reset(2, seed).unwrap();
        let mut digest = 0u64;
        let mut obs = vec![0.0f32; POLICY_OBS_LEN];
        let mut bev = vec![0u8; BEV_LEN];
        for k in 0..400u64 {
            let a = if k % 7 == 3 {
                Action::Crawl.into()
            } else {
                rule_based.act(&env)
            };
            let r = env.step(a);
            env.write_policy_obs(&mut obs).unwrap();
            env.write_bev(&mut bev).unwrap();
            let o: u64 = obs.iter().map(|x| x.to_bits() as u64).sum::<u64>()
                ^ bev.iter().map(|&b| b as u64).sum::<u64>();
            digest =
                sim::math::mix_seed(&[digest, env.state_digest(), o, r.reward.to_bits() as u64]);
            if r.done || r.truncated {
                env.reset(3, seed + k).unwrap();
            }
        }
        digest
    };
    assert_eq!(run(9), run(9));
    assert_ne!(run(9), run(10));
}

#[test]
fn collision_with_a_placed_vehicle_is_detected_and_terminal() {
    let mut env = Env::new(Task::Detour, EnvConfig::default());
    env.reset(0, 0).unwrap();
    env.clear_traffic();
    // Drive into the parked obstacles with always-go: the route passes them, so no
    // collision; then a vehicle placed head-on in the bypass is hit.
    let (c, _) = env.ego_pose();
    let route_len = env.paths()[2].length();
    let (s_on_w, _) = env.paths()[2].project_global(Point2::new(c.x + 30.0, 1.75));
    assert!(s_on_w > 0.0 && s_on_w < route_len);
    env.place_traffic(
        0,
        env.paths()[2].project_global(Point2::new(0.0, 1.75)).0,
        0.0,
    )
    .unwrap();
    let mut hit = false;
    assert_eq!(
        env.collision_bearing(),
        None,
        "nothing touches the car at the start"
    );
    for _ in 0..400 {
        let r = env.step(Action::Go);
        if r.events.contains(Events::COLLISION) {
            assert!(r.done);
            assert!(r.reward < -5.0);
            // Driven into head-on: the car it hit lies ahead.
            let b = env
                .collision_bearing()
                .expect("the car overlaps what it hit");
            assert!(b.abs() < std::f32::consts::FRAC_PI_2, "bearing {b}");
            hit = true;
            break;
        }
        assert_eq!(
            env.collision_bearing(),
            None,
            "no overlap without a collision"
        );
    }
    assert!(
        hit,
        "a stopped car in the oncoming lane must be hit by always-go"
    );
}

#[test]
fn detour_flags_the_centre_line_while_passing() {
    let mut env = Env::new(Task::Detour, EnvConfig::default());
    env.reset(4, 0).unwrap();
    env.clear_traffic();
    let mut flagged = 0;
    let mut goal = false;
    for _ in 0..600 {
        let r = env.step(Action::Go);
        if r.events.contains(Events::CENTRE_LINE) {
            flagged += 1;
        }
        if r.events.contains(Events::GOAL) {
            goal = true;
            break;
        }
    }
    assert!(goal);
    assert!(flagged > 10, "{flagged} steps over the centre line");
}

/// Gap acceptance: with a vehicle about to cross, the agent stops before the junction;
/// with the same vehicle far away, it goes.
#[test]
fn agent_yields_to_a_vehicle_that_will_not_yield() {
    let mut env = Env::new(Task::FourWay, EnvConfig::default());
    let mut rule_based = sim::RuleBasedAgent::new(&env);
    let i = env.num_initial_states() - 1; // 47 m before the junction: room to stop
    // Route 0 comes from the east arm straight through to the west: it crosses the ego.
    let crossing = (0..env.spec().traffic_routes.len())
        .find(|&r| {
            let p = &env.paths()[2 + r];
            let a = p.point_at(0.0);
            let b = p.point_at(p.length());
            a.x > 50.0 && b.x < -50.0
        })
        .unwrap();
    let entry = env.spec().map.lanes[env.spec().traffic_routes[crossing][0]].length;
    // Returns (steps to the goal, lowest speed after moving off, closest distance to traffic).
    let mut drive_once = |npc: Option<f32>| {
        env.reset(i, 0).unwrap();
        env.clear_traffic();
        if let Some(s) = npc {
            env.place_traffic(crossing, s, 9.0).unwrap();
        }
        let (mut min_gap, mut min_v, mut moved) = (f32::INFINITY, f32::INFINITY, false);
        for t in 0..1000 {
            let a = rule_based.act(&env);
            let r = env.step(a);
            assert!(!r.events.contains(Events::COLLISION));
            moved |= env.ego_speed() > 3.0;
            if moved {
                min_v = min_v.min(env.ego_speed());
            }
            for v in env.traffic() {
                min_gap = min_gap.min((v.centre - env.ego_pose().0).norm());
            }
            if r.events.contains(Events::GOAL) {
                return (t, min_v, min_gap);
            }
        }
        (1000, min_v, min_gap)
    };
    // Sweep the crossing car's arrival time: never a collision, always distance kept, and
    // for arrivals that coincide with the ego's it slows below free-road speed or stops.
    let (t_free, v_free, _) = drive_once(None);
    assert!(
        v_free > 1.0,
        "no reason to stop on a free road (lowest speed {v_free})"
    );
    let mut stopped_for_it = 0;
    for k in 0..12 {
        let (t, v, gap) = drive_once(Some(entry - 20.0 - 8.0 * k as f32));
        assert!(t < 1000, "reached the goal");
        assert!(gap > 3.0, "kept its distance: {gap}");
        if v < v_free - 0.5 {
            stopped_for_it += 1;
            assert!(t > t_free);
        }
    }
    assert!(
        stopped_for_it >= 2,
        "slowed or stopped for the crossing car in {stopped_for_it} of 12 timings"
    );
}

#[test]
fn bad_arguments_are_errors_not_panics() {
    let mut env = Env::new(Task::ThreeWay, EnvConfig::default());
    assert!(env.reset(99, 0).is_err());
    assert!(env.begin_return(99).is_err());
    assert!(env.place_traffic(999, 0.0, 0.0).is_err());
    env.reset(0, 0).unwrap();
    // Not at initial state 7 (far away): no teleport without reset.
    assert!(env.begin_episode(7, 0).is_err());
    assert!(env.write_bev(&mut [0u8; 5]).is_err());
}

#[test]
fn non_informative_initial_states_spawn_no_traffic() {
    let cfg = EnvConfig {
        non_informative: vec![0, 1],
        ..EnvConfig::default()
    };
    let mut env = Env::new(Task::FiveWay, cfg);
    env.reset(0, 3).unwrap();
    for _ in 0..100 {
        env.step(Action::Stop);
    }
    assert_eq!(env.traffic().count(), 0);
    env.reset(2, 3).unwrap();
    assert!(env.traffic().count() > 0);
}

/// The rule-based agent waits for oncoming traffic before it swerves into the oncoming
/// lane, not angled into it where the oncoming car passes closer than the safe distance.
#[test]
fn detour_agent_keeps_a_safe_distance_while_waiting_for_oncoming_traffic() {
    let mut env = Env::new(Task::Detour, EnvConfig::default());
    let mut rule_based = sim::RuleBasedAgent::new(&env);
    let (mut unsafe_steps, mut goals) = (0, 0);
    for ep in 0..16u64 {
        env.reset(ep as usize % env.num_initial_states(), ep)
            .unwrap();
        loop {
            let a = rule_based.act(&env);
            let r = env.step(a);
            unsafe_steps += usize::from(r.events.contains(Events::UNSAFE_DISTANCE));
            if r.done || r.truncated {
                goals += usize::from(r.events.contains(Events::GOAL));
                break;
            }
        }
    }
    assert_eq!(goals, 16);
    assert_eq!(unsafe_steps, 0);
}

/// DETOUR's reward carries the speed term by default (a documented deviation from eq. (3));
/// without it, driving and standing earn the same per step.
#[test]
fn detour_reward_rewards_speed_unless_eq3_verbatim() {
    let drive = |detour_speed: bool| {
        let mut cfg = EnvConfig::default();
        cfg.reward.detour_speed = detour_speed;
        let mut env = Env::new(Task::Detour, cfg);
        env.reset(7, 0).unwrap();
        env.clear_traffic();
        let mut r = env.step(Action::Go);
        for _ in 0..20 {
            r = env.step(Action::Go);
        }
        (r.reward, env.ego_speed())
    };
    let (with, v) = drive(true);
    let (without, _) = drive(false);
    let c = EnvConfig::default().reward;
    assert!(v > 3.0);
    assert!((without + c.survive).abs() < 1e-6, "{without}");
    assert!(
        (with - without - c.speed * v / 10.0).abs() < 1e-4,
        "{with} {without}"
    );
}

/// A collision and a step closer than the safe distance cost their own weights
/// (`reward.collision`, `reward.unsafe-distance`), the collision once, on the terminal step.
#[test]
fn collision_and_unsafe_distance_are_weighted_separately() {
    let mut cfg = EnvConfig {
        safe_distance: 3.0,
        ..EnvConfig::default()
    };
    cfg.reward.collision = 37.0;
    cfg.reward.unsafe_distance = 3.0;
    let w = cfg.reward;
    let mut env = Env::new(Task::Detour, cfg);
    env.reset(0, 0).unwrap();
    env.clear_traffic();
    env.place_traffic(
        0,
        env.paths()[2].project_global(Point2::new(0.0, 1.75)).0,
        0.0,
    )
    .unwrap();
    let (mut unsafe_steps, mut hit) = (0, false);
    for _ in 0..400 {
        let r = env.step(Action::Go);
        let ev = r.events;
        let base = w.speed * env.ego_speed() / env.spec().v_limit
            - if ev.contains(Events::CENTRE_LINE) {
                w.centre_line
            } else {
                0.0
            };
        if ev.contains(Events::COLLISION) {
            assert!(r.done);
            assert!((r.reward - (base - 37.0)).abs() < 1e-4, "{}", r.reward);
            hit = true;
            break;
        }
        let c = if ev.contains(Events::UNSAFE_DISTANCE) {
            unsafe_steps += 1;
            3.0
        } else {
            0.0
        };
        assert!(
            (r.reward - (base - c - w.survive)).abs() < 1e-4,
            "{} {ev:?}",
            r.reward
        );
    }
    assert!(hit);
    assert!(unsafe_steps > 0);
}

/// A forward policy that drives into the junction and stops there for the rest of its
/// episode, then the rule-based agent takes over (the way back after a time-out): traffic
/// queued around the stopped ego must not lock itself or the ego up. Before surrounding
/// vehicles kept the junction's box clear, and before the agent knew which of them wait
/// for it, 11–15 of 80 such drives per junction task never reached the goal.
#[test]
fn traffic_does_not_lock_up_around_an_ego_stopped_in_the_junction() {
    for task in [Task::ThreeWay, Task::FourWay, Task::FiveWay] {
        let mut env = Env::new(task, EnvConfig::default());
        let n = env.num_initial_states();
        let (mut reached, mut stuck, mut collided) = (0, 0, 0);
        for ep in 0..80u64 {
            env.reset(ep as usize % n, ep).unwrap();
            let mut crashed = false;
            for t in 0..300 {
                let r = env.step(if t < 40 { Action::Go } else { Action::Stop });
                if r.events.contains(Events::COLLISION) || r.events.contains(Events::GOAL) {
                    crashed = true;
                    break;
                }
            }
            if crashed {
                continue;
            }
            env.continue_to_goal();
            match drive_phase(&mut env, &mut 0) {
                Outcome::Done => reached += 1,
                Outcome::Collision => collided += 1,
                Outcome::Timeout => stuck += 1,
            }
        }
        assert!(reached >= 60, "{task}: reached {reached}");
        assert!(stuck <= 2, "{task}: {stuck} drives to the goal timed out");
        assert_eq!(collided, 0, "{task}: collisions on the way");
    }
}

/// Where a traffic route crosses the ego's forward route at a right angle: (route index,
/// arc length of the crossing on the route, on the forward route).
fn crossing(env: &Env) -> (usize, f32, f32) {
    let fwd = &env.paths()[0];
    let mut best = (0, 0.0, 0.0, f32::INFINITY);
    for (r, path) in env.paths()[2..].iter().enumerate() {
        let mut s = 0.0;
        while s < path.length() {
            let p = path.point_at(s);
            let mut sf = 0.0;
            while sf < fwd.length() {
                let d = (fwd.point_at(sf) - p).norm();
                let angle = (path.heading_at(s) - fwd.heading_at(sf)).sin().abs();
                if d < best.3 && angle > 0.95 {
                    best = (r, s, sf, d);
                }
                sf += 0.5;
            }
            s += 0.5;
        }
    }
    assert!(best.3 < 0.5, "no crossing found");
    (best.0, best.1, best.2)
}

/// Drivers do not expect the ego: one that sees it crawl across its path while it can
/// still stop comfortably yields; one that is too close to stop comfortably gets no chance
/// to react in time (its reaction time and braking limit) and hits it — where the old
/// traffic braked at 8 m/s² the moment the ego was in its way and always stopped.
#[test]
fn a_driver_yields_only_when_it_can_stop_comfortably() {
    let mut env = Env::new(Task::FourWay, EnvConfig::default());
    let (route, s_cross, s_ego_cross) = crossing(&env);
    // Crawl across from a standstill 7 m before the crossing, with a vehicle at 9 m/s
    // `distance` metres before it on the crossing route.
    let mut run = |distance: f32| -> (bool, f32) {
        env.reset(0, 1).unwrap();
        env.clear_traffic();
        while env.ego_progress().0 < s_ego_cross - 25.0 {
            env.step(Action::Go);
        }
        while env.ego_progress().0 < s_ego_cross - 8.0 {
            env.step(Action::Crawl);
        }
        while env.ego_speed() > 0.0 {
            env.step(Action::Stop);
        }
        env.place_traffic(route, s_cross - distance, 9.0).unwrap();
        let mut min_speed = f32::INFINITY;
        for _ in 0..120 {
            let r = env.step(Action::Crawl);

            if let Some(v) = env.traffic().next() {
                min_speed = min_speed.min(v.speed);
            }
            if r.events.contains(Events::COLLISION) {
                return (true, min_speed);
            }
        }
        (false, min_speed)
    };
    let (hit, min_speed) = run(38.0);
    assert!(!hit, "a driver far away must yield");
    assert!(
        min_speed < 0.5,
        "it stopped for the ego (min speed {min_speed})"
    );
    let hits = (16..=28).filter(|&d| run(d as f32).0).count();
    assert!(
        hits >= 3,
        "close drivers never hit the crawling ego ({hits} of 13)"
    );
}

/// `sim drive`'s digest is the documented one: a manual loop over the same episodes (initial
/// state `k % n`, seed `mix_seed([seed, k])`) hashing each step with `TrajectoryDigest`
/// gives the same value; the same seed repeats it, another does not.
#[test]
fn drive_digest_is_the_trajectory_digest_of_its_episodes() {
    use sim::digest::TrajectoryDigest;
    use sim::math::mix_seed;
    let (task, episodes) = (Task::ThreeWay, 3);
    let run = |seed: u64| {
        drive(
            task,
            AgentKind::RuleBased,
            episodes,
            seed,
            EnvConfig::default(),
        )
    };
    let r = run(21).unwrap();
    let mut env = Env::new(task, EnvConfig::default());
    let mut rule_based = sim::RuleBasedAgent::new(&env);
    let mut d = TrajectoryDigest::new();
    let mut obs = [0.0f32; POLICY_OBS_LEN];
    let mut steps = 0;
    for k in 0..episodes {
        env.reset(k % env.num_initial_states(), mix_seed(&[21, k as u64]))
            .unwrap();
        loop {
            let a = rule_based.act(&env);
            let s = env.step(a);
            env.write_policy_obs(&mut obs).unwrap();
            d.push(a, &s, &obs);
            steps += 1;
            if s.done || s.truncated {
                break;
            }
        }
    }
    assert_eq!(r.steps, steps);
    assert_eq!(r.digest, d.value());
    assert_eq!(run(21).unwrap().digest, r.digest);
    assert_ne!(run(22).unwrap().digest, r.digest);
}
