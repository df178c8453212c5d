//! The `novelty` crate's RND predictor as the learner's forward-state trainer: every observed
//! mask enters a `novelty::ForwardBuffer` (which updates the input normaliser and caches the
//! frozen target's features `f(s)` once), and every step is one Adam update of the predictor
//! on a batch drawn from that buffer — so training runs only the predictor.

use crate::predictor::{ForwardStateTrainer, PredictorError};
use novelty::{ForwardBuffer, Rnd, RndConfig, SplitMix64, TrainConfig};
use std::path::Path;

/// File of the RND networks inside a learner checkpoint folder.
const RND_FILE: &str = "rnd.safetensors";

/// RND predictor training on forward-phase states.
#[derive(Debug)]
pub struct RndPredictor {
    rnd: Rnd,
    buffer: ForwardBuffer,
    trainer: novelty::Trainer,
    rng: SplitMix64,
}

impl RndPredictor {
    /// Builds target, predictor, the forward-state buffer (`train.forward-buffer-capacity`)
    /// and the optimiser for masks of `channels` channels; `seed` drives batch sampling.
    ///
    /// When attached to a [`crate::Trainer`], the learner's `predictor.updates-per-insert`
    /// schedules the steps (`train.updates-per-inserted-state` is not used).
    pub fn new(
        rnd: RndConfig,
        train: TrainConfig,
        channels: usize,
        seed: u64,
    ) -> novelty::Result<Self> {
        let rnd = Rnd::new(rnd, channels)?;
        let buffer = ForwardBuffer::new(&rnd, train.forward_buffer_capacity)?;
        let trainer = novelty::Trainer::new(&rnd, train)?;
        Ok(Self {
            rnd,
            buffer,
            trainer,
            rng: SplitMix64::new(seed),
        })
    }

    /// The networks (for novelty queries and weight export).
    pub fn rnd(&self) -> &Rnd {
        &self.rnd
    }

    /// The networks, mutably (to prime the normaliser and fix the novelty unit before
    /// training).
    pub fn rnd_mut(&mut self) -> &mut Rnd {
        &mut self.rnd
    }

    /// The forward-state buffer.
    pub fn buffer(&self) -> &ForwardBuffer {
        &self.buffer
    }

    /// Predictor updates applied.
    pub fn updates(&self) -> u64 {
        self.trainer.updates()
    }

    /// Observes a batch of masks at once (faster target features than one by one).
    pub fn observe_batch(&mut self, bevs: &[u8]) -> novelty::Result<()> {
        self.buffer.push_batch(&mut self.rnd, bevs)
    }
}

impl ForwardStateTrainer for RndPredictor {
    fn bev_len(&self) -> usize {
        self.rnd.bev_len()
    }

    fn observe(&mut self, bev: &[u8]) -> Result<(), PredictorError> {
        Ok(self.buffer.push(&mut self.rnd, bev)?)
    }

    fn step(&mut self) -> Result<f32, PredictorError> {
        Ok(self
            .trainer
            .step(&mut self.rnd, &mut self.buffer, &mut self.rng)?
            .loss)
    }

    /// `novelty`'s flat blob: versioned, layout-hashed weights and normaliser.
    fn export(&self, out: &mut Vec<u8>) {
        self.rnd.export(out);
    }

    /// Target, predictor, normaliser, calibration and Adam state (not the buffered states:
    /// like the replay's contents they refill from new transitions after a resume).
    fn save(&self, dir: &Path) -> Result<(), PredictorError> {
        Ok(self.rnd.save(dir.join(RND_FILE), Some(&self.trainer))?)
    }

    fn load(&mut self, dir: &Path) -> Result<(), PredictorError> {
        Ok(self.rnd.load(dir.join(RND_FILE), Some(&mut self.trainer))?)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::{NetConfig, PredictorSchedule, ReplayConfig, SacConfig, TrainerConfig};
    use crate::{Trainer, Transition};

    /// Wiring end to end: masks inserted with transitions reach the RND buffer, the schedule
    /// steps the predictor, and the novelty of the observed states falls.
    #[test]
    fn the_trainer_drives_rnd_on_observed_masks() {
        let rnd_cfg = RndConfig {
            threads: 1,
            ..RndConfig::default()
        };
        let train = TrainConfig {
            batch_size: 16,
            forward_buffer_capacity: 64,
            ..TrainConfig::default()
        };
        let p = RndPredictor::new(rnd_cfg.clone(), train, 1, 3).unwrap();
        let bev_len = p.bev_len();
        let mut untrained = Rnd::new(rnd_cfg.clone(), 1).unwrap();
        let mut blob = Vec::new();
        p.export(&mut blob);
        untrained.import(&blob).unwrap();
        let cfg = TrainerConfig {
            sac: SacConfig {
                net: NetConfig {
                    obs_dim: 4,
                    hidden: 8,
                },
                batch_size: 8,
                threads: 1,
                ..SacConfig::default()
            },
            replay: ReplayConfig {
                capacity: 64,
                bev_len: 0,
            },
            warmup: 8,
            predictor: PredictorSchedule {
                updates_per_insert: 1.0,
                ..Default::default()
            },
            ..TrainerConfig::default()
        };
        let mut t = Trainer::new(cfg)
            .unwrap()
            .with_predictor(Box::new(p))
            .unwrap();
        let mut rng = SplitMix64::new(1);
        let states = novelty::bench::synthetic_states(bev_len, 1, 4, &mut rng);
        let o = [0.1f32; 4];
        for k in 0..48 {
            let bev = &states[(k % 4) * bev_len..(k % 4 + 1) * bev_len];
            t.insert(&Transition {
                obs: &o,
                bev,
                action: 0,
                reward: 0.0,
                next_obs: &o,
                done: false,
                truncated: false,
            })
            .unwrap();
            t.train_pending().unwrap();
        }
        assert_eq!(
            t.predictor_updates(),
            48,
            "one step per insert from the first (the predictor does not wait for SAC's warm-up)"
        );
        // The predictor learned the observed masks: their novelty fell.
        blob.clear();
        assert!(t.export_predictor(&mut blob));
        let mut trained = Rnd::new(rnd_cfg, 1).unwrap();
        trained.import(&blob).unwrap();
        for k in 0..4 {
            let s = &states[k * bev_len..(k + 1) * bev_len];
            let (before, after) = (
                untrained.novelty(s).unwrap().raw,
                trained.novelty(s).unwrap().raw,
            );
            assert!(after < 0.5 * before, "state {k}: {before} -> {after}");
        }
        // A mask of the wrong length is refused before anything is stored.
        let bad = Transition {
            obs: &o,
            bev: &[0u8; 3],
            action: 0,
            reward: 0.0,
            next_obs: &o,
            done: false,
            truncated: false,
        };
        assert!(t.insert(&bad).is_err());
    }

    /// A checkpoint carries the predictor: resuming gives the same novelty bit for bit.
    #[test]
    fn checkpoint_round_trips_the_predictor() {
        let rnd_cfg = RndConfig {
            threads: 1,
            ..RndConfig::default()
        };
        let train = TrainConfig {
            batch_size: 8,
            forward_buffer_capacity: 32,
            ..TrainConfig::default()
        };
        let mut p = RndPredictor::new(rnd_cfg.clone(), train.clone(), 1, 3).unwrap();
        let mut rng = SplitMix64::new(4);
        let states = novelty::bench::synthetic_states(p.bev_len(), 1, 4, &mut rng);
        p.observe_batch(&states).unwrap();
        for _ in 0..5 {
            p.step().unwrap();
        }
        let cfg = TrainerConfig {
            sac: SacConfig {
                net: NetConfig {
                    obs_dim: 4,
                    hidden: 8,
                },
                batch_size: 4,
                threads: 1,
                ..SacConfig::default()
            },
            replay: ReplayConfig {
                capacity: 16,
                bev_len: 0,
            },
            ..TrainerConfig::default()
        };
        let mut want = Vec::new();
        p.export(&mut want);
        let t = Trainer::new(cfg.clone())
            .unwrap()
            .with_predictor(Box::new(p))
            .unwrap();
        let dir = std::env::temp_dir().join(format!("learner-rnd-ckpt-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        t.save_checkpoint(&dir).unwrap();
        let fresh = RndPredictor::new(
            RndConfig {
                seed: 999,
                ..rnd_cfg
            },
            train,
            1,
            3,
        )
        .unwrap();
        let mut before = Vec::new();
        fresh.export(&mut before);
        assert_ne!(before, want, "a different seed starts elsewhere");
        let resumed = Trainer::resume_with_predictor(&dir, Box::new(fresh)).unwrap();
        let _ = std::fs::remove_dir_all(&dir);
        let mut got = Vec::new();
        assert!(resumed.export_predictor(&mut got));
        assert_eq!(
            got, want,
            "weights, normaliser and version restored bit for bit"
        );
    }

    #[test]
    fn novelty_of_observed_states_falls_with_training() {
        let rnd_cfg = RndConfig {
            threads: 1,
            ..RndConfig::default()
        };
        let train = TrainConfig {
            batch_size: 16,
            forward_buffer_capacity: 64,
            ..TrainConfig::default()
        };
        let mut p = RndPredictor::new(rnd_cfg, train, 1, 3).unwrap();
        let mut rng = SplitMix64::new(2);
        let states = novelty::bench::synthetic_states(p.bev_len(), 1, 8, &mut rng);
        p.observe_batch(&states).unwrap();
        let before = p.rnd().novelty(&states[..p.bev_len()]).unwrap().raw;
        for _ in 0..60 {
            p.step().unwrap();
        }
        let after = p.rnd().novelty(&states[..p.bev_len()]).unwrap().raw;
        assert!(after < 0.5 * before, "novelty {before} -> {after}");
        assert_eq!(p.updates(), 60);
    }
}
