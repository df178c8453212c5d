//! Discrete soft actor-critic (Christodoulou 2019) with a hand-written forward and backward.
//!
//! One gradient step on a batch `(s, a, r, d, s')`:
//! - target: `y = r + γ(1−d) · π(s')ᵀ [min_j Q̄_j(s') − α log π(s')]`, the expectation taken
//!   exactly over the three actions (time-limit truncation bootstraps, `d` is termination only);
//! - critics: `½ (Q_i(s,a) − y)²`, mean over the batch, for `i = 1, 2`;
//! - actor: mean over the batch of `π(s)ᵀ (α log π(s) − min_j Q_j(s))`, `Q` detached;
//! - optional temperature: `J(α) = α (H(π(s)) − H̄)` on `log α`, `H̄ = 0.98 · ln 3` by default;
//! - Adam on every online parameter, then `Q̄ ← Q̄ + τ (Q − Q̄)`, in one fused pass.
//!
//! Actor, critic and temperature losses are computed from the same forward pass and applied
//! together (as the original softlearning implementation does), which is what lets the first
//! layers of actor, Q1 and Q2 run as one `obs × 1536` product on `s`, and those of the actor
//! and both target critics as one product on `s'`. No gradient is formed for the input.

use crate::Rng;
use crate::compute::Compute;
use crate::config::{NUM_ACTIONS, SacConfig};
use crate::error::{Error, TrainError};
use crate::layout::{AgentLayout, NetOffsets, TensorSpec};
use crate::mlp::{TailBackward, backward_tail, bias_relu, forward_tail, relu_mask_col_sum};
use crate::replay::Batch;
use kernels::adam::{AdamCoef, Segment, adam_polyak, adam_scalar};
use kernels::linalg::{Mat, MatMut, Parallelism, matmul};

const A: usize = NUM_ACTIONS;

/// Scalars of one gradient step.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct UpdateStats {
    /// `½ mean (Q1(s,a) − y)²`.
    pub q1_loss: f32,
    /// `½ mean (Q2(s,a) − y)²`.
    pub q2_loss: f32,
    /// Actor loss.
    pub actor_loss: f32,
    /// Mean policy entropy on `s` (nats).
    pub entropy: f32,
    /// Temperature used in this step.
    pub alpha: f32,
    /// Mean of `Q1(s,a)`.
    pub mean_q: f32,
    /// Mean target `y`.
    pub mean_target: f32,
}

/// A named view of one tensor of the agent.
#[derive(Clone, Debug)]
pub struct NamedTensor<'a> {
    /// Name, e.g. `q1.l2.weight`.
    pub name: String,
    /// Shape (`[out, in]` for weights).
    pub shape: Vec<usize>,
    /// Row-major data.
    pub data: &'a [f32],
}

/// The temperature and its Adam state.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub(crate) struct Temperature {
    pub log_alpha: f32,
    pub m: f32,
    pub v: f32,
    pub grad: f32,
}

/// Preallocated activations and gradients for one batch size.
#[derive(Debug)]
struct Workspace {
    b: usize,
    /// `[b, 3h]` fused first-layer activations (on `s'` first, then reused on `s`).
    h1: Vec<f32>,
    /// `[3][b, h]` second-layer activations of the three networks.
    h2: Vec<f32>,
    /// `[3][b, 3]` outputs of the three networks.
    z3: Vec<f32>,
    /// `[3][b, 3]` gradients w.r.t. the outputs.
    dz3: Vec<f32>,
    /// `[b, h]` scratch for the layer-2 gradient.
    dh2: Vec<f32>,
    /// `[b, 3h]` fused first-layer gradient.
    dh1: Vec<f32>,
    /// `[b]` critic targets.
    y: Vec<f32>,
}

impl Workspace {
    fn new(b: usize, h: usize) -> Self {
        Self {
            b,
            h1: vec![0.0; b * 3 * h],
            h2: vec![0.0; 3 * b * h],
            z3: vec![0.0; 3 * b * A],
            dz3: vec![0.0; 3 * b * A],
            dh2: vec![0.0; b * h],
            dh1: vec![0.0; b * 3 * h],
            y: vec![0.0; b],
        }
    }
}

/// Everything the update mutates (kept apart from the thread pool it runs in).
#[derive(Debug)]
struct Core {
    cfg: SacConfig,
    layout: AgentLayout,
    /// Online networks then target critics (see `layout`).
    params: Vec<f32>,
    /// Gradients of the online networks (same offsets as `params`).
    grads: Vec<f32>,
    adam_m: Vec<f32>,
    adam_v: Vec<f32>,
    adam_t: u64,
    segments: Vec<Segment>,
    temp: Temperature,
    target_entropy: f32,
    ws: Workspace,
    updates: u64,
}

/// Numerically stable log-softmax of three logits.
#[inline]
fn log_softmax3(z: &[f32]) -> [f32; A] {
    let mx = z[0].max(z[1]).max(z[2]);
    let s = (z[0] - mx).exp() + (z[1] - mx).exp() + (z[2] - mx).exp();
    let ls = s.ln();
    [(z[0] - mx) - ls, (z[1] - mx) - ls, (z[2] - mx) - ls]
}

/// Runs the fused first layer of three networks: `h1 = relu(x · W1ᵀ + b1)`.
fn fused_first_layer(
    params: &[f32],
    l: &AgentLayout,
    w1_start: usize,
    nets: [&NetOffsets; 3],
    x: &[f32],
    h1: &mut [f32],
    par: Parallelism,
) {
    let (d, h) = (l.obs, l.hidden);
    let b = x.len() / d;
    let w1 = Mat::rows(&params[w1_start..w1_start + 3 * h * d], 3 * h, d).t();
    matmul(
        MatMut::rows(h1, b, 3 * h),
        Mat::rows(x, b, d),
        w1,
        false,
        par,
    );
    for (k, n) in nets.iter().enumerate() {
        bias_relu(h1, 3 * h, k * h, &params[n.b1..n.b1 + h]);
    }
}

/// Runs layers 2 and 3 of three networks on their blocks of the fused activations.
fn forward_tails(
    params: &[f32],
    l: &AgentLayout,
    nets: [&NetOffsets; 3],
    ws: &mut Workspace,
    par: Parallelism,
) {
    let (h, b) = (l.hidden, ws.b);
    let h1 = Mat::rows(&ws.h1, b, 3 * h);
    for (k, (h2, z3)) in ws
        .h2
        .chunks_exact_mut(b * h)
        .zip(ws.z3.chunks_exact_mut(b * A))
        .enumerate()
    {
        forward_tail(params, nets[k], h, h1.cols(k * h, h), h2, z3, par);
    }
}

impl Core {
    fn alpha(&self) -> f32 {
        if self.cfg.auto_alpha {
            self.temp.log_alpha.exp()
        } else {
            self.cfg.alpha
        }
    }

    fn compute_gradients(
        &mut self,
        batch: &Batch,
        par: Parallelism,
    ) -> Result<UpdateStats, TrainError> {
        let l = &self.layout;
        let (h, d, b) = (l.hidden, l.obs, self.ws.b);
        if batch.size() != b || batch.obs_dim() != d {
            return Err(TrainError::BatchShape {
                batch: batch.size(),
                obs: batch.obs_dim(),
                max_batch: b,
                agent_obs: d,
            });
        }
        let alpha = self.alpha();
        let gamma = self.cfg.gamma;
        let inv_b = 1.0 / b as f32;
        let p = &self.params;
        let ws = &mut self.ws;

        // Target on s': fused [A | Q̄1 | Q̄2].
        let next_nets = [&l.actor, &l.tq1, &l.tq2];
        fused_first_layer(
            p,
            l,
            l.fused_next(),
            next_nets,
            &batch.next_obs,
            &mut ws.h1,
            par,
        );
        forward_tails(p, l, next_nets, ws, par);
        let (logits, rest) = ws.z3.split_at(b * A);
        let (tq1, tq2) = rest.split_at(b * A);
        let mut mean_target = 0.0f32;
        for r in 0..b {
            let row = r * A..(r + 1) * A;
            let logp = log_softmax3(&logits[row.clone()]);
            let (q1, q2) = (&tq1[row.clone()], &tq2[row]);
            let mut v = 0.0f32;
            for j in 0..A {
                v += logp[j].exp() * (q1[j].min(q2[j]) - alpha * logp[j]);
            }
            let not_done = if batch.done[r] { 0.0 } else { 1.0 };
            ws.y[r] = batch.reward[r] + gamma * not_done * v;
            mean_target += ws.y[r];
        }

        // Online on s: fused [Q1 | Q2 | A].
        let nets = [&l.q1, &l.q2, &l.actor];
        fused_first_layer(p, l, l.fused_s(), nets, &batch.obs, &mut ws.h1, par);
        forward_tails(p, l, nets, ws, par);

        // Losses and output gradients.
        let (q1, rest) = ws.z3.split_at(b * A);
        let (q2, logits) = rest.split_at(b * A);
        let (dq1, rest) = ws.dz3.split_at_mut(b * A);
        let (dq2, dlogits) = rest.split_at_mut(b * A);
        let (mut q1_loss, mut q2_loss, mut actor_loss, mut entropy, mut mean_q) =
            (0.0f32, 0.0f32, 0.0f32, 0.0f32, 0.0f32);
        for r in 0..b {
            let row = r * A..(r + 1) * A;
            let a = usize::from(batch.action[r]).min(A - 1);
            let (q1r, q2r) = (&q1[row.clone()], &q2[row.clone()]);
            let (e1, e2) = (q1r[a] - ws.y[r], q2r[a] - ws.y[r]);
            q1_loss += 0.5 * e1 * e1;
            q2_loss += 0.5 * e2 * e2;
            mean_q += q1r[a];
            dq1[row.clone()].fill(0.0);
            dq2[row.clone()].fill(0.0);
            dq1[r * A + a] = e1 * inv_b;
            dq2[r * A + a] = e2 * inv_b;

            let logp = log_softmax3(&logits[row.clone()]);
            let mut g = [0.0f32; A];
            let mut pi = [0.0f32; A];
            let mut f = 0.0f32;
            for j in 0..A {
                pi[j] = logp[j].exp();
                g[j] = alpha * logp[j] - q1r[j].min(q2r[j]);
                f += pi[j] * g[j];
                entropy -= pi[j] * logp[j];
            }
            actor_loss += f;
            for j in 0..A {
                dlogits[r * A + j] = pi[j] * (g[j] - f) * inv_b;
            }
        }
        let stats = UpdateStats {
            q1_loss: q1_loss * inv_b,
            q2_loss: q2_loss * inv_b,
            actor_loss: actor_loss * inv_b,
            entropy: entropy * inv_b,
            alpha,
            mean_q: mean_q * inv_b,
            mean_target: mean_target * inv_b,
        };
        let critic = stats.q1_loss + stats.q2_loss;
        if !critic.is_finite() {
            return Err(TrainError::NonFiniteLoss {
                loss: "critic",
                value: critic,
                update: self.updates,
            });
        }
        if !stats.actor_loss.is_finite() {
            return Err(TrainError::NonFiniteLoss {
                loss: "actor",
                value: stats.actor_loss,
                update: self.updates,
            });
        }
        self.temp.grad = if self.cfg.auto_alpha {
            alpha * (stats.entropy - self.target_entropy)
        } else {
            0.0
        };
        if !self.temp.grad.is_finite() {
            return Err(TrainError::NonFiniteLoss {
                loss: "alpha",
                value: self.temp.grad,
                update: self.updates,
            });
        }

        // Backward through layers 3 and 2 of each network, into the fused dh1.
        let g = &mut self.grads;
        let h1 = Mat::rows(&ws.h1, b, 3 * h);
        for (k, net) in nets.iter().enumerate() {
            let bw = TailBackward {
                h1: h1.cols(k * h, h),
                h2: &ws.h2[k * b * h..(k + 1) * b * h],
                dz3: &ws.dz3[k * b * A..(k + 1) * b * A],
                dh2: &mut ws.dh2,
                dh1: &mut ws.dh1,
                ld: 3 * h,
                block: k * h,
            };
            backward_tail(p, g, net, h, bw, par);
        }
        for (k, net) in nets.iter().enumerate() {
            relu_mask_col_sum(
                &mut ws.dh1,
                &ws.h1,
                3 * h,
                k * h,
                &mut g[net.b1..net.b1 + h],
            );
        }
        // Fused first-layer weight gradient: dW1[3h, d] = dh1ᵀ · x. No input gradient.
        let w1 = l.fused_s();
        matmul(
            MatMut::rows(&mut g[w1..w1 + 3 * h * d], 3 * h, d),
            Mat::rows(&ws.dh1, b, 3 * h).t(),
            Mat::rows(&batch.obs, b, d),
            false,
            par,
        );
        Ok(stats)
    }

    fn apply_gradients(&mut self, threads: usize) {
        self.adam_t += 1;
        let c = &self.cfg;
        let coef = AdamCoef::new(c.lr, c.beta1, c.beta2, c.adam_eps, c.tau, self.adam_t);
        let (online, target) = self.params.split_at_mut(self.layout.online_len);
        adam_polyak(
            online,
            target,
            &self.grads,
            &mut self.adam_m,
            &mut self.adam_v,
            &self.segments,
            &coef,
            threads,
        );
        if c.auto_alpha {
            let t = &mut self.temp;
            adam_scalar(&mut t.log_alpha, t.grad, &mut t.m, &mut t.v, &coef);
        }
        self.updates += 1;
    }
}

/// The discrete SAC agent: actor, twin critics, target critics, Adam state and the
/// preallocated work buffers of one batch size. A second agent (e.g. LNT's reset agent) is a
/// second value built from its own config.
#[derive(Debug)]
pub struct SacAgent {
    core: Core,
    compute: Compute,
}

impl SacAgent {
    /// Builds and initialises an agent (PyTorch's default `Linear` initialisation,
    /// `U(±1/√fan_in)`, seeded by `cfg.init_seed`; target critics start as copies).
    pub fn new(cfg: &SacConfig) -> Result<Self, Error> {
        cfg.validate("sac")?;
        let n = &cfg.net;
        let layout = AgentLayout::new(n);
        let mut params = vec![0.0f32; layout.total_len];
        let mut rng = Rng::new(cfg.init_seed);
        for t in layout.online_tensors() {
            let fan_in = *t.shape.last().unwrap_or(&1);
            // Biases take the fan-in of their layer's weight.
            let fan_in = if t.shape.len() == 1 {
                if t.name.ends_with("l1.bias") {
                    n.obs_dim
                } else {
                    n.hidden
                }
            } else {
                fan_in
            };
            let bound = 1.0 / (fan_in as f32).sqrt();
            for x in &mut params[t.offset..t.offset + t.len()] {
                *x = rng.uniform(-bound, bound);
            }
        }
        for (on, tg, len) in layout.polyak_ranges() {
            params.copy_within(on..on + len, tg);
        }
        let segments = segments(&layout);
        let core = Core {
            cfg: cfg.clone(),
            grads: vec![0.0; layout.online_len],
            adam_m: vec![0.0; layout.online_len],
            adam_v: vec![0.0; layout.online_len],
            adam_t: 0,
            segments,
            temp: Temperature {
                log_alpha: cfg.alpha.ln(),
                m: 0.0,
                v: 0.0,
                grad: 0.0,
            },
            target_entropy: cfg.target_entropy_scale * (A as f32).ln(),
            ws: Workspace::new(cfg.batch_size, n.hidden),
            updates: 0,
            layout,
            params,
        };
        Ok(Self {
            core,
            compute: Compute::new(cfg.threads)?,
        })
    }

    /// One gradient step: gradients, then Adam and the Polyak update. On a non-finite loss
    /// nothing is changed and the error says which loss.
    pub fn update(&mut self, batch: &Batch) -> Result<UpdateStats, TrainError> {
        let (core, par, threads) = (&mut self.core, self.compute.par(), self.compute.threads());
        self.compute.install(|| {
            let stats = core.compute_gradients(batch, par)?;
            core.apply_gradients(threads);
            Ok(stats)
        })
    }

    /// Computes the losses and gradients of one step without applying them (for checks;
    /// read them with [`SacAgent::named_gradients`]).
    pub fn compute_gradients(&mut self, batch: &Batch) -> Result<UpdateStats, TrainError> {
        let (core, par) = (&mut self.core, self.compute.par());
        self.compute.install(|| core.compute_gradients(batch, par))
    }

    /// Gradient steps taken.
    pub fn updates(&self) -> u64 {
        self.core.updates
    }

    /// Current temperature.
    pub fn alpha(&self) -> f32 {
        self.core.alpha()
    }

    /// The configuration it was built with.
    pub fn config(&self) -> &SacConfig {
        &self.core.cfg
    }

    /// Worker threads of the update.
    pub fn threads(&self) -> usize {
        self.compute.threads()
    }

    fn named<'a>(&self, specs: Vec<TensorSpec>, data: &'a [f32]) -> Vec<NamedTensor<'a>> {
        specs
            .into_iter()
            .map(|t| NamedTensor {
                data: &data[t.offset..t.offset + t.len()],
                name: t.name,
                shape: t.shape,
            })
            .collect()
    }

    /// Every parameter tensor: `actor.*`, `q1.*`, `q2.*`, `q1-target.*`, `q2-target.*`.
    pub fn named_parameters(&self) -> Vec<NamedTensor<'_>> {
        let l = &self.core.layout;
        let mut v = self.named(l.online_tensors(), &self.core.params);
        v.extend(self.named(l.target_tensors(), &self.core.params));
        v
    }

    /// Gradients of the last computed step for the online tensors (same names).
    pub fn named_gradients(&self) -> Vec<NamedTensor<'_>> {
        self.named(self.core.layout.online_tensors(), &self.core.grads)
    }

    pub(crate) fn layout(&self) -> &AgentLayout {
        &self.core.layout
    }

    /// Flat state for checkpoints: (params, adam m, adam v, adam t, temperature, updates).
    pub(crate) fn state(&self) -> AgentState<'_> {
        let c = &self.core;
        AgentState {
            params: &c.params,
            adam_m: &c.adam_m,
            adam_v: &c.adam_v,
            adam_t: c.adam_t,
            temp: c.temp,
            updates: c.updates,
        }
    }

    /// Mutable flat state for restoring a checkpoint.
    pub(crate) fn state_mut(&mut self) -> AgentStateMut<'_> {
        let c = &mut self.core;
        AgentStateMut {
            params: &mut c.params,
            adam_m: &mut c.adam_m,
            adam_v: &mut c.adam_v,
            adam_t: &mut c.adam_t,
            temp: &mut c.temp,
            updates: &mut c.updates,
        }
    }
}

/// Read view of the agent's persistent state.
#[derive(Debug)]
pub(crate) struct AgentState<'a> {
    pub params: &'a [f32],
    pub adam_m: &'a [f32],
    pub adam_v: &'a [f32],
    pub adam_t: u64,
    pub temp: Temperature,
    pub updates: u64,
}

/// Write view of the agent's persistent state.
#[derive(Debug)]
pub(crate) struct AgentStateMut<'a> {
    pub params: &'a mut [f32],
    pub adam_m: &'a mut [f32],
    pub adam_v: &'a mut [f32],
    pub adam_t: &'a mut u64,
    pub temp: &'a mut Temperature,
    pub updates: &'a mut u64,
}

/// Adam segments over the online vector, with their Polyak partners in the target vector.
fn segments(l: &AgentLayout) -> Vec<Segment> {
    let [(rest_on, rest_tg, rest_len), (w1_on, w1_tg, w1_len)] = l.polyak_ranges();
    let on = l.online_len;
    vec![
        Segment {
            start: rest_on,
            len: rest_len,
            target: Some(rest_tg - on),
        },
        Segment {
            start: rest_on + rest_len,
            len: l.rest,
            target: None,
        },
        Segment {
            start: w1_on,
            len: w1_len,
            target: Some(w1_tg - on),
        },
        Segment {
            start: w1_on + w1_len,
            len: l.w1_len,
            target: None,
        },
    ]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::NetConfig;

    #[test]
    fn segments_cover_online_vector_once() {
        let l = AgentLayout::new(&NetConfig {
            obs_dim: 6,
            hidden: 5,
        });
        let s = segments(&l);
        let mut pos = 0;
        for seg in &s {
            assert_eq!(seg.start, pos);
            pos += seg.len;
        }
        assert_eq!(pos, l.online_len);
    }

    #[test]
    fn log_softmax_is_normalised_and_stable() {
        let lp = log_softmax3(&[1000.0, 999.0, -1000.0]);
        let s: f32 = lp.iter().map(|x| x.exp()).sum();
        assert!((s - 1.0).abs() < 1e-6);
        assert!(lp.iter().all(|x| x.is_finite() || *x == f32::NEG_INFINITY));
    }

    #[test]
    fn targets_start_equal_and_move_by_tau() -> Result<(), Error> {
        let cfg = SacConfig {
            net: NetConfig {
                obs_dim: 4,
                hidden: 8,
            },
            batch_size: 4,
            threads: 1,
            ..SacConfig::default()
        };
        let mut agent = SacAgent::new(&cfg)?;
        let get = |a: &SacAgent, n: &str| -> Vec<f32> {
            a.named_parameters()
                .into_iter()
                .find(|t| t.name == n)
                .map(|t| t.data.to_vec())
                .unwrap_or_default()
        };
        assert_eq!(
            get(&agent, "q1.l2.weight"),
            get(&agent, "q1-target.l2.weight")
        );
        assert_eq!(
            get(&agent, "q2.l1.weight"),
            get(&agent, "q2-target.l1.weight")
        );
        let mut b = Batch::new(4, 4, 0);
        for (i, x) in b.obs.iter_mut().enumerate() {
            *x = (i as f32).sin();
        }
        b.reward.fill(1.0);
        let q_before = get(&agent, "q1.l3.bias");
        let t_before = get(&agent, "q1-target.l3.bias");
        agent.update(&b)?;
        let q_after = get(&agent, "q1.l3.bias");
        let t_after = get(&agent, "q1-target.l3.bias");
        for j in 0..3 {
            let want = t_before[j] + 0.005 * (q_after[j] - t_before[j]);
            assert!((t_after[j] - want).abs() < 1e-7);
        }
        // All actions in the batch are 0, so only that output's bias moves.
        assert_ne!(q_before[0], q_after[0]);
        assert_eq!(q_before[1..], q_after[1..]);
        // The actor has no target: its tensors never appear twice.
        assert!(
            agent
                .named_parameters()
                .iter()
                .all(|t| !t.name.starts_with("actor-target"))
        );
        Ok(())
    }
}
