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

/// Reads the JSON file at `path` into a `T`, `None` when there is no such file (a manifest
/// that a campaign's first run writes and a resumed one must match).
pub fn read_json_if_exists<T: serde::de::DeserializeOwned>(
    path: &Path,
) -> Result<Option<T>, OutputError> {
    if !path.exists() {
        return Ok(None);
    }
    let text = std::fs::read_to_string(path).map_err(|source| OutputError::Io {
        action: "read",
        path: path.to_path_buf(),
        source,
    })?;
    serde_json::from_str(&text)
        .map(Some)
        .map_err(|e| OutputError::Data {
            path: path.to_path_buf(),
            message: e.to_string(),
        })
}
