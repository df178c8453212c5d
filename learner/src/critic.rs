//! `InferenceCritic`: a forward-only copy of an agent's two online critics, imported from a
//! critic blob ([`crate::SacAgent::export_critics`]). Batch 1, no allocation after
//! construction, the same kernels as [`InferencePolicy`]. LNT's actor reads its reset
//! agent's `Q(s, a)` through it.

use crate::blob::check_blob;
use crate::config::NUM_ACTIONS;
use crate::error::{BlobError, Error, LayoutId};
use crate::layout::{critic_id, policy_len};
use crate::policy::InferencePolicy;

/// Forward-only `Q1` and `Q2`.
#[derive(Clone, Debug)]
pub struct InferenceCritic {
    q1: InferencePolicy,
    q2: InferencePolicy,
    id: LayoutId,
    len: usize,
    version: u64,
}

impl InferenceCritic {
    /// A zero critic pair of this shape (every Q is 0 until a blob is loaded).
    pub fn new(obs: usize, hidden: usize) -> Self {
        Self {
            q1: InferencePolicy::new(obs, hidden),
            q2: InferencePolicy::new(obs, hidden),
            id: critic_id(obs, hidden),
            len: policy_len(obs, hidden),
            version: 0,
        }
    }

    /// A critic pair of this shape loaded from `blob`.
    pub fn from_blob(obs: usize, hidden: usize, blob: &[u8]) -> Result<Self, BlobError> {
        let mut c = Self::new(obs, hidden);
        c.load_blob(blob)?;
        Ok(c)
    }

    /// Replaces the weights with those of `blob` (refused, and the old weights kept, if its
    /// layout hash or length does not match). Returns the blob's version.
    pub fn load_blob(&mut self, blob: &[u8]) -> Result<u64, BlobError> {
        let (header, payload) = check_blob(blob, &self.id, 2 * self.len)?;
        let (a, b) = payload.split_at(4 * self.len);
        self.q1.load_payload(a);
        self.q2.load_payload(b);
        self.version = header.version;
        Ok(header.version)
    }

    /// Version of the loaded blob (0 before any).
    pub fn version(&self) -> u64 {
        self.version
    }

    /// `min(Q1(s, ·), Q2(s, ·))` for the three actions (the clipped double-Q estimate the
    /// SAC update itself uses for the actor and the targets).
    pub fn q_values(&mut self, obs: &[f32]) -> Result<[f32; NUM_ACTIONS], Error> {
        let a = self.q1.outputs(obs)?;
        let b = self.q2.outputs(obs)?;
        Ok([a[0].min(b[0]), a[1].min(b[1]), a[2].min(b[2])])
    }

    /// `min(Q1(s, a), Q2(s, a))`.
    pub fn q(&mut self, obs: &[f32], action: usize) -> Result<f32, Error> {
        if action >= NUM_ACTIONS {
            return Err(Error::Config(format!(
                "action {action} out of range (there are {NUM_ACTIONS})"
            )));
        }
        Ok(self.q_values(obs)?[action])
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::{NetConfig, SacConfig};
    use crate::replay::Batch;
    use crate::sac::SacAgent;

    /// Naive reference forward of one named network of the agent.
    fn reference(agent: &SacAgent, net: &str, x: &[f32]) -> Vec<f32> {
        let p = agent.named_parameters();
        let get = |n: &str| {
            p.iter()
                .find(|t| t.name == format!("{net}.{n}"))
                .map(|t| (t.data.to_vec(), t.shape.clone()))
                .unwrap_or_default()
        };
        let layer = |x: &[f32], w: &str, b: &str, relu: bool| {
            let ((w, shape), (b, _)) = (get(w), get(b));
            (0..shape[0])
                .map(|o| {
                    let v = b[o]
                        + (0..shape[1])
                            .map(|i| w[o * shape[1] + i] * x[i])
                            .sum::<f32>();
                    if relu { v.max(0.0) } else { v }
                })
                .collect::<Vec<f32>>()
        };
        let h1 = layer(x, "l1.weight", "l1.bias", true);
        let h2 = layer(&h1, "l2.weight", "l2.bias", true);
        layer(&h2, "l3.weight", "l3.bias", false)
    }

    #[test]
    fn matches_the_agents_critics_and_refuses_other_layouts() -> Result<(), Error> {
        let cfg = SacConfig {
            net: NetConfig {
                obs_dim: 5,
                hidden: 8,
            },
            batch_size: 4,
            threads: 1,
            ..SacConfig::default()
        };
        let mut agent = SacAgent::new(&cfg)?;
        // A few updates so Q1 and Q2 differ from their initialisation.
        let mut b = Batch::new(4, 5, 0);
        for (i, x) in b.obs.iter_mut().enumerate() {
            *x = (i as f32 * 0.7).sin();
        }
        b.reward.fill(1.0);
        for _ in 0..3 {
            agent.update(&b)?;
        }
        let mut blob = Vec::new();
        agent.export_critics(9, &mut blob);
        let mut critic = InferenceCritic::from_blob(5, 8, &blob)?;
        assert_eq!(critic.version(), 9);
        let x = [0.3f32, -0.2, 0.9, 0.0, -1.1];
        let (r1, r2) = (reference(&agent, "q1", &x), reference(&agent, "q2", &x));
        let q = critic.q_values(&x)?;
        for a in 0..NUM_ACTIONS {
            let want = r1[a].min(r2[a]);
            assert!((q[a] - want).abs() < 1e-5, "{a}: {} vs {want}", q[a]);
            assert_eq!(critic.q(&x, a)?, q[a]);
        }
        assert!(critic.q(&x, 3).is_err());
        assert!(critic.q_values(&x[..4]).is_err());
        // A policy blob is not a critic blob, nor is a critic of another shape.
        let mut policy = Vec::new();
        agent.export_policy(1, &mut policy);
        assert!(matches!(
            critic.load_blob(&policy),
            Err(BlobError::LayoutMismatch { .. })
        ));
        assert!(InferenceCritic::from_blob(5, 9, &blob).is_err());
        assert_eq!(critic.version(), 9, "old weights kept");
        Ok(())
    }
}
