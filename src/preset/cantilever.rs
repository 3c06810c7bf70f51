//! The `cantilever` scene: a clamped strip under an end shear force or end moment
//! ([`crate::scene::cantilever`]), solved by load stepping.
//!
//! Units: mm, N, s (moduli in N/mm², moments in N·mm). [`CANTILEVER_FIELDS`] lists every key
//! with its unit, default, check and help.

use super::{
    check, deserialize_at, invalid, resolved_table, schema_field, validate_name, verify_table,
    Field, PresetError, Scene, GEOMETRY, HEADER_FIELDS, MATERIAL, TOP,
};
use crate::mesh::Diagonal;
use crate::scene::cantilever::{CantileverSpec, EndLoad};
use crate::scene::schema::DefaultValue::{Num, Str};
use crate::scene::schema::{closed, field, open, Check};
use crate::shell::element::ThicknessStrain;
use crate::solver::NewtonOptions;
use serde::{Deserialize, Serialize};

/// Largest number of requested load steps.
pub const MAX_STEPS: usize = 100_000;
/// Largest number of mesh divisions in either direction.
pub const MAX_DIVISIONS: usize = 2000;
/// Largest number of Newton iterations per increment.
pub const MAX_NEWTON_ITERATIONS: usize = 1000;
/// Largest accepted `newton.max_rotation_increment` (rad).
pub const MAX_ROTATION_INCREMENT: f64 = 1.5;

const MESH: &str = "Mesh";
const LOAD: &str = "Load";
const ELEMENT: &str = "Element";
const NEWTON: &str = "Newton";

/// The isotropic elastic material of a shell, the keys the cantilever and shell presets share.
pub(super) const ELASTIC_FIELDS: [Field; 2] = [
    field(
        MATERIAL,
        "material.youngs_modulus",
        "N/mm²",
        Check::Above(0.0),
    )
    .help("Young's modulus E"),
    field(
        MATERIAL,
        "material.poisson_ratio",
        "",
        Check::Range(closed(0.0), open(0.5)),
    )
    .help("Poisson's ratio ν"),
];

/// Every key a cantilever preset may hold (and `--set` may override), in file order. The
/// `element.*` and `newton.*` keys are optional; their defaults are those of
/// [`ThicknessStrain::default`] and [`NewtonOptions::default`].
pub const CANTILEVER_FIELDS: &[Field] = &[
    HEADER_FIELDS[0],
    HEADER_FIELDS[1],
    HEADER_FIELDS[2],
    field(TOP, "steps", "", Check::Integers(1, MAX_STEPS))
        .help("equal load steps from 0 to the full load"),
    field(GEOMETRY, "geometry.length", "mm", Check::Above(0.0))
        .help("strip length along x (clamped at x = 0, loaded at x = length)"),
    field(GEOMETRY, "geometry.width", "mm", Check::Above(0.0)).help("strip width along y"),
    field(GEOMETRY, "geometry.thickness", "mm", Check::Above(0.0))
        .rule("< min(length, width)")
        .help("shell thickness"),
    field(MESH, "mesh.nx", "", Check::Integers(1, MAX_DIVISIONS))
        .help("divisions along the length"),
    field(MESH, "mesh.ny", "", Check::Integers(1, MAX_DIVISIONS))
        .help("divisions across the width (2·nx·ny triangles)"),
    field(
        MESH,
        "mesh.diagonal",
        "",
        Check::OneOf(&["right", "left", "alternate"]),
    )
    .or(Str("alternate"))
    .help("how each quad cell is split"),
    ELASTIC_FIELDS[0],
    ELASTIC_FIELDS[1],
    field(LOAD, "load.kind", "", Check::OneOf(&["shear", "moment"]))
        .help("total tip force in +z, or total end moment rolling the strip towards +z"),
    field(
        LOAD,
        "load.magnitude",
        "N (shear) or N·mm (moment)",
        Check::Finite,
    )
    .help("the total force (shear) or moment (moment) at the last step"),
    STATIC_SOLVER_FIELDS[0],
    STATIC_SOLVER_FIELDS[1],
    STATIC_SOLVER_FIELDS[2],
    STATIC_SOLVER_FIELDS[3],
    STATIC_SOLVER_FIELDS[4],
    STATIC_SOLVER_FIELDS[5],
    STATIC_SOLVER_FIELDS[6],
    STATIC_SOLVER_FIELDS[7],
];

/// The element and Newton keys of a static shell solve, shared by the cantilever and shell
/// presets: [`ThicknessStrain::default`] and [`NewtonOptions::default`] are their defaults.
pub(super) const STATIC_SOLVER_FIELDS: [Field; 8] = [
    field(
        ELEMENT,
        "element.thickness_strain",
        "",
        Check::OneOf(&["linear", "full"]),
    )
    .or(Str("linear"))
    .help("in-plane Green–Lagrange strain first order in ξ (shell theory) or complete (Eq. 10)"),
    NEWTON_FIELDS[0],
    NEWTON_FIELDS[1],
    NEWTON_FIELDS[2],
    NEWTON_FIELDS[3],
    field(
        NEWTON,
        "newton.max_rotation_increment",
        "rad",
        Check::Range(open(0.0), closed(MAX_ROTATION_INCREMENT)),
    )
    .or(Num(1.0))
    .help(
        "rotation guard: with \"iteration\" updates a correction rotating a node by more than \
         half of it is shortened to that; with \"increment\" an increment rotating a node by \
         more is cut",
    ),
    field(
        NEWTON,
        "newton.director_update",
        "",
        Check::OneOf(&["iteration", "increment"]),
    )
    .or(Str("iteration"))
    .help(
        "when the directors are rotated and the triads rebuilt: after every Newton iteration, \
         or only after a converged increment (the paper's scheme)",
    ),
    field(
        NEWTON,
        "newton.min_step_fraction",
        "",
        Check::Range(open(0.0), closed(1.0)),
    )
    .or(Num(1e-4))
    .help("smallest increment, as a fraction of one load step, before giving up"),
];

/// The `[newton]` tolerances: [`NewtonOptions`]' defaults.
const NEWTON_FIELDS: [Field; 4] = super::newton_fields(NEWTON, [1e-7, 1e-7, 1e-7]);

/// Strip dimensions (mm). The strip spans x ∈ [0, length], y ∈ [0, width] and is clamped at x = 0.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Geometry {
    /// Length along x (mm), > 0.
    pub length: f64,
    /// Width along y (mm), > 0.
    pub width: f64,
    /// Shell thickness (mm), > 0 and < min(length, width).
    pub thickness: f64,
}

/// Structured triangle mesh of the strip: 2·nx·ny triangles.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MeshSpec {
    /// Divisions along the length, 1..=2000.
    pub nx: usize,
    /// Divisions across the width, 1..=2000.
    pub ny: usize,
    /// How each quad cell is split. Default `alternate`.
    #[serde(default)]
    pub diagonal: Diagonal,
}

/// St Venant–Kirchhoff material.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Material {
    /// Young's modulus E (N/mm²), > 0.
    pub youngs_modulus: f64,
    /// Poisson's ratio ν, in [0, 0.5).
    pub poisson_ratio: f64,
}

/// The end load at load factor 1.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Load {
    /// `shear` (total tip force in +z) or `moment` (total end moment).
    pub kind: EndLoad,
    /// Total force (N) for `shear`, total moment (N·mm) for `moment`; finite.
    pub magnitude: f64,
}

/// A validated cantilever preset.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CantileverPreset {
    /// Identifier and output directory name: non-empty, characters [A-Za-z0-9_-].
    pub name: String,
    /// Free text. Default empty.
    #[serde(default)]
    pub description: String,
    /// The problem type: always [`Scene::Cantilever`].
    pub scene: Scene,
    /// Number of equal load steps to load factor 1, 1..=100000.
    pub steps: usize,
    pub geometry: Geometry,
    pub mesh: MeshSpec,
    pub material: Material,
    pub load: Load,
    /// Element formulation options; optional.
    #[serde(default)]
    pub element: ElementSpec,
    /// Newton–Raphson and step-control options; every field optional (defaults of
    /// [`NewtonOptions`]).
    #[serde(default)]
    pub newton: NewtonOptions,
}

/// Element formulation options.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ElementSpec {
    /// How the in-plane Green–Lagrange strain varies through the thickness: `linear` (first
    /// order in ξ, the default) or `full` (Eq. 10 complete, quadratic in ξ).
    pub thickness_strain: ThicknessStrain,
}

impl CantileverPreset {
    /// Parses, deserializes and validates cantilever preset text.
    pub fn from_toml_str(text: &str) -> Result<CantileverPreset, PresetError> {
        CantileverPreset::from_table(super::parse_table(text)?)
    }

    /// Deserializes (unknown keys rejected) and validates a cantilever preset table.
    pub fn from_table(table: toml::Table) -> Result<CantileverPreset, PresetError> {
        let preset: CantileverPreset = deserialize_at(table, "", CANTILEVER_FIELDS)?;
        preset.validate()?;
        Ok(preset)
    }

    /// The fully resolved preset (defaults included) as TOML text.
    pub fn to_toml_string(&self) -> Result<String, PresetError> {
        super::to_toml(self)
    }

    /// The cantilever problem this preset describes.
    pub fn to_cantilever_spec(&self) -> CantileverSpec {
        CantileverSpec {
            length: self.geometry.length,
            width: self.geometry.width,
            thickness: self.geometry.thickness,
            nx: self.mesh.nx,
            ny: self.mesh.ny,
            diagonal: self.mesh.diagonal,
            youngs_modulus: self.material.youngs_modulus,
            poisson_ratio: self.material.poisson_ratio,
            load: self.load.kind,
            magnitude: self.load.magnitude,
            steps: self.steps,
            newton: self.newton.clone(),
            thickness_strain: self.element.thickness_strain,
        }
    }

    /// Checks every value against its allowed range ([`CANTILEVER_FIELDS`]' checks, then the
    /// rules between keys); the first violation is returned.
    pub fn validate(&self) -> Result<(), PresetError> {
        validate_name("name", &self.name)?;
        check(
            self.scene == Scene::Cantilever,
            "scene",
            "\"cantilever\" for a cantilever preset",
            format!("\"{}\"", self.scene.as_str()),
        )?;
        verify_table(CANTILEVER_FIELDS, resolved_table(self)?)?;
        let g = &self.geometry;
        let limit = g.length.min(g.width);
        if g.thickness >= limit {
            let f = schema_field(CANTILEVER_FIELDS, "geometry.thickness");
            return Err(invalid(f.key, f.rule_violation(limit, g.thickness)));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::super::{apply_overrides, parse_table, Preset};
    use super::*;
    use std::path::Path;

    const END_MOMENT: &str = include_str!("../../presets/cantilever-end-moment.toml");
    const END_SHEAR: &str = include_str!("../../presets/cantilever-end-shear.toml");

    fn table() -> toml::Table {
        parse_table(END_MOMENT).expect("shipped preset parses")
    }

    fn with(overrides: &[&str]) -> Result<CantileverPreset, PresetError> {
        let mut t = table();
        apply_overrides(&mut t, overrides)?;
        CantileverPreset::from_table(t)
    }

    fn err(overrides: &[&str]) -> String {
        match with(overrides) {
            Ok(p) => panic!("expected an error for {overrides:?}, got {p:?}"),
            Err(e) => e.to_string(),
        }
    }

    /// All dotted leaf keys of a table.
    fn leaf_keys(t: &toml::Table, prefix: &str, out: &mut Vec<String>) {
        for (k, v) in t {
            let key = super::super::dotted(prefix, k);
            match v.as_table() {
                Some(sub) => leaf_keys(sub, &key, out),
                None => out.push(key),
            }
        }
    }

    #[test]
    fn shipped_presets_parse_and_match_sze() {
        let m = CantileverPreset::from_toml_str(END_MOMENT).unwrap();
        assert_eq!(m.load.kind, EndLoad::Moment);
        assert_eq!((m.mesh.nx, m.mesh.ny, m.steps), (128, 1, 100));
        let g = &m.geometry;
        let ei = m.material.youngs_modulus * g.width * g.thickness.powi(3) / 12.0;
        assert!((ei - 100.0).abs() < 1e-9);
        let mmax = 2.0 * std::f64::consts::PI * ei / g.length;
        assert!((m.load.magnitude - mmax).abs() < 1e-12);

        let s = CantileverPreset::from_toml_str(END_SHEAR).unwrap();
        assert_eq!(s.load.kind, EndLoad::Shear);
        assert_eq!((s.mesh.nx, s.mesh.ny, s.steps), (64, 2, 50));
        assert_eq!((s.geometry.length, s.load.magnitude), (10.0, 4.0));
    }

    #[test]
    fn fields_list_matches_the_resolved_schema() {
        let text = CantileverPreset::from_toml_str(END_MOMENT)
            .unwrap()
            .to_toml_string()
            .unwrap();
        let mut keys = Vec::new();
        leaf_keys(&parse_table(&text).unwrap(), "", &mut keys);
        keys.sort();
        let mut documented: Vec<String> = CANTILEVER_FIELDS
            .iter()
            .map(|f| f.key.to_string())
            .collect();
        documented.sort();
        assert_eq!(keys, documented);
    }

    #[test]
    fn resolved_toml_round_trips() {
        let p = with(&["newton.tol_residual=1e-7", "mesh.diagonal=left"]).unwrap();
        let text = p.to_toml_string().unwrap();
        assert!(
            text.contains("max_rotation_increment"),
            "defaults written: {text}"
        );
        assert_eq!(CantileverPreset::from_toml_str(&text).unwrap(), p);
    }

    #[test]
    fn overrides_set_values_by_dotted_path() {
        let p = with(&[
            "steps=10",
            "newton.tol_residual=1e-8",
            "mesh.diagonal=right",
            "geometry.thickness = 0.2",
            "description=two words",
            "name=\"quoted\"",
        ])
        .unwrap();
        assert_eq!(p.steps, 10);
        assert_eq!(p.newton.tol_residual, 1e-8);
        assert_eq!(p.mesh.diagonal, Diagonal::Right);
        assert_eq!(p.geometry.thickness, 0.2);
        assert_eq!(p.description, "two words");
        assert_eq!(p.name, "quoted");
    }

    #[test]
    fn overrides_create_missing_tables_and_later_ones_win() {
        let mut t = table();
        t.remove("newton");
        apply_overrides(&mut t, &["newton.max_iterations=7", "steps=3", "steps=5"]).unwrap();
        let p = CantileverPreset::from_table(t).unwrap();
        assert_eq!((p.newton.max_iterations, p.steps), (7, 5));
        assert_eq!(p.newton.tol_rotation, NewtonOptions::default().tol_rotation);
    }

    #[test]
    fn override_unknown_key_is_named() {
        let e = err(&["newton.tolerance=1e-8"]);
        assert!(e.contains("unknown key 'newton.tolerance'"), "{e}");
        let e = err(&["geometry=3"]);
        assert!(e.contains("unknown key 'geometry'"), "{e}");
    }

    #[test]
    fn override_without_equals_is_rejected() {
        let e = err(&["steps"]);
        assert!(
            e.contains("override 'steps' is not of the form KEY=VALUE"),
            "{e}"
        );
    }

    #[test]
    fn override_bad_value_names_the_key() {
        let e = err(&["steps=abc"]);
        assert!(
            e.starts_with("'steps': invalid type: string \"abc\""),
            "{e}"
        );
        assert!(e.ends_with("(allowed: an integer in 1..=100000)"), "{e}");
        let e = err(&["mesh.nx=-3"]);
        assert!(e.starts_with("'mesh.nx'"), "{e}");
        let e = err(&["mesh.diagonal=cross"]);
        assert!(
            e.starts_with("'mesh.diagonal'") && e.contains("cross"),
            "{e}"
        );
        let e = err(&["load.kind=twist"]);
        assert!(e.starts_with("'load.kind'") && e.contains("twist"), "{e}");
    }

    #[test]
    fn override_through_a_non_table_is_rejected() {
        let mut t = table();
        t.insert("newton".into(), toml::Value::Integer(3));
        let e = apply_overrides(&mut t, &["newton.max_iterations=5"]).unwrap_err();
        assert!(e.to_string().contains("'newton' is not a table"), "{e}");
    }

    #[test]
    fn validation_messages_name_field_range_and_value() {
        let cases: &[(&str, &str)] = &[
            (
                "geometry.thickness=-0.1",
                "'geometry.thickness' must be > 0 mm, got -0.1",
            ),
            (
                "geometry.thickness=1.5",
                "'geometry.thickness' must be < min(length, width) = 1.0 mm, got 1.5",
            ),
            (
                "geometry.length=0",
                "'geometry.length' must be > 0 mm, got 0.0",
            ),
            (
                "geometry.width=inf",
                "'geometry.width' must be finite, got inf",
            ),
            ("steps=0", "'steps' must be in 1..=100000, got 0"),
            ("steps=100001", "'steps' must be in 1..=100000, got 100001"),
            ("mesh.nx=0", "'mesh.nx' must be in 1..=2000, got 0"),
            ("mesh.ny=2001", "'mesh.ny' must be in 1..=2000, got 2001"),
            (
                "material.youngs_modulus=-1",
                "'material.youngs_modulus' must be > 0 N/mm², got -1.0",
            ),
            (
                "material.poisson_ratio=0.5",
                "'material.poisson_ratio' must be in [0, 0.5), got 0.5",
            ),
            (
                "material.poisson_ratio=-0.1",
                "'material.poisson_ratio' must be in [0, 0.5), got -0.1",
            ),
            (
                "load.magnitude=nan",
                "'load.magnitude' must be finite, got NaN",
            ),
            (
                "name=a b",
                "'name' must be a non-empty string of [A-Za-z0-9_-], got 'a b'",
            ),
            (
                "name=\"\"",
                "'name' must be a non-empty string of [A-Za-z0-9_-], got ''",
            ),
            (
                "newton.max_iterations=0",
                "'newton.max_iterations' must be in 1..=1000, got 0",
            ),
            (
                "newton.tol_residual=0",
                "'newton.tol_residual' must be > 0, got 0.0",
            ),
            (
                "newton.tol_rotation=-1e-9",
                "'newton.tol_rotation' must be > 0 rad, got -1e-9",
            ),
            (
                "newton.max_rotation_increment=1.6",
                "'newton.max_rotation_increment' must be in (0, 1.5] rad, got 1.6",
            ),
            (
                "newton.min_step_fraction=0",
                "'newton.min_step_fraction' must be in (0, 1], got 0.0",
            ),
        ];
        for (arg, expected) in cases {
            assert_eq!(err(&[arg]), *expected, "override {arg}");
        }
    }

    #[test]
    fn unknown_fields_in_text_are_rejected() {
        let text = END_MOMENT.replace("[geometry]", "[geometry]\nlenght = 3");
        let e = CantileverPreset::from_toml_str(&text)
            .unwrap_err()
            .to_string();
        assert!(e.contains("in 'geometry': unknown field `lenght`"), "{e}");
    }

    #[test]
    fn syntax_errors_carry_the_line() {
        let e = CantileverPreset::from_toml_str("name = \n")
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("not valid TOML") && e.contains("line 1"),
            "{e}"
        );
    }

    #[test]
    fn load_reads_files_and_names_them_in_errors() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR"));
        let path = dir.join("presets/cantilever-end-shear.toml");
        assert_eq!(Preset::load(&path).unwrap().name(), "cantilever-end-shear");
        let Preset::Cantilever(p) = Preset::load_with_overrides(&path, &["steps=7"]).unwrap()
        else {
            panic!("a cantilever preset");
        };
        assert_eq!(p.steps, 7);
        let e = Preset::load_with_overrides(&path, &["steps=0"]).unwrap_err();
        assert!(matches!(e, PresetError::InFile { .. }), "{e:?}");
        let chain = format!("{e}: {}", std::error::Error::source(&e).unwrap());
        assert!(
            chain.contains("cantilever-end-shear.toml") && chain.contains("'steps'"),
            "{chain}"
        );
        let missing = Preset::load(&dir.join("presets/none.toml")).unwrap_err();
        assert!(
            missing.to_string().starts_with("cannot read preset"),
            "{missing}"
        );
    }

    #[test]
    fn spec_carries_every_value() {
        let p = with(&["mesh.diagonal=left", "newton.max_iterations=9"]).unwrap();
        let s = p.to_cantilever_spec();
        assert_eq!((s.length, s.width, s.thickness), (12.0, 1.0, 0.1));
        assert_eq!((s.nx, s.ny, s.steps), (128, 1, 100));
        assert_eq!(s.diagonal, Diagonal::Left);
        assert_eq!((s.youngs_modulus, s.poisson_ratio), (1.2e6, 0.0));
        assert_eq!((s.load, s.magnitude), (EndLoad::Moment, p.load.magnitude));
        assert_eq!(s.newton.max_iterations, 9);
    }
}
