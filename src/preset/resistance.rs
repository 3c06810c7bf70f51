//! The `resistance` scene: rigid bodies moving through an unbounded Stokes fluid, and still
//! walls ([`crate::stokes::scene`]). The bodies' forces and torques, the surface tractions and
//! a slice of the flow field are computed; no shell mechanics.
//!
//! A preset holds `[fluid]`, one `[[bodies]]` entry per surface (each with a `[bodies.mesh]`
//! table whose `kind` chooses the generator or a gmsh file), and the optional `[bem]`
//! (quadrature) and `[field]` (flow-field slice) tables. [`RESISTANCE_FIELDS`] lists every key
//! with its unit, default, check and help. Units: mm, N, s; viscosity N·s/mm², velocity mm/s,
//! angular velocity rad/s.

use super::{
    check, deserialize_at, fmt_vec3, in_range_usize, resolved_table, schema_field, validate_name,
    verify_table, Field, PresetError, Scene, FLUID, HEADER_FIELDS, NUMERICS,
};
use crate::mesh::{Mesh, MeshError};
use crate::reference::{
    stokes_law_reference, thin_disk_reference, StokesReference, ThinDiskReference,
};
use crate::scene::schema::DefaultValue::{Int, Num, Str, Text};
use crate::scene::schema::{closed, field, open, Check};
pub use crate::stokes::field::{FieldPlane, FieldSlice};
use crate::stokes::{BemOptions, Body, Motion, ResistanceScene};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// Largest total number of mesh nodes over all bodies. The BEM system is dense: 3N unknowns,
/// a 3N × 3N matrix of f64, 72·N² bytes: 7.2 GB at 10000 nodes, twice that with the LU
/// factorization's copy, which keeps a run within this machine's 23 GB.
pub const MAX_NODES: usize = 10_000;
/// Largest icosphere subdivision level (7: 327680 triangles, far beyond [`MAX_NODES`]; the
/// node limit is what binds).
pub const MAX_SUBDIVISIONS: usize = 7;
/// Largest cube-sphere divisions per cube edge.
pub const MAX_CUBE_SPHERE_N: usize = 100;
/// Largest plate divisions per side.
pub const MAX_PLATE_N: usize = 1000;
/// Largest number of disk rings (about 3·n² nodes: [`MAX_NODES`] binds near 57).
pub const MAX_DISK_RINGS: usize = 500;
/// Allowed disk grading exponents p (r_i = a·(1 − (1 − i/n)^p)): 1 is uniform; at 4 the rim
/// strip is a·n^(−4) wide and its triangles are stretched ≈ n³ along the rim.
pub const DISK_GRADING: (f64, f64) = (1.0, 4.0);
/// Default disk grading exponent: rim strip a/n² (the convergence study of
/// docs/validation.md, "Thin disk").
pub const DEFAULT_DISK_GRADING: f64 = 2.0;
/// Largest perturbed-sphere amplitude (fraction of the local edge length).
pub const MAX_AMPLITUDE: f64 = 0.3;
/// Deepest near-singular subdivision (`bem.max_depth`).
pub const MAX_BEM_DEPTH: usize = 20;
/// Allowed Gauss points across the singular rule (`bem.singular_points`).
pub const SINGULAR_POINTS: (usize, usize) = (2, 64);
/// Allowed field points per side (`field.points`).
pub const FIELD_POINTS: (usize, usize) = (2, 400);
/// Default field points per side.
pub const DEFAULT_FIELD_POINTS: usize = 81;
/// Default field half-width as a multiple of the first rigid body's size (its largest node
/// distance from its centre: the radius of a sphere).
pub const DEFAULT_FIELD_SIZE: f64 = 3.0;

const BODIES: &str = "Bodies";
const SLICE: &str = "Flow field";

/// Every key a resistance preset may hold (and `--set` may override), in file order.
/// `bodies.<i>` is the 0-based index of a `[[bodies]]` entry (`bodies.0.mesh.radius`).
pub const RESISTANCE_FIELDS: &[Field] = &[
    HEADER_FIELDS[0],
    HEADER_FIELDS[1],
    HEADER_FIELDS[2],
    field(FLUID, "fluid.viscosity", "N·s/mm²", Check::Above(0.0)).help("dynamic viscosity μ"),
    field(BODIES, "bodies.<i>.name", "", Check::Code(super::NAME))
        .rule("unique among the bodies")
        .help("the body's name in the outputs"),
    field(
        BODIES,
        "bodies.<i>.motion",
        "",
        Check::OneOf(&["rigid", "still"]),
    )
    .help(
        "rigid: moves with u(x) = velocity + angular_velocity × (x − center); still: a no-slip \
         wall (u = 0)",
    ),
    field(BODIES, "bodies.<i>.velocity", "mm/s", Check::Vector)
        .rule("required with motion = \"rigid\", absent with \"still\"")
        .help("translational velocity U"),
    field(
        BODIES,
        "bodies.<i>.angular_velocity",
        "rad/s",
        Check::Vector,
    )
    .rule("rigid only")
    .or(Text("[0, 0, 0]"))
    .help("angular velocity Ω"),
    field(BODIES, "bodies.<i>.center", "mm", Check::Vector)
        .rule("rigid only")
        .or(Text("the mesh's center ([0, 0, 0] for gmsh)"))
        .help(
            "rotation centre and the point torques are taken about (a still body's torque is \
             about the origin)",
        ),
    field(
        BODIES,
        "bodies.<i>.mesh.kind",
        "",
        Check::OneOf(&[
            "icosphere",
            "cube-sphere",
            "perturbed-sphere",
            "graded-sphere",
            "plate",
            "disk",
            "gmsh",
        ]),
    )
    .help("the surface: a generator of `magswim::mesh` or a gmsh file"),
    field(BODIES, "bodies.<i>.mesh.center", "mm", Check::Vector)
        .or(Text("[0, 0, 0]"))
        .help("the sphere's, the plate's or the disk's centre (every kind but gmsh)"),
    field(BODIES, "bodies.<i>.mesh.radius", "mm", Check::Above(0.0))
        .help("sphere radius (sphere kinds); disk radius a (disk)"),
    field(
        BODIES,
        "bodies.<i>.mesh.subdivisions",
        "",
        Check::Integers(0, MAX_SUBDIVISIONS),
    )
    .help(
        "icosahedron subdivision level k: 20·4^k triangles, 10·4^k + 2 nodes (icosphere, \
         perturbed-sphere, graded-sphere)",
    ),
    field(BODIES, "bodies.<i>.mesh.n", "", Check::Code(MESH_N)).help(
        "cube-sphere: cells per cube-face edge, 12·n² triangles, 6·n² + 2 nodes; plate: cells \
         per side, 2·n² triangles, (n + 1)² nodes",
    ),
    field(
        BODIES,
        "bodies.<i>.mesh.amplitude",
        "",
        Check::Range(closed(0.0), closed(MAX_AMPLITUDE)),
    )
    .help(
        "random tangential node offsets as a fraction of the local edge length, an \
         unstructured sphere mesh (perturbed-sphere)",
    ),
    field(
        BODIES,
        "bodies.<i>.mesh.seed",
        "",
        Check::Code("an integer ≥ 0"),
    )
    .or(Int(0))
    .help("random seed of the offsets (perturbed-sphere)"),
    field(BODIES, "bodies.<i>.mesh.pole", "", Check::Vector)
        .rule("non-zero")
        .help("the direction the sphere mesh is refined towards (graded-sphere)"),
    field(
        BODIES,
        "bodies.<i>.mesh.ratio",
        "",
        Check::Range(open(0.0), closed(1.0)),
    )
    .or(Text("1 for plate (required for graded-sphere)"))
    .help(
        "element size at the pole relative to the icosphere's (graded-sphere); central cell \
         size relative to the uniform side/n (plate)",
    ),
    field(BODIES, "bodies.<i>.mesh.side", "mm", Check::Above(0.0))
        .help("side of the square plate, which lies in the plane z = center.z (plate)"),
    field(
        BODIES,
        "bodies.<i>.mesh.rings",
        "",
        Check::Integers(1, MAX_DISK_RINGS),
    )
    .help(
        "node rings around the centre of the disk, which lies in the plane z = center.z with \
         normal +z; 6n nodes on the rim, 1 + 3n(n + 1) nodes in all when uniform (disk)",
    ),
    field(
        BODIES,
        "bodies.<i>.mesh.grading",
        "",
        Check::Range(closed(DISK_GRADING.0), closed(DISK_GRADING.1)),
    )
    .or(Num(DEFAULT_DISK_GRADING))
    .help(
        "exponent p of the ring radii r_i = a·(1 − (1 − i/n)^p): 1 uniform, larger packs the \
         rings towards the rim, where the traction is singular (disk)",
    ),
    field(
        BODIES,
        "bodies.<i>.mesh.path",
        "",
        Check::Code("a gmsh .msh file"),
    )
    .help(
        "ASCII 4.1 or 2.2, linear triangles, relative to the preset file's directory (also \
         when given by --set; the resolved preset holds the absolute path); a closed surface \
         is oriented outward (gmsh)",
    ),
    field(
        BODIES,
        "bodies.<i>.mesh.region",
        "",
        Check::Code("a physical group name of the file"),
    )
    .or(Text("every triangle"))
    .help("keep only the triangles of this physical surface (gmsh)"),
    BEM_FIELDS[0],
    BEM_FIELDS[1],
    BEM_FIELDS[2],
    field(SLICE, "field.plane", "", Check::OneOf(&["xy", "xz", "yz"]))
        .or(Str("xz"))
        .help("the coordinate plane of the flow-field slice"),
    field(SLICE, "field.center", "mm", Check::Vector)
        .or(Text("the first rigid body's center"))
        .help("centre of the square slice"),
    field(SLICE, "field.half_width", "mm", Check::Above(0.0))
        .or(Text(
            "3 × the first rigid body's size (its largest node distance from its centre: 3a for \
             a sphere)",
        ))
        .help("half the side of the slice"),
    field(
        SLICE,
        "field.points",
        "",
        Check::Integers(FIELD_POINTS.0, FIELD_POINTS.1),
    )
    .or(Int(DEFAULT_FIELD_POINTS as i64))
    .help("grid points per side of the slice"),
];

/// The resistance scenes' `[bem]` keys: [`BemOptions`]' defaults.
const BEM_FIELDS: [Field; 3] = super::bem_fields(NUMERICS, 4.0);

/// What `bodies.<i>.mesh.n` allows (checked in code: the range depends on the kind).
const MESH_N: &str = "an integer in 1..=100 (cube-sphere), 1..=1000 (plate)";

/// The fluid.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Fluid {
    /// Dynamic viscosity μ (N·s/mm², > 0).
    pub viscosity: f64,
}

/// One surface of the scene.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct BodySpec {
    /// Name in outputs: non-empty, [A-Za-z0-9_-], unique.
    pub name: String,
    #[serde(flatten)]
    pub motion: BodyMotion,
    pub mesh: BodyMesh,
}

/// How a body moves, as written in a preset (`motion = "rigid"` with its velocities, or
/// `motion = "still"`).
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(tag = "motion", rename_all = "kebab-case")]
pub enum BodyMotion {
    /// `u(x) = velocity + angular_velocity × (x − center)`.
    Rigid {
        /// mm/s.
        velocity: [f64; 3],
        /// rad/s.
        angular_velocity: [f64; 3],
        /// Rotation centre and torque point (mm).
        center: [f64; 3],
    },
    /// A no-slip wall.
    Still,
}

impl BodyMotion {
    /// Moves at all: rigid with a non-zero velocity or angular velocity.
    pub fn is_moving(&self) -> bool {
        match self {
            BodyMotion::Rigid {
                velocity,
                angular_velocity,
                ..
            } => velocity.iter().chain(angular_velocity).any(|&v| v != 0.0),
            BodyMotion::Still => false,
        }
    }

    /// The motion for the BEM solver.
    pub fn to_stokes(&self) -> Motion {
        match self {
            BodyMotion::Rigid {
                velocity,
                angular_velocity,
                center,
            } => Motion::Rigid {
                velocity: Vector3::from(*velocity),
                angular_velocity: Vector3::from(*angular_velocity),
                center: Vector3::from(*center),
            },
            BodyMotion::Still => Motion::Still,
        }
    }
}

/// A body's surface mesh: a generator and its parameters, or a gmsh file.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum BodyMesh {
    /// [`Mesh::icosphere`].
    Icosphere(IcosphereMesh),
    /// [`Mesh::cube_sphere`].
    CubeSphere(CubeSphereMesh),
    /// [`Mesh::perturbed_icosphere`].
    PerturbedSphere(PerturbedSphereMesh),
    /// [`Mesh::graded_icosphere`].
    GradedSphere(GradedSphereMesh),
    /// [`Mesh::square_plate`].
    Plate(PlateMesh),
    /// [`Mesh::disk`].
    Disk(DiskMesh),
    /// [`Mesh::read_gmsh`], optionally restricted to a physical group ([`Mesh::region`]).
    Gmsh(GmshMesh),
}

/// Subdivided icosahedron: 20·4^k triangles, 10·4^k + 2 nodes.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IcosphereMesh {
    /// Centre (mm); default the origin.
    #[serde(default)]
    pub center: [f64; 3],
    /// Radius (mm), > 0.
    pub radius: f64,
    /// Subdivision level k, 0..=7.
    pub subdivisions: usize,
}

/// Cube sphere: 12·n² triangles, 6·n² + 2 nodes.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CubeSphereMesh {
    /// Centre (mm); default the origin.
    #[serde(default)]
    pub center: [f64; 3],
    /// Radius (mm), > 0.
    pub radius: f64,
    /// Divisions per cube edge, 1..=100.
    pub n: usize,
}

/// Icosphere with randomly moved nodes (an unstructured sphere mesh).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PerturbedSphereMesh {
    /// Centre (mm); default the origin.
    #[serde(default)]
    pub center: [f64; 3],
    /// Radius (mm), > 0.
    pub radius: f64,
    /// Subdivision level k, 0..=7.
    pub subdivisions: usize,
    /// Tangential node offsets as a fraction of the local edge length, [0, 0.3].
    pub amplitude: f64,
    /// Random seed; default 0.
    #[serde(default)]
    pub seed: u64,
}

/// Icosphere refined towards `pole`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GradedSphereMesh {
    /// Centre (mm); default the origin.
    #[serde(default)]
    pub center: [f64; 3],
    /// Radius (mm), > 0.
    pub radius: f64,
    /// Subdivision level k, 0..=7.
    pub subdivisions: usize,
    /// Direction of the refined pole (any finite non-zero vector).
    pub pole: [f64; 3],
    /// Element size at the pole relative to the icosphere's, (0, 1].
    pub ratio: f64,
}

/// Square plate in the plane z = center.z, graded towards its centre.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlateMesh {
    /// Centre (mm); default the origin.
    #[serde(default)]
    pub center: [f64; 3],
    /// Side (mm), > 0.
    pub side: f64,
    /// Cells per side, 1..=1000 (2·n² triangles).
    pub n: usize,
    /// Central cell size relative to the uniform side/n, (0, 1]; default 1.
    #[serde(default = "one")]
    pub ratio: f64,
}

fn one() -> f64 {
    1.0
}

/// Circular disk in the plane z = center.z, normal +z, its rings graded towards the rim.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DiskMesh {
    /// Centre (mm); default the origin.
    #[serde(default)]
    pub center: [f64; 3],
    /// Radius a (mm), > 0.
    pub radius: f64,
    /// Node rings n around the centre, 1..=[`MAX_DISK_RINGS`].
    pub rings: usize,
    /// Ring-radius exponent p in [`DISK_GRADING`]; default [`DEFAULT_DISK_GRADING`].
    #[serde(default = "default_disk_grading")]
    pub grading: f64,
}

fn default_disk_grading() -> f64 {
    DEFAULT_DISK_GRADING
}

/// A gmsh mesh file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GmshMesh {
    /// The `.msh` file; relative paths are relative to the preset file's directory.
    pub path: PathBuf,
    /// Physical group to keep; default every triangle.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub region: Option<String>,
}

/// The `kind` key of a `[bodies.mesh]` table.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
enum MeshKind {
    Icosphere,
    CubeSphere,
    PerturbedSphere,
    GradedSphere,
    Plate,
    Disk,
    Gmsh,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct KindField {
    kind: MeshKind,
}

impl BodyMesh {
    /// The generator's centre (mm); `None` for a gmsh file.
    pub fn center(&self) -> Option<[f64; 3]> {
        match self {
            BodyMesh::Icosphere(m) => Some(m.center),
            BodyMesh::CubeSphere(m) => Some(m.center),
            BodyMesh::PerturbedSphere(m) => Some(m.center),
            BodyMesh::GradedSphere(m) => Some(m.center),
            BodyMesh::Plate(m) => Some(m.center),
            BodyMesh::Disk(m) => Some(m.center),
            BodyMesh::Gmsh(_) => None,
        }
    }

    /// Centre (mm) and radius (mm) of a sphere mesh; `None` for plates, disks and gmsh files.
    pub fn sphere(&self) -> Option<([f64; 3], f64)> {
        match self {
            BodyMesh::Icosphere(m) => Some((m.center, m.radius)),
            BodyMesh::CubeSphere(m) => Some((m.center, m.radius)),
            BodyMesh::PerturbedSphere(m) => Some((m.center, m.radius)),
            BodyMesh::GradedSphere(m) => Some((m.center, m.radius)),
            BodyMesh::Plate(_) | BodyMesh::Disk(_) | BodyMesh::Gmsh(_) => None,
        }
    }

    /// The `kind` as written in presets.
    pub fn kind(&self) -> &'static str {
        match self {
            BodyMesh::Icosphere(_) => "icosphere",
            BodyMesh::CubeSphere(_) => "cube-sphere",
            BodyMesh::PerturbedSphere(_) => "perturbed-sphere",
            BodyMesh::GradedSphere(_) => "graded-sphere",
            BodyMesh::Plate(_) => "plate",
            BodyMesh::Disk(_) => "disk",
            BodyMesh::Gmsh(_) => "gmsh",
        }
    }

    /// Builds (or reads) the mesh; a closed gmsh surface is oriented outward. The parameters
    /// must have passed validation: the generators assert on out-of-range values.
    pub fn build(&self) -> Result<Mesh, MeshError> {
        let v = |a: &[f64; 3]| Vector3::from(*a);
        match self {
            BodyMesh::Icosphere(m) => Ok(Mesh::icosphere(v(&m.center), m.radius, m.subdivisions)),
            BodyMesh::CubeSphere(m) => Ok(Mesh::cube_sphere(v(&m.center), m.radius, m.n)),
            BodyMesh::PerturbedSphere(m) => Ok(Mesh::perturbed_icosphere(
                v(&m.center),
                m.radius,
                m.subdivisions,
                m.amplitude,
                m.seed,
            )),
            BodyMesh::GradedSphere(m) => Ok(Mesh::graded_icosphere(
                v(&m.center),
                m.radius,
                m.subdivisions,
                v(&m.pole),
                m.ratio,
            )),
            BodyMesh::Plate(m) => Ok(Mesh::square_plate(v(&m.center), m.side, m.n, m.ratio)),
            BodyMesh::Disk(m) => Ok(Mesh::disk(v(&m.center), m.radius, m.rings, m.grading)),
            BodyMesh::Gmsh(m) => {
                let mut mesh = Mesh::read_gmsh(&m.path)?;
                if let Some(region) = &m.region {
                    mesh = mesh.region(region)?;
                }
                // Gmsh orients triangles by its surface parametrisation; the BEM wants closed
                // surfaces outward.
                if mesh.is_closed() {
                    mesh.orient_outward();
                }
                Ok(mesh)
            }
        }
    }

    /// What [`BodyMesh::build`] was doing, for error messages.
    fn action(&self) -> String {
        match self {
            BodyMesh::Gmsh(GmshMesh { path, region: None }) => {
                format!("cannot read the gmsh mesh '{}'", path.display())
            }
            BodyMesh::Gmsh(GmshMesh {
                path,
                region: Some(region),
            }) => format!(
                "cannot read region '{region}' of the gmsh mesh '{}'",
                path.display()
            ),
            other => format!("cannot build the {} mesh", other.kind()),
        }
    }
}

/// The `[field]` table as written: every key optional (defaults in
/// [`ResistancePreset::field_slice`]).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FieldSpec {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub plane: Option<FieldPlane>,
    /// mm.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub center: Option<[f64; 3]>,
    /// mm.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub half_width: Option<f64>,
    /// Grid points per side.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub points: Option<usize>,
}

impl FieldSlice {
    /// The same slice as a fully specified `[field]` table.
    pub fn spec(&self) -> FieldSpec {
        FieldSpec {
            plane: Some(self.plane),
            center: Some(self.center),
            half_width: Some(self.half_width),
            points: Some(self.points),
        }
    }
}

/// A validated resistance preset.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ResistancePreset {
    /// Identifier and output directory name: non-empty, characters [A-Za-z0-9_-].
    pub name: String,
    /// Free text. Default empty.
    pub description: String,
    /// The problem type: always [`Scene::Resistance`].
    pub scene: Scene,
    pub fluid: Fluid,
    /// At least one; at least one moving rigid body; names unique.
    pub bodies: Vec<BodySpec>,
    /// Quadrature options; every field optional (defaults of [`BemOptions`]).
    pub bem: BemOptions,
    /// The flow-field slice; every field optional.
    pub field: FieldSpec,
}

/// The top level as written, bodies still raw (they are read one by one, so that errors
/// name the entry's index).
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ResistanceFile {
    name: String,
    #[serde(default)]
    description: String,
    scene: Scene,
    fluid: Fluid,
    bodies: Vec<toml::Table>,
    #[serde(default)]
    bem: BemOptions,
    #[serde(default)]
    field: FieldSpec,
}

/// A `[[bodies]]` entry as written, the mesh still raw.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct BodyFile {
    name: String,
    motion: MotionKind,
    velocity: Option<[f64; 3]>,
    angular_velocity: Option<[f64; 3]>,
    center: Option<[f64; 3]>,
    mesh: toml::Table,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
enum MotionKind {
    Rigid,
    Still,
}

impl ResistancePreset {
    /// Parses, deserializes and validates resistance preset text.
    pub fn from_toml_str(text: &str) -> Result<ResistancePreset, PresetError> {
        ResistancePreset::from_table(super::parse_table(text)?)
    }

    /// Deserializes (unknown keys rejected), fills in the body defaults and validates.
    pub fn from_table(table: toml::Table) -> Result<ResistancePreset, PresetError> {
        let file: ResistanceFile = deserialize_at(table, "", RESISTANCE_FIELDS)?;
        let bodies = file
            .bodies
            .into_iter()
            .enumerate()
            .map(|(i, t)| body_from_table(i, t))
            .collect::<Result<Vec<_>, _>>()?;
        let preset = ResistancePreset {
            name: file.name,
            description: file.description,
            scene: file.scene,
            fluid: file.fluid,
            bodies,
            bem: file.bem,
            field: file.field,
        };
        preset.validate()?;
        Ok(preset)
    }

    /// The fully resolved preset (defaults included) as TOML text.
    pub fn to_toml_string(&self) -> Result<String, PresetError> {
        super::to_toml(self)
    }

    /// Makes relative gmsh paths relative to `dir` (the preset file's directory) and absolute.
    pub fn resolve_paths(&mut self, dir: &Path) {
        for body in &mut self.bodies {
            if let BodyMesh::Gmsh(m) = &mut body.mesh {
                if m.path.is_relative() {
                    let joined = dir.join(&m.path);
                    m.path = std::path::absolute(&joined).unwrap_or(joined);
                }
            }
        }
    }

    /// Checks every value against its allowed range; the first violation is returned.
    pub fn validate(&self) -> Result<(), PresetError> {
        validate_name("name", &self.name)?;
        check(
            self.scene == Scene::Resistance,
            "scene",
            "\"resistance\" for a resistance preset",
            format!("\"{}\"", self.scene.as_str()),
        )?;
        verify_table(RESISTANCE_FIELDS, resolved_table(self)?)?;
        check(
            !self.bodies.is_empty(),
            "bodies",
            "at least one [[bodies]] entry",
            "none",
        )?;
        let unique = schema_field(RESISTANCE_FIELDS, "bodies.<i>.name").rule;
        for (i, body) in self.bodies.iter().enumerate() {
            validate_body(i, body)?;
            if let Some(j) = self.bodies[..i].iter().position(|b| b.name == body.name) {
                check(
                    false,
                    &format!("bodies.{i}.name"),
                    unique,
                    format!("'{}', the name of bodies.{j}", body.name),
                )?;
            }
        }
        check(
            self.bodies.iter().any(|b| b.motion.is_moving()),
            "bodies",
            "a list with at least one body of motion = \"rigid\" and a non-zero velocity or \
             angular_velocity",
            "no moving body",
        )
    }

    /// Builds every body's mesh (checked with [`Mesh::check`]) and the BEM scene. Errors name
    /// the body's mesh (and the gmsh file); more than [`MAX_NODES`] nodes in total are
    /// rejected.
    pub fn build_scene(&self) -> Result<ResistanceScene, PresetError> {
        let mut bodies = Vec::with_capacity(self.bodies.len());
        let mut nodes = 0;
        for (i, spec) in self.bodies.iter().enumerate() {
            let key = format!("bodies.{i}.mesh");
            let mesh = spec.mesh.build().map_err(|source| PresetError::Mesh {
                key: key.clone(),
                what: spec.mesh.action(),
                source: Box::new(source),
            })?;
            mesh.check().map_err(|source| PresetError::Mesh {
                key,
                what: format!("the {} mesh is not a valid surface", spec.mesh.kind()),
                source: Box::new(source),
            })?;
            nodes += mesh.nodes.len();
            check(
                nodes <= MAX_NODES,
                "bodies",
                format!(
                    "meshes of at most {MAX_NODES} nodes in total (a dense BEM matrix of N \
                     nodes takes 72·N² bytes: 7.2 GB at {MAX_NODES})"
                ),
                format!("{nodes} nodes up to bodies.{i}"),
            )?;
            bodies.push(Body {
                name: spec.name.clone(),
                mesh,
                motion: spec.motion.to_stokes(),
            });
        }
        Ok(ResistanceScene {
            viscosity: self.fluid.viscosity,
            bodies,
            options: self.bem,
        })
    }

    /// Stokes' law F = −6πμaU when the scene is a single rigid sphere (any sphere mesh kind)
    /// translating without rotation, against `force` (N), the computed force on it.
    pub fn stokes_reference(&self, force: [f64; 3]) -> Option<StokesReference> {
        let [body] = self.bodies.as_slice() else {
            return None;
        };
        let (_, radius) = body.mesh.sphere()?;
        let BodyMotion::Rigid {
            velocity,
            angular_velocity,
            ..
        } = body.motion
        else {
            return None;
        };
        if angular_velocity != [0.0; 3] || velocity == [0.0; 3] {
            return None;
        }
        Some(stokes_law_reference(
            self.fluid.viscosity,
            radius,
            velocity,
            force,
        ))
    }

    /// The closed-form thin-disk resistance (`reference::thin_disk_resistance`) when the scene
    /// is a single rigid disk moving about its own centre, against `computed`: the force (N)
    /// and torque (N·mm, about the centre) on it.
    pub fn disk_reference(&self, computed: ([f64; 3], [f64; 3])) -> Option<ThinDiskReference> {
        let [body] = self.bodies.as_slice() else {
            return None;
        };
        let BodyMesh::Disk(disk) = &body.mesh else {
            return None;
        };
        let BodyMotion::Rigid {
            velocity,
            angular_velocity,
            center,
        } = body.motion
        else {
            return None;
        };
        if center != disk.center {
            return None;
        }
        Some(thin_disk_reference(
            self.fluid.viscosity,
            disk.radius,
            [0.0, 0.0, 1.0],
            velocity,
            angular_velocity,
            computed,
        ))
    }

    /// The flow-field slice: the `[field]` values, the missing ones defaulted from the first
    /// rigid body of `scene` (built from this preset): the xz plane through its centre,
    /// half-width [`DEFAULT_FIELD_SIZE`] × its size, [`DEFAULT_FIELD_POINTS`] points per side.
    pub fn field_slice(&self, scene: &ResistanceScene) -> FieldSlice {
        let first_rigid = self
            .bodies
            .iter()
            .zip(&scene.bodies)
            .find_map(|(spec, body)| match spec.motion {
                BodyMotion::Rigid { center, .. } => Some((center, &body.mesh)),
                BodyMotion::Still => None,
            });
        let (center, size) = match first_rigid {
            Some((center, mesh)) => {
                let c = Vector3::from(center);
                let size = mesh
                    .nodes
                    .iter()
                    .map(|p| (p - c).norm())
                    .fold(0.0, f64::max);
                (center, size)
            }
            None => ([0.0; 3], 0.0),
        };
        // Six significant digits: a sphere's node distances differ from its radius by
        // round-off, which would otherwise show in the resolved preset.
        let size = if size > 0.0 && size.is_finite() {
            format!("{size:.5e}").parse().unwrap_or(size)
        } else {
            1.0
        };
        FieldSlice {
            plane: self.field.plane.unwrap_or(FieldPlane::Xz),
            center: self.field.center.unwrap_or(center),
            half_width: self.field.half_width.unwrap_or(DEFAULT_FIELD_SIZE * size),
            points: self.field.points.unwrap_or(DEFAULT_FIELD_POINTS),
        }
    }
}

/// Reads `[[bodies]]` entry `i`: its motion fields (checked against `motion`) and its mesh.
fn body_from_table(i: usize, table: toml::Table) -> Result<BodySpec, PresetError> {
    let prefix = format!("bodies.{i}");
    let file: BodyFile = deserialize_at(table, &prefix, RESISTANCE_FIELDS)?;
    let mesh = mesh_from_table(&format!("{prefix}.mesh"), file.mesh)?;
    let motion = match file.motion {
        MotionKind::Rigid => {
            let Some(velocity) = file.velocity else {
                return Err(PresetError::Invalid {
                    key: format!("{prefix}.velocity"),
                    allowed: "[x, y, z] in mm/s (required with motion = \"rigid\")".into(),
                    got: "nothing".into(),
                });
            };
            BodyMotion::Rigid {
                velocity,
                angular_velocity: file.angular_velocity.unwrap_or([0.0; 3]),
                center: file.center.or(mesh.center()).unwrap_or([0.0; 3]),
            }
        }
        MotionKind::Still => {
            let given = [
                ("velocity", file.velocity),
                ("angular_velocity", file.angular_velocity),
                ("center", file.center),
            ];
            if let Some((key, Some(v))) = given.iter().find(|(_, v)| v.is_some()) {
                return Err(PresetError::Invalid {
                    key: format!("{prefix}.{key}"),
                    allowed: "absent with motion = \"still\"".into(),
                    got: fmt_vec3(v),
                });
            }
            BodyMotion::Still
        }
    };
    Ok(BodySpec {
        name: file.name,
        motion,
        mesh,
    })
}

/// Reads a `[bodies.mesh]` table at the dotted path `prefix`: `kind`, then that kind's keys.
fn mesh_from_table(prefix: &str, mut table: toml::Table) -> Result<BodyMesh, PresetError> {
    let mut kind_table = toml::Table::new();
    if let Some(kind) = table.remove("kind") {
        kind_table.insert("kind".into(), kind);
    }
    let KindField { kind } = deserialize_at(kind_table, prefix, RESISTANCE_FIELDS)?;
    let d = RESISTANCE_FIELDS;
    Ok(match kind {
        MeshKind::Icosphere => BodyMesh::Icosphere(deserialize_at(table, prefix, d)?),
        MeshKind::CubeSphere => BodyMesh::CubeSphere(deserialize_at(table, prefix, d)?),
        MeshKind::PerturbedSphere => BodyMesh::PerturbedSphere(deserialize_at(table, prefix, d)?),
        MeshKind::GradedSphere => BodyMesh::GradedSphere(deserialize_at(table, prefix, d)?),
        MeshKind::Plate => BodyMesh::Plate(deserialize_at(table, prefix, d)?),
        MeshKind::Disk => BodyMesh::Disk(deserialize_at(table, prefix, d)?),
        MeshKind::Gmsh => BodyMesh::Gmsh(deserialize_at(table, prefix, d)?),
    })
}

/// The rules of body `i` that [`RESISTANCE_FIELDS`]' checks do not make: its name and the
/// mesh kind's own.
fn validate_body(i: usize, body: &BodySpec) -> Result<(), PresetError> {
    let key = |k: &str| format!("bodies.{i}.{k}");
    validate_name(&key("name"), &body.name)?;
    validate_mesh(&key("mesh"), &body.mesh)
}

fn validate_mesh(prefix: &str, mesh: &BodyMesh) -> Result<(), PresetError> {
    let key = |k: &str| format!("{prefix}.{k}");
    match mesh {
        BodyMesh::CubeSphere(m) => in_range_usize(&key("n"), m.n, 1, MAX_CUBE_SPHERE_N),
        BodyMesh::GradedSphere(m) => check(
            m.pole.iter().any(|&p| p != 0.0),
            &key("pole"),
            "a non-zero vector",
            fmt_vec3(&m.pole),
        ),
        BodyMesh::Plate(m) => in_range_usize(&key("n"), m.n, 1, MAX_PLATE_N),
        BodyMesh::Gmsh(m) => {
            check(
                !m.path.as_os_str().is_empty(),
                &key("path"),
                "a file name",
                "''",
            )?;
            match &m.region {
                Some(region) => check(
                    !region.is_empty(),
                    &key("region"),
                    "a non-empty physical group name",
                    "''",
                ),
                None => Ok(()),
            }
        }
        BodyMesh::Icosphere(_) | BodyMesh::PerturbedSphere(_) | BodyMesh::Disk(_) => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::super::{apply_overrides, doc_key, parse_table, Preset};
    use super::*;

    fn preset_with(text: &str, overrides: &[&str]) -> ResistancePreset {
        let mut t = crate::preset::parse_table(text).unwrap();
        crate::preset::apply_overrides(&mut t, overrides).unwrap();
        ResistancePreset::from_table(t).unwrap()
    }

    #[test]
    fn stokes_reference_for_a_single_translating_sphere_only() {
        let p = preset_with(SPHERE_DRAG, &[]);
        let r = p.stokes_reference([-1.9, 0.0, 0.0]).unwrap();
        assert!((r.stokes_drag_n[0] + 0.6 * PI).abs() < 1e-12, "{r:?}");
        assert!((r.rel_error_fx.unwrap() - (1.9 - 0.6 * PI) / (0.6 * PI)).abs() < 1e-12);
        let p = preset_with(SPHERE_DRAG, &["bodies.0.velocity=[0, 1, 0]"]);
        let r = p.stokes_reference([0.0, -1.0, 0.0]).unwrap();
        assert_eq!(r.rel_error_fx, None);
        assert!((r.stokes_drag_n[1] + 1.2 * PI).abs() < 1e-12);
        let rotating = preset_with(SPHERE_DRAG, &["bodies.0.angular_velocity=[0, 0, 1]"]);
        assert!(rotating.stokes_reference([0.0; 3]).is_none());
        let plate = preset_with(
            SPHERE_DRAG,
            &["bodies.0.mesh={kind=\"plate\", side=1, n=2}"],
        );
        assert!(plate.stokes_reference([0.0; 3]).is_none());
        let two = preset_with(
            SPHERE_DRAG,
            &[
                "bodies.1.name=wall",
                "bodies.1.motion=still",
                "bodies.1.mesh={kind=\"plate\", center=[0, 0, -1], side=4, n=2}",
            ],
        );
        assert!(two.stokes_reference([0.0; 3]).is_none());
    }

    use std::f64::consts::PI;

    const SPHERE_DRAG: &str = include_str!("../../presets/sphere-drag.toml");
    const NEAR_WALL: &str = include_str!("../../presets/sphere-near-wall.toml");

    /// One body of every mesh kind, every optional key given.
    const EVERY_KIND: &str = r#"
name = "every-kind"
description = "one body of each mesh kind"
scene = "resistance"
[fluid]
viscosity = 1.0
[[bodies]]
name = "ico"
motion = "rigid"
velocity = [1.0, 0.0, 0.0]
angular_velocity = [0.0, 0.0, 1.0]
center = [0.0, 0.0, 0.0]
mesh = { kind = "icosphere", center = [0.0, 0.0, 0.0], radius = 0.5, subdivisions = 1 }
[[bodies]]
name = "cube"
motion = "still"
mesh = { kind = "cube-sphere", center = [3.0, 0.0, 0.0], radius = 0.5, n = 2 }
[[bodies]]
name = "perturbed"
motion = "still"
mesh = { kind = "perturbed-sphere", center = [6.0, 0.0, 0.0], radius = 0.5, subdivisions = 1, amplitude = 0.2, seed = 7 }
[[bodies]]
name = "graded"
motion = "still"
mesh = { kind = "graded-sphere", center = [9.0, 0.0, 0.0], radius = 0.5, subdivisions = 1, pole = [0.0, 0.0, -1.0], ratio = 0.5 }
[[bodies]]
name = "plate"
motion = "still"
mesh = { kind = "plate", center = [0.0, 0.0, -2.0], side = 4.0, n = 4, ratio = 0.5 }
[[bodies]]
name = "file"
motion = "still"
mesh = { kind = "gmsh", path = "part.msh", region = "top" }
[[bodies]]
name = "disk"
motion = "still"
mesh = { kind = "disk", center = [0.0, 0.0, 4.0], radius = 1.0, rings = 3, grading = 2.5 }
[bem]
far_ratio = 3.0
max_depth = 8
singular_points = 12
[field]
plane = "xy"
center = [0.0, 0.0, 0.5]
half_width = 2.0
points = 11
"#;

    fn with(text: &str, overrides: &[&str]) -> Result<ResistancePreset, PresetError> {
        let mut t = parse_table(text)?;
        apply_overrides(&mut t, overrides)?;
        ResistancePreset::from_table(t)
    }

    fn err(overrides: &[&str]) -> String {
        match with(SPHERE_DRAG, overrides) {
            Ok(p) => panic!("expected an error for {overrides:?}, got {p:?}"),
            Err(e) => e.to_string(),
        }
    }

    /// All dotted leaf keys of a value, array-of-table indices written `<i>`.
    fn leaf_keys(v: &toml::Value, prefix: &str, out: &mut Vec<String>) {
        let join = |k: &str| super::super::dotted(prefix, k);
        match v {
            toml::Value::Table(t) => t.iter().for_each(|(k, v)| leaf_keys(v, &join(k), out)),
            toml::Value::Array(a) if a.iter().all(|x| x.is_table()) && !a.is_empty() => {
                a.iter().for_each(|x| leaf_keys(x, &join("<i>"), out))
            }
            _ => out.push(prefix.to_string()),
        }
    }

    fn rigid(p: &ResistancePreset, i: usize) -> ([f64; 3], [f64; 3], [f64; 3]) {
        match p.bodies[i].motion {
            BodyMotion::Rigid {
                velocity,
                angular_velocity,
                center,
            } => (velocity, angular_velocity, center),
            BodyMotion::Still => panic!("body {i} is still"),
        }
    }

    #[test]
    fn sphere_drag_is_the_papers_case() {
        let p = ResistancePreset::from_toml_str(SPHERE_DRAG).unwrap();
        assert_eq!(p.fluid.viscosity, 2.0);
        let BodyMesh::Icosphere(m) = &p.bodies[0].mesh else {
            panic!("an icosphere: {:?}", p.bodies[0].mesh);
        };
        assert_eq!((m.radius, m.subdivisions, m.center), (0.1, 3, [0.0; 3]));
        assert_eq!(20 * 4usize.pow(m.subdivisions as u32), 1280);
        let (u, w, c) = rigid(&p, 0);
        assert_eq!((u, w, c), ([0.5, 0.0, 0.0], [0.0; 3], [0.0; 3]));
        let drag = 6.0 * PI * p.fluid.viscosity * m.radius * u[0];
        assert!((drag - 1.88496).abs() < 1e-5, "{drag}");
        assert_eq!(p.bem, BemOptions::default());
    }

    #[test]
    fn sphere_near_wall_matches_goldman_cox_brenner_geometry() {
        let p = ResistancePreset::from_toml_str(NEAR_WALL).unwrap();
        assert_eq!(p.fluid.viscosity, 1.0);
        assert_eq!(p.bodies[0].motion, BodyMotion::Still);
        let BodyMesh::Plate(wall) = &p.bodies[0].mesh else {
            panic!("a plate wall");
        };
        assert_eq!((wall.side, wall.n, wall.ratio), (32.0, 40, 0.1));
        assert_eq!(wall.center[2], 0.0);
        let BodyMesh::GradedSphere(s) = &p.bodies[1].mesh else {
            panic!("a graded sphere");
        };
        assert_eq!((s.radius, s.subdivisions, s.ratio), (1.0, 3, 0.3));
        assert_eq!(s.pole, [0.0, 0.0, -1.0]);
        assert_eq!(wall.side, 32.0 * s.radius);
        let h = s.center[2] / s.radius;
        assert!((h - 0.5f64.cosh()).abs() < 1e-15 && (h - 1.1276).abs() < 1e-4);
        let (u, _, c) = rigid(&p, 1);
        assert_eq!((u, c), ([1.0, 0.0, 0.0], s.center));
        assert_eq!(
            p.field,
            FieldSpec::default(),
            "the field slice is defaulted"
        );
    }

    #[test]
    fn fields_list_matches_the_resolved_schema() {
        let p = ResistancePreset::from_toml_str(EVERY_KIND).unwrap();
        let text = p.to_toml_string().unwrap();
        let mut keys = Vec::new();
        leaf_keys(
            &toml::Value::Table(parse_table(&text).unwrap()),
            "",
            &mut keys,
        );
        keys.sort();
        keys.dedup();
        let mut documented: Vec<String> = RESISTANCE_FIELDS
            .iter()
            .map(|f| f.key.to_string())
            .collect();
        documented.sort();
        assert_eq!(keys, documented);
    }

    #[test]
    fn resolved_toml_round_trips_with_defaults_written() {
        for text in [SPHERE_DRAG, NEAR_WALL, EVERY_KIND] {
            let p = ResistancePreset::from_toml_str(text).unwrap();
            let resolved = p.to_toml_string().unwrap();
            assert!(resolved.contains("far_ratio"), "{resolved}");
            assert_eq!(ResistancePreset::from_toml_str(&resolved).unwrap(), p);
            assert_eq!(
                Preset::from_toml_str(&resolved).unwrap(),
                Preset::Resistance(p)
            );
        }
        let minimal = r#"
name = "m"
scene = "resistance"
fluid = { viscosity = 1.0 }
[[bodies]]
name = "s"
motion = "rigid"
velocity = [0.0, 1.0, 0.0]
mesh = { kind = "icosphere", center = [1.0, 2.0, 3.0], radius = 1.0, subdivisions = 0 }
[[bodies]]
name = "w"
motion = "still"
mesh = { kind = "plate", side = 9.0, n = 3 }
"#;
        let p = ResistancePreset::from_toml_str(minimal).unwrap();
        let (_, w, c) = rigid(&p, 0);
        assert_eq!(
            (w, c),
            ([0.0; 3], [1.0, 2.0, 3.0]),
            "defaults: no spin, mesh centre"
        );
        let BodyMesh::Plate(plate) = &p.bodies[1].mesh else {
            panic!("a plate");
        };
        assert_eq!((plate.center, plate.ratio), ([0.0; 3], 1.0));
        let resolved = p.to_toml_string().unwrap();
        assert!(
            resolved.contains("angular_velocity = [0.0, 0.0, 0.0]"),
            "{resolved}"
        );
        assert_eq!(ResistancePreset::from_toml_str(&resolved).unwrap(), p);
    }

    #[test]
    fn overrides_reach_every_table() {
        let p = with(
            SPHERE_DRAG,
            &[
                "fluid.viscosity=1e-9",
                "bodies.0.mesh.subdivisions=2",
                "bodies.0.velocity=[0, 0, -1]",
                "bodies.0.name=ball",
                "bem.far_ratio=6",
                "bem.singular_points=32",
                "field.plane=yz",
                "field.points=21",
            ],
        )
        .unwrap();
        assert_eq!(p.fluid.viscosity, 1e-9);
        assert!(matches!(&p.bodies[0].mesh, BodyMesh::Icosphere(m) if m.subdivisions == 2));
        assert_eq!(rigid(&p, 0).0, [0.0, 0.0, -1.0]);
        assert_eq!(p.bodies[0].name, "ball");
        assert_eq!((p.bem.far_ratio, p.bem.singular_points), (6.0, 32));
        assert_eq!(p.bem.max_depth, BemOptions::default().max_depth);
        assert_eq!(p.field.plane, Some(FieldPlane::Yz));
        assert_eq!(p.field.points, Some(21));
    }

    #[test]
    fn every_documented_key_is_reachable_by_override() {
        for doc in RESISTANCE_FIELDS {
            let key = doc.key.replace("<i>", "0");
            let mut t = parse_table(SPHERE_DRAG).unwrap();
            let arg = format!("{key}=1");
            apply_overrides(&mut t, &[arg.as_str()]).unwrap_or_else(|e| panic!("{arg}: {e}"));
            assert_eq!(doc_key(&key), doc.key);
        }
    }

    #[test]
    fn validation_messages_name_field_range_and_value() {
        let cases: &[(&str, &str)] = &[
            (
                "fluid.viscosity=0",
                "'fluid.viscosity' must be > 0 N·s/mm², got 0.0",
            ),
            (
                "fluid.viscosity=-2",
                "'fluid.viscosity' must be > 0 N·s/mm², got -2.0",
            ),
            (
                "bodies.0.name=a b",
                "'bodies.0.name' must be a non-empty string of [A-Za-z0-9_-], got 'a b'",
            ),
            (
                "bodies.0.velocity=[nan, 0, 0]",
                "'bodies.0.velocity' must be three finite numbers, got [NaN, 0.0, 0.0]",
            ),
            (
                "bodies.0.angular_velocity=[0, inf, 0]",
                "'bodies.0.angular_velocity' must be three finite numbers, got [0.0, inf, 0.0]",
            ),
            (
                "bodies.0.center=[0, 0, nan]",
                "'bodies.0.center' must be three finite numbers, got [0.0, 0.0, NaN]",
            ),
            (
                "bodies.0.mesh.radius=-1",
                "'bodies.0.mesh.radius' must be > 0 mm, got -1.0",
            ),
            (
                "bodies.0.mesh.subdivisions=8",
                "'bodies.0.mesh.subdivisions' must be in 0..=7, got 8",
            ),
            (
                "bodies.0.mesh.center=[0, nan, 0]",
                "'bodies.0.mesh.center' must be three finite numbers, got [0.0, NaN, 0.0]",
            ),
            (
                "bodies.0.mesh={kind=\"cube-sphere\", radius=1, n=0}",
                "'bodies.0.mesh.n' must be in 1..=100, got 0",
            ),
            (
                "bodies.0.mesh={kind=\"perturbed-sphere\", radius=1, subdivisions=1, amplitude=0.31}",
                "'bodies.0.mesh.amplitude' must be in [0, 0.3], got 0.31",
            ),
            (
                "bodies.0.mesh={kind=\"graded-sphere\", radius=1, subdivisions=1, pole=[0, 0, 0], ratio=0.5}",
                "'bodies.0.mesh.pole' must be a non-zero vector, got [0.0, 0.0, 0.0]",
            ),
            (
                "bodies.0.mesh={kind=\"graded-sphere\", radius=1, subdivisions=1, pole=[0, 0, 1], ratio=0}",
                "'bodies.0.mesh.ratio' must be in (0, 1], got 0.0",
            ),
            (
                "bodies.0.mesh={kind=\"plate\", side=0, n=2}",
                "'bodies.0.mesh.side' must be > 0 mm, got 0.0",
            ),
            (
                "bodies.0.mesh={kind=\"plate\", side=1, n=1001}",
                "'bodies.0.mesh.n' must be in 1..=1000, got 1001",
            ),
            (
                "bodies.0.mesh={kind=\"plate\", side=1, n=2, ratio=1.5}",
                "'bodies.0.mesh.ratio' must be in (0, 1], got 1.5",
            ),
            (
                "bodies.0.mesh={kind=\"disk\", radius=0, rings=2}",
                "'bodies.0.mesh.radius' must be > 0 mm, got 0.0",
            ),
            (
                "bodies.0.mesh={kind=\"disk\", radius=1, rings=0}",
                "'bodies.0.mesh.rings' must be in 1..=500, got 0",
            ),
            (
                "bodies.0.mesh={kind=\"disk\", radius=1, rings=501}",
                "'bodies.0.mesh.rings' must be in 1..=500, got 501",
            ),
            (
                "bodies.0.mesh={kind=\"disk\", radius=1, rings=2, grading=0.5}",
                "'bodies.0.mesh.grading' must be in [1, 4], got 0.5",
            ),
            (
                "bodies.0.mesh={kind=\"disk\", radius=1, rings=2, grading=4.5}",
                "'bodies.0.mesh.grading' must be in [1, 4], got 4.5",
            ),
            (
                "bodies.0.mesh={kind=\"disk\", radius=1, rings=2, grading=nan}",
                "'bodies.0.mesh.grading' must be in [1, 4], got NaN",
            ),
            (
                "bodies.0.mesh={kind=\"gmsh\", path=\"\"}",
                "'bodies.0.mesh.path' must be a file name, got ''",
            ),
            (
                "bodies.0.mesh={kind=\"gmsh\", path=\"a.msh\", region=\"\"}",
                "'bodies.0.mesh.region' must be a non-empty physical group name, got ''",
            ),
            (
                "bodies.0.velocity=[0, 0, 0]",
                "'bodies' must be a list with at least one body of motion = \"rigid\" and a \
                 non-zero velocity or angular_velocity, got no moving body",
            ),
            (
                "bem.far_ratio=1",
                "'bem.far_ratio' must be > 1, got 1.0",
            ),
            (
                "bem.max_depth=21",
                "'bem.max_depth' must be in 0..=20, got 21",
            ),
            (
                "bem.singular_points=1",
                "'bem.singular_points' must be in 2..=64, got 1",
            ),
            (
                "bem.singular_points=65",
                "'bem.singular_points' must be in 2..=64, got 65",
            ),
            (
                "field.center=[0, 0, inf]",
                "'field.center' must be three finite numbers, got [0.0, 0.0, inf]",
            ),
            (
                "field.half_width=0",
                "'field.half_width' must be > 0 mm, got 0.0",
            ),
            ("field.points=1", "'field.points' must be in 2..=400, got 1"),
            (
                "field.points=401",
                "'field.points' must be in 2..=400, got 401",
            ),
            (
                "name=\"\"",
                "'name' must be a non-empty string of [A-Za-z0-9_-], got ''",
            ),
        ];
        for (arg, expected) in cases {
            assert_eq!(err(&[arg]), *expected, "override {arg}");
        }
    }

    #[test]
    fn schema_errors_name_the_indexed_field() {
        let cases: &[(&[&str], &str)] = &[
            (
                &["bodies.0.velocity=[1, 0]"],
                "'bodies.0.velocity': invalid length 2, expected an array of length 3 \
                 (allowed: three finite numbers, required with motion = \"rigid\", absent \
                 with \"still\", in mm/s)",
            ),
            (
                &["bodies.0.mesh.subdivisions=2.5"],
                "'bodies.0.mesh.subdivisions': invalid type: floating point `2.5`, expected usize",
            ),
            (
                &["bodies.0.mesh.kind=cube"],
                "'bodies.0.mesh.kind': unknown variant `cube`, expected one of `icosphere`, \
                 `cube-sphere`, `perturbed-sphere`, `graded-sphere`, `plate`, `disk`, `gmsh`",
            ),
            (
                &["bodies.0.motion=spinning"],
                "'bodies.0.motion': unknown variant `spinning`, expected `rigid` or `still`",
            ),
            (
                &["bodies.0.mesh.n=3"],
                "in 'bodies.0.mesh': unknown field `n`, expected one of `center`, `radius`, \
                 `subdivisions`",
            ),
            (
                &["bodies.0.mesh={radius=1}"],
                "in 'bodies.0.mesh': missing field `kind`",
            ),
            (
                &["bodies.1.name=wall", "bodies.1.motion=still"],
                "in 'bodies.1': missing field `mesh`",
            ),
            (
                &["field.plane=ab"],
                "'field.plane': unknown variant `ab`, expected one of `xy`, `xz`, `yz`",
            ),
            (&["bem.order=3"], "unknown key 'bem.order'"),
            (
                &["fluid.viscosity=\"thick\""],
                "'fluid.viscosity': invalid type: string \"thick\", expected f64 (allowed: > 0, \
                 in N·s/mm²)",
            ),
        ];
        for (args, expected) in cases {
            let e = err(args);
            assert!(
                e.contains(expected),
                "{args:?}: expected {expected:?} in\n{e}"
            );
        }
        let text = SPHERE_DRAG.replace("name = \"sphere\"", "name = \"sphere\"\nspeed = 3");
        let e = ResistancePreset::from_toml_str(&text)
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("in 'bodies.0': unknown field `speed`"), "{e}");
        let text = SPHERE_DRAG.replace("[fluid]", "[fluid]\ndensity = 1");
        let e = ResistancePreset::from_toml_str(&text)
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("in 'fluid': unknown field `density`"), "{e}");
    }

    #[test]
    fn motion_fields_must_match_the_motion() {
        let e = err(&["bodies.0.motion=still"]);
        assert_eq!(
            e,
            "'bodies.0.velocity' must be absent with motion = \"still\", got [0.5, 0.0, 0.0]"
        );
        let text = SPHERE_DRAG.replace("velocity = [0.5, 0.0, 0.0]\n", "");
        let e = ResistancePreset::from_toml_str(&text)
            .unwrap_err()
            .to_string();
        assert_eq!(
            e,
            "'bodies.0.velocity' must be [x, y, z] in mm/s (required with motion = \"rigid\"), \
             got nothing"
        );
    }

    #[test]
    fn bodies_must_exist_move_and_have_unique_names() {
        let text = NEAR_WALL.replace("name = \"wall\"", "name = \"sphere\"");
        let e = ResistancePreset::from_toml_str(&text)
            .unwrap_err()
            .to_string();
        assert_eq!(
            e,
            "'bodies.1.name' must be unique among the bodies, got 'sphere', the name of bodies.0"
        );
        let head = SPHERE_DRAG.split("[[bodies]]").next().unwrap();
        let e = ResistancePreset::from_toml_str(&format!("bodies = []\n{head}"))
            .unwrap_err()
            .to_string();
        assert_eq!(
            e,
            "'bodies' must be at least one [[bodies]] entry, got none"
        );
        let e = ResistancePreset::from_toml_str(head)
            .unwrap_err()
            .to_string();
        assert_eq!(e, "missing field `bodies`");
        let spinning = with(
            SPHERE_DRAG,
            &[
                "bodies.0.velocity=[0, 0, 0]",
                "bodies.0.angular_velocity=[0, 0, 2]",
            ],
        );
        assert!(spinning.is_ok(), "a rotating body moves: {spinning:?}");
    }

    #[test]
    fn gmsh_paths_are_taken_relative_to_the_preset_file() {
        let mut p = ResistancePreset::from_toml_str(EVERY_KIND).unwrap();
        p.resolve_paths(Path::new("/data/scenes"));
        let BodyMesh::Gmsh(m) = &p.bodies[5].mesh else {
            panic!("a gmsh body");
        };
        assert_eq!(m.path, Path::new("/data/scenes/part.msh"));
        p.resolve_paths(Path::new("/elsewhere"));
        let BodyMesh::Gmsh(m) = &p.bodies[5].mesh else {
            panic!("a gmsh body");
        };
        assert_eq!(
            m.path,
            Path::new("/data/scenes/part.msh"),
            "absolute paths stay"
        );
    }

    #[test]
    fn a_missing_gmsh_file_is_named() {
        let p = with(
            SPHERE_DRAG,
            &["bodies.0.mesh={kind=\"gmsh\", path=\"/no/such/file.msh\"}"],
        )
        .unwrap();
        let e = p.build_scene().unwrap_err();
        let chain = format!("{e}: {}", std::error::Error::source(&e).unwrap());
        assert!(
            chain.starts_with("'bodies.0.mesh': cannot read the gmsh mesh '/no/such/file.msh'"),
            "{chain}"
        );
    }

    #[test]
    fn gmsh_meshes_are_read_oriented_outward_and_cut_to_a_region() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR"));
        let tetra = |region: &str| {
            let mut p = with(
                SPHERE_DRAG,
                &[&format!(
                    "bodies.0.mesh={{kind=\"gmsh\", path=\"tests/meshes/tetra_v41.msh\"{region}}}"
                )],
            )
            .unwrap();
            p.resolve_paths(root);
            p
        };
        // The file lists the faces inward: the closed surface is turned outward.
        let scene = tetra("").build_scene().unwrap();
        let mesh = &scene.bodies[0].mesh;
        assert!(mesh.is_closed() && mesh.signed_volume() > 0.0);
        let sides = tetra(", region=\"sides\"").build_scene().unwrap();
        assert_eq!(sides.bodies[0].mesh.triangles.len(), 3);
        assert!(!sides.bodies[0].mesh.is_closed());
        let e = tetra(", region=\"lid\"").build_scene().unwrap_err();
        let chain = format!("{e}: {}", std::error::Error::source(&e).unwrap());
        assert!(
            chain.starts_with("'bodies.0.mesh': cannot read region 'lid' of the gmsh mesh '")
                && chain.contains("tests/meshes/tetra_v41.msh")
                && chain.contains("no triangle set (region) named 'lid'"),
            "{chain}"
        );
    }

    #[test]
    fn loading_a_preset_file_resolves_gmsh_paths_against_its_directory() {
        let dir = std::env::temp_dir().join(format!("magswim-gmsh-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let root = Path::new(env!("CARGO_MANIFEST_DIR"));
        std::fs::copy(
            root.join("tests/meshes/tetra_v41.msh"),
            dir.join("tetra.msh"),
        )
        .unwrap();
        let file = dir.join("tetra.toml");
        let text = r#"
name = "tetra"
scene = "resistance"
fluid = { viscosity = 1.0 }
[[bodies]]
name = "tetra"
motion = "rigid"
velocity = [1.0, 0.0, 0.0]
mesh = { kind = "gmsh", path = "tetra.msh" }
"#;
        std::fs::write(&file, text).unwrap();
        let Preset::Resistance(p) = Preset::load(&file).unwrap() else {
            panic!("a resistance preset");
        };
        let BodyMesh::Gmsh(m) = &p.bodies[0].mesh else {
            panic!("a gmsh body: {:?}", p.bodies[0].mesh);
        };
        assert!(
            m.path.is_absolute() && m.path.ends_with("tetra.msh"),
            "{m:?}"
        );
        assert_eq!(p.build_scene().unwrap().bodies[0].mesh.triangles.len(), 4);
        let resolved = ResistancePreset::from_toml_str(&p.to_toml_string().unwrap()).unwrap();
        assert_eq!(resolved, p, "the resolved preset runs from anywhere");
        std::fs::remove_dir_all(dir).unwrap();
    }

    #[test]
    fn scenes_are_built_with_the_preset_motions() {
        let p = ResistancePreset::from_toml_str(NEAR_WALL).unwrap();
        let scene = p.build_scene().unwrap();
        assert_eq!(scene.viscosity, 1.0);
        assert_eq!(scene.options, BemOptions::default());
        let names: Vec<&str> = scene.bodies.iter().map(|b| b.name.as_str()).collect();
        assert_eq!(names, ["wall", "sphere"]);
        assert_eq!(scene.bodies[0].mesh.triangles.len(), 2 * 40 * 40);
        assert_eq!(scene.bodies[1].mesh.triangles.len(), 20 * 4usize.pow(3));
        assert_eq!(scene.bodies[0].motion, Motion::Still);
        let h = 0.5f64.cosh();
        let x = Vector3::new(0.0, 1.0, h);
        assert_eq!(scene.bodies[1].motion.velocity_at(&x), Vector3::x());
        assert!(!scene.bodies[0].mesh.is_closed() && scene.bodies[1].mesh.is_closed());
    }

    #[test]
    fn the_default_field_slice_follows_the_first_rigid_body() {
        let p = ResistancePreset::from_toml_str(NEAR_WALL).unwrap();
        let slice = p.field_slice(&p.build_scene().unwrap());
        assert_eq!(slice.plane, FieldPlane::Xz);
        assert_eq!(slice.center, [0.0, 0.0, 0.5f64.cosh()]);
        assert_eq!(slice.half_width, 3.0);
        assert_eq!(slice.points, DEFAULT_FIELD_POINTS);
        let grid = slice.grid();
        assert_eq!(grid.len(), 81 * 81);
        assert!((grid[0] - Vector3::new(-3.0, 0.0, slice.center[2] - 3.0)).norm() < 1e-12);
        assert!((grid[80] - Vector3::new(3.0, 0.0, slice.center[2] - 3.0)).norm() < 1e-12);
        assert_eq!(
            slice.range(1),
            (slice.center[2] - 3.0, slice.center[2] + 3.0)
        );
        // Given keys win; the rest are defaulted.
        let q = with(NEAR_WALL, &["field.points=5", "field.plane=xy"]).unwrap();
        let slice = q.field_slice(&q.build_scene().unwrap());
        assert_eq!((slice.points, slice.plane), (5, FieldPlane::Xy));
        assert_eq!(slice.half_width, 3.0);
        assert_eq!(slice.spec().points, Some(5));
    }

    #[test]
    fn too_many_nodes_are_rejected_before_solving() {
        let p = with(SPHERE_DRAG, &["bodies.0.mesh.subdivisions=5"]).unwrap();
        let e = p.build_scene().unwrap_err().to_string();
        assert_eq!(
            e,
            "'bodies' must be meshes of at most 10000 nodes in total (a dense BEM matrix of N \
             nodes takes 72·N² bytes: 7.2 GB at 10000), got 10242 nodes up to bodies.0"
        );
    }
}
