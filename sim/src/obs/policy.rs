//! The policy's observation vector (`POLICY_OBS_LEN` f32, ego frame, roughly in [-1, 1]):
//!
//! | offset | length | content |
//! |---|---|---|
//! | 0 | 4 | ego speed / 10, acceleration / 3, steering / max, distance to the route's target / 100 |
//! | 4 | 12 | planned trajectory: route points 3, 6, 10, 15, 20, 30 m ahead (x, y) / 30 |
//! | 16 | 7 × 16 | the K nearest other vehicles or obstacles, nearest first: presence, speed / 10, cos and sin of relative heading, position (x, y) / 30, predicted positions after 0.5, 1, 1.5, 2, 3 s at constant speed along their routes (x, y) / 30; zeros where absent |

use crate::env::Env;
use crate::error::SimError;
use crate::math::{Point2, Real, to_local};

/// Length of the policy vector.
pub const POLICY_OBS_LEN: usize = 128;
/// Number of surrounding vehicles observed.
pub const K_NEAREST: usize = 7;
const EGO_BLOCK: usize = 16;
const VEH_BLOCK: usize = 16;
const AHEAD: [Real; 6] = [3.0, 6.0, 10.0, 15.0, 20.0, 30.0];
const HORIZON: [Real; 5] = [0.5, 1.0, 1.5, 2.0, 3.0];
const POS_SCALE: Real = 30.0;

impl Env {
    /// Writes the policy vector of the current state into `out` (`POLICY_OBS_LEN` floats).
    pub fn write_policy_obs(&self, out: &mut [f32]) -> Result<(), SimError> {
        if out.len() != POLICY_OBS_LEN {
            return Err(SimError::BufferLength {
                what: "policy observation",
                expected: POLICY_OBS_LEN,
                got: out.len(),
            });
        }
        out.fill(0.0);
        let (c, h) = self.ego_pose();
        let local = |p: Point2| {
            let v = to_local(p - c, h);
            (
                (v.x / POS_SCALE).clamp(-3.0, 3.0),
                (v.y / POS_SCALE).clamp(-3.0, 3.0),
            )
        };
        let path = &self.paths[self.ego_path];
        out[0] = self.ego.v / 10.0;
        out[1] = self.ego.a / 3.0;
        out[2] = self.ego.steer / self.cfg.car.max_steer;
        out[3] = ((self.target_s() - self.ego_s) / 100.0).clamp(-1.0, 2.0);
        for (k, d) in AHEAD.iter().enumerate() {
            let (x, y) = local(path.point_at(self.ego_s + d));
            out[4 + 2 * k] = x;
            out[5 + 2 * k] = y;
        }
        // K nearest by distance: a fixed-size insertion list, no allocation.
        let mut best: [(Real, usize); K_NEAREST] = [(Real::INFINITY, usize::MAX); K_NEAREST];
        let n_npc = self.traffic.npcs.len();
        let mut offer = |d2: Real, idx: usize| {
            if d2 < best[K_NEAREST - 1].0 {
                let mut k = K_NEAREST - 1;
                while k > 0 && best[k - 1].0 > d2 {
                    best[k] = best[k - 1];
                    k -= 1;
                }
                best[k] = (d2, idx);
            }
        };
        for (i, n) in self.traffic.npcs.iter().enumerate() {
            if n.active {
                offer((self.npc_centre(n) - c).norm_squared(), i);
            }
        }
        for (j, o) in self.spec.map.obstacles.iter().enumerate() {
            offer((o.centre - c).norm_squared(), n_npc + j);
        }
        for (k, &(d2, idx)) in best.iter().enumerate() {
            if !d2.is_finite() {
                break;
            }
            let o = &mut out[EGO_BLOCK + k * VEH_BLOCK..EGO_BLOCK + (k + 1) * VEH_BLOCK];
            o[0] = 1.0;
            if idx < n_npc {
                let n = &self.traffic.npcs[idx];
                let p = &self.paths[n.path];
                let rel = self.npc_heading(n) - h;
                o[1] = n.v / 10.0;
                o[2] = rel.cos();
                o[3] = rel.sin();
                (o[4], o[5]) = local(self.npc_centre(n));
                for (t, dt) in HORIZON.iter().enumerate() {
                    (o[6 + 2 * t], o[7 + 2 * t]) = local(p.point_at(n.s + n.v * dt));
                }
            } else {
                let ob = &self.spec.map.obstacles[idx - n_npc];
                let rel = ob.heading - h;
                o[2] = rel.cos();
                o[3] = rel.sin();
                let pos = local(ob.centre);
                (o[4], o[5]) = pos;
                for t in 0..HORIZON.len() {
                    (o[6 + 2 * t], o[7 + 2 * t]) = pos;
                }
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::EnvConfig;
    use crate::tasks::Task;

    #[test]
    fn layout_and_ranges() {
        let mut env = Env::new(Task::FourWay, EnvConfig::default());
        env.reset(0, 5).unwrap();
        let mut o = vec![0.0f32; POLICY_OBS_LEN];
        env.write_policy_obs(&mut o).unwrap();
        assert!(o.iter().all(|x| x.is_finite() && x.abs() <= 3.0));
        // The route ahead is straight ahead at the start (x grows, y ~ 0).
        assert!(o[4] > 0.0 && o[14] > o[4] && o[5].abs() < 0.05);
        // Some vehicles are present, nearest first, absent slots all zero.
        let present: Vec<f32> = (0..K_NEAREST)
            .map(|k| o[EGO_BLOCK + k * VEH_BLOCK])
            .collect();
        assert!(present[0] == 1.0);
        let dist = |k: usize| {
            (o[EGO_BLOCK + k * VEH_BLOCK + 4].powi(2) + o[EGO_BLOCK + k * VEH_BLOCK + 5].powi(2))
                .sqrt()
        };
        let n = present.iter().filter(|p| **p == 1.0).count();
        for k in 1..n {
            assert!(
                dist(k) >= dist(k - 1) - 1e-5 || dist(k) >= 2.9,
                "sorted by distance"
            );
        }
        for k in n..K_NEAREST {
            assert!(
                o[EGO_BLOCK + k * VEH_BLOCK..EGO_BLOCK + (k + 1) * VEH_BLOCK]
                    .iter()
                    .all(|x| *x == 0.0)
            );
        }
        assert!(env.write_policy_obs(&mut [0.0; 3]).is_err());
    }
}
