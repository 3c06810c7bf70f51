//! The explorer's parameter panel: one row per editable preset field, each holding the text
//! the user typed, validated as a whole against the swimmer preset's rules
//! ([`SwimmerPreset::validate`]), so the explorer accepts exactly what `magswim run` accepts.
//!
//! A row left as loaded is not written back: the preset keeps its exact value (the panel
//! shows six significant digits), so loading and running a preset runs it unchanged.

use super::worker::edges;
use crate::mesh::SwimmerGeometry;
use crate::preset::swimmer::{swimmer_fields, BodySpec, ProtocolSpec, SwimmerPreset, PERIOD_KEY};
use crate::preset::{field_doc, Field, PresetError};
use crate::scene::dimensionless::Dimensionless;
pub use crate::scene::schema::short;
use crate::scene::schema::{field, Check, DefaultValue};
use crate::scene::swimmer::{RunPlan, ShellBody};
use std::f64::consts::PI;
use std::path::PathBuf;

/// How a row's text becomes a TOML value (from its key's check).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// A real number.
    Float,
    /// A real number, or empty for the preset's default (the key left out).
    OptionalFloat,
    /// A non-negative integer.
    Integer,
    /// `true` / `false`, toggled.
    Bool,
    /// One of the listed strings, cycled.
    Choice(&'static [&'static str]),
    /// ω = 2π/T (rad/s): shown and editable, but stored as the period row.
    Omega,
}

/// One row of the panel: a key of the swimmer schema (its label, unit, group and help) and
/// how its text is parsed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FieldDef {
    pub field: &'static Field,
    pub kind: Kind,
}

/// The pseudo-key of the ω row (not a preset field).
pub const OMEGA_KEY: &str = "protocol.omega";

/// The ω row, shown after the period's: not a preset key, it writes T = 2π/ω.
static OMEGA: Field = field("Field", OMEGA_KEY, "rad/s", Check::Above(0.0))
    .label("ω")
    .help("oscillation frequency 2π/T (edits T)");

/// The protocol kind the panel cannot cycle to: a custom protocol needs a phase list.
const NOT_CYCLED: &str = "custom";

/// Every row of the panel, in display order: the swimmer schema's keys that have an
/// explorer label (paper Fig. 1 and Table 1 symbols), and ω after T.
pub fn fields() -> &'static [FieldDef] {
    static ROWS: std::sync::OnceLock<Vec<FieldDef>> = std::sync::OnceLock::new();
    ROWS.get_or_init(|| {
        let mut rows = Vec::new();
        for f in swimmer_fields().iter().filter(|f| !f.label.is_empty()) {
            rows.push(FieldDef {
                field: f,
                kind: kind_of(f),
            });
            if f.key == PERIOD_KEY {
                rows.push(FieldDef {
                    field: &OMEGA,
                    kind: Kind::Omega,
                });
            }
        }
        rows
    })
}

/// How the text of `f`'s row is parsed: from its check (a number with a computed default
/// may be left empty).
fn kind_of(f: &Field) -> Kind {
    match f.check {
        Check::Boolean => Kind::Bool,
        Check::OneOf(options) => Kind::Choice(options),
        Check::Integers(..) => Kind::Integer,
        _ if matches!(f.default, DefaultValue::Text(_)) => Kind::OptionalFloat,
        _ => Kind::Float,
    }
}

/// One row: its definition and the text it holds.
#[derive(Clone, Debug, PartialEq)]
pub struct Row {
    pub def: FieldDef,
    /// What the panel shows and the user edits.
    pub text: String,
    /// The text as loaded: a row still equal to it is not written back.
    pub loaded: String,
    /// False when the preset does not take this field (a Gmsh body has no generator
    /// geometry; a custom protocol has no paper numbers).
    pub enabled: bool,
    /// Why the current text is not acceptable, naming the allowed range.
    pub error: Option<String>,
}

impl Row {
    /// Whether the text differs from the loaded one.
    pub fn is_edited(&self) -> bool {
        self.text != self.loaded
    }
}

/// The panel: the loaded preset, one row per field, and the validated result of the rows.
#[derive(Clone, Debug)]
pub struct Form {
    /// The preset as loaded (or last saved).
    pub base: SwimmerPreset,
    /// Where it was loaded from (a Gmsh body's mesh path is relative to its directory).
    pub source: Option<PathBuf>,
    /// `base` as a TOML table, which every validation starts from.
    base_table: toml::Table,
    pub rows: Vec<Row>,
    /// The preset the rows describe, or the first reason they do not describe one.
    pub candidate: Result<SwimmerPreset, String>,
    /// The mesh of the candidate's geometry, for the plan view (generator bodies only).
    pub preview: Option<Preview>,
    /// What the candidate's run will be (mesh, unknowns, steps, memory), and the preset it
    /// was planned for; `Err` says why it cannot be built.
    pub plan: Option<(SwimmerPreset, Result<RunPlan, String>)>,
}

/// The flat swimmer of the current rows, as the plan view draws it.
#[derive(Clone, Debug, PartialEq)]
pub struct Preview {
    pub geometry: SwimmerGeometry,
    /// (x, y) of every node (mm).
    pub xy: Vec<[f64; 2]>,
    /// Mesh edges (node pairs); `magnetic` those of the magnetic segments' triangles.
    pub edges: Vec<[usize; 2]>,
    pub magnetic: Vec<[usize; 2]>,
    /// The hinge lines' end points (x, y) (mm).
    pub hinges: Vec<[[f64; 2]; 2]>,
}

impl Preview {
    /// The mesh of `geometry`; `None` when it cannot be meshed.
    pub fn of(geometry: &SwimmerGeometry) -> Option<Preview> {
        let body = ShellBody::from_geometry(geometry).ok()?;
        let magnetic: Vec<[usize; 3]> = body
            .magnetic
            .iter()
            .flat_map(|r| r.elements.iter().map(|&e| body.mesh.triangles[e]))
            .collect();
        Some(Preview {
            geometry: geometry.clone(),
            xy: body.mesh.nodes.iter().map(|p| [p.x, p.y]).collect(),
            edges: edges(&body.mesh.triangles),
            magnetic: edges(&magnetic),
            hinges: body
                .hinges
                .iter()
                .map(|h| [[h.a.x, h.a.y], [h.b.x, h.b.y]])
                .collect(),
        })
    }
}

impl Form {
    /// The panel of `preset`, every row as loaded.
    pub fn new(preset: SwimmerPreset, source: Option<PathBuf>) -> Form {
        let table = preset_table(&preset);
        let custom = matches!(preset.protocol, ProtocolSpec::Custom { .. });
        let gmsh = matches!(preset.body.as_deref(), Some(BodySpec::Gmsh(_)));
        let rows = fields()
            .iter()
            .map(|&d| {
                let text = initial_text(&d, &table);
                let key = d.field.key;
                let enabled = if key.starts_with("geometry.") {
                    !gmsh
                } else {
                    !(key.starts_with("protocol.") && custom)
                };
                Row {
                    def: d,
                    loaded: text.clone(),
                    text,
                    enabled,
                    error: None,
                }
            })
            .collect();
        let mut form = Form {
            candidate: Ok(preset.clone()),
            preview: None,
            plan: None,
            base_table: table,
            base: preset,
            source,
            rows,
        };
        form.validate();
        form
    }

    /// Sets row `i`'s text (keeping T and ω consistent) and validates the panel.
    pub fn set_text(&mut self, i: usize, text: String) {
        let Some(row) = self.rows.get_mut(i) else {
            return;
        };
        let key = row.def.field.key;
        row.text = text;
        let value = row.text.trim().parse::<f64>().ok();
        let other = match key {
            OMEGA_KEY => Some(PERIOD_KEY),
            PERIOD_KEY => Some(OMEGA_KEY),
            _ => None,
        };
        if let (Some(other), Some(v)) = (other, value) {
            let converted = 2.0 * PI / v;
            if v.is_finite() && v > 0.0 && converted.is_finite() && converted > 0.0 {
                if let Some(j) = self.index_of(other) {
                    self.rows[j].text = short(converted);
                }
            }
        }
        self.validate();
    }

    /// Cycles a Bool or Choice row to its next value; false for other rows.
    pub fn cycle(&mut self, i: usize) -> bool {
        let Some(row) = self.rows.get(i) else {
            return false;
        };
        let next = match row.def.kind {
            Kind::Bool => if row.text == "true" { "false" } else { "true" }.to_string(),
            Kind::Choice(options) => {
                let options: Vec<&str> = options
                    .iter()
                    .copied()
                    .filter(|o| *o != NOT_CYCLED)
                    .collect();
                let at = options.iter().position(|o| *o == row.text).unwrap_or(0);
                options[(at + 1) % options.len()].to_string()
            }
            _ => return false,
        };
        self.set_text(i, next);
        true
    }

    /// Row `i` back to its loaded text.
    pub fn revert(&mut self, i: usize) {
        if let Some(row) = self.rows.get(i) {
            let loaded = row.loaded.clone();
            self.set_text(i, loaded);
        }
    }

    /// The index of the row of `key`.
    pub fn index_of(&self, key: &str) -> Option<usize> {
        self.rows.iter().position(|r| r.def.field.key == key)
    }

    /// Re-reads every row into the preset and validates it: row errors for text that is not
    /// a value, then the preset's own rules (whose first error names its key, and so a row).
    pub fn validate(&mut self) {
        let mut table = self.base_table.clone();
        for row in &mut self.rows {
            row.error = None;
            if !row.enabled || !row.is_edited() {
                continue;
            }
            if row.def.kind == Kind::Omega {
                // ω writes T's row when it is a frequency (`set_text`); otherwise it is
                // refused here, so that what is shown is what runs
                row.error = parse_omega(&row.text).err();
                continue;
            }
            match parse_row(row) {
                Ok(value) => set_value(&mut table, row.def.field.key, value),
                Err(message) => row.error = Some(message),
            }
        }
        if let Some(row) = self.rows.iter().find(|r| r.error.is_some()) {
            self.candidate = Err(row.error.clone().unwrap_or_default());
            return;
        }
        // the explorer runs what `magswim run` runs: the preset's run must make sense too
        let candidate =
            SwimmerPreset::from_table(table).and_then(|p| p.check_runnable().map(|()| p));
        self.candidate = candidate.map_err(|e| self.blame(&e));
        self.refresh_preview();
        self.refresh_plan();
    }

    /// Re-plans the run when the candidate changed: its model built as `magswim run
    /// --dry-run` builds it (a Gmsh body read relative to the preset's directory).
    fn refresh_plan(&mut self) {
        let Ok(p) = &self.candidate else {
            self.plan = None;
            return;
        };
        if self.plan.as_ref().is_some_and(|(planned, _)| planned == p) {
            return;
        }
        let base = self
            .source
            .as_deref()
            .and_then(std::path::Path::parent)
            .unwrap_or(std::path::Path::new("."));
        let plan = p.plan(base).map_err(|e| e.to_string());
        self.plan = Some((p.clone(), plan));
    }

    /// Re-meshes the plan view when the candidate's geometry changed.
    fn refresh_preview(&mut self) {
        let Ok(p) = &self.candidate else {
            return;
        };
        if p.body.is_some() {
            self.preview = None;
            return;
        }
        if self.preview.as_ref().map(|v| &v.geometry) != Some(&p.geometry) {
            self.preview = Preview::of(&p.geometry);
        }
    }

    /// Puts a preset error on the row of the key it names; the message.
    fn blame(&mut self, e: &PresetError) -> String {
        let message = e.to_string();
        let key = match e {
            PresetError::Invalid { key, .. } => Some(key.clone()),
            _ => None,
        };
        let row = self.rows.iter_mut().find(|r| {
            let k = r.def.field.key;
            key.as_deref() == Some(k) || message.contains(&format!("'{k}'"))
        });
        if let Some(row) = row {
            row.error = Some(message.clone());
        }
        // T and ω are one value: an error on T is shown on ω too
        if key.as_deref() == Some(PERIOD_KEY) {
            if let Some(j) = self.index_of(OMEGA_KEY) {
                self.rows[j].error = Some(message.clone());
            }
        }
        message
    }

    /// Whether the rows describe a runnable preset.
    pub fn is_valid(&self) -> bool {
        self.candidate.is_ok()
    }

    /// Whether any row differs from the loaded preset.
    pub fn is_edited(&self) -> bool {
        self.rows.iter().any(Row::is_edited)
    }

    /// The loaded description, and for an edited design what was changed from the loaded
    /// preset (`edited from paper-protocol-a: L_m = 3 mm, ω = 200 rad/s`), which a saved
    /// preset carries so that it does not claim to be the one it came from.
    pub fn edited_description(&self) -> String {
        let changes: Vec<String> = self
            .rows
            .iter()
            .filter(|r| r.is_edited() && r.enabled)
            .map(|r| {
                let unit = r.def.field.unit;
                let text = if r.text.is_empty() {
                    "default"
                } else {
                    r.text.trim()
                };
                format!(
                    "{} = {text}{}{unit}",
                    r.def.field.label,
                    if unit.is_empty() { "" } else { " " }
                )
            })
            .collect();
        if changes.is_empty() {
            return self.base.description.clone();
        }
        let edited = format!("edited from {}: {}", self.base.name, changes.join(", "));
        if self.base.description.is_empty() {
            edited
        } else {
            format!("{}; {edited}", self.base.description)
        }
    }

    /// L*, M_n and F_n (Eq. 42) of the current rows, when they are valid.
    pub fn dimensionless(&self) -> Option<Dimensionless> {
        self.candidate
            .as_ref()
            .ok()?
            .to_swimmer_spec()
            .dimensionless()
    }

    /// The phase-II time step T / steps (s) of the current rows, when they are valid.
    pub fn oscillation_dt(&self) -> Option<f64> {
        let p = self.candidate.as_ref().ok()?;
        let (_, period, _) = p.to_swimmer_spec().oscillation()?;
        Some(period / p.time.steps_per_period as f64)
    }

    /// The number of time steps the current rows plan.
    pub fn planned_steps(&self) -> Option<usize> {
        Some(
            self.candidate
                .as_ref()
                .ok()?
                .to_swimmer_spec()
                .planned_steps(),
        )
    }

    /// The preset's allowed values of row `i` (from the preset's field list).
    pub fn allowed(&self, i: usize) -> String {
        let Some(row) = self.rows.get(i) else {
            return String::new();
        };
        if row.def.kind == Kind::Omega {
            return "> 0 rad/s; sets T = 2π/ω".into();
        }
        field_doc(swimmer_fields(), row.def.field.key)
            .map(Field::describe)
            .unwrap_or_default()
    }
}

/// The preset as a TOML table (the form of a preset file).
fn preset_table(preset: &SwimmerPreset) -> toml::Table {
    preset
        .to_toml_string()
        .ok()
        .and_then(|s| s.parse::<toml::Table>().ok())
        .unwrap_or_default()
}

/// The loaded text of a row.
fn initial_text(d: &FieldDef, table: &toml::Table) -> String {
    if d.kind == Kind::Omega {
        return match get_value(table, PERIOD_KEY).and_then(toml::Value::as_float) {
            Some(t) if t > 0.0 => short(2.0 * PI / t),
            _ => String::new(),
        };
    }
    match get_value(table, d.field.key) {
        Some(toml::Value::Float(x)) => short(*x),
        Some(toml::Value::Integer(n)) => n.to_string(),
        Some(toml::Value::Boolean(b)) => b.to_string(),
        Some(toml::Value::String(s)) => s.clone(),
        _ => String::new(),
    }
}

/// ω (rad/s) from the ω row's text: finite, > 0, and with a finite T = 2π/ω > 0.
fn parse_omega(text: &str) -> Result<f64, String> {
    match text.trim().parse::<f64>() {
        Ok(w) if w.is_finite() && w > 0.0 && (2.0 * PI / w).is_finite() => Ok(w),
        _ => Err(format!(
            "'{OMEGA_KEY}' (ω = 2π/T) must be a finite number > 0 rad/s, got '{}'",
            text.trim()
        )),
    }
}

/// The TOML value of a row's text; `None` leaves the key out (an empty optional number).
fn parse_row(row: &Row) -> Result<Option<toml::Value>, String> {
    let (d, key) = (row.def, row.def.field.key);
    let text = row.text.trim();
    let unit = if d.field.unit.is_empty() {
        String::new()
    } else {
        format!(" {}", d.field.unit)
    };
    match d.kind {
        Kind::Float | Kind::OptionalFloat | Kind::Omega => {
            if text.is_empty() && d.kind == Kind::OptionalFloat {
                return Ok(None);
            }
            match text.parse::<f64>() {
                Ok(x) if x.is_finite() => Ok(Some(toml::Value::Float(x))),
                _ => Err(format!(
                    "'{key}' must be a finite number{unit}, got '{text}'"
                )),
            }
        }
        Kind::Integer => match text.parse::<i64>() {
            Ok(n) if n >= 0 => Ok(Some(toml::Value::Integer(n))),
            _ => Err(format!("'{key}' must be a whole number ≥ 0, got '{text}'")),
        },
        Kind::Bool => Ok(Some(toml::Value::Boolean(text == "true"))),
        Kind::Choice(_) => Ok(Some(toml::Value::String(text.to_string()))),
    }
}

fn get_value<'a>(table: &'a toml::Table, key: &str) -> Option<&'a toml::Value> {
    let (section, name) = key.split_once('.')?;
    table.get(section)?.as_table()?.get(name)
}

/// Sets (or with `None` removes) a `section.name` key, creating the section.
fn set_value(table: &mut toml::Table, key: &str, value: Option<toml::Value>) {
    let Some((section, name)) = key.split_once('.') else {
        return;
    };
    let entry = table
        .entry(section)
        .or_insert_with(|| toml::Value::Table(toml::Table::new()));
    if let toml::Value::Table(t) = entry {
        match value {
            Some(v) => {
                t.insert(name.to_string(), v);
            }
            None => {
                t.remove(name);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const PAPER_A: &str = include_str!("../../presets/paper-protocol-a.toml");

    fn form() -> Form {
        Form::new(SwimmerPreset::from_toml_str(PAPER_A).unwrap(), None)
    }

    fn row(f: &Form, key: &str) -> usize {
        f.index_of(key).unwrap()
    }

    #[test]
    fn an_unedited_form_is_the_loaded_preset_exactly() {
        let f = form();
        assert!(f.is_valid());
        // S = 2/3 is shown in six digits but kept exact
        assert_eq!(f.rows[row(&f, "geometry.middle_width")].text, "0.666667");
        assert_eq!(f.candidate.as_ref().unwrap(), &f.base);
    }

    #[test]
    fn the_dimensionless_numbers_follow_the_rows() {
        let mut f = form();
        // Eq. 42 with Table 1: L* = L_m/L = 1/10
        let d = f.dimensionless().unwrap();
        assert!((d.l_star - 0.1).abs() < 1e-12);
        let i = row(&f, "geometry.arm_magnetic_length");
        f.set_text(i, "3".into());
        let d = f.dimensionless().unwrap();
        assert!((d.l_star - 0.25).abs() < 1e-12, "L* = 3/12");
    }

    #[test]
    fn an_out_of_range_value_is_flagged_on_its_row_with_the_allowed_range() {
        let mut f = form();
        let i = row(&f, "geometry.thickness");
        f.set_text(i, "-0.1".into());
        assert!(!f.is_valid());
        let e = f.rows[i].error.clone().unwrap();
        assert!(
            e.contains("'geometry.thickness'") && e.contains("in (0, 10000] mm"),
            "{e}"
        );
        f.revert(i);
        assert!(f.is_valid() && f.rows[i].error.is_none());
    }

    #[test]
    fn text_that_is_not_a_number_is_flagged() {
        let mut f = form();
        let i = row(&f, "material.youngs_modulus");
        f.set_text(i, "0.5x".into());
        let e = f.rows[i].error.clone().unwrap();
        assert!(
            e.contains("finite number N/mm²") && e.contains("'0.5x'"),
            "{e}"
        );
    }

    #[test]
    fn a_magnetic_length_beyond_the_hinge_rules_is_refused_by_the_preset_rules() {
        // hinge_offset must lie in [0, L) outside the magnetic segment: L_e = 0.5 with the
        // hinge at 1 mm puts the hinge inside the magnetic segment
        let mut f = form();
        f.set_text(row(&f, "geometry.arm_elastic_length"), "0.5".into());
        f.set_text(row(&f, "geometry.hinge_offset"), "1".into());
        assert!(!f.is_valid());
        assert!(f.rows.iter().any(|r| r.error.is_some()));
    }

    #[test]
    fn a_mesh_too_large_for_the_dense_solve_is_refused_before_it_is_built() {
        let mut f = form();
        let i = row(&f, "geometry.arm_divisions_length");
        f.set_text(i, "1000".into());
        let e = f.rows[i].error.clone().unwrap();
        assert!(
            e.contains("at most 3000 nodes") && e.contains("about 16033 nodes"),
            "{e}"
        );
        assert!(
            f.preview.as_ref().unwrap().xy.len() < 3000,
            "the preview keeps the last mesh"
        );
    }

    #[test]
    fn omega_and_the_period_stay_consistent() {
        let mut f = form();
        let w = row(&f, OMEGA_KEY);
        let t = row(&f, PERIOD_KEY);
        // T = 0.0375 s: ω = 2π/T = 167.552 rad/s
        assert_eq!(f.rows[w].text, "167.552");
        f.set_text(w, "100".into());
        assert_eq!(f.rows[t].text, short(2.0 * PI / 100.0));
        let p = f.candidate.clone().unwrap();
        let (_, period, _) = p.to_swimmer_spec().oscillation().unwrap();
        assert!((period - 2.0 * PI / 100.0).abs() < 1e-7);
        f.set_text(t, "0.05".into());
        assert_eq!(f.rows[w].text, short(2.0 * PI / 0.05));
    }

    #[test]
    fn cycling_the_protocol_gives_protocol_b() {
        let mut f = form();
        let i = row(&f, "protocol.kind");
        assert!(f.cycle(i));
        assert!(matches!(
            f.candidate.as_ref().unwrap().protocol,
            ProtocolSpec::PaperB(_)
        ));
        assert!(!f.cycle(row(&f, "geometry.thickness")));
    }

    #[test]
    fn an_emptied_magnetic_start_is_the_tip() {
        let mut f = form();
        let i = row(&f, "geometry.magnetic_start");
        f.set_text(i, "4".into());
        assert_eq!(
            f.candidate.as_ref().unwrap().geometry.magnetic_start,
            Some(4.0)
        );
        f.set_text(i, String::new());
        assert_eq!(f.candidate.as_ref().unwrap().geometry.magnetic_start, None);
    }
}
