//! The keys of a scene's specification: each with its dotted path, unit and allowed values,
//! the one list that validation messages, `--set`, the explorer and the docs read.

/// One preset key: its dotted path, unit and allowed values (used in messages and docs).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FieldDoc {
    /// Dotted TOML path, e.g. `geometry.thickness`; an array index is written `<i>`
    /// (`bodies.<i>.mesh.radius`).
    pub key: &'static str,
    /// Unit, empty when dimensionless or not a number.
    pub unit: &'static str,
    /// Allowed values, in words.
    pub allowed: &'static str,
}

pub const fn field(key: &'static str, unit: &'static str, allowed: &'static str) -> FieldDoc {
    FieldDoc { key, unit, allowed }
}

/// The path segment [`FieldDoc`] keys use for an array index.
pub const INDEX: &str = "<i>";

/// The documentation entry of a dotted key in `docs`, if the key exists. Numeric path
/// segments (array indices, `bodies.0.name`) match `<i>`.
pub fn field_doc<'a>(docs: &'a [FieldDoc], key: &str) -> Option<&'a FieldDoc> {
    let generic = doc_key(key);
    docs.iter().find(|f| f.key == generic)
}

/// `key` with every all-digit segment replaced by `<i>`: `bodies.0.mesh` → `bodies.<i>.mesh`.
pub fn doc_key(key: &str) -> String {
    key.split('.')
        .map(|part| if is_index(part) { INDEX } else { part })
        .collect::<Vec<_>>()
        .join(".")
}

/// Whether a dotted-path segment is an array index (all digits).
pub fn is_index(part: &str) -> bool {
    !part.is_empty() && part.bytes().all(|b| b.is_ascii_digit())
}

/// Formats a float for messages: shortest round-trip form, `1e-9`, `-0.1`, `2.0`, `NaN`.
pub fn fmt_f64(x: f64) -> String {
    format!("{x:?}")
}
