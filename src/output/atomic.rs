//! Atomic file writes: write a temporary file in the target's directory, then rename it over
//! the target, so a reader never sees a half-written file.

use super::OutputError;
use std::io::Write;
use std::path::{Path, PathBuf};

/// Writes `bytes` to `path` atomically, creating missing parent directories.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), OutputError> {
    write_atomic_with(path, |tmp| {
        let mut file = std::fs::File::create(tmp)?;
        file.write_all(bytes)?;
        file.sync_all()
    })
}

/// Lets `write` produce the file at a temporary path (same directory and extension as `path`),
/// then renames it to `path`. On failure the temporary file is removed.
pub fn write_atomic_with<F>(path: &Path, write: F) -> Result<(), OutputError>
where
    F: FnOnce(&Path) -> std::io::Result<()>,
{
    create_parent(path)?;
    let tmp = temp_path(path);
    let result = write(&tmp).map_err(|source| io_error("write", path, source));
    let result = result.and_then(|()| {
        std::fs::rename(&tmp, path).map_err(|source| io_error("rename into", path, source))
    });
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

/// Creates `dir` and its parents if missing.
pub fn create_dir(dir: &Path) -> Result<(), OutputError> {
    std::fs::create_dir_all(dir).map_err(|source| io_error("create directory", dir, source))
}

fn create_parent(path: &Path) -> Result<(), OutputError> {
    match path.parent() {
        Some(dir) if !dir.as_os_str().is_empty() => create_dir(dir),
        _ => Ok(()),
    }
}

/// `dir/.name.tmp-<pid>.<ext>`: hidden, unique per process, same extension (plotters picks
/// the image format from it).
fn temp_path(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy())
        .unwrap_or_default();
    let mut tmp = format!(".{name}.tmp-{}", std::process::id());
    if let Some(ext) = path.extension() {
        tmp = format!("{tmp}.{}", ext.to_string_lossy());
    }
    path.with_file_name(tmp)
}

pub(crate) fn io_error(action: &'static str, path: &Path, source: std::io::Error) -> OutputError {
    OutputError::Io {
        action,
        path: path.to_path_buf(),
        source,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let dir =
            std::env::temp_dir().join(format!("magswim-atomic-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        dir
    }

    #[test]
    fn writes_creating_directories_and_leaves_no_temp_file() {
        let dir = scratch("ok");
        let path = dir.join("a/b/out.txt");
        write_atomic(&path, b"hello").unwrap();
        write_atomic(&path, b"again").unwrap();
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "again");
        let entries: Vec<_> = std::fs::read_dir(path.parent().unwrap()).unwrap().collect();
        assert_eq!(entries.len(), 1);
        std::fs::remove_dir_all(dir).unwrap();
    }

    #[test]
    fn failure_names_the_path_and_cleans_up() {
        let dir = scratch("fail");
        let path = dir.join("out.csv");
        let err = write_atomic_with(&path, |tmp| {
            std::fs::write(tmp, "partial")?;
            Err(std::io::Error::other("disk full"))
        })
        .unwrap_err();
        assert!(err.to_string().starts_with("cannot write '"), "{err}");
        assert!(err.to_string().contains("out.csv"), "{err}");
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 0);
        std::fs::remove_dir_all(dir).unwrap();
    }

    #[test]
    fn a_file_in_place_of_the_directory_is_reported() {
        let dir = scratch("blocked");
        write_atomic(&dir.join("file"), b"x").unwrap();
        let err = write_atomic(&dir.join("file/out.json"), b"{}").unwrap_err();
        assert!(
            err.to_string().starts_with("cannot create directory"),
            "{err}"
        );
        std::fs::remove_dir_all(dir).unwrap();
    }
}
