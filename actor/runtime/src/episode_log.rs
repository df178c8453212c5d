//! Each actor's episodes as JSON lines in `DIR/episodes/actor-<id>.jsonl`, one line written
//! (and flushed) per finished episode. A line is complete before it counts, so a SIGKILL can
//! lose at most the episode in flight — which the supervisor then records, once, as lost.
//! A restarted actor reads its file to know how much of its quota is done.

use std::fs::{File, OpenOptions};
use std::io::{BufRead, BufReader, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

use crate::error::RuntimeError;

pub use proto::EpisodeRecord;

/// Path of actor `id`'s log under run folder `dir`.
pub fn log_path(dir: &Path, id: u16) -> PathBuf {
    dir.join("episodes").join(format!("actor-{id}.jsonl"))
}

/// Opens `path` for appending, creating it (the run's JSONL logs and process logs); an error
/// names the file.
pub fn open_append(path: &Path) -> Result<File, RuntimeError> {
    OpenOptions::new()
        .create(true)
        .append(true)
        .open(path)
        .map_err(RuntimeError::io("open", path))
}

/// Cuts an unfinished last line (a write interrupted by a kill) and returns the complete
/// records. Only for a log whose writer is gone or not yet started: a live writer's line
/// may be in flight (use [`read_records`]).
pub fn repair_and_read(path: &Path) -> Result<Vec<EpisodeRecord>, RuntimeError> {
    read_log(path, true)
}

/// The complete records of a log that may be being written: an unfinished last line is
/// skipped, the file is never changed.
pub fn read_records(path: &Path) -> Result<Vec<EpisodeRecord>, RuntimeError> {
    read_log(path, false)
}

fn read_log(path: &Path, repair: bool) -> Result<Vec<EpisodeRecord>, RuntimeError> {
    let mut f = match OpenOptions::new().read(true).write(repair).open(path) {
        Ok(f) => f,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Vec::new()),
        Err(e) => return Err(RuntimeError::io("open", path)(e)),
    };
    let mut bytes = Vec::new();
    std::io::Read::read_to_end(&mut f, &mut bytes).map_err(RuntimeError::io("read", path))?;
    let complete = bytes.iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1);
    if repair && complete < bytes.len() {
        f.set_len(complete as u64)
            .and_then(|()| f.seek(SeekFrom::End(0)))
            .map_err(RuntimeError::io("repair", path))?;
    }
    let mut out = Vec::new();
    for line in BufReader::new(&bytes[..complete]).lines() {
        let line = line.map_err(RuntimeError::io("read", path))?;
        if line.trim().is_empty() {
            continue;
        }
        let r: EpisodeRecord =
            serde_json::from_str(&line).map_err(|source| proto::FileError::Json {
                path: path.to_owned(),
                source,
            })?;
        out.push(r);
    }
    Ok(out)
}

/// An append-only episode log.
#[derive(Debug)]
pub struct EpisodeLog {
    file: File,
    path: PathBuf,
}

impl EpisodeLog {
    /// Opens (creating) the log for appending.
    pub fn open(path: &Path) -> Result<Self, RuntimeError> {
        if let Some(parent) = path.parent() {
            std::fs::create_dir_all(parent).map_err(RuntimeError::io("create", parent))?;
        }
        let file = open_append(path)?;
        Ok(EpisodeLog {
            file,
            path: path.to_owned(),
        })
    }

    /// Appends one record as one `write` of one complete line.
    pub fn append(&mut self, r: &EpisodeRecord) -> Result<(), RuntimeError> {
        let mut line = proto::json_file::line(&self.path, r)?;
        line.push('\n');
        self.file
            .write_all(line.as_bytes())
            .map_err(RuntimeError::io("write", &self.path))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_torn_last_line_is_cut_and_the_rest_kept() {
        let dir = std::env::temp_dir().join(format!("eplog-{}", std::process::id()));
        let path = log_path(&dir, 3);
        let _ = std::fs::remove_file(&path);
        let mut log = EpisodeLog::open(&path).unwrap();
        log.append(&EpisodeRecord::lost(3, 1, 0)).unwrap();
        log.append(&EpisodeRecord {
            actor: 3,
            episode: 1,
            outcome: proto::EpisodeOutcome {
                reached_goal: true,
                ..proto::EpisodeOutcome::default()
            },
            ..EpisodeRecord::default()
        })
        .unwrap();
        drop(log);
        let mut f = OpenOptions::new().append(true).open(&path).unwrap();
        f.write_all(b"{\"actor\":3,\"epis").unwrap();
        drop(f);
        let torn = std::fs::metadata(&path).unwrap().len();
        assert_eq!(read_records(&path).unwrap().len(), 2);
        assert_eq!(
            std::fs::metadata(&path).unwrap().len(),
            torn,
            "a live reader never cuts"
        );
        let recs = repair_and_read(&path).unwrap();
        assert_eq!(recs.len(), 2);
        assert!(recs[1].outcome.reached_goal);
        let mut log = EpisodeLog::open(&path).unwrap();
        log.append(&EpisodeRecord::lost(3, 2, 2)).unwrap();
        let recs = repair_and_read(&path).unwrap();
        assert_eq!(recs.len(), 3);
        assert_eq!(recs[2].outcome.manual_reset, Some(proto::ManualReset::Lost));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
