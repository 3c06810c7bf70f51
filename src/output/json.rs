//! Pretty-printed JSON files.

use super::atomic::write_atomic;
use super::OutputError;
use std::path::Path;

/// Writes `value` as pretty JSON with a trailing newline, atomically.
pub fn write_json<T: serde::Serialize + ?Sized>(path: &Path, value: &T) -> Result<(), OutputError> {
    let mut text = serde_json::to_string_pretty(value).map_err(|e| OutputError::Serialize {
        path: path.to_path_buf(),
        message: e.to_string(),
    })?;
    text.push('\n');
    write_atomic(path, text.as_bytes())
}
