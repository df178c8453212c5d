//! The run folder's lock: one supervisor per folder at a time. `spawn-actors` takes an
//! exclusive `flock` on `DIR/run.lock` before it reads or writes anything else there and holds
//! it for the life of the run; the kernel releases it when the process ends, however it ends
//! (SIGKILL included), so a stale lock never blocks a resume. A second run or resume on a held
//! folder is refused with the holder's pid, which the holder writes into the file.

use std::fs::{File, OpenOptions};
use std::io::{Read, Seek, Write};
use std::os::fd::AsRawFd;
use std::path::{Path, PathBuf};

use crate::error::RuntimeError;

/// The lock file's name inside a run folder.
pub const LOCK_FILE: &str = "run.lock";

/// An exclusive hold on a run folder; released on drop (or by the kernel at exit).
#[derive(Debug)]
pub struct RunLock {
    _file: File,
    path: PathBuf,
}

impl RunLock {
    /// Takes the lock of run folder `dir` (which must exist), or says who holds it.
    pub fn acquire(dir: &Path) -> Result<RunLock, RuntimeError> {
        let path = dir.join(LOCK_FILE);
        let mut file = OpenOptions::new()
            .read(true)
            .write(true)
            .create(true)
            .truncate(false)
            .open(&path)
            .map_err(RuntimeError::io("open", &path))?;
        // SAFETY: a plain syscall on a descriptor this function owns.
        let rc = unsafe { libc::flock(file.as_raw_fd(), libc::LOCK_EX | libc::LOCK_NB) };
        if rc != 0 {
            let err = std::io::Error::last_os_error();
            if err.raw_os_error() == Some(libc::EWOULDBLOCK) {
                let mut text = String::new();
                let _ = file.read_to_string(&mut text);
                return Err(RuntimeError::Locked {
                    dir: dir.to_owned(),
                    holder: text.trim().parse().ok(),
                });
            }
            return Err(RuntimeError::io("lock", &path)(err));
        }
        file.set_len(0)
            .and_then(|()| file.rewind())
            .and_then(|()| writeln!(file, "{}", std::process::id()))
            .map_err(RuntimeError::io("write", &path))?;
        Ok(RunLock { _file: file, path })
    }

    /// The lock file.
    pub fn path(&self) -> &Path {
        &self.path
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_held_folder_is_refused_with_the_holders_pid_and_free_again_after_drop() {
        let dir = std::env::temp_dir().join(format!("av-run-lock-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let first = RunLock::acquire(&dir).unwrap();
        // flock locks belong to the open file description: a second open in the same
        // process conflicts just as another process's would.
        match RunLock::acquire(&dir) {
            Err(RuntimeError::Locked { holder, .. }) => {
                assert_eq!(holder, Some(std::process::id()));
            }
            other => panic!("expected Locked, got {other:?}"),
        }
        drop(first);
        let again = RunLock::acquire(&dir).unwrap();
        assert!(again.path().is_file());
        drop(again);
        let _ = std::fs::remove_dir_all(&dir);
    }
}
