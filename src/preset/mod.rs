//! TOML presets: runnable problem descriptions, validated field by field.
//!
//! A preset is read into a [`toml::Table`], command-line overrides (`--set KEY=VALUE`) are
//! applied to that table by dotted path ([`apply_overrides`]), and only then is it
//! deserialized (unknown keys rejected) and validated ([`Preset::from_table`]). The `scene`
//! key chooses the schema: [`cantilever`] (a shell strip under an end load),
//! [`resistance`] (rigid bodies and walls in a Stokes fluid) or [`swimmer`] (the paper's
//! foldable swimmer driven by a field protocol). Every error names the dotted
//! field, the allowed range and quotes the bad value, for example
//! `'geometry.thickness' must be in (0, 10000] mm, got -0.1` or
//! `'bodies.0.mesh.radius' must be > 0 mm, got -1.0`.
//!
//! Array entries are addressed by their 0-based index as a path segment (`bodies.0.name`);
//! [`Field`] keys write it as `<i>` (`bodies.<i>.name`).
//!
//! Units: mm, N, s (moduli in N/mm², moments in N·mm, viscosity in N·s/mm²). [`fields`]
//! lists every key of a scene with its unit, default, check and help: the numeric checks of
//! validation ([`verify_table`]), the keys `--set` knows, the explorer's rows and the preset
//! reference in docs/presets.md ([`reference_markdown`]) are all read from it.

pub mod cantilever;
pub mod resistance;
pub mod runnable;
pub mod shell;
pub mod swimmer;

pub use cantilever::{
    CantileverPreset, ElementSpec, Geometry, Load, Material, MeshSpec, CANTILEVER_FIELDS,
    MAX_DIVISIONS, MAX_NEWTON_ITERATIONS, MAX_ROTATION_INCREMENT, MAX_STEPS,
};
pub use resistance::{
    BodyMesh, BodyMotion, BodySpec, DiskMesh, FieldPlane, FieldSlice, FieldSpec, Fluid,
    ResistancePreset, MAX_NODES, RESISTANCE_FIELDS,
};
pub use shell::{ShellPreset, SHELL_FIELDS};
pub use swimmer::{ProtocolSpec, SwimmerPreset, SWIMMER_FIELDS};

pub use crate::scene::schema::{doc_key, field_doc, fmt_f64, is_index, Field, INDEX};
use crate::scene::schema::{field, Check, DefaultValue, Value, Violation};
pub use crate::scene::Scene;
use serde::de::DeserializeOwned;
use serde::Serialize;
use std::fmt::Display;
use std::path::{Path, PathBuf};

/// Every key a preset of `scene` may hold (and `--set` may override), grouped as the
/// explorer and the docs show them.
pub fn fields(scene: Scene) -> &'static [Field] {
    match scene {
        Scene::Cantilever => CANTILEVER_FIELDS,
        Scene::Resistance => RESISTANCE_FIELDS,
        Scene::Swimmer => swimmer::swimmer_fields(),
        Scene::Shell => SHELL_FIELDS,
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
    /// Boxed: a swimmer preset is twice the size of the others.
    Swimmer(Box<SwimmerPreset>),
    Shell(Box<ShellPreset>),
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
        let dir = path.parent().unwrap_or(Path::new(""));
        match &mut preset {
            Preset::Resistance(r) => r.resolve_paths(dir),
            Preset::Shell(s) => s.resolve_paths(dir),
            _ => {}
        }
        Ok(preset)
    }

    /// Deserializes (unknown keys rejected) and validates a preset table; its `scene` key
    /// chooses the schema.
    pub fn from_table(table: toml::Table) -> Result<Preset, PresetError> {
        match scene_of(&table)? {
            Scene::Cantilever => CantileverPreset::from_table(table).map(Preset::Cantilever),
            Scene::Resistance => ResistancePreset::from_table(table).map(Preset::Resistance),
            Scene::Swimmer => {
                SwimmerPreset::from_table(table).map(|p| Preset::Swimmer(Box::new(p)))
            }
            Scene::Shell => ShellPreset::from_table(table).map(|p| Preset::Shell(Box::new(p))),
        }
    }

    /// The fully resolved preset (defaults included) as TOML text.
    pub fn to_toml_string(&self) -> Result<String, PresetError> {
        match self {
            Preset::Cantilever(p) => to_toml(p),
            Preset::Resistance(p) => to_toml(p),
            Preset::Swimmer(p) => to_toml(p),
            Preset::Shell(p) => to_toml(p),
        }
    }

    /// Identifier and output directory name.
    pub fn name(&self) -> &str {
        match self {
            Preset::Cantilever(p) => &p.name,
            Preset::Resistance(p) => &p.name,
            Preset::Swimmer(p) => &p.name,
            Preset::Shell(p) => &p.name,
        }
    }

    /// Free text.
    pub fn description(&self) -> &str {
        match self {
            Preset::Cantilever(p) => &p.description,
            Preset::Resistance(p) => &p.description,
            Preset::Swimmer(p) => &p.description,
            Preset::Shell(p) => &p.description,
        }
    }

    pub fn scene(&self) -> Scene {
        match self {
            Preset::Cantilever(_) => Scene::Cantilever,
            Preset::Resistance(_) => Scene::Resistance,
            Preset::Swimmer(_) => Scene::Swimmer,
            Preset::Shell(_) => Scene::Shell,
        }
    }
}

/// The preset reference of `scene` as Markdown, one table per group: what docs/presets.md
/// holds between `<!-- schema:SCENE begin -->` and `<!-- schema:SCENE end -->`.
pub fn reference_markdown(scene: Scene) -> String {
    crate::scene::schema::markdown(fields(scene))
}

/// The `scene` of a preset table, with the usual field-naming errors.
fn scene_of(table: &toml::Table) -> Result<Scene, PresetError> {
    let Some(value) = table.get("scene") else {
        return Err(PresetError::Schema("missing field `scene`".into()));
    };
    value.clone().try_into().map_err(|e: toml::de::Error| {
        let doc = HEADER_FIELDS[2].describe();
        let message = e.to_string();
        PresetError::Schema(format!("'scene': {} (allowed: {doc})", message.trim_end()))
    })
}

/// What names of presets and bodies allow.
const NAME: &str = "a non-empty string of [A-Za-z0-9_-]";

/// The groups (the explorer's headings and the docs' tables) several scenes share: the keys
/// at a preset's top level, and the usual tables.
pub(crate) const TOP: &str = "Preset";
pub(crate) const GEOMETRY: &str = "Geometry";
pub(crate) const MATERIAL: &str = "Material";
pub(crate) const FLUID: &str = "Fluid";
pub(crate) const NUMERICS: &str = "Numerics";

/// The keys every scene has, first in every preset.
pub(crate) const HEADER_FIELDS: [Field; 3] = [
    field(TOP, "name", "", Check::Code(NAME)).help("identifier; the output directory name"),
    field(TOP, "description", "", Check::Code("any string"))
        .or(DefaultValue::Text("empty"))
        .help("free text"),
    field(
        TOP,
        "scene",
        "",
        Check::OneOf(&["cantilever", "resistance", "swimmer", "shell"]),
    )
    .help("the problem type: chooses the schema"),
];

/// The `[newton]` keys every solve has, with the scene's default tolerances: relative
/// residual, translation correction (relative to the model size) and rotation correction
/// (rad).
pub(crate) const fn newton_fields(group: &'static str, tolerances: [f64; 3]) -> [Field; 4] {
    let [residual, displacement, rotation] = tolerances;
    [
        field(
            group,
            "newton.max_iterations",
            "",
            Check::Integers(1, MAX_NEWTON_ITERATIONS),
        )
        .or(DefaultValue::Int(20))
        .help("Newton iterations per step before the step is cut"),
        field(group, "newton.tol_residual", "", Check::Above(0.0))
            .or(DefaultValue::Num(residual))
            .help("relative residual tolerance (forces, and moments divided by the model size)"),
        field(group, "newton.tol_displacement", "", Check::Above(0.0))
            .or(DefaultValue::Num(displacement))
            .help("translation correction tolerance, relative to the model size"),
        field(group, "newton.tol_rotation", "rad", Check::Above(0.0))
            .or(DefaultValue::Num(rotation))
            .help("rotation correction tolerance"),
    ]
}

/// The `[bem]` keys of a scene whose `bem.far_ratio` defaults to `far_ratio`
/// ([`crate::stokes::BemOptions`]).
pub(crate) const fn bem_fields(group: &'static str, far_ratio: f64) -> [Field; 3] {
    let (lo, hi) = resistance::SINGULAR_POINTS;
    [
        field(group, "bem.far_ratio", "", Check::Above(1.0))
            .or(DefaultValue::Num(far_ratio))
            .help(
                "regular 7-point rule when the centroid of a (sub)triangle is at least this many \
                 of its radii from the evaluation point, otherwise split into four",
            ),
        field(
            group,
            "bem.max_depth",
            "",
            Check::Integers(0, resistance::MAX_BEM_DEPTH),
        )
        .or(DefaultValue::Int(10))
        .help("deepest near-singular subdivision level"),
        field(group, "bem.singular_points", "", Check::Integers(lo, hi))
            .or(DefaultValue::Int(16))
            .help("Gauss points across the angle of the singular rule at the collocation node"),
    ]
}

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
fn all_fields() -> Vec<Field> {
    let mut out: Vec<Field> = Vec::new();
    for doc in CANTILEVER_FIELDS
        .iter()
        .chain(RESISTANCE_FIELDS)
        .chain(swimmer::swimmer_fields())
        .chain(SHELL_FIELDS)
    {
        if !out.iter().any(|d| d.key == doc.key) {
            out.push(*doc);
        }
    }
    out
}

/// Splits `KEY=VALUE` and parses the value; the key must be a known field, or a table that
/// holds known fields when the value is a table or an array.
fn parse_override(arg: &str, docs: &[Field]) -> Result<(String, toml::Value), PresetError> {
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
    docs: &[Field],
) -> Result<T, PresetError> {
    toml::Value::Table(table)
        .try_into()
        .map_err(|e| schema_error(e, prefix, docs))
}

/// Removes the array of tables `key` from `table` and deserializes its entries one by one, so
/// that an error names its entry (`key.i.field`): toml's own path leaves the index out.
pub(crate) fn take_entries<T: DeserializeOwned>(
    table: &mut toml::Table,
    key: &str,
    docs: &[Field],
) -> Result<Vec<T>, PresetError> {
    let items = match table.remove(key) {
        None => return Ok(Vec::new()),
        Some(toml::Value::Array(items)) => items,
        Some(other) => {
            return Err(PresetError::Schema(format!(
                "'{key}' must be an array of tables ([[{key}]]), got a {}",
                other.type_str()
            )))
        }
    };
    items
        .into_iter()
        .enumerate()
        .map(|(i, item)| {
            let prefix = format!("{key}.{i}");
            match item {
                toml::Value::Table(t) => deserialize_at(t, &prefix, docs),
                other => Err(PresetError::Schema(format!(
                    "'{prefix}' must be a table, got a {}",
                    other.type_str()
                ))),
            }
        })
        .collect()
}

/// Rewrites a deserialization error as `'key': message (allowed: ...)` when it names a field,
/// `in 'table': message` when it names a table; `prefix` is prepended to toml's path.
fn schema_error(e: toml::de::Error, prefix: &str, docs: &[Field]) -> PresetError {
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
            PresetError::Schema(format!("'{path}': {message} (allowed: {})", doc.describe()))
        }
        None => PresetError::Schema(format!("in '{path}': {message}")),
    }
}

/// `[x, y, z]` for messages, each in [`fmt_f64`] form.
pub(crate) fn fmt_vec3(v: &[f64; 3]) -> String {
    format!("[{}, {}, {}]", fmt_f64(v[0]), fmt_f64(v[1]), fmt_f64(v[2]))
}

/// Checks every value of `preset` (serialized to its resolved table) against the machine
/// check of its key in `fields`, in the order of `fields` and of array entries; the first
/// violation is returned as `'key' must be ALLOWED, got VALUE`, the key with its indices.
/// Rules that involve other keys, names and strings are checked in code.
pub fn verify_table(fields: &[Field], table: toml::Table) -> Result<(), PresetError> {
    let root = toml::Value::Table(table);
    for f in fields {
        if matches!(f.check, Check::Code(_) | Check::OneOf(_) | Check::Boolean) {
            continue;
        }
        let parts: Vec<&str> = f.key.split('.').collect();
        verify_at(f, &parts, &root, "")?;
    }
    Ok(())
}

/// [`verify_table`] below `node`, the value at the dotted path `path`; `parts` are the rest
/// of the key.
fn verify_at(f: &Field, parts: &[&str], node: &toml::Value, path: &str) -> Result<(), PresetError> {
    let Some((first, rest)) = parts.split_first() else {
        return verify_value(f, path, node);
    };
    match node {
        toml::Value::Array(items) if *first == INDEX => {
            for (i, item) in items.iter().enumerate() {
                verify_at(f, rest, item, &dotted(path, &i.to_string()))?;
            }
            Ok(())
        }
        toml::Value::Table(t) => match t.get(*first) {
            Some(v) => verify_at(f, rest, v, &dotted(path, first)),
            None => Ok(()),
        },
        _ => Ok(()),
    }
}

/// The check of `f` on the value `v` at `key`.
fn verify_value(f: &Field, key: &str, v: &toml::Value) -> Result<(), PresetError> {
    let number = |v: &toml::Value| v.as_float().or(v.as_integer().map(|n| n as f64));
    let floats: Vec<f64>;
    let value = match v {
        toml::Value::Integer(n) if matches!(f.check, Check::Integers(..)) => Value::Int(*n),
        toml::Value::Array(items) => {
            floats = items.iter().filter_map(number).collect();
            Value::Vector(&floats)
        }
        other => match number(other) {
            Some(x) => Value::Float(x),
            None => return Ok(()),
        },
    };
    f.verify(value).map_err(|e| invalid(key, e))
}

/// The dotted path `prefix.segment` (`segment` alone at the top level).
pub(crate) fn dotted(prefix: &str, segment: &str) -> String {
    if prefix.is_empty() {
        segment.to_string()
    } else {
        format!("{prefix}.{segment}")
    }
}

/// A violation of the key `key` as a preset error.
pub(crate) fn invalid(key: &str, v: Violation) -> PresetError {
    PresetError::Invalid {
        key: key.into(),
        allowed: v.allowed,
        got: v.got,
    }
}

/// `preset` as its resolved TOML table, for [`verify_table`].
pub(crate) fn resolved_table<T: Serialize>(preset: &T) -> Result<toml::Table, PresetError> {
    toml::Table::try_from(preset).map_err(|e| PresetError::Serialize(e.to_string()))
}

/// The entry of `key` in `fields` (a key of the schema: a missing one is a bug).
pub(crate) fn schema_field(fields: &'static [Field], key: &str) -> &'static Field {
    field_doc(fields, key).unwrap_or_else(|| panic!("'{key}' is not in the schema"))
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

pub(crate) fn in_range_usize(key: &str, x: usize, lo: usize, hi: usize) -> Result<(), PresetError> {
    check((lo..=hi).contains(&x), key, format!("in {lo}..={hi}"), x)
}

/// Names of presets and bodies: non-empty, characters [A-Za-z0-9_-].
pub(crate) fn validate_name(key: &str, name: &str) -> Result<(), PresetError> {
    let ok = !name.is_empty()
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-');
    check(ok, key, NAME, format!("'{name}'"))
}

#[cfg(test)]
mod tests {
    use super::*;

    const END_MOMENT: &str = include_str!("../../presets/cantilever-end-moment.toml");
    const SPHERE_DRAG: &str = include_str!("../../presets/sphere-drag.toml");
    const PAPER_A: &str = include_str!("../../presets/paper-protocol-a.toml");
    const PINCHED: &str = include_str!("../../presets/pinched-cylinder.toml");
    const STRIP: &str = include_str!("../../presets/magnetic-strip.toml");

    fn overridden(text: &str, overrides: &[&str]) -> Result<toml::Table, PresetError> {
        let mut t = parse_table(text).unwrap();
        apply_overrides(&mut t, overrides)?;
        Ok(t)
    }

    /// The values at the dotted key `parts` below `v` (`<i>` over every entry).
    fn values_at<'a>(v: &'a toml::Value, parts: &[&str], out: &mut Vec<&'a toml::Value>) {
        let Some((first, rest)) = parts.split_first() else {
            out.push(v);
            return;
        };
        match v {
            toml::Value::Array(items) if *first == INDEX => {
                items.iter().for_each(|item| values_at(item, rest, out))
            }
            toml::Value::Table(t) => {
                if let Some(next) = t.get(*first) {
                    values_at(next, rest, out)
                }
            }
            _ => {}
        }
    }

    /// Removes the leaf at the dotted key `parts` below `v` (`<i>` over every entry).
    fn remove_at(v: &mut toml::Value, parts: &[&str]) {
        match (v, parts) {
            (toml::Value::Table(t), [last]) => {
                t.remove(*last);
            }
            (toml::Value::Array(items), [first, rest @ ..]) if *first == INDEX => {
                items.iter_mut().for_each(|item| remove_at(item, rest))
            }
            (toml::Value::Table(t), [first, rest @ ..]) => {
                if let Some(next) = t.get_mut(*first) {
                    remove_at(next, rest)
                }
            }
            _ => {}
        }
    }

    /// A schema default as the TOML value a resolved preset holds; `None` for required keys
    /// and defaults in words.
    fn as_toml(d: DefaultValue) -> Option<toml::Value> {
        match d {
            DefaultValue::Num(x) => Some(toml::Value::Float(x)),
            DefaultValue::Int(n) => Some(toml::Value::Integer(n)),
            DefaultValue::Flag(b) => Some(toml::Value::Boolean(b)),
            DefaultValue::Str(s) => Some(toml::Value::String(s.into())),
            DefaultValue::Required | DefaultValue::Text(_) => None,
        }
    }

    /// Every default the schema states as a value is the one a preset resolves to when the
    /// key is left out: the schema (and so the docs and messages) and the `Default` impls
    /// agree. Table 1's come from `TABLE1` on both sides; this holds the rest together.
    #[test]
    fn schema_defaults_are_the_resolved_defaults() {
        let custom = [
            "protocol={kind=\"custom\"}",
            "protocol.phases.0={kind=\"oscillation\", duration=0.3, amplitude=1e-4, \
             mean_angle=1.5, angle_amplitude=0.5, period=0.05}",
        ];
        let perturbed = [
            "bodies.0.mesh={kind=\"perturbed-sphere\", radius=0.1, subdivisions=1, \
                          amplitude=0.1}",
        ];
        let disk = ["bodies.0.mesh={kind=\"disk\", radius=1.0, rings=2, grading=1.5}"];
        // the shell presets' Gmsh files are relative to presets/: the generators stand in
        let cylinder = [
            "mesh={kind=\"cylinder\", radius=300.0, angle=1.5707963267948966, \
                         length=300.0, nx=4, ny=4}",
        ];
        let rectangle = ["mesh={kind=\"rectangle\", length=10.0, width=1.0, nx=8, ny=1}"];
        let samples: [(Scene, &str, &[&str]); 8] = [
            (Scene::Cantilever, END_MOMENT, &[]),
            (Scene::Resistance, SPHERE_DRAG, &[]),
            (Scene::Resistance, SPHERE_DRAG, &perturbed),
            (Scene::Resistance, SPHERE_DRAG, &disk),
            (Scene::Swimmer, PAPER_A, &[]),
            (Scene::Swimmer, PAPER_A, &custom),
            (Scene::Shell, PINCHED, &cylinder),
            (Scene::Shell, STRIP, &rectangle),
        ];
        let mut seen = std::collections::BTreeSet::new();
        for (scene, text, overrides) in samples {
            let mut root = toml::Value::Table(overridden(text, overrides).unwrap());
            let defaulted: Vec<(&Field, toml::Value)> = fields(scene)
                .iter()
                .filter_map(|f| Some((f, as_toml(f.default)?)))
                .collect();
            for (f, _) in &defaulted {
                remove_at(&mut root, &f.key.split('.').collect::<Vec<_>>());
            }
            let toml::Value::Table(table) = root else {
                unreachable!()
            };
            let resolved = Preset::from_table(table).unwrap().to_toml_string().unwrap();
            let resolved = toml::Value::Table(parse_table(&resolved).unwrap());
            for (f, default) in &defaulted {
                let mut found = Vec::new();
                values_at(&resolved, &f.key.split('.').collect::<Vec<_>>(), &mut found);
                for value in found {
                    assert_eq!(value, default, "{}: {}", scene.as_str(), f.key);
                    seen.insert(f.key);
                }
            }
        }
        // The slice's plane and points are filled in when the slice is built
        // (`ResistancePreset::field_slice`), not in the resolved preset.
        for scene in Scene::ALL {
            for f in fields(scene) {
                if as_toml(f.default).is_some() && !f.key.starts_with("field.") {
                    assert!(
                        seen.contains(f.key),
                        "{}: {} not resolved",
                        scene.as_str(),
                        f.key
                    );
                }
            }
        }
    }

    /// The explorer and the docs show a scene's keys group by group.
    #[test]
    fn each_group_is_listed_together() {
        for scene in Scene::ALL {
            let mut done: Vec<&str> = Vec::new();
            for f in fields(scene) {
                if done.last() != Some(&f.group) {
                    assert!(
                        !done.contains(&f.group),
                        "{}: {} split",
                        scene.as_str(),
                        f.key
                    );
                    done.push(f.group);
                }
                assert!(!f.help.is_empty(), "{} has no help", f.key);
            }
        }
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
             `swimmer`, `shell` (allowed: \"cantilever\", \"resistance\", \"swimmer\" or \"shell\")"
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
