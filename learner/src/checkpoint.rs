//! Checkpoints: every network, target network and Adam state as safetensors, optionally the
//! replay contents, and a JSON manifest (counters, temperature, sampler RNG state, config,
//! layout hash, and length + FNV-1a checksum of every data file).
//!
//! A checkpoint is a folder `ckpt-<updates>-<inserts>` under a root. It is written as a hidden
//! temporary folder, synced, and renamed into place, so a crash leaves the previous complete
//! checkpoint as the newest one; older ones beyond `keep-checkpoints` are deleted afterwards.

use std::collections::HashMap;
use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};

use candle_core::{DType, Device, Tensor};
use serde::{Deserialize, Serialize};

use crate::Rng;
use crate::config::TrainerConfig;
use crate::error::{CheckpointError, Error, LayoutId};
use crate::layout::{TensorSpec, fnv1a64};
use crate::predictor::ForwardStateTrainer;
use crate::replay::RingState;
use crate::sac::Temperature;
use crate::trainer::Trainer;

/// Format version of the manifest and file set.
pub const CHECKPOINT_FORMAT: u32 = 1;
const MANIFEST: &str = "manifest.json";
const NETWORKS: &str = "networks.safetensors";
const REPLAY: &str = "replay.safetensors";

/// A data file of a checkpoint as the manifest records it.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, rename_all = "kebab-case")]
struct FileEntry {
    file: String,
    len: u64,
    fnv1a64: u64,
}

/// The manifest of one checkpoint.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields, rename_all = "kebab-case")]
struct Manifest {
    format: u32,
    name: String,
    layout_hash: u64,
    layout_desc: String,
    updates: u64,
    adam_t: u64,
    temperature: Temperature,
    sampler_rng: [u64; 4],
    credit: f64,
    predictor_credit: f64,
    predictor_updates: u64,
    ring: RingState,
    networks: FileEntry,
    replay: Option<FileEntry>,
    config: TrainerConfig,
}

fn st_err(path: &Path) -> impl Fn(candle_core::Error) -> CheckpointError + '_ {
    move |e| CheckpointError::Safetensors {
        path: path.to_owned(),
        msg: e.to_string(),
    }
}

fn sync_dir(dir: &Path) -> Result<(), CheckpointError> {
    fs::File::open(dir)
        .and_then(|f| f.sync_all())
        .map_err(CheckpointError::io(dir))
}

/// Writes tensors as safetensors, syncs the file and returns its manifest entry.
fn write_tensors(
    dir: &Path,
    file: &str,
    tensors: &HashMap<String, Tensor>,
) -> Result<FileEntry, CheckpointError> {
    let path = dir.join(file);
    candle_core::safetensors::save(tensors, &path).map_err(st_err(&path))?;
    fs::File::open(&path)
        .and_then(|f| f.sync_all())
        .map_err(CheckpointError::io(&path))?;
    let bytes = fs::read(&path).map_err(CheckpointError::io(&path))?;
    Ok(FileEntry {
        file: file.to_owned(),
        len: bytes.len() as u64,
        fnv1a64: fnv1a64(&bytes),
    })
}

/// Reads a data file and checks it against its manifest entry.
fn read_checked(dir: &Path, e: &FileEntry) -> Result<HashMap<String, Tensor>, CheckpointError> {
    let path = dir.join(&e.file);
    let bytes = fs::read(&path).map_err(CheckpointError::io(&path))?;
    if bytes.len() as u64 != e.len {
        return Err(CheckpointError::Length {
            path,
            expected: e.len,
            found: bytes.len() as u64,
        });
    }
    let sum = fnv1a64(&bytes);
    if sum != e.fnv1a64 {
        return Err(CheckpointError::Checksum {
            path,
            expected: e.fnv1a64,
            found: sum,
        });
    }
    candle_core::safetensors::load_buffer(&bytes, &Device::Cpu).map_err(st_err(&path))
}

fn f32_tensor(data: &[f32], shape: &[usize], path: &Path) -> Result<Tensor, CheckpointError> {
    Tensor::from_slice(data, shape, &Device::Cpu).map_err(st_err(path))
}

/// Takes tensor `name` of `shape` and `dtype` out of `map` as raw values.
fn take<T: candle_core::WithDType>(
    map: &HashMap<String, Tensor>,
    name: &str,
    shape: &[usize],
    dtype: DType,
    path: &Path,
) -> Result<Vec<T>, CheckpointError> {
    let Some(t) = map.get(name) else {
        return Err(CheckpointError::Tensor {
            name: name.into(),
            expected: format!("{dtype:?} {shape:?}"),
            found: "nothing".into(),
        });
    };
    if t.dims() != shape || t.dtype() != dtype {
        return Err(CheckpointError::Tensor {
            name: name.into(),
            expected: format!("{dtype:?} {shape:?}"),
            found: format!("{:?} {:?}", t.dtype(), t.dims()),
        });
    }
    t.flatten_all()
        .and_then(|t| t.to_vec1::<T>())
        .map_err(st_err(path))
}

/// The complete checkpoint folders under `root`, oldest first.
fn complete_checkpoints(root: &Path) -> Result<Vec<PathBuf>, CheckpointError> {
    let mut v: Vec<PathBuf> = fs::read_dir(root)
        .map_err(CheckpointError::io(root))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            p.file_name()
                .and_then(|n| n.to_str())
                .is_some_and(|n| n.starts_with("ckpt-"))
                && p.join(MANIFEST).is_file()
        })
        .collect();
    v.sort();
    Ok(v)
}

/// The configuration saved in the newest checkpoint under `root` whose manifest reads.
fn newest_config(root: &Path) -> Result<TrainerConfig, CheckpointError> {
    let mut first_err = None;
    for dir in complete_checkpoints(root)?.into_iter().rev() {
        match read_manifest(&dir) {
            Ok(m) => return Ok(m.config),
            Err(e) => {
                first_err.get_or_insert(e);
            }
        }
    }
    Err(first_err.unwrap_or_else(|| CheckpointError::NotFound(root.to_owned())))
}

/// What [`Trainer::load_latest`] loaded.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Resumed {
    /// The checkpoint folder loaded.
    pub dir: PathBuf,
    /// Newer complete checkpoints that failed a check, newest first, with the failure.
    pub skipped: Vec<(PathBuf, String)>,
}

/// The newest complete checkpoint folder under `root`.
pub fn latest_checkpoint(root: &Path) -> Result<PathBuf, CheckpointError> {
    complete_checkpoints(root)?
        .pop()
        .ok_or_else(|| CheckpointError::NotFound(root.to_owned()))
}

fn read_manifest(dir: &Path) -> Result<Manifest, CheckpointError> {
    let path = dir.join(MANIFEST);
    let text = fs::read_to_string(&path).map_err(CheckpointError::io(&path))?;
    let m: Manifest = serde_json::from_str(&text).map_err(|e| CheckpointError::Manifest {
        path: path.clone(),
        msg: e.to_string(),
    })?;
    if m.format != CHECKPOINT_FORMAT {
        return Err(CheckpointError::Version {
            expected: CHECKPOINT_FORMAT,
            found: m.format,
        });
    }
    Ok(m)
}

impl Trainer {
    fn network_specs(&self) -> Vec<(String, TensorSpec, u8)> {
        // (tensor name, where it lives, 0 params / 1 adam m / 2 adam v)
        let l = self.agent.layout();
        let mut v: Vec<(String, TensorSpec, u8)> = l
            .online_tensors()
            .into_iter()
            .chain(l.target_tensors())
            .map(|t| (t.name.clone(), t, 0))
            .collect();
        for t in l.online_tensors() {
            v.push((format!("adam-m.{}", t.name), t.clone(), 1));
            v.push((format!("adam-v.{}", t.name), t, 2));
        }
        v
    }

    /// Saves a checkpoint under `root` and returns its folder. Refused for a halted trainer.
    pub fn save_checkpoint(&self, root: &Path) -> Result<PathBuf, Error> {
        if let Some(msg) = &self.halted {
            return Err(CheckpointError::Halted(msg.clone()).into());
        }
        fs::create_dir_all(root).map_err(CheckpointError::io(root))?;
        let ring = self.replay.ring();
        let name = format!("ckpt-{:012}-{:012}", self.agent.updates(), ring.inserted);
        let dir = root.join(&name);
        let tmp = root.join(format!(".tmp-{name}-{}", std::process::id()));
        if tmp.exists() {
            fs::remove_dir_all(&tmp).map_err(CheckpointError::io(&tmp))?;
        }
        fs::create_dir(&tmp).map_err(CheckpointError::io(&tmp))?;
        // A write that fails (a full disk, say) leaves nothing behind: the newest complete
        // checkpoint stays the last good one.
        if let Err(e) = self.write_checkpoint_files(&tmp, ring) {
            let _ = fs::remove_dir_all(&tmp);
            return Err(e);
        }

        // Same counters as an existing checkpoint (e.g. saved twice): move the old one aside.
        let old = root.join(format!(".old-{name}-{}", std::process::id()));
        let had_old = dir.exists();
        if had_old {
            fs::rename(&dir, &old).map_err(CheckpointError::io(&dir))?;
        }
        fs::rename(&tmp, &dir).map_err(CheckpointError::io(&dir))?;
        sync_dir(root)?;
        if had_old {
            fs::remove_dir_all(&old).map_err(CheckpointError::io(&old))?;
        }
        let all = complete_checkpoints(root)?;
        let keep = self.cfg.keep_checkpoints.max(1);
        for p in all.iter().take(all.len().saturating_sub(keep)) {
            fs::remove_dir_all(p).map_err(CheckpointError::io(p))?;
        }
        Ok(dir)
    }

    /// Writes a checkpoint's files (networks, replay, manifest, predictor) into the temporary
    /// folder `tmp` and syncs it.
    fn write_checkpoint_files(&self, tmp: &Path, ring: RingState) -> Result<(), Error> {
        let s = self.agent.state();
        let net_path = tmp.join(NETWORKS);
        let mut tensors = HashMap::new();
        for (name, t, kind) in self.network_specs() {
            let src = match kind {
                0 => s.params,
                1 => s.adam_m,
                _ => s.adam_v,
            };
            tensors.insert(
                name,
                f32_tensor(&src[t.offset..t.offset + t.len()], &t.shape, &net_path)?,
            );
        }
        let networks = write_tensors(tmp, NETWORKS, &tensors)?;
        drop(tensors);

        let replay = if self.cfg.checkpoint_replay {
            let path = tmp.join(REPLAY);
            let (n, d, l) = (ring.len, self.replay.obs_dim(), self.replay.bev_len());
            let r = &self.replay;
            let dev = &Device::Cpu;
            let u8t = |v: &[u8], shape: &[usize]| {
                Tensor::from_slice(v, shape, dev).map_err(st_err(&path))
            };
            let mut m = HashMap::new();
            m.insert(
                "obs".to_owned(),
                f32_tensor(&r.obs[..n * d], &[n, d], &path)?,
            );
            m.insert(
                "next-obs".to_owned(),
                f32_tensor(&r.next_obs[..n * d], &[n, d], &path)?,
            );
            if l > 0 {
                m.insert("bev".to_owned(), u8t(&r.bev[..n * l], &[n, l])?);
            }
            m.insert("action".to_owned(), u8t(&r.action[..n], &[n])?);
            m.insert(
                "reward".to_owned(),
                f32_tensor(&r.reward[..n], &[n], &path)?,
            );
            m.insert("done".to_owned(), u8t(&r.done[..n], &[n])?);
            m.insert("truncated".to_owned(), u8t(&r.truncated[..n], &[n])?);
            Some(write_tensors(tmp, REPLAY, &m)?)
        } else {
            None
        };

        let id = self.agent.layout().agent_id();
        let manifest = Manifest {
            format: CHECKPOINT_FORMAT,
            name: self.cfg.name.clone(),
            layout_hash: id.hash,
            layout_desc: id.desc,
            updates: s.updates,
            adam_t: s.adam_t,
            temperature: s.temp,
            sampler_rng: self.rng.state(),
            credit: self.credit,
            predictor_credit: self.predictor_credit,
            predictor_updates: self.predictor_updates,
            ring,
            networks,
            replay,
            config: self.cfg.clone(),
        };
        let mpath = tmp.join(MANIFEST);
        let text = serde_json::to_vec_pretty(&manifest).map_err(|e| CheckpointError::Manifest {
            path: mpath.clone(),
            msg: e.to_string(),
        })?;
        let mut f = fs::File::create(&mpath).map_err(CheckpointError::io(&mpath))?;
        f.write_all(&text)
            .and_then(|()| f.sync_all())
            .map_err(CheckpointError::io(&mpath))?;
        if let Some(p) = &self.predictor {
            p.save(tmp)
                .map_err(|e| CheckpointError::Predictor(e.to_string()))?;
        }
        sync_dir(tmp)?;
        Ok(())
    }

    /// Restores the trainer from the checkpoint folder `dir` (see [`latest_checkpoint`]).
    /// Nothing is changed unless every check passes: format version, layout hash, file lengths
    /// and checksums, tensor names, shapes and types, replay shape.
    pub fn load_checkpoint(&mut self, dir: &Path) -> Result<(), Error> {
        let m = read_manifest(dir)?;
        let expected = self.agent.layout().agent_id();
        if m.layout_hash != expected.hash {
            let found = LayoutId {
                hash: m.layout_hash,
                desc: m.layout_desc,
            };
            return Err(CheckpointError::LayoutMismatch { expected, found }.into());
        }
        let net_path = dir.join(NETWORKS);
        let map = read_checked(dir, &m.networks)?;
        let mut loaded = Vec::new();
        for (name, t, kind) in self.network_specs() {
            loaded.push((
                take::<f32>(&map, &name, &t.shape, DType::F32, &net_path)?,
                t,
                kind,
            ));
        }
        drop(map);

        let replay = match &m.replay {
            Some(e) => {
                let path = dir.join(REPLAY);
                let (n, d, l) = (m.ring.len, self.replay.obs_dim(), self.replay.bev_len());
                if n > self.replay.capacity() || m.ring.head >= self.replay.capacity() {
                    return Err(CheckpointError::Tensor {
                        name: "replay".into(),
                        expected: format!("at most {} records", self.replay.capacity()),
                        found: format!("{n} records, head {}", m.ring.head),
                    }
                    .into());
                }
                let map = read_checked(dir, e)?;
                let bev = if l > 0 {
                    take::<u8>(&map, "bev", &[n, l], DType::U8, &path)?
                } else {
                    Vec::new()
                };
                Some((
                    take::<f32>(&map, "obs", &[n, d], DType::F32, &path)?,
                    take::<f32>(&map, "next-obs", &[n, d], DType::F32, &path)?,
                    bev,
                    take::<u8>(&map, "action", &[n], DType::U8, &path)?,
                    take::<f32>(&map, "reward", &[n], DType::F32, &path)?,
                    take::<u8>(&map, "done", &[n], DType::U8, &path)?,
                    take::<u8>(&map, "truncated", &[n], DType::U8, &path)?,
                ))
            }
            None => None,
        };

        // The predictor last among the checks: its own load validates before it changes.
        if let Some(p) = self.predictor.as_mut() {
            p.load(dir)
                .map_err(|e| CheckpointError::Predictor(e.to_string()))?;
        }

        // Every check passed: commit.
        let s = self.agent.state_mut();
        for (data, t, kind) in loaded {
            let dst = match kind {
                0 => &mut *s.params,
                1 => &mut *s.adam_m,
                _ => &mut *s.adam_v,
            };
            dst[t.offset..t.offset + t.len()].copy_from_slice(&data);
        }
        *s.adam_t = m.adam_t;
        *s.temp = m.temperature;
        *s.updates = m.updates;
        self.rng = Rng::from_state(m.sampler_rng);
        self.credit = m.credit;
        self.predictor_credit = m.predictor_credit;
        self.predictor_updates = m.predictor_updates;
        self.halted = None;
        let (d, l) = (self.replay.obs_dim(), self.replay.bev_len());
        match replay {
            Some((obs, next, bev, action, reward, done, trunc)) => {
                let r = &mut self.replay;
                let n = m.ring.len;
                r.obs[..n * d].copy_from_slice(&obs);
                r.next_obs[..n * d].copy_from_slice(&next);
                r.bev[..n * l].copy_from_slice(&bev);
                r.action[..n].copy_from_slice(&action);
                r.reward[..n].copy_from_slice(&reward);
                r.done[..n].copy_from_slice(&done);
                r.truncated[..n].copy_from_slice(&trunc);
                r.set_ring(m.ring);
            }
            None => self.replay.set_ring(RingState {
                len: 0,
                head: 0,
                inserted: m.ring.inserted,
            }),
        }
        Ok(())
    }

    /// Loads into this trainer (built from the run's own configuration) the newest checkpoint
    /// under `root` that passes every check of [`Trainer::load_checkpoint`], falling back to
    /// older ones: a checkpoint cut off or corrupted after its manifest was written is skipped,
    /// and what was skipped is returned with why. A checkpoint of another network shape than
    /// this trainer's fails the layout check, so with every checkpoint of another shape the
    /// error is [`CheckpointError::NoneIntact`] naming both layouts.
    pub fn load_latest(&mut self, root: &Path) -> Result<Resumed, Error> {
        let all = complete_checkpoints(root)?;
        if all.is_empty() {
            return Err(CheckpointError::NotFound(root.to_owned()).into());
        }
        let mut skipped = Vec::new();
        for dir in all.into_iter().rev() {
            match self.load_checkpoint(&dir) {
                Ok(()) => return Ok(Resumed { dir, skipped }),
                Err(e) => skipped.push((dir, e.to_string())),
            }
        }
        Err(CheckpointError::NoneIntact {
            root: root.to_owned(),
            why: skipped
                .iter()
                .map(|(d, e)| format!("{}: {e}", d.display()))
                .collect::<Vec<_>>()
                .join("; "),
        }
        .into())
    }

    /// Builds a trainer with the configuration of the newest checkpoint under `root` whose
    /// manifest reads, and loads the newest intact checkpoint into it ([`Trainer::load_latest`]).
    pub fn resume(root: &Path) -> Result<Self, Error> {
        let mut t = Trainer::new(newest_config(root)?)?;
        t.load_latest(root)?;
        Ok(t)
    }

    /// As [`Trainer::resume`], with a forward-state predictor (built with the same shapes)
    /// whose state the checkpoint also restores.
    pub fn resume_with_predictor(
        root: &Path,
        p: Box<dyn ForwardStateTrainer>,
    ) -> Result<Self, Error> {
        let mut t = Trainer::new(newest_config(root)?)?.with_predictor(p)?;
        t.load_latest(root)?;
        Ok(t)
    }
}
