//! The one way run files are read and written: JSON through serde, typed on both ends, and
//! every write to a temporary file first, then renamed over the target, so a reader (or a
//! crash) never sees half a file. Errors name the file.

use std::path::{Path, PathBuf};

use serde::Serialize;
use serde::de::DeserializeOwned;

/// A run file that could not be read or written.
#[derive(Debug, thiserror::Error)]
pub enum FileError {
    /// The file system refused.
    #[error("cannot {op} {}", .path.display())]
    Io {
        /// `read`, `write`, `rename`, `create`, ...
        op: &'static str,
        /// The file.
        path: PathBuf,
        /// Why.
        #[source]
        source: std::io::Error,
    },
    /// The file is not the JSON of the expected record (or the record cannot be encoded).
    #[error("{}: not a valid record", .path.display())]
    Json {
        /// The file.
        path: PathBuf,
        /// serde_json's reason (with line and column).
        #[source]
        source: serde_json::Error,
    },
}

impl FileError {
    /// Whether the file does not exist.
    pub fn is_not_found(&self) -> bool {
        matches!(self, FileError::Io { source, .. } if source.kind() == std::io::ErrorKind::NotFound)
    }
}

/// An I/O failure of `op` on `path`, for `map_err` (any file of a run folder).
pub fn io_error<'a>(
    op: &'static str,
    path: &'a Path,
) -> impl FnOnce(std::io::Error) -> FileError + 'a {
    move |source| FileError::Io {
        op,
        path: path.to_owned(),
        source,
    }
}

/// Reads the record in `path`.
pub fn read<T: DeserializeOwned>(path: &Path) -> Result<T, FileError> {
    let text = std::fs::read_to_string(path).map_err(io_error("read", path))?;
    serde_json::from_str(&text).map_err(|source| FileError::Json {
        path: path.to_owned(),
        source,
    })
}

/// Writes `value` to `path` as indented JSON with a final newline, atomically.
pub fn write<T: Serialize + ?Sized>(path: &Path, value: &T) -> Result<(), FileError> {
    let mut text = serde_json::to_string_pretty(value).map_err(|source| FileError::Json {
        path: path.to_owned(),
        source,
    })?;
    text.push('\n');
    write_bytes(path, text.as_bytes())
}

/// Writes `bytes` to `path` atomically: into `path` + `.tmp` in the same folder, then renamed
/// over `path`; a failed write removes the temporary and leaves `path` as it was.
pub fn write_bytes(path: &Path, bytes: &[u8]) -> Result<(), FileError> {
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(".tmp");
    let tmp = PathBuf::from(tmp);
    // A write that fails (a full disk) leaves no half-written temporary behind.
    if let Err(e) = std::fs::write(&tmp, bytes) {
        let _ = std::fs::remove_file(&tmp);
        return Err(io_error("write", &tmp)(e));
    }
    std::fs::rename(&tmp, path).map_err(io_error("rename", path))
}

/// `value` as one JSON line (no newline), for the line-per-event logs.
pub fn line<T: Serialize + ?Sized>(path: &Path, value: &T) -> Result<String, FileError> {
    serde_json::to_string(value).map_err(|source| FileError::Json {
        path: path.to_owned(),
        source,
    })
}

/// `value` as compact JSON text: a run file carried inside a message, `what` naming it in
/// the error.
pub fn to_text<T: Serialize + ?Sized>(what: &str, value: &T) -> Result<String, FileError> {
    line(Path::new(what), value)
}

/// The record in JSON `text` (a run file carried inside a message), `what` naming it in the
/// error.
pub fn from_text<T: DeserializeOwned>(what: &str, text: &str) -> Result<T, FileError> {
    serde_json::from_str(text).map_err(|source| FileError::Json {
        path: PathBuf::from(what),
        source,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn written_records_read_back_and_leave_no_temporary() {
        let dir = std::env::temp_dir().join(format!("proto-json-file-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("r.json");
        write(&path, &vec![1u64, 2, 3]).unwrap();
        let back: Vec<u64> = read(&path).unwrap();
        assert_eq!(back, [1, 2, 3]);
        assert!(std::fs::read_to_string(&path).unwrap().ends_with("]\n"));
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 1, "no .tmp left");
        let e = read::<Vec<u64>>(&dir.join("missing.json")).unwrap_err();
        assert!(
            e.is_not_found() && e.to_string().contains("missing.json"),
            "{e}"
        );
        std::fs::write(&path, "{").unwrap();
        let e = read::<Vec<u64>>(&path).unwrap_err();
        assert!(matches!(e, FileError::Json { .. }) && e.to_string().contains("r.json"));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
