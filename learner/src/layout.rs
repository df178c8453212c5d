//! Where every parameter lives in the agent's one flat `f32` buffer, and the layout hashes.
//!
//! Each network is `obs -> hidden -> hidden -> 3` with weights stored output-major
//! (`[out, in]`, as PyTorch and candle do). A network's parameters are split into its first
//! layer weight `W1` and the rest (`b1, W2, b2, W3, b3`). The buffer is
//!
//! ```text
//! online: [Q1.rest | Q2.rest | A.rest | Q1.W1 | Q2.W1 | A.W1]  target: [Q̄1.W1 | Q̄2.W1 | Q̄1.rest | Q̄2.rest]
//! ```
//!
//! so that `Q1.W1 | Q2.W1 | A.W1` (the fused first layer on `s`) and `A.W1 | Q̄1.W1 | Q̄2.W1`
//! (the fused first layer on `s'`) are each one contiguous `[3·hidden, obs]` matrix, the online
//! part is one flat vector for Adam, and the critics map onto their targets as two contiguous
//! ranges for the Polyak update.

use crate::config::{NUM_ACTIONS, NetConfig};
use crate::error::LayoutId;

/// FNV-1a, 64 bit (the workspace's one implementation, `proto`'s).
pub(crate) use proto::layout_hash::fnv1a as fnv1a64;

/// Absolute offsets of one network's tensors in the flat buffer.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct NetOffsets {
    pub w1: usize,
    pub b1: usize,
    pub w2: usize,
    pub b2: usize,
    pub w3: usize,
    pub b3: usize,
}

/// One named tensor of the layout.
#[derive(Clone, Debug, PartialEq, Eq)]
pub(crate) struct TensorSpec {
    pub name: String,
    pub offset: usize,
    pub shape: Vec<usize>,
}

impl TensorSpec {
    pub fn len(&self) -> usize {
        self.shape.iter().product()
    }
}

/// The layout of all five networks (actor, two critics, two target critics).
#[derive(Clone, Debug, PartialEq, Eq)]
pub(crate) struct AgentLayout {
    pub obs: usize,
    pub hidden: usize,
    /// Length of `b1, W2, b2, W3, b3` of one network.
    pub rest: usize,
    /// Length of `W1` of one network.
    pub w1_len: usize,
    pub online_len: usize,
    pub total_len: usize,
    pub q1: NetOffsets,
    pub q2: NetOffsets,
    pub actor: NetOffsets,
    pub tq1: NetOffsets,
    pub tq2: NetOffsets,
    /// Layout identity of the exported policy (cached: computing it allocates).
    pub policy: LayoutId,
    /// Layout identity of the exported critic pair (cached likewise).
    pub critic: LayoutId,
}

impl AgentLayout {
    pub fn new(net: &NetConfig) -> Self {
        let (d, h, a) = (net.obs_dim, net.hidden, NUM_ACTIONS);
        let rest = h + h * h + h + a * h + a;
        let w1_len = h * d;
        let net_at = |rest_base: usize, w1: usize| NetOffsets {
            w1,
            b1: rest_base,
            w2: rest_base + h,
            b2: rest_base + h + h * h,
            w3: rest_base + 2 * h + h * h,
            b3: rest_base + 2 * h + h * h + a * h,
        };
        let online_len = 3 * (rest + w1_len);
        let w1_base = 3 * rest;
        let q1 = net_at(0, w1_base);
        let q2 = net_at(rest, w1_base + w1_len);
        let actor = net_at(2 * rest, w1_base + 2 * w1_len);
        let t = online_len;
        let tq1 = net_at(t + 2 * w1_len, t);
        let tq2 = net_at(t + 2 * w1_len + rest, t + w1_len);
        Self {
            obs: d,
            hidden: h,
            rest,
            w1_len,
            online_len,
            total_len: online_len + 2 * (rest + w1_len),
            q1,
            q2,
            actor,
            tq1,
            tq2,
            policy: policy_id(d, h),
            critic: critic_id(d, h),
        }
    }

    /// Start of the fused `[Q1 | Q2 | A]` first-layer matrix (applied to `s`).
    pub fn fused_s(&self) -> usize {
        self.q1.w1
    }

    /// Start of the fused `[A | Q̄1 | Q̄2]` first-layer matrix (applied to `s'`).
    pub fn fused_next(&self) -> usize {
        self.actor.w1
    }

    /// Pairs `(online_start, target_start, len)` that the Polyak update blends.
    pub fn polyak_ranges(&self) -> [(usize, usize, usize); 2] {
        [
            (self.q1.b1, self.tq1.b1, 2 * self.rest),
            (self.q1.w1, self.tq1.w1, 2 * self.w1_len),
        ]
    }

    /// Named tensors of one network.
    pub fn net_tensors(&self, prefix: &str, n: &NetOffsets) -> Vec<TensorSpec> {
        let (d, h, a) = (self.obs, self.hidden, NUM_ACTIONS);
        let spec = |s: &str, offset: usize, shape: Vec<usize>| TensorSpec {
            name: format!("{prefix}.{s}"),
            offset,
            shape,
        };
        vec![
            spec("l1.weight", n.w1, vec![h, d]),
            spec("l1.bias", n.b1, vec![h]),
            spec("l2.weight", n.w2, vec![h, h]),
            spec("l2.bias", n.b2, vec![h]),
            spec("l3.weight", n.w3, vec![a, h]),
            spec("l3.bias", n.b3, vec![a]),
        ]
    }

    /// Named tensors of the online networks (these also name the gradient and Adam states).
    pub fn online_tensors(&self) -> Vec<TensorSpec> {
        let mut v = self.net_tensors("actor", &self.actor);
        v.extend(self.net_tensors("q1", &self.q1));
        v.extend(self.net_tensors("q2", &self.q2));
        v
    }

    /// Named tensors of the target critics.
    pub fn target_tensors(&self) -> Vec<TensorSpec> {
        let mut v = self.net_tensors("q1-target", &self.tq1);
        v.extend(self.net_tensors("q2-target", &self.tq2));
        v
    }

    /// Layout identity of the whole agent (checkpoints).
    pub fn agent_id(&self) -> LayoutId {
        let desc = format!(
            "sac-discrete v1: obs={} hidden={}x2 actions={} nets=actor,q1,q2,q1-target,q2-target relu out-major f32",
            self.obs, self.hidden, NUM_ACTIONS
        );
        LayoutId {
            hash: fnv1a64(desc.as_bytes()),
            desc,
        }
    }
}

/// Layout identity of an exported policy (weight blobs).
pub(crate) fn policy_id(obs: usize, hidden: usize) -> LayoutId {
    let desc = format!(
        "policy-mlp v1: obs={obs} hidden={hidden}x2 actions={NUM_ACTIONS} relu softmax \
         order=l1.weight[h,obs],l1.bias,l2.weight[h,h],l2.bias,l3.weight[a,h],l3.bias f32-le"
    );
    LayoutId {
        hash: fnv1a64(desc.as_bytes()),
        desc,
    }
}

/// Layout identity of an exported critic pair (`q1` then `q2`, each in the policy's order).
pub(crate) fn critic_id(obs: usize, hidden: usize) -> LayoutId {
    let desc = format!(
        "critic-mlp-pair v1: obs={obs} hidden={hidden}x2 actions={NUM_ACTIONS} relu linear \
         nets=q1,q2 order=l1.weight[h,obs],l1.bias,l2.weight[h,h],l2.bias,l3.weight[a,h],l3.bias f32-le"
    );
    LayoutId {
        hash: fnv1a64(desc.as_bytes()),
        desc,
    }
}

/// Parameter count of one policy network.
pub(crate) fn policy_len(obs: usize, hidden: usize) -> usize {
    hidden * obs + hidden + hidden * hidden + hidden + NUM_ACTIONS * hidden + NUM_ACTIONS
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tensors_tile_the_buffer_exactly() {
        let l = AgentLayout::new(&NetConfig {
            obs_dim: 5,
            hidden: 7,
        });
        let mut covered = vec![0u8; l.total_len];
        for t in l.online_tensors().iter().chain(l.target_tensors().iter()) {
            for c in &mut covered[t.offset..t.offset + t.len()] {
                *c += 1;
            }
        }
        assert!(covered.iter().all(|&c| c == 1));
        assert!(
            l.online_tensors()
                .iter()
                .all(|t| t.offset + t.len() <= l.online_len)
        );
        // Fused first layers are contiguous.
        assert_eq!(l.q2.w1, l.q1.w1 + l.w1_len);
        assert_eq!(l.actor.w1, l.q2.w1 + l.w1_len);
        assert_eq!(l.tq1.w1, l.actor.w1 + l.w1_len);
        assert_eq!(l.tq2.w1, l.tq1.w1 + l.w1_len);
        // Polyak ranges map each critic tensor onto its target.
        for (on, tg, len) in l.polyak_ranges() {
            assert!(on + len <= l.online_len && tg + len <= l.total_len);
        }
        assert_eq!(l.tq1.w2 - l.tq1.b1, l.q1.w2 - l.q1.b1);
        assert_eq!(l.tq2.b3 - l.tq1.b1, l.q2.b3 - l.q1.b1);
        assert_eq!(policy_len(5, 7), l.rest + l.w1_len);
    }

    #[test]
    fn hashes_differ_by_shape() {
        assert_ne!(policy_id(128, 512).hash, policy_id(64, 512).hash);
        assert_ne!(policy_id(128, 512).hash, critic_id(128, 512).hash);
        assert_eq!(fnv1a64(b""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(fnv1a64(b"a"), 0xaf63_dc4c_8601_ec8c);
    }
}
