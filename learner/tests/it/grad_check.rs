//! The hand-written SAC gradients (critics and actor, every parameter) against candle
//! autograd in f64 on random inputs, and the exported policy against a candle forward.

use std::collections::HashMap;

use candle_core::{DType, Device, Tensor, Var};
use learner::{Batch, InferencePolicy, NetConfig, Rng, SacAgent, SacConfig};

type R<T> = Result<T, Box<dyn std::error::Error>>;

fn random_batch(b: usize, d: usize, seed: u64) -> Batch {
    let mut rng = Rng::new(seed);
    let mut batch = Batch::new(b, d, 0);
    batch
        .obs
        .iter_mut()
        .for_each(|x| *x = rng.uniform(-1.0, 1.0));
    batch
        .next_obs
        .iter_mut()
        .for_each(|x| *x = rng.uniform(-1.0, 1.0));
    for i in 0..b {
        batch.action[i] = rng.below(3) as u8;
        batch.reward[i] = rng.uniform(-2.0, 2.0);
        batch.done[i] = rng.below(4) == 0;
        batch.truncated[i] = !batch.done[i] && rng.below(4) == 0;
    }
    batch
}

struct Reference {
    vars: HashMap<String, Var>,
    consts: HashMap<String, Tensor>,
}

impl Reference {
    fn new(agent: &SacAgent) -> R<Self> {
        let (mut vars, mut consts) = (HashMap::new(), HashMap::new());
        for t in agent.named_parameters() {
            let data: Vec<f64> = t.data.iter().map(|&x| f64::from(x)).collect();
            let tensor = Tensor::from_vec(data, t.shape.as_slice(), &Device::Cpu)?;
            if t.name.contains("target") {
                consts.insert(t.name, tensor);
            } else {
                vars.insert(t.name, Var::from_tensor(&tensor)?);
            }
        }
        Ok(Self { vars, consts })
    }

    fn p(&self, name: &str, detach: bool) -> R<Tensor> {
        if let Some(v) = self.vars.get(name) {
            return Ok(if detach {
                v.as_tensor().detach()
            } else {
                v.as_tensor().clone()
            });
        }
        self.consts
            .get(name)
            .cloned()
            .ok_or_else(|| format!("no tensor {name}").into())
    }

    fn mlp(&self, net: &str, x: &Tensor, detach: bool) -> R<Tensor> {
        let mut h = x.clone();
        for (i, layer) in ["l1", "l2", "l3"].iter().enumerate() {
            let w = self.p(&format!("{net}.{layer}.weight"), detach)?;
            let b = self.p(&format!("{net}.{layer}.bias"), detach)?;
            h = h.matmul(&w.t()?)?.broadcast_add(&b)?;
            if i < 2 {
                h = h.relu()?;
            }
        }
        Ok(h)
    }
}

fn f64_tensor(v: &[f32], shape: &[usize]) -> R<Tensor> {
    let data: Vec<f64> = v.iter().map(|&x| f64::from(x)).collect();
    Ok(Tensor::from_vec(data, shape, &Device::Cpu)?)
}

/// Guards the hand-written backward: a wrong stride, mask or fused block shows up here.
fn check_gradients(threads: usize, hidden: usize, b: usize, d: usize, seed: u64) -> R<()> {
    let cfg = SacConfig {
        net: NetConfig { obs_dim: d, hidden },
        batch_size: b,
        threads,
        init_seed: seed,
        ..SacConfig::default()
    };
    let mut agent = SacAgent::new(&cfg)?;
    // Move the targets away from the online critics so they are really distinct inputs.
    let warm = random_batch(b, d, seed + 100);
    for _ in 0..3 {
        agent.update(&warm)?;
    }
    let batch = random_batch(b, d, seed);
    let stats = agent.compute_gradients(&batch)?;
    let reference = Reference::new(&agent)?;

    let (alpha, gamma) = (f64::from(cfg.alpha), f64::from(cfg.gamma));
    let s = f64_tensor(&batch.obs, &[b, d])?;
    let s2 = f64_tensor(&batch.next_obs, &[b, d])?;
    let r = f64_tensor(&batch.reward, &[b, 1])?;
    let not_done: Vec<f32> = batch
        .done
        .iter()
        .map(|&x| if x { 0.0 } else { 1.0 })
        .collect();
    let not_done = f64_tensor(&not_done, &[b, 1])?;
    let mut onehot = vec![0.0f32; b * 3];
    for i in 0..b {
        onehot[i * 3 + usize::from(batch.action[i])] = 1.0;
    }
    let onehot = f64_tensor(&onehot, &[b, 3])?;

    // Target (no gradient).
    let logp2 = candle_nn::ops::log_softmax(&reference.mlp("actor", &s2, true)?, 1)?;
    let qmin2 = reference
        .mlp("q1-target", &s2, true)?
        .minimum(&reference.mlp("q2-target", &s2, true)?)?;
    let v2 = (logp2.exp()? * (qmin2 - (&logp2 * alpha)?)?)?.sum_keepdim(1)?;
    let y = (r + ((not_done * v2)? * gamma)?)?.detach();

    // Critic loss.
    let q1 = reference.mlp("q1", &s, false)?;
    let q2 = reference.mlp("q2", &s, false)?;
    let q1a = (&q1 * &onehot)?.sum_keepdim(1)?;
    let q2a = (&q2 * &onehot)?.sum_keepdim(1)?;
    let l1 = ((q1a - &y)?.sqr()?.mean_all()? * 0.5)?;
    let l2 = ((q2a - &y)?.sqr()?.mean_all()? * 0.5)?;
    // Actor loss.
    let logp = candle_nn::ops::log_softmax(&reference.mlp("actor", &s, false)?, 1)?;
    let qmin = q1.minimum(&q2)?.detach();
    let actor = (logp.exp()? * ((&logp * alpha)? - qmin)?)?
        .sum_keepdim(1)?
        .mean_all()?;
    let total = ((&l1 + &l2)? + &actor)?;
    let grads = total.backward()?;

    let close = |ours: f32, want: f64, what: &str| -> R<()> {
        let err = (f64::from(ours) - want).abs();
        if err > 1e-6 + 1e-5 * want.abs() {
            return Err(format!("{what}: ours {ours}, candle {want}").into());
        }
        Ok(())
    };
    close(stats.q1_loss, l1.to_scalar::<f64>()?, "q1 loss")?;
    close(stats.q2_loss, l2.to_scalar::<f64>()?, "q2 loss")?;
    close(stats.actor_loss, actor.to_scalar::<f64>()?, "actor loss")?;

    let mut checked = 0;
    let mut worst = 0.0f64;
    for g in agent.named_gradients() {
        let var = reference.vars.get(&g.name).ok_or("missing var")?;
        let want = grads
            .get(var.as_tensor())
            .ok_or(format!("no candle grad for {}", g.name))?;
        assert_eq!(want.dims(), g.shape.as_slice(), "{}", g.name);
        let want: Vec<f64> = want.to_dtype(DType::F64)?.flatten_all()?.to_vec1()?;
        let scale = want.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        assert!(scale > 0.0, "{} has an all-zero reference gradient", g.name);
        for (i, (&o, &w)) in g.data.iter().zip(&want).enumerate() {
            close(o, w, &format!("{}[{i}] (tensor max {scale:e})", g.name))?;
            worst = worst.max((f64::from(o) - w).abs());
            checked += 1;
        }
    }
    assert_eq!(
        checked,
        agent
            .named_gradients()
            .iter()
            .map(|g| g.data.len())
            .sum::<usize>()
    );
    eprintln!(
        "grad check threads={threads} hidden={hidden}: {checked} values, worst abs error {worst:e}"
    );
    Ok(())
}

#[test]
fn gradients_match_candle_autograd_one_thread() -> R<()> {
    check_gradients(1, 32, 24, 7, 11)
}

#[test]
fn gradients_match_candle_autograd_two_threads_wide() -> R<()> {
    check_gradients(2, 128, 64, 20, 12)
}

/// Guards the blob order and the transposed import of the inference policy.
#[test]
fn exported_policy_matches_candle_forward() -> R<()> {
    let (d, h) = (9, 24);
    let cfg = SacConfig {
        net: NetConfig {
            obs_dim: d,
            hidden: h,
        },
        batch_size: 8,
        threads: 1,
        init_seed: 3,
        ..SacConfig::default()
    };
    let mut agent = SacAgent::new(&cfg)?;
    agent.update(&random_batch(8, d, 4))?;
    let mut blob = Vec::new();
    agent.export_policy(42, &mut blob);
    let mut policy = InferencePolicy::from_blob(d, h, &blob)?;
    assert_eq!(policy.version(), 42);
    let reference = Reference::new(&agent)?;
    let batch = random_batch(8, d, 5);
    let x = f64_tensor(&batch.obs, &[8, d])?;
    let probs: Vec<Vec<f64>> =
        candle_nn::ops::softmax(&reference.mlp("actor", &x, true)?, 1)?.to_vec2()?;
    for (i, want) in probs.iter().enumerate() {
        let got = policy.probs(&batch.obs[i * d..(i + 1) * d])?;
        for j in 0..3 {
            assert!(
                (f64::from(got[j]) - want[j]).abs() < 1e-6,
                "row {i}: {got:?} vs {want:?}"
            );
        }
    }
    Ok(())
}

/// Guards the import checks: another shape or a cut blob is refused with both sides named.
#[test]
fn mismatched_blobs_are_refused() -> R<()> {
    let cfg = SacConfig {
        net: NetConfig {
            obs_dim: 6,
            hidden: 8,
        },
        batch_size: 4,
        threads: 1,
        ..SacConfig::default()
    };
    let agent = SacAgent::new(&cfg)?;
    let mut blob = Vec::new();
    agent.export_policy(1, &mut blob);
    match InferencePolicy::from_blob(5, 8, &blob) {
        Err(e @ learner::BlobError::LayoutMismatch { .. }) => {
            let msg = e.to_string();
            assert!(msg.contains("obs=5"), "{msg}");
        }
        other => panic!("expected a layout mismatch, got {other:?}"),
    }
    let mut policy = InferencePolicy::from_blob(6, 8, &blob)?;
    let n = (blob.len() - 32) / 4;
    assert_eq!(
        policy.load_blob(&blob[..blob.len() - 8]),
        Err(learner::BlobError::Length {
            expected: n,
            found: n - 2
        })
    );
    assert_eq!(policy.version(), 1, "old weights kept");
    Ok(())
}
