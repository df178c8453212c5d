//! Room kept for a run's last words. A run can fill its disk (episode logs, checkpoints);
//! the supervisor then still has to write `pids.json` and `summary.json`, the books that let
//! `--resume` finish the run once there is room. So it writes `DIR/summary.reserve` (64 KiB
//! of zeros, real blocks, not a sparse file) when a run or resume starts and removes it just
//! before those last writes.

use std::path::{Path, PathBuf};

use crate::error::RuntimeError;

/// The reserve's name inside a run folder.
pub const RESERVE_FILE: &str = "summary.reserve";
/// Its size: room for `pids.json` and `summary.json` of a run of 64 actors.
pub const RESERVE_BYTES: usize = 64 * 1024;

/// The reserve of one run folder; removed by [`SpaceReserve::release`] or on drop.
#[derive(Debug)]
pub struct SpaceReserve {
    path: Option<PathBuf>,
}

impl SpaceReserve {
    /// Writes the reserve into run folder `dir` (replacing one a killed supervisor left).
    pub fn take(dir: &Path) -> Result<SpaceReserve, RuntimeError> {
        let path = dir.join(RESERVE_FILE);
        if let Err(e) = std::fs::write(&path, vec![0u8; RESERVE_BYTES]) {
            let _ = std::fs::remove_file(&path);
            return Err(RuntimeError::io("write", &path)(e));
        }
        Ok(SpaceReserve { path: Some(path) })
    }

    /// Gives the room back for the last writes.
    pub fn release(&mut self) {
        if let Some(p) = self.path.take() {
            let _ = std::fs::remove_file(p);
        }
    }
}

impl Drop for SpaceReserve {
    fn drop(&mut self) {
        self.release();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_reserve_holds_real_bytes_until_released() {
        let dir = std::env::temp_dir().join(format!("av-reserve-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let mut r = SpaceReserve::take(&dir).unwrap();
        let path = dir.join(RESERVE_FILE);
        let meta = std::fs::metadata(&path).unwrap();
        assert_eq!(meta.len(), RESERVE_BYTES as u64);
        use std::os::unix::fs::MetadataExt;
        assert!(meta.blocks() * 512 >= RESERVE_BYTES as u64, "not sparse");
        r.release();
        assert!(!path.exists());
        drop(SpaceReserve::take(&dir).unwrap());
        assert!(!path.exists(), "dropped with its holder");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
