//! The `shell` scene's presets: a static shell on a Gmsh mesh or a generator, with supports,
//! loads, output points and reference checks on the mesh's named sets
//! ([`crate::scene::shell`]).
//!
//! Units: mm, N, s (moduli and pressures in N/mm², moments in N·mm, fields in N/(mm·A)).
//! [`SHELL_FIELDS`] lists every key with its unit, default, check and help. The checks that
//! need the mesh (a set that exists and is not empty, a load on a free DOF, supports that hold
//! the body) are made when the scene is built, on the same keys.

use super::{
    check, deserialize_at, resolved_table, take_entries, validate_name, verify_table, Field,
    PresetError, Scene, MATERIAL, TOP,
};
use crate::mesh::{Diagonal, Mesh, MeshError};
use crate::scene::schema::DefaultValue::{Flag, Num, Str, Text};
use crate::scene::schema::{closed, field, open, Check};
use crate::scene::shell::{
    Analysis, BoxSetSpec, ControlSpec, LoadKind, LoadSpec, PointSpec, RegionSpec, ShellRun,
    ShellSpec, SupportKind, SupportSpec,
};
use crate::shell::element::ThicknessStrain;
use crate::shell::Material;
use crate::solver::NewtonOptions;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

use super::cantilever::{
    ElementSpec, ELASTIC_FIELDS, MAX_DIVISIONS, MAX_STEPS, STATIC_SOLVER_FIELDS,
};

const MESH: &str = "Mesh";
const BOX_SETS: &str = "Box sets";
const REGIONS: &str = "Regions";
const SUPPORTS: &str = "Supports";
const LOADS: &str = "Loads";
const POINTS: &str = "Points";
const CONTROL: &str = "Displacement control";
const CHECKS: &str = "Reference checks";

const SET: &str = "the name of a set of the mesh";
const NAME: &str = "a non-empty string of [A-Za-z0-9_-], unique among the points";
const BOX_NAME: &str = "a non-empty string of [A-Za-z0-9_-], unique among the sets";

/// Every key a shell preset may hold (and `--set` may override), in file order.
pub const SHELL_FIELDS: &[Field] = &[
    super::HEADER_FIELDS[0],
    super::HEADER_FIELDS[1],
    super::HEADER_FIELDS[2],
    field(TOP, "analysis", "", Check::OneOf(&["linear", "nonlinear"]))
        .or(Str("nonlinear"))
        .help("one Newton step from the unloaded state, or load stepping to the full load"),
    field(TOP, "steps", "", Check::Integers(1, MAX_STEPS))
        .or(super::DefaultValue::Int(10))
        .help("equal load steps from 0 to the full load (nonlinear; linear takes one)"),
    field(
        TOP,
        "hinges",
        "",
        Check::Code("a list of straight line sets of the mesh"),
    )
    .or(Text("none"))
    .help("lines along which the shell is hinged (a director per side, paper §2.2)"),
    field(
        MESH,
        "mesh.kind",
        "",
        Check::OneOf(&["gmsh", "rectangle", "cylinder"]),
    )
    .help("a Gmsh MSH 4.1 or 2.2 ASCII file, or a generator"),
    field(
        MESH,
        "mesh.file",
        "",
        Check::Code("a path, relative to the preset's directory"),
    )
    .rule("gmsh only")
    .help("the mesh file: physical surfaces, lines and points become the named sets"),
    field(MESH, "mesh.length", "mm", Check::Above(0.0))
        .rule("rectangle, cylinder")
        .help("rectangle: along x from 0; cylinder: along the axis z from 0"),
    field(MESH, "mesh.width", "mm", Check::Above(0.0))
        .rule("rectangle only")
        .help("along y from 0"),
    field(MESH, "mesh.radius", "mm", Check::Above(0.0))
        .rule("cylinder only")
        .help("the cylinder's radius, about the z axis"),
    field(
        MESH,
        "mesh.angle",
        "rad",
        Check::Range(open(0.0), closed(std::f64::consts::TAU).named("2π")),
    )
    .rule("cylinder only")
    .help("the patch spans θ ∈ [0, angle] from the x axis towards y"),
    field(MESH, "mesh.nx", "", Check::Integers(1, MAX_DIVISIONS))
        .rule("rectangle, cylinder")
        .help("cells along x (rectangle) or around (cylinder)"),
    field(MESH, "mesh.ny", "", Check::Integers(1, MAX_DIVISIONS))
        .rule("rectangle, cylinder")
        .help("cells along y (rectangle) or along the axis (cylinder)"),
    field(
        MESH,
        "mesh.diagonal",
        "",
        Check::OneOf(&["right", "left", "alternate"]),
    )
    .or(Str("alternate"))
    .help("how each generator cell is split into two triangles"),
    field(BOX_SETS, "sets.<i>.name", "", Check::Code(BOX_NAME))
        .help("a surface set added to the mesh's: the triangles whose centroids lie in the box"),
    field(BOX_SETS, "sets.<i>.min", "mm", Check::Vector).help("the box's lower corner"),
    field(BOX_SETS, "sets.<i>.max", "mm", Check::Vector)
        .rule("≥ min, component by component")
        .help("the box's upper corner"),
    ELASTIC_FIELDS[0],
    ELASTIC_FIELDS[1],
    field(MATERIAL, "material.thickness", "mm", Check::Above(0.0)).help("shell thickness"),
    field(REGIONS, "regions.<i>.set", "", Check::Code(SET))
        .help("a surface set with its own material or thickness"),
    field(
        REGIONS,
        "regions.<i>.youngs_modulus",
        "N/mm²",
        Check::Above(0.0),
    )
    .or(Text("material.youngs_modulus"))
    .help("the region's E"),
    field(
        REGIONS,
        "regions.<i>.poisson_ratio",
        "",
        Check::Range(closed(0.0), open(0.5)),
    )
    .or(Text("material.poisson_ratio"))
    .help("the region's ν"),
    field(REGIONS, "regions.<i>.thickness", "mm", Check::Above(0.0))
        .or(Text("material.thickness"))
        .help("the region's thickness"),
    field(SUPPORTS, "supports.<i>.set", "", Check::Code(SET))
        .help("the supported nodes: a node, line or surface set"),
    field(
        SUPPORTS,
        "supports.<i>.kind",
        "",
        Check::OneOf(&["clamped", "pinned", "fixed", "symmetry", "displacement"]),
    )
    .help(
        "every DOF held; the translations held; the DOFs of `dofs` held; a symmetry plane \
         normal to `normal`; the translations prescribed as `value`",
    ),
    field(
        SUPPORTS,
        "supports.<i>.dofs",
        "",
        Check::Code(
            "a list of \"ux\", \"uy\", \"uz\", \"rx\", \"ry\", \"rz\", \"alpha\", \"beta\"",
        ),
    )
    .rule("fixed only")
    .help(
        "global translations; rotations about global axes (where the node's triad has an axis \
         along it); the triad's own rotations α, β about V1, V2 (Eq. 8)",
    ),
    field(
        SUPPORTS,
        "supports.<i>.normal",
        "",
        Check::OneOf(&["x", "y", "z"]),
    )
    .rule("symmetry only")
    .help("the plane's normal; its nodes keep u·n = 0 and turn only about n"),
    field(SUPPORTS, "supports.<i>.value", "mm", Check::Vector)
        .rule("displacement only")
        .help("[ux, uy, uz] reached at load factor 1"),
    field(
        LOADS,
        "loads.<i>.kind",
        "",
        Check::OneOf(&["point", "edge", "pressure", "body", "magnetic"]),
    )
    .help(
        "at each node of a set; per length along a line; per area; per volume; a magnetic couple",
    ),
    field(LOADS, "loads.<i>.set", "", Check::Code(SET))
        .or(Text("the whole mesh (pressure, body, magnetic)"))
        .help("node set (point), line set (edge), surface set (the others)"),
    field(LOADS, "loads.<i>.force", "N or N/mm", Check::Vector)
        .or(Text("none"))
        .help("point: at each node (N); edge: per reference length (N/mm)"),
    field(LOADS, "loads.<i>.moment", "N·mm or N·mm/mm", Check::Vector)
        .or(Text("none"))
        .help("point: at each node (N·mm); edge: per reference length (N·mm/mm)"),
    field(LOADS, "loads.<i>.pressure", "N/mm²", Check::Finite)
        .rule("pressure only")
        .help("positive pushes against the triangles' normal"),
    field(LOADS, "loads.<i>.follower", "", Check::Boolean)
        .or(Flag(false))
        .help("pressure: normal to the deformed surface (true) or fixed in space"),
    field(LOADS, "loads.<i>.per_volume", "N/mm³", Check::Vector)
        .rule("body only")
        .help("force per unit volume (gravity: ρ g), over area × thickness"),
    field(LOADS, "loads.<i>.field", "N/(mm·A)", Check::Vector)
        .rule("magnetic only; one field for all")
        .help("the uniform field b at load factor 1 (1 T = 1e-3 N/(mm·A))"),
    field(LOADS, "loads.<i>.remanence", "A/mm", Check::AtLeast(0.0))
        .rule("magnetic only")
        .help("remanent magnetization m_r"),
    field(LOADS, "loads.<i>.magnetization", "", Check::Vector)
        .rule("magnetic only")
        .help("initial magnetization direction m0, tangent to the region (paper Eq. 34)"),
    field(POINTS, "points.<i>.name", "", Check::Code(NAME))
        .help("the name in summary.json, trace.csv and the plot"),
    field(POINTS, "points.<i>.set", "", Check::Code(SET))
        .help("its nodes: the point's displacement is their mean"),
    field(CONTROL, "control.point", "", Check::Code("the name of a point"))
        .or(Text("no [control]: load control"))
        .rule("nonlinear only")
        .help("the point whose displacement the steps raise; the load factor is solved for"),
    field(CONTROL, "control.axis", "", Check::OneOf(&["x", "y", "z"]))
        .help("the direction of the controlled displacement"),
    field(CONTROL, "control.displacement", "mm", Check::Finite)
        .rule("≠ 0")
        .help("the point's displacement along the axis at the last step"),
    field(
        CHECKS,
        "checks.<i>.point",
        "",
        Check::Code("the name of a point"),
    )
    .help("the point the check reads"),
    field(
        CHECKS,
        "checks.<i>.quantity",
        "",
        Check::OneOf(&["ux", "uy", "uz", "rx", "ry", "rz"]),
    )
    .help("a displacement component (mm) or the angle its director turned about an axis (rad)"),
    field(
        CHECKS,
        "checks.<i>.load_factor",
        "",
        Check::Range(open(0.0), closed(1.0)),
    )
    .or(Num(1.0))
    .rule("a multiple of 1/steps")
    .help("the level the value is read at: its load factor, or under [control] its fraction of the controlled displacement"),
    field(CHECKS, "checks.<i>.reference", "mm or rad", Check::Finite)
        .rule("≠ 0")
        .help("the published value"),
    field(CHECKS, "checks.<i>.tolerance", "", Check::Above(0.0))
        .help("largest relative error |value − reference| / |reference| that passes"),
    field(CHECKS, "checks.<i>.source", "", Check::Code("any string"))
        .help("where the reference comes from"),
    STATIC_SOLVER_FIELDS[0],
    STATIC_SOLVER_FIELDS[1],
    STATIC_SOLVER_FIELDS[2],
    STATIC_SOLVER_FIELDS[3],
    STATIC_SOLVER_FIELDS[4],
    STATIC_SOLVER_FIELDS[5],
    STATIC_SOLVER_FIELDS[6],
    STATIC_SOLVER_FIELDS[7],
];

/// Which mesh, and its generator's parameters.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ShellMeshKind {
    Gmsh,
    Rectangle,
    Cylinder,
}

/// The `[mesh]` table; the keys a kind does not use must be left out.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShellMeshSpec {
    pub kind: ShellMeshKind,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub file: Option<PathBuf>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub length: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub width: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub radius: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub angle: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub nx: Option<usize>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ny: Option<usize>,
    #[serde(default)]
    pub diagonal: Diagonal,
}

/// The shell's material and thickness.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShellMaterial {
    pub youngs_modulus: f64,
    pub poisson_ratio: f64,
    pub thickness: f64,
}

/// What a reference check reads.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Quantity {
    Ux,
    Uy,
    Uz,
    Rx,
    Ry,
    Rz,
}

impl Quantity {
    /// The component: 0..3 displacements, 3..6 rotations.
    pub fn index(self) -> usize {
        self as usize
    }

    pub fn unit(self) -> &'static str {
        if self.index() < 3 {
            "mm"
        } else {
            "rad"
        }
    }
}

/// A published value the run is compared with.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CheckSpec {
    pub point: String,
    pub quantity: Quantity,
    #[serde(default = "full_load")]
    pub load_factor: f64,
    pub reference: f64,
    pub tolerance: f64,
    pub source: String,
}

fn full_load() -> f64 {
    1.0
}

fn default_steps() -> usize {
    10
}

fn default_analysis() -> Analysis {
    Analysis::Nonlinear
}

/// A validated shell preset.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShellPreset {
    pub name: String,
    #[serde(default)]
    pub description: String,
    pub scene: Scene,
    #[serde(default = "default_analysis")]
    pub analysis: Analysis,
    #[serde(default = "default_steps")]
    pub steps: usize,
    #[serde(default)]
    pub hinges: Vec<String>,
    pub mesh: ShellMeshSpec,
    pub material: ShellMaterial,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub sets: Vec<BoxSetSpec>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub regions: Vec<RegionSpec>,
    #[serde(default)]
    pub supports: Vec<SupportSpec>,
    #[serde(default)]
    pub loads: Vec<LoadSpec>,
    #[serde(default)]
    pub points: Vec<PointSpec>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub control: Option<ControlSpec>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub checks: Vec<CheckSpec>,
    #[serde(default)]
    pub element: ElementSpec,
    #[serde(default)]
    pub newton: NewtonOptions,
}

impl ShellPreset {
    pub fn from_toml_str(text: &str) -> Result<ShellPreset, PresetError> {
        ShellPreset::from_table(super::parse_table(text)?)
    }

    /// Deserializes (unknown keys rejected) and validates a shell preset table.
    pub fn from_table(table: toml::Table) -> Result<ShellPreset, PresetError> {
        let mut table = table;
        let sets = take_entries(&mut table, "sets", SHELL_FIELDS)?;
        let regions = take_entries(&mut table, "regions", SHELL_FIELDS)?;
        let supports = take_entries(&mut table, "supports", SHELL_FIELDS)?;
        let loads = take_entries(&mut table, "loads", SHELL_FIELDS)?;
        let points = take_entries(&mut table, "points", SHELL_FIELDS)?;
        let checks = take_entries(&mut table, "checks", SHELL_FIELDS)?;
        let preset = ShellPreset {
            sets,
            regions,
            supports,
            loads,
            points,
            checks,
            ..deserialize_at(table, "", SHELL_FIELDS)?
        };
        preset.validate()?;
        Ok(preset)
    }

    pub fn to_toml_string(&self) -> Result<String, PresetError> {
        super::to_toml(self)
    }

    /// Makes a relative mesh file absolute against `dir` (the preset's directory).
    pub fn resolve_paths(&mut self, dir: &Path) {
        if let Some(file) = &mut self.mesh.file {
            if file.is_relative() {
                let joined = dir.join(&*file);
                *file = std::path::absolute(&joined).unwrap_or(joined);
            }
        }
    }

    /// Every check of the schema, then the rules between keys.
    pub fn validate(&self) -> Result<(), PresetError> {
        validate_name("name", &self.name)?;
        check(
            self.scene == Scene::Shell,
            "scene",
            "\"shell\" for a shell preset",
            format!("\"{}\"", self.scene.as_str()),
        )?;
        verify_table(SHELL_FIELDS, resolved_table(self)?)?;
        self.validate_mesh()?;
        for (i, s) in self.supports.iter().enumerate() {
            let key = |k: &str| format!("supports.{i}.{k}");
            let kind = s.kind;
            check(
                (kind == SupportKind::Fixed) != s.dofs.is_empty(),
                &key("dofs"),
                "a non-empty list for kind = \"fixed\", and left out otherwise",
                format!("{:?} with kind {kind:?}", s.dofs).to_lowercase(),
            )?;
            check(
                (kind == SupportKind::Symmetry) == s.normal.is_some(),
                &key("normal"),
                "given for kind = \"symmetry\" only",
                format!("{:?} with kind {kind:?}", s.normal).to_lowercase(),
            )?;
            check(
                (kind == SupportKind::Displacement) == s.value.is_some(),
                &key("value"),
                "given for kind = \"displacement\" only",
                format!("{:?} with kind {kind:?}", s.value).to_lowercase(),
            )?;
        }
        for (i, l) in self.loads.iter().enumerate() {
            validate_load(i, l)?;
        }
        for (i, b) in self.sets.iter().enumerate() {
            validate_name(&format!("sets.{i}.name"), &b.name)?;
            check(
                !self.sets[..i].iter().any(|c| c.name == b.name),
                &format!("sets.{i}.name"),
                "unique among the [[sets]]",
                format!("'{}' again", b.name),
            )?;
            check(
                (0..3).all(|k| b.min[k] <= b.max[k]),
                &format!("sets.{i}.max"),
                format!("≥ sets.{i}.min = {:?} in every component", b.min),
                format!("{:?}", b.max),
            )?;
        }
        for (i, p) in self.points.iter().enumerate() {
            validate_name(&format!("points.{i}.name"), &p.name)?;
            check(
                !self.points[..i].iter().any(|q| q.name == p.name),
                &format!("points.{i}.name"),
                NAME,
                format!("'{}' (named twice)", p.name),
            )?;
        }
        if let Some(c) = &self.control {
            self.validate_control(c)?;
        }
        for (i, c) in self.checks.iter().enumerate() {
            check(
                self.points.iter().any(|p| p.name == c.point),
                &format!("checks.{i}.point"),
                "the name of one of [[points]]",
                format!("'{}'", c.point),
            )?;
            check(
                c.reference != 0.0,
                &format!("checks.{i}.reference"),
                "≠ 0 (the error is relative)",
                c.reference,
            )?;
            let steps = self.level_count() as f64;
            let k = c.load_factor * steps;
            check(
                (k - k.round()).abs() <= 1e-9 * steps,
                &format!("checks.{i}.load_factor"),
                format!("a multiple of 1/{steps} (a load level the run stops at)"),
                c.load_factor,
            )?;
        }
        Ok(())
    }

    /// A control the run can follow: on a named point, a displacement to reach, a nonlinear
    /// analysis and no prescribed displacements.
    fn validate_control(&self, c: &ControlSpec) -> Result<(), PresetError> {
        check(
            self.points.iter().any(|p| p.name == c.point),
            "control.point",
            "the name of one of [[points]]",
            format!("'{}'", c.point),
        )?;
        check(
            c.displacement != 0.0,
            "control.displacement",
            "≠ 0 mm",
            c.displacement,
        )?;
        check(
            self.analysis == Analysis::Nonlinear,
            "analysis",
            "\"nonlinear\" with [control]",
            "\"linear\"",
        )?;
        match self
            .supports
            .iter()
            .position(|s| s.kind == SupportKind::Displacement)
        {
            Some(i) => check(
                false,
                &format!("supports.{i}.kind"),
                "not \"displacement\" with [control] (one displacement drives the steps)",
                "\"displacement\"",
            ),
            None => Ok(()),
        }
    }

    /// The load levels the run stops at.
    pub fn level_count(&self) -> usize {
        match self.analysis {
            Analysis::Linear => 1,
            Analysis::Nonlinear => self.steps,
        }
    }

    fn validate_mesh(&self) -> Result<(), PresetError> {
        let m = &self.mesh;
        let (file, generator, cylinder, rectangle) = match m.kind {
            ShellMeshKind::Gmsh => (true, false, false, false),
            ShellMeshKind::Rectangle => (false, true, false, true),
            ShellMeshKind::Cylinder => (false, true, true, false),
        };
        let given = |name: &str, present: bool, wanted: bool| {
            let allowed = if wanted {
                format!("given for mesh.kind = \"{}\"", kind_name(m.kind))
            } else {
                format!("left out for mesh.kind = \"{}\"", kind_name(m.kind))
            };
            check(
                present == wanted,
                &format!("mesh.{name}"),
                allowed,
                if present { "a value" } else { "nothing" },
            )
        };
        given("file", m.file.is_some(), file)?;
        given("length", m.length.is_some(), generator)?;
        given("nx", m.nx.is_some(), generator)?;
        given("ny", m.ny.is_some(), generator)?;
        given("width", m.width.is_some(), rectangle)?;
        given("radius", m.radius.is_some(), cylinder)?;
        given("angle", m.angle.is_some(), cylinder)?;
        let t = self.material.thickness;
        let size = match m.kind {
            ShellMeshKind::Rectangle => m.length.unwrap_or(0.0).min(m.width.unwrap_or(0.0)),
            ShellMeshKind::Cylinder => m.length.unwrap_or(0.0).min(m.radius.unwrap_or(0.0)),
            ShellMeshKind::Gmsh => f64::INFINITY,
        };
        check(
            t < size,
            "material.thickness",
            format!("< the generator's smallest dimension = {size} mm"),
            t,
        )
    }

    /// The mesh: the Gmsh file (a relative path against `base_dir`) or the generator's.
    pub fn build_mesh(&self, base_dir: &Path) -> Result<Mesh, PresetError> {
        let m = &self.mesh;
        let mesh = match m.kind {
            ShellMeshKind::Gmsh => {
                let file = m.file.as_deref().unwrap_or(Path::new(""));
                let path = if file.is_absolute() {
                    file.to_path_buf()
                } else {
                    base_dir.join(file)
                };
                Mesh::read_gmsh(&path).and_then(|mesh| mesh.check().map(|_| mesh))
            }
            ShellMeshKind::Rectangle => Ok(Mesh::rectangle(
                0.0,
                0.0,
                m.length.unwrap_or(1.0),
                m.width.unwrap_or(1.0),
                m.nx.unwrap_or(1),
                m.ny.unwrap_or(1),
                m.diagonal,
            )),
            ShellMeshKind::Cylinder => Ok(Mesh::cylinder_patch(
                m.radius.unwrap_or(1.0),
                m.angle.unwrap_or(1.0),
                m.length.unwrap_or(1.0),
                m.nx.unwrap_or(1),
                m.ny.unwrap_or(1),
                m.diagonal,
            )),
        };
        mesh.map_err(|source: MeshError| PresetError::Mesh {
            key: "mesh".into(),
            what: "cannot use the mesh".into(),
            source: Box::new(source),
        })
    }

    /// The shell problem this preset describes, its mesh built.
    pub fn to_shell_spec(&self, base_dir: &Path) -> Result<ShellSpec, PresetError> {
        Ok(self.spec_on(self.build_mesh(base_dir)?))
    }

    /// The shell problem this preset describes on `mesh` (one read elsewhere, as the
    /// validation suite's meshes built into the binary).
    pub fn spec_on(&self, mesh: Mesh) -> ShellSpec {
        ShellSpec {
            mesh,
            material: Material::new(self.material.youngs_modulus, self.material.poisson_ratio),
            thickness: self.material.thickness,
            thickness_strain: self.element.thickness_strain,
            regions: self.regions.clone(),
            box_sets: self.sets.clone(),
            hinges: self.hinges.clone(),
            supports: self.supports.clone(),
            loads: self.loads.clone(),
            points: self.points.clone(),
            analysis: self.analysis,
            steps: self.level_count(),
            newton: self.newton.clone(),
            control: self.control.clone(),
        }
    }

    /// The thickness strain model, for summaries.
    pub fn thickness_strain(&self) -> ThicknessStrain {
        self.element.thickness_strain
    }
}

/// One reference check of a run, as `summary.json` lists it.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ReferenceCheck {
    /// `point quantity at λ` in words, with the unit.
    pub quantity: String,
    /// The run's value (`null` when the run did not reach the load level).
    pub value: Option<f64>,
    pub reference: f64,
    /// |value − reference| / |reference|.
    pub rel_error: Option<f64>,
    pub tolerance: f64,
    pub pass: bool,
    pub source: String,
}

impl ShellPreset {
    /// The value each check reads from `run`: its point's quantity at its load level, `None`
    /// when the run stopped below it.
    pub fn check_values(&self, run: &ShellRun) -> Vec<Option<f64>> {
        self.checks
            .iter()
            .map(|c| {
                let point = run.points.iter().find(|p| p.name == c.point)?;
                let level = run
                    .levels
                    .iter()
                    .position(|&l| (l - c.load_factor).abs() <= 1e-9)?;
                let q = c.quantity.index();
                Some(if q < 3 {
                    point.displacement[level][q]
                } else {
                    point.rotation[level][q - 3]
                })
            })
            .collect()
    }

    /// The checks of `run` against their references.
    pub fn reference_checks(&self, run: &ShellRun) -> Vec<ReferenceCheck> {
        self.checks
            .iter()
            .zip(self.check_values(run))
            .map(|(c, value)| {
                let rel_error = value.map(|v| (v - c.reference).abs() / c.reference.abs());
                ReferenceCheck {
                    quantity: format!(
                        "{} of '{}' at load factor {} ({})",
                        format!("{:?}", c.quantity).to_lowercase(),
                        c.point,
                        c.load_factor,
                        c.quantity.unit()
                    ),
                    value,
                    reference: c.reference,
                    rel_error,
                    tolerance: c.tolerance,
                    pass: rel_error.is_some_and(|e| e <= c.tolerance),
                    source: c.source.clone(),
                }
            })
            .collect()
    }
}

fn kind_name(kind: ShellMeshKind) -> &'static str {
    match kind {
        ShellMeshKind::Gmsh => "gmsh",
        ShellMeshKind::Rectangle => "rectangle",
        ShellMeshKind::Cylinder => "cylinder",
    }
}

/// The keys load `l` (entry `i`) must and must not have for its kind.
fn validate_load(i: usize, l: &LoadSpec) -> Result<(), PresetError> {
    let kind = l.kind;
    let name = format!("{kind:?}").to_lowercase();
    let uses = |k: &str| -> bool {
        match k {
            "force" | "moment" => matches!(kind, LoadKind::Point | LoadKind::Edge),
            "pressure" | "follower" => kind == LoadKind::Pressure,
            "per_volume" => kind == LoadKind::Body,
            "field" | "remanence" | "magnetization" => kind == LoadKind::Magnetic,
            _ => true,
        }
    };
    let present = [
        ("force", l.force.is_some()),
        ("moment", l.moment.is_some()),
        ("pressure", l.pressure.is_some()),
        ("follower", l.follower),
        ("per_volume", l.per_volume.is_some()),
        ("field", l.field.is_some()),
        ("remanence", l.remanence.is_some()),
        ("magnetization", l.magnetization.is_some()),
    ];
    for (k, given) in present {
        check(
            !given || uses(k),
            &format!("loads.{i}.{k}"),
            format!("left out for kind = \"{name}\""),
            "a value",
        )?;
    }
    let required: &[(&str, bool)] = match kind {
        LoadKind::Point | LoadKind::Edge => &[
            ("force", l.force.is_some() || l.moment.is_some()),
            ("set", l.set.is_some()),
        ],
        LoadKind::Pressure => &[("pressure", l.pressure.is_some())],
        LoadKind::Body => &[("per_volume", l.per_volume.is_some())],
        LoadKind::Magnetic => &[
            ("field", l.field.is_some()),
            ("remanence", l.remanence.is_some()),
            ("magnetization", l.magnetization.is_some()),
        ],
    };
    for (k, given) in required {
        let allowed = if *k == "force" {
            format!("a force or a moment for kind = \"{name}\"")
        } else {
            format!("given for kind = \"{name}\"")
        };
        check(*given, &format!("loads.{i}.{k}"), allowed, "nothing")?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    const PINCHED: &str = include_str!("../../presets/pinched-cylinder.toml");

    fn with(overrides: &[&str]) -> Result<ShellPreset, PresetError> {
        let mut t = super::super::parse_table(PINCHED).unwrap();
        super::super::apply_overrides(&mut t, overrides)?;
        ShellPreset::from_table(t)
    }

    #[test]
    fn the_shipped_preset_round_trips() {
        let p = ShellPreset::from_toml_str(PINCHED).unwrap();
        let text = p.to_toml_string().unwrap();
        assert_eq!(ShellPreset::from_toml_str(&text).unwrap(), p);
    }

    #[test]
    fn keys_a_kind_does_not_use_are_refused_by_name() {
        let e = with(&["supports.3.normal=\"x\""]).unwrap_err().to_string();
        assert!(
            e.starts_with("'supports.3.normal' must be given for kind = \"symmetry\" only"),
            "{e}"
        );
        let e = with(&["loads.0.pressure=1.0"]).unwrap_err().to_string();
        assert!(
            e.starts_with("'loads.0.pressure' must be left out for kind = \"point\""),
            "{e}"
        );
        let e = with(&["mesh.width=3.0"]).unwrap_err().to_string();
        assert!(
            e.starts_with("'mesh.width' must be left out for mesh.kind = \"gmsh\""),
            "{e}"
        );
        let e = with(&["checks.0.point=\"nowhere\""])
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("'checks.0.point' must be the name of one of [[points]]"),
            "{e}"
        );
        let e = with(&["material.thickness=0"]).unwrap_err().to_string();
        assert_eq!(e, "'material.thickness' must be > 0 mm, got 0.0");
        let e = with(&["supports.0.kind=\"glued\""])
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("'supports.0.kind': unknown variant `glued`"),
            "{e}"
        );
    }
}
