//! The rule-based driving agent (the paper's reset policy), after CARLA's BasicAgent /
//! BehaviorAgent: it follows the global route with the same low-level controllers as every
//! other action, keeps a time gap to leaders, and accepts gaps at conflict points
//! defensively — surrounding vehicles do not yield, so it assumes they will not brake,
//! stops before a conflict cluster if any vehicle could reach it while the ego is inside,
//! and never stops once its nose is in a cluster. Safe first, slow if it must. The one
//! vehicle behaviour it counts on: a vehicle held by the ego (waiting at the box of a zone
//! the ego occupies, or queued behind or at such a vehicle; `Traffic::held_by_ego`) stays
//! put until the ego has cleared the zone that holds it — without that, a car stopped in a
//! junction and the queue it caused waited for each other for ever. The one thing it does
//! that no policy can: with `EnvConfig::agent_backs_up` it backs out of a head-on standoff
//! (`standoff`).

use crate::conflict::{Conflict, ConflictKind, merge_zones};
use crate::env::{Env, FORWARD, Phase, RETURN};
use crate::events::{Action, Command};
use crate::math::Real;
use crate::traffic::{Held, TRAFFIC0};

/// Tuning of the rule-based agent.
#[derive(Clone, Copy, Debug)]
pub struct AgentParams {
    /// Safety margin between the ego's and another vehicle's occupancy of a zone (s).
    pub time_margin: Real,
    /// Acceleration the ego is assumed to manage when it goes (m/s²).
    pub go_accel: Real,
    /// Acceleration surrounding vehicles are assumed capable of (m/s²).
    pub npc_accel: Real,
    /// Deceleration used to plan stops (m/s²).
    pub plan_decel: Real,
    /// Standstill distance to a leader (m).
    pub follow_gap: Real,
    /// Time gap to a leader (s).
    pub time_gap: Real,
    /// How far ahead conflict zones are considered (m).
    pub horizon: Real,
    /// Length of the entry of a merge that must be clear (m).
    pub merge_len: Real,
    /// How far before an oncoming-lane zone the agent treats it as begun (m): the zone
    /// starts where the footprints would overlap, but a car waiting there, already angled
    /// into its swerve, is passed closer than the safe distance.
    pub opposite_lead: Real,
    /// Extra time allowed, on top of the drivers' longest reaction time, before a driver
    /// sees the ego in a zone it entered (s).
    pub see_margin: Real,
    /// Distance to spare when counting on a driver to stop comfortably for the ego (m).
    pub yield_margin: Real,
    /// Caught inside a conflict cluster it did not commit to: the margin by which it must be
    /// able to clear a zone before a vehicle reaches it to drive on rather than stop (s).
    pub escape_margin: Real,
    /// Whether it backs out of a head-on standoff (`EnvConfig::agent_backs_up`).
    pub backs_up: bool,
    /// How long it stands, stopped by its own decision, before it judges a standoff (steps).
    pub standoff_steps: u32,
}

impl Default for AgentParams {
    fn default() -> Self {
        Self {
            time_margin: 1.0,
            go_accel: 1.8,
            npc_accel: 2.0,
            plan_decel: 3.0,
            follow_gap: 3.0,
            time_gap: 1.2,
            horizon: 60.0,
            merge_len: 8.0,
            opposite_lead: 4.0,
            see_margin: 0.3,
            yield_margin: 3.0,
            escape_margin: 0.3,
            backs_up: false,
            standoff_steps: 20,
        }
    }
}

/// The rule-based driving agent for one task's simulator: its tuning, the conflict clusters
/// of the ego's two routes under that tuning (static, computed once), and what it remembers
/// between steps — the arc length up to which it has committed to a cluster, forgotten
/// whenever the simulator begins a phase (a forward episode or a return drive). It reads
/// the simulator and never changes it, so one agent drives any number of phases, and any
/// clone of the simulator it was built for.
#[derive(Clone, Debug)]
pub struct RuleBasedAgent {
    params: AgentParams,
    /// Gap-acceptance clusters of the forward and the return route.
    clusters: [Vec<(Real, Real)>; 2],
    commit: Real,
    /// The simulator's phase count when `commit` was last set.
    phase: u64,
    /// Steps it has stood still by its own decision.
    standing: u32,
    /// While it backs out of a standoff: the arc length it backs up to.
    back_to: Option<Real>,
}

impl RuleBasedAgent {
    /// The agent with the default tuning, for `env`'s task (backing out of standoffs if
    /// `env`'s configuration says so).
    pub fn new(env: &Env) -> Self {
        let params = AgentParams {
            backs_up: env.cfg.agent_backs_up,
            ..AgentParams::default()
        };
        Self::with_params(env, params)
    }

    /// The agent with explicit tuning, for `env`'s task.
    pub fn with_params(env: &Env, params: AgentParams) -> Self {
        let n = env.paths.len();
        let clusters = [FORWARD, RETURN].map(|e| {
            let zones = (TRAFFIC0..n)
                .flat_map(|t| {
                    env.conflicts
                        .get(e, t)
                        .iter()
                        .map(|c| zone_on_ego(c, &params))
                })
                .collect();
            merge_zones(zones, env.cfg.car.length)
        });
        Self {
            params,
            clusters,
            commit: Real::NEG_INFINITY,
            phase: u64::MAX,
            standing: 0,
            back_to: None,
        }
    }

    /// The agent's command in `env`'s current state: a high-level action, or (only with
    /// [`AgentParams::backs_up`]) backing up. A standoff is judged after it has stood, by
    /// its own decision, for [`AgentParams::standoff_steps`]; it then backs up until its
    /// footprint has left the oncoming zone (or something is behind it), forgets what it
    /// had committed to, and decides afresh.
    pub fn act(&mut self, env: &Env) -> Command {
        if self.phase != env.phases_begun {
            self.phase = env.phases_begun;
            self.commit = Real::NEG_INFINITY;
            self.standing = 0;
            self.back_to = None;
        }
        if !self.params.backs_up {
            return Command::Act(self.decide(env));
        }
        if let Some(to) = self.back_to {
            if env.ego_s > to && env.clear_behind(to) {
                return Command::BackUp;
            }
            self.back_to = None;
        }
        if env.ego.v < 0.0 {
            // Still rolling back: stand first.
            return Command::Act(Action::Stop);
        }
        let a = self.decide(env);
        self.standing = if a == Action::Stop && env.ego.v < 0.1 {
            self.standing + 1
        } else {
            0
        };
        if self.standing >= self.params.standoff_steps
            && let Some(to) = env.head_on_standoff()
        {
            self.standing = 0;
            self.commit = Real::NEG_INFINITY;
            self.back_to = Some(to);
            return Command::BackUp;
        }
        Command::Act(a)
    }

    /// The gap-acceptance decision, remembering what it commits to.
    #[inline]
    fn decide(&mut self, env: &Env) -> Action {
        let clusters = &self.clusters[env.ego_path];
        let (a, commit) = env.rule_based_decision(&self.params, clusters, self.commit);
        self.commit = commit;
        a
    }
}

/// Distance covered in `t` seconds from speed `v` accelerating at `a` up to `vmax`, and the
/// speed then.
#[inline]
pub(crate) fn advance(t: Real, v: Real, a: Real, vmax: Real) -> (Real, Real) {
    let v = v.min(vmax);
    let t_acc = if a > 1e-6 {
        ((vmax - v) / a).min(t)
    } else {
        0.0
    };
    let d = v * t_acc + 0.5 * a * t_acc * t_acc;
    let v_end = v + a * t_acc;
    (d + v_end * (t - t_acc), v_end)
}

/// Time to cover `d` metres from speed `v` accelerating at `a` up to `vmax`.
#[inline]
pub(crate) fn time_to_cover(d: Real, v: Real, a: Real, vmax: Real) -> Real {
    if d <= 0.0 {
        return 0.0;
    }
    let vmax = vmax.max(0.1);
    let v = v.min(vmax);
    if a <= 1e-6 {
        return d / v.max(0.05);
    }
    let t_acc = (vmax - v) / a;
    let d_acc = v * t_acc + 0.5 * a * t_acc * t_acc;
    if d <= d_acc {
        ((v * v + 2.0 * a * d).sqrt() - v) / a
    } else {
        t_acc + (d - d_acc) / vmax
    }
}

impl Env {
    /// The rule-based agent's action under tuning `p`, with `clusters` the agent's clusters
    /// of the ego's current route and `commit` the arc length it has committed up to; and
    /// the arc length up to which it is then committed (it has entered a cluster it found
    /// clear).
    fn rule_based_decision(
        &self,
        p: &AgentParams,
        clusters: &[(Real, Real)],
        commit: Real,
    ) -> (Action, Real) {
        let mut commit = commit;
        let len = self.cfg.car.length;
        let s = self.ego_s;
        let v = self.ego.v;
        let path = &self.paths[self.ego_path];
        let mut stop_at = Real::INFINITY;
        if self.phase == Phase::Return {
            stop_at = self.target_s();
        }
        // Leaders on shared lanes.
        let mut leader = |pj: usize, sj: Real, vj: Real| {
            for c in self.conflicts.get(self.ego_path, pj) {
                if c.kind == ConflictKind::Follow && sj >= c.b0 - len && sj <= c.b1 + len {
                    let m = c.map_b_to_a(sj);
                    if m > s + 0.01 && m - s < p.horizon {
                        let keep = p.follow_gap + len + vj * p.time_gap * 0.5;
                        let stop = m - keep + vj * vj / (2.0 * p.plan_decel);
                        stop_at = stop_at.min(stop);
                    }
                }
            }
        };
        for n in self.traffic.npcs.iter().filter(|n| n.active) {
            leader(n.path, n.s, n.v);
        }
        // Gap acceptance over the static conflict clusters of the ego's route.
        let v_go = self.cfg.v_go;
        let mut cluster_start = Real::INFINITY;
        let held = self.held_by_ego();
        let mut blocked = false;
        for &(a0, a1) in clusters {
            if s - len / 2.0 > a1 {
                continue;
            }
            if a0 > s + p.horizon {
                break;
            }
            let inside = s + len / 2.0 > a0 + 0.5;
            if inside && a1 <= commit + 0.01 {
                continue;
            }
            // Times for the ego to enter and clear the cluster if it goes now.
            let vmax = v_go.min(path.vmax_at(a0));
            let t_in = time_to_cover(a0 - len / 2.0 - s, v, p.go_accel, vmax);
            let t_out = time_to_cover(a1 + len / 2.0 - s, v, p.go_accel, vmax);
            let mut conflict = false;
            // Caught inside: whether driving on clears every conflict of the cluster in time
            // (with the smaller escape margin), as it often does when stopping would not.
            let mut escape = inside;
            self.for_each_zone(p, &held, |c, pj, sj, vj, v0j, release_s| {
                let (b0, b1) = zone_on_ego(c, p);
                // Zones of other clusters, and zones the ego has already driven through.
                if b0 < a0 - 0.01 || b0 > a1 + 0.01 || s - len / 2.0 > b1 {
                    return;
                }
                let (z0, z1) = zone_on_other(c, p);
                if sj - len / 2.0 > z1 {
                    return;
                }
                // Times the other vehicle is in the zone, and the ego's times to compare
                // them with (by default entering and clearing the whole cluster).
                let (tj_in, tj_out, e_in, e_out) = if let Some(release_s) = release_s
                    && (sj + len / 2.0 <= z0
                        || s + len / 2.0 > b1
                        || (vj < 0.1 && c.kind == ConflictKind::Cross))
                {
                    // A vehicle waiting for the ego stays where it is until the ego has
                    // cleared the zone that holds the first of them, and only then may pull
                    // away (if it is already in this zone — the ego drives away from it, or
                    // it stopped at the ego's side in a crossing — it waits there): its times are bounded
                    // by the ego's own, zone by zone.
                    if sj + len / 2.0 > z0 {
                        return;
                    }
                    let release = time_to_cover(release_s + len / 2.0 - s, v, p.go_accel, vmax);
                    let tj_in =
                        release + time_to_cover(z0 - (sj + len / 2.0), 0.0, p.npc_accel, v0j);
                    let e_in = time_to_cover(b0 - len / 2.0 - s, v, p.go_accel, vmax);
                    if c.kind == ConflictKind::Follow && tj_in > e_in + p.time_margin {
                        // A merge the ego enters first: the other vehicle follows it.
                        return;
                    }
                    let d_out = z1 + len / 2.0 - sj;
                    (
                        tj_in,
                        release + time_to_cover(d_out, 0.0, p.npc_accel, v0j.max(0.5)),
                        e_in,
                        time_to_cover(b1 + len / 2.0 - s, v, p.go_accel, vmax),
                    )
                } else if sj + len / 2.0 > z0 {
                    let tj_out = if vj > 0.3 {
                        (z1 + len / 2.0 - sj) / vj
                    } else {
                        Real::INFINITY
                    };
                    (0.0, tj_out, t_in, t_out)
                } else {
                    let d_in = z0 - (sj + len / 2.0);
                    let d_out = z1 + len / 2.0 - sj;
                    let tj_in = time_to_cover(d_in, vj, p.npc_accel, v0j);
                    if c.kind != ConflictKind::Follow
                        && self.yields_when_it_sees_the_ego(p, c, pj, sj, vj, v0j, tj_in)
                    {
                        return;
                    }
                    (
                        tj_in,
                        time_to_cover(d_out, vj, 0.0, vj.max(0.5)),
                        time_to_cover(b0 - len / 2.0 - s, v, p.go_accel, vmax),
                        time_to_cover(b1 + len / 2.0 - s, v, p.go_accel, vmax),
                    )
                };
                if tj_in < e_out + p.time_margin && tj_out + p.time_margin > e_in {
                    conflict = true;
                    let zone_out = time_to_cover(b1 + len / 2.0 - s, v, p.go_accel, vmax);
                    if tj_in < zone_out + p.escape_margin {
                        escape = false;
                    }
                }
            });
            if conflict && escape {
                // Caught inside with a vehicle coming that it can still beat: drive on.
                conflict = false;
            }
            if conflict {
                // Before the cluster: stop short of it. Caught inside a cluster it never
                // committed to (it overshot a stop): stop where it is.
                cluster_start = if inside { s + len / 2.0 + 1.0 } else { a0 };
                blocked = true;
                break;
            }
            if inside {
                commit = commit.max(a1);
            }
        }
        if blocked {
            stop_at = stop_at.min(cluster_start - len / 2.0 - 1.0);
        }
        let dist = stop_at - s;
        if !dist.is_finite() {
            return (Action::Go, commit);
        }
        let brake = v * v / (2.0 * p.plan_decel) + v * self.cfg.dt * 2.0;
        let action = if dist <= brake + 0.3 {
            Action::Stop
        } else if dist <= brake + 8.0 + v {
            Action::Crawl
        } else {
            Action::Go
        };
        (action, commit)
    }

    /// Whether a vehicle on path `pj` at `sj` (speed `vj`, desired `v0j`; it reaches crossing
    /// or oncoming zone `c` in `tj_in` at the earliest) will yield to the ego if the ego goes
    /// now: when its driver sees the ego in the zone — the ego's entry plus the longest
    /// reaction time — it can still stop comfortably before the zone (or its junction box),
    /// even if it accelerated until then (the traffic rule, `Traffic::would_yield`).
    #[allow(clippy::too_many_arguments)]
    fn yields_when_it_sees_the_ego(
        &self,
        p: &AgentParams,
        c: &Conflict,
        pj: usize,
        sj: Real,
        vj: Real,
        v0j: Real,
        tj_in: Real,
    ) -> bool {
        let len = self.cfg.car.length;
        let vmax = self.cfg.v_go.min(self.paths[self.ego_path].vmax_at(c.a0));
        let e_enter = time_to_cover(c.a0 - len / 2.0 - self.ego_s, self.ego.v, p.go_accel, vmax);
        let t_seen = e_enter + self.traffic.reaction_max() + p.see_margin;
        if t_seen + p.time_margin >= tj_in {
            return false;
        }
        let (d, v_seen) = advance(t_seen, vj, p.npc_accel, v0j);
        self.traffic
            .would_yield(pj, c.b0, c.kind, sj + len / 2.0 + d, v_seen, p.yield_margin)
    }

    /// Calls `f(zone, path_other, s_other, v_other, v0_other, release_s)` for every crossing, oncoming
    /// or merge zone between the ego's route and an active vehicle's route; `release_s`, for
    /// a vehicle that waits for the ego (`Traffic::held_by_ego`): the arc length on the
    /// ego's route whose passing by the ego's rear may release it (its own, when it waits
    /// for the ego itself; the earliest of any, when it waits for another held vehicle).
    fn for_each_zone(
        &self,
        p: &AgentParams,
        held: &Held,
        mut f: impl FnMut(&Conflict, usize, Real, Real, Real, Option<Real>),
    ) {
        let len = self.cfg.car.length;
        for (i, n) in self
            .traffic
            .npcs
            .iter()
            .enumerate()
            .filter(|(_, n)| n.active)
        {
            let held = held.contains(i).then(|| {
                if n.ego_zone_end.is_finite() {
                    n.ego_zone_end.max(held.release_s)
                } else {
                    held.release_s
                }
            });
            for c in self.conflicts.get(self.ego_path, n.path) {
                match c.kind {
                    ConflictKind::Cross | ConflictKind::Opposite => {
                        f(c, n.path, n.s, n.v, n.v0, held)
                    }
                    ConflictKind::Follow => {
                        // A merge: the other vehicle has not reached the shared lane yet and
                        // the shared lane starts ahead of the ego.
                        if n.s + len / 2.0 < c.b0 + p.merge_len * 0.5
                            && c.a0 > self.ego_s + len / 2.0
                        {
                            f(c, n.path, n.s, n.v, n.v0, held)
                        }
                    }
                }
            }
        }
    }
}

/// The part of a zone on the ego's path that matters for gap acceptance.
#[inline]
fn zone_on_ego(c: &Conflict, p: &AgentParams) -> (Real, Real) {
    match c.kind {
        ConflictKind::Follow => (c.a0, c.a0 + p.merge_len.min(c.a1 - c.a0)),
        ConflictKind::Opposite => (c.a0 - p.opposite_lead, c.a1),
        ConflictKind::Cross => (c.a0, c.a1),
    }
}

/// The part of a zone on the other vehicle's path that matters.
#[inline]
fn zone_on_other(c: &Conflict, p: &AgentParams) -> (Real, Real) {
    match c.kind {
        ConflictKind::Follow => (c.b0, c.b0 + p.merge_len.min(c.b1 - c.b0)),
        _ => (c.b0, c.b1),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn advance_matches_time_to_cover() {
        let (d, v) = advance(2.0, 0.0, 2.0, 10.0);
        assert!((d - 4.0).abs() < 1e-5 && (v - 4.0).abs() < 1e-5);
        let (d, v) = advance(4.0, 0.0, 2.0, 4.0);
        assert!((d - 12.0).abs() < 1e-5 && (v - 4.0).abs() < 1e-5);
        assert!((time_to_cover(d, 0.0, 2.0, 4.0) - 4.0).abs() < 1e-4);
        let (d, v) = advance(3.0, 5.0, 0.0, 9.0);
        assert!((d - 15.0).abs() < 1e-5 && (v - 5.0).abs() < 1e-5);
    }

    #[test]
    fn time_to_cover_kinematics() {
        assert_eq!(time_to_cover(0.0, 5.0, 1.0, 10.0), 0.0);
        assert!((time_to_cover(10.0, 5.0, 0.0, 5.0) - 2.0).abs() < 1e-6);
        // From rest at 2 m/s² over 4 m: t = 2 s.
        assert!((time_to_cover(4.0, 0.0, 2.0, 10.0) - 2.0).abs() < 1e-5);
        // Accelerate to 4 m/s (2 s, 4 m), then cruise 8 m (2 s).
        assert!((time_to_cover(12.0, 0.0, 2.0, 4.0) - 4.0).abs() < 1e-5);
    }
}
