//! Safetensors checkpoints (candle's format) of the networks, the normaliser's running `f64`
//! statistics, the calibration scale and, optionally, the trainer's Adam state.
//!
//! Tensors: `target.<layer>.<weight|bias>` and `predictor.…` (`rows × cols` as stored,
//! weights `(patch (kh, kw, c)) × out`), `normaliser.{mean,var,count}` (f64),
//! `calibration.scale` (f32), `meta` (i64: layout hash, weights version) and, with a trainer,
//! `adam.{m,v}` (f32, flat) and `adam.t`, `trainer.updates` (i64).

use std::collections::HashMap;
use std::path::Path;

use candle_core::{Device, Tensor};

use crate::calibration::Calibration;
use crate::error::{CheckpointError, Result};
use crate::normaliser::Normaliser;
use crate::rnd::Rnd;
use crate::trainer::Trainer;

type Map = HashMap<String, Tensor>;

impl Rnd {
    /// Writes a checkpoint; with `trainer`, its Adam state is included.
    pub fn save(&self, path: impl AsRef<Path>, trainer: Option<&Trainer>) -> Result<()> {
        let dev = Device::Cpu;
        let mut map = Map::new();
        let c = |e| CheckpointError::Candle(e);
        for (prefix, params) in [("target", &self.target), ("predictor", &self.predictor)] {
            let mut at = 0;
            for (name, rows, cols, _) in self.layout.tensors() {
                let t = Tensor::from_slice(&params[at..at + rows * cols], (rows, cols), &dev)
                    .map_err(c)?;
                map.insert(format!("{prefix}.{name}"), t);
                at += rows * cols;
            }
        }
        let (count, mean, var) = self.normaliser.stats64();
        let l = mean.len();
        map.insert(
            "normaliser.mean".into(),
            Tensor::from_vec(mean, l, &dev).map_err(c)?,
        );
        map.insert(
            "normaliser.var".into(),
            Tensor::from_vec(var, l, &dev).map_err(c)?,
        );
        map.insert(
            "normaliser.count".into(),
            Tensor::from_vec(vec![count], 1, &dev).map_err(c)?,
        );
        map.insert(
            "calibration.scale".into(),
            Tensor::from_vec(vec![self.calibration.scale], 1, &dev).map_err(c)?,
        );
        let meta = vec![self.layout.hash() as i64, self.version as i64];
        map.insert("meta".into(), Tensor::from_vec(meta, 2, &dev).map_err(c)?);
        if let Some(t) = trainer {
            let adam = t.adam();
            let p = adam.m.len();
            map.insert(
                "adam.m".into(),
                Tensor::from_slice(&adam.m, p, &dev).map_err(c)?,
            );
            map.insert(
                "adam.v".into(),
                Tensor::from_slice(&adam.v, p, &dev).map_err(c)?,
            );
            map.insert(
                "adam.t".into(),
                Tensor::from_vec(vec![adam.t as i64], 1, &dev).map_err(c)?,
            );
            map.insert(
                "trainer.updates".into(),
                Tensor::from_vec(vec![t.updates() as i64], 1, &dev).map_err(c)?,
            );
        }
        candle_core::safetensors::save(&map, path).map_err(c)?;
        Ok(())
    }

    /// Reads a checkpoint written by [`Rnd::save`] for the same layout; with `trainer`, its
    /// Adam state is restored too (and must be present). On error nothing changes.
    pub fn load(&mut self, path: impl AsRef<Path>, trainer: Option<&mut Trainer>) -> Result<()> {
        let map =
            candle_core::safetensors::load(path, &Device::Cpu).map_err(CheckpointError::Candle)?;
        let meta: Vec<i64> = get(&map, "meta", 2)?;
        let expected = self.layout.hash();
        if meta[0] as u64 != expected {
            return Err(CheckpointError::LayoutHash {
                expected,
                found: meta[0] as u64,
            }
            .into());
        }
        let mut target = Vec::with_capacity(self.target.len());
        let mut predictor = Vec::with_capacity(self.predictor.len());
        for (name, rows, cols, _) in self.layout.tensors() {
            target.extend(get::<f32>(&map, &format!("target.{name}"), rows * cols)?);
            predictor.extend(get::<f32>(&map, &format!("predictor.{name}"), rows * cols)?);
        }
        let l = self.bev_len();
        let mean: Vec<f64> = get(&map, "normaliser.mean", l)?;
        let var: Vec<f64> = get(&map, "normaliser.var", l)?;
        let count: Vec<f64> = get(&map, "normaliser.count", 1)?;
        let scale: Vec<f32> = get(&map, "calibration.scale", 1)?;
        let adam = match &trainer {
            Some(_) => {
                let p = self.layout.param_count();
                let m: Vec<f32> = get(&map, "adam.m", p)?;
                let v: Vec<f32> = get(&map, "adam.v", p)?;
                let t: Vec<i64> = get(&map, "adam.t", 1)?;
                let u: Vec<i64> = get(&map, "trainer.updates", 1)?;
                Some((m, v, t[0] as u64, u[0] as u64))
            }
            None => None,
        };
        self.target = target;
        self.predictor = predictor;
        self.normaliser = Normaliser::from_stats64(count[0], &mean, &var);
        self.weights_changed();
        let mut calibration = Calibration::new(self.cfg.calibration_rate);
        calibration.scale = scale[0];
        self.calibration = calibration;
        self.version = meta[1] as u64;
        if let (Some(t), Some((m, v, step, updates))) = (trainer, adam) {
            let a = t.adam_mut();
            a.m = m;
            a.v = v;
            a.t = step;
            t.set_updates(updates);
        }
        Ok(())
    }
}

fn get<T: candle_core::WithDType>(
    map: &Map,
    name: &str,
    len: usize,
) -> Result<Vec<T>, CheckpointError> {
    let t = map
        .get(name)
        .ok_or_else(|| CheckpointError::Missing(name.to_string()))?;
    if t.elem_count() != len {
        return Err(CheckpointError::Shape {
            name: name.to_string(),
            expected: len,
            found: t.elem_count(),
        });
    }
    Ok(t.flatten_all()?.to_vec1::<T>()?)
}
