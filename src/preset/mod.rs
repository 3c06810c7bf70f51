//! TOML presets: runnable problem descriptions, validated field by field.
//!
//! A preset is read into a [`toml::Table`], command-line overrides (`--set KEY=VALUE`) are
//! applied to that table by dotted path ([`apply_overrides`]), and only then is it
//! deserialized (unknown keys rejected) and validated ([`Preset::from_table`]). The `scene`
//! key chooses the schema: [`cantilever`] (a shell strip under an end load),
//! [`resistance`] (rigid bodies and walls in a Stokes fluid) or [`swimmer`] (the paper's
//! foldable swimmer driven by a field protocol). Every error names the dotted
//! field, the allowed range and quotes the bad value, for example
//! `'geometry.thickness' must be > 0 mm, got -0.1` or
//! `'bodies.0.mesh.radius' must be > 0 mm, got -1.0`.
//!
//! Array entries are addressed by their 0-based index as a path segment (`bodies.0.name`);
//! [`FieldDoc`] keys write it as `<i>` (`bodies.<i>.name`).
//!
//! Units: mm, N, s (moduli in N/mm², moments in N·mm, viscosity in N·s/mm²). [`fields`]
//! lists every key of a scene with its unit and allowed values; the preset reference,
//! docs/presets.md, is written from it.

pub mod cantilever;
pub mod resistance;
pub mod swimmer;

pub use cantilever::{
    CantileverPreset, ElementSpec, Geometry, Load, Material, MeshSpec, CANTILEVER_FIELDS,
    MAX_DIVISIONS, MAX_NEWTON_ITERATIONS, MAX_ROTATION_INCREMENT, MAX_STEPS,
};
pub use resistance::{
    BodyMesh, BodyMotion, BodySpec, FieldPlane, FieldSlice, FieldSpec, Fluid, ResistancePreset,
    MAX_NODES, RESISTANCE_FIELDS,
};
pub use swimmer::{ProtocolSpec, SwimmerPreset, SWIMMER_FIELDS};

pub(crate) use crate::scene::schema::field;
pub use crate::scene::schema::{doc_key, field_doc, fmt_f64, is_index, FieldDoc, INDEX};
pub use crate::scene::Scene;
use serde::de::DeserializeOwned;
use serde::Serialize;
use std::fmt::Display;
use std::path::{Path, PathBuf};

/// Every key a preset of `scene` may hold (and `--set` may override), in file order.
pub fn fields(scene: Scene) -> &'static [FieldDoc] {
    match scene {
        Scene::Cantilever => CANTILEVER_FIELDS,
        Scene::Resistance => RESISTANCE_FIELDS,
        Scene::Swimmer => swimmer::swimmer_fields(),
    }
}

/// What can go wrong reading, overriding or validating a preset.
#[derive(Debug, thiserror::Error)]
pub enum PresetError {
    /// The preset file could not be read.
    #[error("cannot read preset '{path}'")]
    Read {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// An error in the preset file `path`.
    #[error("in preset '{path}'")]
    InFile {
        path: PathBuf,
        #[source]
        source: Box<PresetError>,
    },
    /// The text is not valid TOML (the message carries line and column).
    #[error("not valid TOML: {0}")]
    Syntax(String),
    /// The TOML does not match the schema (unknown key, missing key, wrong type).
    #[error("{0}")]
    Schema(String),
    /// A value is outside its allowed range.
    #[error("'{key}' must be {allowed}, got {got}")]
    Invalid {
        key: String,
        allowed: String,
        got: String,
    },
    /// A `--set` argument is not `KEY=VALUE`.
    #[error("override '{arg}' is not of the form KEY=VALUE")]
    OverrideSyntax { arg: String },
    /// A `--set` key is not a preset field.
    #[error("unknown key '{key}' in override '{arg}' (known keys: {known})")]
    UnknownKey {
        key: String,
        arg: String,
        known: String,
    },
    /// A `--set` key runs through a value that is not a table.
    #[error("cannot set '{key}': '{parent}' is not a table in the preset")]
    NotATable { key: String, parent: String },
    /// A `--set` key indexes an array past its end (`len` appends a new entry).
    #[error("cannot set '{key}': '{parent}' has {len} entries, so its index must be in 0..={len} ({len} appends one), got {index}")]
    BadIndex {
        key: String,
        parent: String,
        index: usize,
        len: usize,
    },
    /// A body's mesh could not be built, read or checked; `key` is its dotted path.
    #[error("'{key}': {what}")]
    Mesh {
        key: String,
        what: String,
        #[source]
        source: Box<crate::mesh::MeshError>,
    },
    /// The preset could not be written as TOML.
    #[error("cannot write the preset as TOML: {0}")]
    Serialize(String),
    /// The protocol as it would run takes too many steps.
    #[error(transparent)]
    StepBudget(#[from] crate::scene::swimmer::StepBudgetError),
}

/// A validated preset of any scene.
#[derive(Clone, Debug, PartialEq)]
pub enum Preset {
    Cantilever(CantileverPreset),
    Resistance(ResistancePreset),
    Swimmer(SwimmerPreset),
}

impl Preset {
    /// Parses, deserializes and validates preset text.
    pub fn from_toml_str(text: &str) -> Result<Preset, PresetError> {
        Preset::from_table(parse_table(text)?)
    }

    /// Reads, parses and validates the preset file `path`; errors name the file.
    pub fn load(path: &Path) -> Result<Preset, PresetError> {
        Preset::load_with_overrides(path, &[] as &[&str])
    }

    /// Reads `path`, applies `--set` style `overrides` (see [`apply_overrides`]) and validates.
    /// File paths inside the preset (gmsh meshes) are taken relative to the preset file's
    /// directory and made absolute, so the resolved preset runs from anywhere.
    pub fn load_with_overrides<S: AsRef<str>>(
        path: &Path,
        overrides: &[S],
    ) -> Result<Preset, PresetError> {
        let mut table = read_table(path)?;
        apply_overrides(&mut table, overrides)?;
        let mut preset = Preset::from_table(table).map_err(|e| in_file(path, e))?;
        if let Preset::Resistance(r) = &mut preset {
            let dir = path.parent().unwrap_or(Path::new(""));
            r.resolve_paths(dir);
        }
        Ok(preset)
    }

    /// Deserializes (unknown keys rejected) and validates a preset table; its `scene` key
    /// chooses the schema.
    pub fn from_table(table: toml::Table) -> Result<Preset, PresetError> {
        match scene_of(&table)? {
            Scene::Cantilever => CantileverPreset::from_table(table).map(Preset::Cantilever),
            Scene::Resistance => ResistancePreset::from_table(table).map(Preset::Resistance),
            Scene::Swimmer => SwimmerPreset::from_table(table).map(Preset::Swimmer),
        }
    }

    /// The fully resolved preset (defaults included) as TOML text.
    pub fn to_toml_string(&self) -> Result<String, PresetError> {
        match self {
            Preset::Cantilever(p) => to_toml(p),
            Preset::Resistance(p) => to_toml(p),
            Preset::Swimmer(p) => to_toml(p),
        }
    }

    /// Identifier and output directory name.
    pub fn name(&self) -> &str {
        match self {
            Preset::Cantilever(p) => &p.name,
            Preset::Resistance(p) => &p.name,
            Preset::Swimmer(p) => &p.name,
        }
    }

    /// Free text.
    pub fn description(&self) -> &str {
        match self {
            Preset::Cantilever(p) => &p.description,
            Preset::Resistance(p) => &p.description,
            Preset::Swimmer(p) => &p.description,
        }
    }

    pub fn scene(&self) -> Scene {
        match self {
            Preset::Cantilever(_) => Scene::Cantilever,
            Preset::Resistance(_) => Scene::Resistance,
            Preset::Swimmer(_) => Scene::Swimmer,
        }
    }
}

/// The `scene` of a preset table, with the usual field-naming errors.
fn scene_of(table: &toml::Table) -> Result<Scene, PresetError> {
    let Some(value) = table.get("scene") else {
        return Err(PresetError::Schema("missing field `scene`".into()));
    };
    value.clone().try_into().map_err(|e: toml::de::Error| {
        let doc = describe(&HEADER_FIELDS[2]);
        let message = e.to_string();
        PresetError::Schema(format!("'scene': {} (allowed: {doc})", message.trim_end()))
    })
}

/// The keys every scene has, first in every preset.
pub(crate) const HEADER_FIELDS: [FieldDoc; 3] = [
    field("name", "", "a non-empty string of [A-Za-z0-9_-]"),
    field("description", "", "any string; default empty"),
    field("scene", "", "\"cantilever\", \"resistance\" or \"swimmer\""),
];

pub(crate) fn to_toml<T: Serialize>(value: &T) -> Result<String, PresetError> {
    toml::to_string(value).map_err(|e| PresetError::Serialize(e.to_string()))
}

/// Reads the preset file `path` into a TOML table (no schema check yet).
pub fn read_table(path: &Path) -> Result<toml::Table, PresetError> {
    let text = std::fs::read_to_string(path).map_err(|source| PresetError::Read {
        path: path.to_path_buf(),
        source,
    })?;
    parse_table(&text).map_err(|e| in_file(path, e))
}

/// Parses TOML text into a table (no schema check yet).
pub fn parse_table(text: &str) -> Result<toml::Table, PresetError> {
    toml::from_str(text).map_err(|e| PresetError::Syntax(e.to_string().trim_end().to_string()))
}

/// Applies `KEY=VALUE` overrides to a preset table, in order (a later one wins).
///
/// `KEY` is a dotted path that must be one of the [`fields`] of the table's scene (all scenes'
/// keys while the table has no valid `scene`); missing tables are created. An array entry is
/// addressed by its 0-based index (`bodies.0.mesh.subdivisions`); the index one past the end
/// appends a new entry (`bodies.2.name=wall` on a preset with two bodies). A key may also name
/// a whole table or array entry when the value is an inline table (or an array), which
/// replaces it: `bodies.0.mesh={kind="cube-sphere", radius=0.1, n=4}`.
///
/// `VALUE` is parsed as a TOML value (`10`, `1e-8`, `"text"`, `true`, `[1, 0, 0]`); when it
/// does not parse it is taken as a string, so `--set mesh.diagonal=left` works unquoted. Type
/// and range errors surface in [`Preset::from_table`], naming the key.
pub fn apply_overrides<S: AsRef<str>>(
    table: &mut toml::Table,
    overrides: &[S],
) -> Result<(), PresetError> {
    for arg in overrides {
        let docs = match scene_of(table) {
            Ok(scene) => fields(scene).to_vec(),
            Err(_) => all_fields(),
        };
        let (key, value) = parse_override(arg.as_ref(), &docs)?;
        set_dotted(table, &key, value)?;
    }
    Ok(())
}

/// The keys of every scene, without repeats.
fn all_fields() -> Vec<FieldDoc> {
    let mut out: Vec<FieldDoc> = Vec::new();
    for doc in CANTILEVER_FIELDS
        .iter()
        .chain(RESISTANCE_FIELDS)
        .chain(swimmer::swimmer_fields())
    {
        if !out.iter().any(|d| d.key == doc.key) {
            out.push(*doc);
        }
    }
    out
}

/// Splits `KEY=VALUE` and parses the value; the key must be a known field, or a table that
/// holds known fields when the value is a table or an array.
fn parse_override(arg: &str, docs: &[FieldDoc]) -> Result<(String, toml::Value), PresetError> {
    let Some((key, raw)) = arg.split_once('=') else {
        return Err(PresetError::OverrideSyntax { arg: arg.into() });
    };
    let key = key.trim();
    let value = parse_value(raw.trim());
    let generic = doc_key(key);
    let is_field = docs.iter().any(|f| f.key == generic);
    let is_table = matches!(value, toml::Value::Table(_) | toml::Value::Array(_))
        && docs
            .iter()
            .any(|f| f.key.starts_with(&format!("{generic}.")));
    if !is_field && !is_table {
        let known = docs.iter().map(|f| f.key).collect::<Vec<_>>().join(", ");
        return Err(PresetError::UnknownKey {
            key: key.into(),
            arg: arg.into(),
            known,
        });
    }
    Ok((key.to_string(), value))
}

/// A command-line value as TOML, falling back to a plain string.
fn parse_value(raw: &str) -> toml::Value {
    let parsed: Result<toml::Table, _> = toml::from_str(&format!("v = {raw}"));
    match parsed {
        Ok(mut t) if t.len() == 1 => t.remove("v").unwrap_or_else(|| raw.into()),
        _ => toml::Value::String(raw.to_string()),
    }
}

/// Sets `table[a][b]... = value` for the dotted `key`, creating missing tables (and arrays,
/// where the next segment is an index) and appending an array entry at index `len`.
fn set_dotted(table: &mut toml::Table, key: &str, value: toml::Value) -> Result<(), PresetError> {
    let parts: Vec<&str> = key.split('.').collect();
    let mut root = toml::Value::Table(std::mem::take(table));
    let result = set_path(&mut root, &parts, 0, key, value);
    if let toml::Value::Table(t) = root {
        *table = t;
    }
    result
}

/// Sets `parts[depth..]` below `node`, the value at `parts[..depth]`.
fn set_path(
    node: &mut toml::Value,
    parts: &[&str],
    depth: usize,
    key: &str,
    value: toml::Value,
) -> Result<(), PresetError> {
    let part = parts[depth];
    let parent = || parts[..depth].join(".");
    let fresh = |next: &str| {
        if is_index(next) {
            toml::Value::Array(Vec::new())
        } else {
            toml::Value::Table(toml::Table::new())
        }
    };
    let last = depth + 1 == parts.len();
    let child = match node {
        toml::Value::Table(t) => {
            if last {
                t.insert(part.to_string(), value);
                return Ok(());
            }
            t.entry(part.to_string())
                .or_insert_with(|| fresh(parts[depth + 1]))
        }
        toml::Value::Array(items) => {
            let index = Some(part)
                .filter(|p| is_index(p))
                .and_then(|p| p.parse().ok());
            let Some(index) = index else {
                return Err(PresetError::NotATable {
                    key: key.into(),
                    parent: parent(),
                });
            };
            let len = items.len();
            if index > len {
                return Err(PresetError::BadIndex {
                    key: key.into(),
                    parent: parent(),
                    index,
                    len,
                });
            }
            if last {
                if index == len {
                    items.push(value);
                } else {
                    items[index] = value;
                }
                return Ok(());
            }
            if index == len {
                items.push(fresh(parts[depth + 1]));
            }
            &mut items[index]
        }
        _ => {
            return Err(PresetError::NotATable {
                key: key.into(),
                parent: parent(),
            })
        }
    };
    set_path(child, parts, depth + 1, key, value)
}

/// `e` as an error in the preset file `path`.
pub fn in_file(path: &Path, e: PresetError) -> PresetError {
    PresetError::InFile {
        path: path.to_path_buf(),
        source: Box::new(e),
    }
}

/// Deserializes `table`, the value at the dotted path `prefix` (empty for the whole preset),
/// into `T`; errors name the full dotted path and, when documented in `docs`, the allowed
/// values.
pub(crate) fn deserialize_at<T: DeserializeOwned>(
    table: toml::Table,
    prefix: &str,
    docs: &[FieldDoc],
) -> Result<T, PresetError> {
    toml::Value::Table(table)
        .try_into()
        .map_err(|e| schema_error(e, prefix, docs))
}

/// Rewrites a deserialization error as `'key': message (allowed: ...)` when it names a field,
/// `in 'table': message` when it names a table; `prefix` is prepended to toml's path.
fn schema_error(e: toml::de::Error, prefix: &str, docs: &[FieldDoc]) -> PresetError {
    let text = e.to_string();
    let text = text.trim_end();
    let (message, path) = match text.rsplit_once("\nin `") {
        Some((message, path)) => (message.trim(), path.trim_end_matches('`')),
        None => (text, ""),
    };
    let path = match (prefix, path) {
        ("", path) => path.to_string(),
        (prefix, "") => prefix.to_string(),
        (prefix, path) => format!("{prefix}.{path}"),
    };
    if path.is_empty() {
        return PresetError::Schema(message.to_string());
    }
    match field_doc(docs, &path) {
        Some(doc) => {
            PresetError::Schema(format!("'{path}': {message} (allowed: {})", describe(doc)))
        }
        None => PresetError::Schema(format!("in '{path}': {message}")),
    }
}

/// "allowed values [unit]" for messages.
pub(crate) fn describe(doc: &FieldDoc) -> String {
    if doc.unit.is_empty() {
        doc.allowed.to_string()
    } else {
        format!("{}, in {}", doc.allowed, doc.unit)
    }
}

/// `[x, y, z]` for messages, each in [`fmt_f64`] form.
pub(crate) fn fmt_vec3(v: &[f64; 3]) -> String {
    format!("[{}, {}, {}]", fmt_f64(v[0]), fmt_f64(v[1]), fmt_f64(v[2]))
}

pub(crate) fn check(
    ok: bool,
    key: &str,
    allowed: impl Display,
    got: impl Display,
) -> Result<(), PresetError> {
    if ok {
        return Ok(());
    }
    Err(PresetError::Invalid {
        key: key.into(),
        allowed: allowed.to_string(),
        got: got.to_string(),
    })
}

pub(crate) fn finite(key: &str, x: f64) -> Result<(), PresetError> {
    check(x.is_finite(), key, "finite", fmt_f64(x))
}

/// Every component finite.
pub(crate) fn finite_vec3(key: &str, v: &[f64; 3]) -> Result<(), PresetError> {
    check(
        v.iter().all(|x| x.is_finite()),
        key,
        "three finite numbers",
        fmt_vec3(v),
    )
}

/// `x` finite and > 0 (`unit` for the message, may be empty).
pub(crate) fn positive(key: &str, unit: &str, x: f64) -> Result<(), PresetError> {
    finite(key, x)?;
    let allowed = format!("> 0 {unit}");
    check(x > 0.0, key, allowed.trim_end(), fmt_f64(x))
}

pub(crate) fn in_range_usize(key: &str, x: usize, lo: usize, hi: usize) -> Result<(), PresetError> {
    check((lo..=hi).contains(&x), key, format!("in {lo}..={hi}"), x)
}

/// Names of presets and bodies: non-empty, characters [A-Za-z0-9_-].
pub(crate) fn validate_name(key: &str, name: &str) -> Result<(), PresetError> {
    let ok = !name.is_empty()
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-');
    check(
        ok,
        key,
        "a non-empty string of [A-Za-z0-9_-]",
        format!("'{name}'"),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    const END_MOMENT: &str = include_str!("../../presets/cantilever-end-moment.toml");
    const SPHERE_DRAG: &str = include_str!("../../presets/sphere-drag.toml");

    fn overridden(text: &str, overrides: &[&str]) -> Result<toml::Table, PresetError> {
        let mut t = parse_table(text).unwrap();
        apply_overrides(&mut t, overrides)?;
        Ok(t)
    }

    #[test]
    fn doc_keys_replace_indices() {
        assert_eq!(doc_key("bodies.0.mesh.radius"), "bodies.<i>.mesh.radius");
        assert_eq!(doc_key("bodies.12"), "bodies.<i>");
        assert_eq!(doc_key("geometry.length"), "geometry.length");
        assert!(field_doc(RESISTANCE_FIELDS, "bodies.3.mesh.kind").is_some());
        assert!(field_doc(CANTILEVER_FIELDS, "bodies.3.mesh.kind").is_none());
    }

    #[test]
    fn the_scene_chooses_the_schema() {
        assert_eq!(
            Preset::from_toml_str(END_MOMENT).unwrap().scene(),
            Scene::Cantilever
        );
        let p = Preset::from_toml_str(SPHERE_DRAG).unwrap();
        assert_eq!((p.scene(), p.name()), (Scene::Resistance, "sphere-drag"));
        let e = Preset::from_toml_str("name = \"a\"\n").unwrap_err();
        assert_eq!(e.to_string(), "missing field `scene`");
        let e = Preset::from_toml_str("scene = \"rocket\"\n").unwrap_err();
        assert_eq!(
            e.to_string(),
            "'scene': unknown variant `rocket`, expected one of `cantilever`, `resistance`, \
             `swimmer` (allowed: \"cantilever\", \"resistance\" or \"swimmer\")"
        );
    }

    #[test]
    fn overrides_index_arrays_and_append_at_the_end() {
        let t = overridden(
            SPHERE_DRAG,
            &[
                "bodies.0.mesh.subdivisions=2",
                "bodies.1.name=wall",
                "bodies.1.motion=still",
                "bodies.1.mesh={kind=\"plate\", center=[0, 0, -1], side=4, n=4, ratio=1}",
            ],
        )
        .unwrap();
        let bodies = t["bodies"].as_array().unwrap();
        assert_eq!(bodies.len(), 2);
        assert_eq!(bodies[0]["mesh"]["subdivisions"].as_integer(), Some(2));
        assert_eq!(bodies[1]["mesh"]["kind"].as_str(), Some("plate"));
        let p = ResistancePreset::from_table(t).unwrap();
        assert_eq!(p.bodies[1].name, "wall");
        assert_eq!(p.bodies[1].motion, BodyMotion::Still);
    }

    #[test]
    fn overrides_past_the_end_of_an_array_are_rejected() {
        let e = overridden(SPHERE_DRAG, &["bodies.3.name=x"]).unwrap_err();
        assert_eq!(
            e.to_string(),
            "cannot set 'bodies.3.name': 'bodies' has 1 entries, so its index must be in \
             0..=1 (1 appends one), got 3"
        );
        let e = overridden(SPHERE_DRAG, &["bodies.name=x"]).unwrap_err();
        assert!(e.to_string().contains("unknown key 'bodies.name'"), "{e}");
        let e = overridden(SPHERE_DRAG, &["bodies.0.mesh.radius.0=1"]).unwrap_err();
        assert!(
            e.to_string()
                .contains("unknown key 'bodies.0.mesh.radius.0'"),
            "{e}"
        );
    }

    #[test]
    fn whole_tables_may_be_replaced_by_inline_tables_only() {
        let e = overridden(SPHERE_DRAG, &["bodies.0.mesh=3"]).unwrap_err();
        assert!(e.to_string().contains("unknown key 'bodies.0.mesh'"), "{e}");
        let t = overridden(
            SPHERE_DRAG,
            &["bodies.0.mesh={kind=\"cube-sphere\", radius=0.1, n=3}"],
        )
        .unwrap();
        let p = ResistancePreset::from_table(t).unwrap();
        assert!(matches!(p.bodies[0].mesh, BodyMesh::CubeSphere(_)));
    }

    #[test]
    fn override_keys_follow_the_scene_of_the_table() {
        let e = overridden(END_MOMENT, &["fluid.viscosity=1"]).unwrap_err();
        assert!(
            e.to_string().contains("unknown key 'fluid.viscosity'"),
            "{e}"
        );
        let e = overridden(SPHERE_DRAG, &["steps=3"]).unwrap_err();
        assert!(e.to_string().contains("unknown key 'steps'"), "{e}");
        // Without a valid scene every scene's keys are accepted; the schema check decides.
        let mut t = toml::Table::new();
        apply_overrides(&mut t, &["steps=3", "fluid.viscosity=1"]).unwrap();
        assert_eq!(t.len(), 2);
    }
}
