//! Numeric CSV tables: a header row, then one row of floats per record.

use super::atomic::write_atomic;
use super::OutputError;
use std::fmt::Write as _;
use std::path::Path;

/// CSV text of `rows` under `header`; floats in shortest round-trip form (`0.1`, `1e-9`).
/// Every row must have as many values as the header has columns.
pub fn csv_string(header: &[&str], rows: &[Vec<f64>]) -> Result<String, String> {
    let mut text = header.join(",");
    text.push('\n');
    for (i, row) in rows.iter().enumerate() {
        if row.len() != header.len() {
            return Err(format!(
                "row {i} has {} values, the header {} columns",
                row.len(),
                header.len()
            ));
        }
        let cells: Vec<String> = row.iter().map(|v| format!("{v:?}")).collect();
        let _ = writeln!(text, "{}", cells.join(","));
    }
    Ok(text)
}

/// Writes a CSV table atomically (see [`csv_string`]).
pub fn write_csv(path: &Path, header: &[&str], rows: &[Vec<f64>]) -> Result<(), OutputError> {
    let text = csv_string(header, rows).map_err(|message| OutputError::Data {
        path: path.to_path_buf(),
        message,
    })?;
    write_atomic(path, text.as_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn header_then_rows_in_round_trip_form() {
        let text = csv_string(&["a", "b"], &[vec![0.1, -2.0], vec![1e-9, 3.5]]).unwrap();
        assert_eq!(text, "a,b\n0.1,-2.0\n1e-9,3.5\n");
    }

    #[test]
    fn ragged_rows_are_rejected() {
        let err = csv_string(&["a", "b"], &[vec![1.0]]).unwrap_err();
        assert!(err.contains("row 0 has 1 values"), "{err}");
    }
}
