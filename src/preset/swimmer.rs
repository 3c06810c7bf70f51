//! The `swimmer` scene: the paper's foldable shell swimmer (§3, Fig. 1, Table 1) driven by a
//! field protocol in an unbounded Stokes fluid ([`crate::scene::swimmer`]).
//!
//! A preset holds `[geometry]` (every [`SwimmerGeometry`] field), `[material]`, `[fluid]`,
//! `[protocol]` (the paper's protocol A or B with its numbers, or a custom list of
//! `[[protocol.phases]]`), `[time]`, and the optional `[newton]`, `[bem]` and `[output]`
//! tables. Every number not given takes Table 1's value ([`TABLE1`]). [`SWIMMER_FIELDS`]
//! lists every key with its unit, default, check, the explorer's label and group, and help.
//! Units: mm, N, s; E in N/mm², μ in N·s/mm², the field b in N/(mm·A), m_r in A/mm, angles
//! in rad.

use super::{
    check, deserialize_at, invalid, resolved_table, schema_field, validate_name, verify_table,
    Field, PresetError, Scene, FLUID, GEOMETRY, HEADER_FIELDS, MATERIAL, NUMERICS,
};
use crate::magnet::protocol::{Phase, Protocol, ProtocolError};
use crate::mesh::{SwimmerError, SwimmerGeometry, MAX_SWIMMER_DIVISIONS, SWIMMER_EDGE_GRADING};
use crate::scene::mesh_body::{MeshBodyError, MeshBodySpec, FILE_ALLOWED};
use crate::scene::schema::DefaultValue::{Flag, Int, Num, Str, Text};
use crate::scene::schema::{closed, field, open, Check};
use crate::scene::swimmer::BodySource;
use crate::scene::swimmer::{
    SwimmerSpec, TimeStepping, RECOMMENDED_RAMP_DT, RECOMMENDED_SCHEME,
    RECOMMENDED_STEPS_PER_PERIOD,
};
use crate::solver::coupled::TimeScheme;
use crate::solver::NewtonOptions;
use crate::stokes::BemOptions;
use crate::table1::TABLE1;
use serde::{Deserialize, Serialize};
use std::f64::consts::FRAC_PI_2;
use std::path::Path;

pub use crate::scene::swimmer::{MAX_STEPS_PER_PERIOD, MAX_SWIMMER_NODES};
/// Largest `time.skip_periods`.
pub const MAX_SKIP_PERIODS: usize = 100_000;
/// Largest `output.snapshots`.
pub const MAX_SNAPSHOTS: usize = 24;
/// Largest `output.vtk_frames`.
pub const MAX_VTK_FRAMES: usize = 10_000;
/// Allowed `output.flow_points` (grid points per side of the flow slice).
pub const FLOW_POINTS: (usize, usize) = (2, 400);

/// The swimmer's own groups (the explorer's headings, and the docs' tables).
const FIELD: &str = "Field";
const CUSTOM: &str = "Custom protocol";
const OUTPUT: &str = "Output";

const T: crate::table1::Table1 = TABLE1;
const DIVISIONS: Check = Check::Integers(1, MAX_SWIMMER_DIVISIONS);
/// The longest length of the generator's swimmer (mm): ten metres, a thousand times Table
/// 1's arm, where the mesh's coordinates are still exact enough; beyond it (1e308 typed for
/// 1e-3, say) they overflow.
pub const MAX_GEOMETRY_LENGTH: f64 = 1e4;
const LENGTH: Check = Check::Range(open(0.0), closed(MAX_GEOMETRY_LENGTH));
const LENGTH_OR_ZERO: Check = Check::Range(closed(0.0), closed(MAX_GEOMETRY_LENGTH));

/// Every key a swimmer preset may hold (and `--set` may override), in the explorer's order
/// (a key with a label is one of its rows); `protocol.phases.<i>` is the 0-based index of a
/// `[[protocol.phases]]` entry. The Gmsh body's keys follow in [`swimmer_fields`].
pub const SWIMMER_FIELDS: &[Field] = &[
    HEADER_FIELDS[0],
    HEADER_FIELDS[1],
    HEADER_FIELDS[2],
    field(GEOMETRY, "geometry.arm_elastic_length", "mm", LENGTH_OR_ZERO)
        .or(Num(T.arm_elastic_length))
        .label("L_e")
        .help("elastic length of each arm (0: all magnetic, L* = 1)"),
    field(GEOMETRY, "geometry.arm_magnetic_length", "mm", LENGTH)
        .or(Num(T.arm_magnetic_length))
        .label("L_m")
        .help("magnetic length of each arm; the arm length is L = L_e + L_m"),
    field(GEOMETRY, "geometry.arm_width", "mm", LENGTH)
        .or(Num(T.arm_width))
        .label("W")
        .help("arm width, along x"),
    field(GEOMETRY, "geometry.middle_length", "mm", LENGTH)
        .or(Num(T.middle_length))
        .label("B")
        .help("middle-piece length, along y: the arm spacing"),
    field(GEOMETRY, "geometry.middle_width", "mm", LENGTH)
        .rule("≤ arm_width")
        .or(Num(T.middle_width))
        .label("S")
        .help("middle-piece width, along x: the hinge length"),
    field(GEOMETRY, "geometry.thickness", "mm", LENGTH)
        .rule("< arm_width")
        .or(Num(T.thickness))
        .label("t0")
        .help("shell thickness"),
    field(GEOMETRY, "geometry.hinge_offset", "mm", LENGTH_OR_ZERO)
        .rule("< L, outside the magnetic segment")
        .or(Num(0.0))
        .label("hinge at")
        .help("hinge lines' distance from the junction into the arms"),
    field(GEOMETRY, "geometry.hinge_plus", "", Check::Boolean)
        .or(Flag(true))
        .label("hinge +")
        .help("arm + (y > 0) hinged (false: rigidly joined)"),
    field(GEOMETRY, "geometry.hinge_minus", "", Check::Boolean)
        .or(Flag(true))
        .label("hinge −")
        .help("arm − (y < 0) hinged (false: rigidly joined)"),
    field(GEOMETRY, "geometry.magnetic_start", "mm", LENGTH_OR_ZERO)
        .rule("≤ arm_elastic_length")
        .or(Text("the tip, L_e"))
        .label("mag. at")
        .help("start of the magnetic segment from the arm root (empty: the tip, L_e)"),
    field(GEOMETRY, "geometry.arm_divisions_width", "", DIVISIONS)
        .rule("middle_divisions_width + 2k with k ≥ 1 (equal to it when middle_width = arm_width)")
        .or(Int(6))
        .label("arm nx")
        .help("cells across each arm"),
    field(GEOMETRY, "geometry.arm_divisions_length", "", DIVISIONS)
        .rule(NODES_RULE)
        .or(Int(20))
        .label("arm ny")
        .help(
            "cells along each arm (grid lines are added at the hinge offset and the \
             magnetic-segment ends, keeping the total)",
        ),
    field(GEOMETRY, "geometry.middle_divisions_width", "", DIVISIONS)
        .or(Int(2))
        .label("mid nx")
        .help("cells across the middle piece"),
    field(
        GEOMETRY,
        "geometry.middle_divisions_length",
        "",
        Check::Integers(2, MAX_SWIMMER_DIVISIONS),
    )
    .rule("even")
    .or(Int(4))
    .label("mid ny")
    .help("cells along the middle piece (y = 0, the tracked centre, is a grid line)"),
    field(
        GEOMETRY,
        "geometry.mesh_pattern",
        "",
        Check::OneOf(&["mirror", "checker"]),
    )
    .or(Text("mirror"))
    .label("pattern")
    .help(
        "cell diagonals: mirror (mirror symmetric in x, crossed cells on x = 0) or checker \
         (the old x-asymmetric pattern)",
    ),
    field(
        GEOMETRY,
        "geometry.edge_grading",
        "",
        Check::Range(
            closed(SWIMMER_EDGE_GRADING.0),
            closed(SWIMMER_EDGE_GRADING.1),
        ),
    )
    .or(Num(2.0))
    .label("grading")
    .help(
        "arm cells graded towards the free edges (tip, root, sides) with exponent p: 1 \
         uniform (the paper's mesh), 2 cells ∝ (i/n)² near each edge",
    ),
    field(
        GEOMETRY,
        "geometry.side_grading",
        "",
        Check::Range(
            closed(SWIMMER_EDGE_GRADING.0),
            closed(SWIMMER_EDGE_GRADING.1),
        ),
    )
    .or(Text("edge_grading"))
    .help(
        "grading exponent across the arm only, towards its long free sides (empty: \
         edge_grading)",
    ),
    field(MATERIAL, "material.youngs_modulus", "N/mm²", Check::Above(0.0))
        .or(Num(T.youngs_modulus))
        .label("E")
        .help("Young's modulus"),
    field(
        MATERIAL,
        "material.poisson_ratio",
        "",
        Check::Range(closed(0.0), open(0.5)),
    )
    .or(Num(T.poisson_ratio))
    .label("ν")
    .help("Poisson's ratio"),
    field(FLUID, "fluid.viscosity", "N·s/mm²", Check::Above(0.0))
        .or(Num(T.viscosity))
        .label("μ")
        .help("dynamic viscosity (1 mPa·s, water, = 1e-9)"),
    field(
        FIELD,
        "protocol.kind",
        "",
        Check::OneOf(&["paper-a", "paper-b", "custom"]),
    )
    .label("protocol")
    .help(
        "loading protocol: A (Eqs. 39–41: ramp to b(0, 0, −1) until t_p1, then swing about −z \
         until t_final) swims −z, B (A mirrored in z) swims +z; custom: a list of phases",
    ),
    field(FIELD, "protocol.field", "N/(mm·A)", Check::AtLeast(0.0))
        .or(Num(T.field))
        .label("b")
        .help("field intensity (1 T = 1e-3 N/(mm·A)); paper kinds"),
    field(FIELD, "material.remanence", "A/mm", Check::AtLeast(0.0))
        .or(Num(T.remanence))
        .label("m_r")
        .help("remanent magnetization of the magnetic segments"),
    field(FIELD, PERIOD_KEY, "s", Check::Above(0.0))
        .or(Num(T.period))
        .label("T")
        .help("oscillation period (ω = 2π/T); paper kinds"),
    field(
        FIELD,
        "protocol.alpha_rot",
        "rad",
        Check::Range(closed(0.0), closed(FRAC_PI_2).named("π/2")),
    )
    .or(Num(T.alpha_rot))
    .label("α_rot")
    .help("oscillation amplitude (π/6 = 0.5236); paper kinds"),
    field(FIELD, "protocol.t_p1", "s", Check::Above(0.0))
        .or(Num(T.t_p1))
        .label("t_p1")
        .help("end of phase I, the ramp; paper kinds"),
    field(FIELD, "protocol.t_final", "s", Check::Finite)
        .rule("> t_p1")
        .or(Num(T.t_final))
        .label("t_final")
        .help("end of phase II, the oscillation; paper kinds"),
    field(
        CUSTOM,
        "protocol.phases.<i>.kind",
        "",
        Check::OneOf(&["ramp", "hold", "oscillation", "rotation"]),
    )
    .help("one [[protocol.phases]] entry of kind = \"custom\"; phases run back to back from t = 0"),
    field(CUSTOM, "protocol.phases.<i>.duration", "s", Check::Above(0.0))
        .help("the phase's duration"),
    field(CUSTOM, "protocol.phases.<i>.from", "N/(mm·A)", Check::Vector)
        .help("the field at the ramp's start, moving linearly to `to` (ramp)"),
    field(CUSTOM, "protocol.phases.<i>.to", "N/(mm·A)", Check::Vector)
        .help("the field at the ramp's end (ramp)"),
    field(CUSTOM, "protocol.phases.<i>.field", "N/(mm·A)", Check::Vector)
        .help("the constant field (hold)"),
    field(CUSTOM, "protocol.phases.<i>.amplitude", "N/(mm·A)", Check::Finite).help(
        "field intensity: b = amplitude (0, cos θ, −sin θ), θ = mean_angle + angle_amplitude \
         sin(2πτ/period) (oscillation) or θ = start_angle + 2πτ/period (rotation)",
    ),
    field(CUSTOM, "protocol.phases.<i>.mean_angle", "rad", Check::Finite)
        .help("mean direction, from +y towards −z; π/2: along −z (oscillation)"),
    field(CUSTOM, "protocol.phases.<i>.angle_amplitude", "rad", Check::Finite)
        .help("the swing α_rot (oscillation)"),
    field(CUSTOM, "protocol.phases.<i>.start_angle", "rad", Check::Finite).help(
        "the field's direction at the phase's start, from +y towards −z; π/2: along −z, \
         where protocol A's ramp ends (rotation)",
    ),
    field(CUSTOM, "protocol.phases.<i>.period", "s", Check::Above(0.0))
        .help("the swing period T, or the time of one turn (oscillation, rotation)"),
    field(CUSTOM, "protocol.phases.<i>.mirror_z", "", Check::Boolean)
        .or(Flag(false))
        .help(
            "flip the field's z component, as protocol B's phase II does (oscillation, \
             rotation)",
        ),
    field(NUMERICS, "time.ramp_dt", "s", Check::Above(0.0))
        .rule(STEPS_RULE)
        .or(Num(RECOMMENDED_RAMP_DT))
        .label("Δt ramp")
        .help("time step of ramp and hold phases (shortened to the phase when longer)"),
    field(
        NUMERICS,
        "time.steps_per_period",
        "",
        Check::Integers(1, MAX_STEPS_PER_PERIOD),
    )
    .or(Int(RECOMMENDED_STEPS_PER_PERIOD as i64))
    .label("steps/T")
    .help("time steps per period in oscillation phases: Δt = T/steps, so every periodic point is a step end"),
    field(
        NUMERICS,
        "time.skip_periods",
        "",
        Check::Integers(0, MAX_SKIP_PERIODS),
    )
    .or(Int(2))
    .label("skip T")
    .help("periods of each oscillation left out of the velocity fit (the start-up transient)"),
    field(
        NUMERICS,
        "time.scheme",
        "",
        Check::OneOf(&["backward-euler", "bdf2", "bdf3"]),
    )
    .or(Str("bdf3"))
    .label("scheme")
    .help(
        "fluid-force velocity: bdf2 (second order, H on the shape extrapolated to the step's \
         end), bdf3 (third order once three steps are of one size, bdf2 before) or \
         backward-euler (the paper's, first order)",
    ),
    field(NUMERICS, "time.periodic_predictor", "", Check::Boolean)
        .or(Flag(true))
        .help(
            "whether each oscillation step starts Newton from the state moved as it moved over \
             the same step one period earlier, instead of from the state at the step's start",
        ),
    field(NUMERICS, "time.mirror_symmetry", "", Check::Boolean)
        .or(Flag(true))
        .help(
            "whether a body and field mirror symmetric about x = 0 (the generator's swimmer \
             under a field in the y-z plane) are solved on the x >= 0 half: the same motion \
             to round-off, each dense factorization an eighth of the cost",
        ),
    NEWTON_FIELDS[0],
    NEWTON_FIELDS[1],
    NEWTON_FIELDS[2],
    NEWTON_FIELDS[3],
    BEM_FIELDS[0],
    BEM_FIELDS[1],
    BEM_FIELDS[2],
    field(OUTPUT, "output.snapshots", "", Check::Integers(0, MAX_SNAPSHOTS))
        .or(Int(8))
        .help("shapes in snapshots.png, evenly spaced in time from t = 0 (0: no file)"),
    field(OUTPUT, "output.vtk_frames", "", Check::Integers(0, MAX_VTK_FRAMES))
        .or(Int(60))
        .help("frames of the VTK series, evenly spaced in time (0: none)"),
    field(OUTPUT, "output.flow_slice", "", Check::Boolean)
        .or(Flag(true))
        .help("whether to write flow_vz.png (v_z on the plane x = 0 at the final step)"),
    field(
        OUTPUT,
        "output.flow_points",
        "",
        Check::Integers(FLOW_POINTS.0, FLOW_POINTS.1),
    )
    .or(Int(81))
    .help("grid points per side of the flow slice"),
    field(OUTPUT, "output.flow_half_width", "mm", Check::Above(0.0))
        .or(Text("0.6 × the final swimmer's larger extent in y and z"))
        .help("half the side of the square flow slice (the resolved preset.toml holds the value used)"),
];

/// The swimmer runs' `[newton]` tolerances: those of [`crate::scene::swimmer::swimmer_newton`].
const NEWTON_FIELDS: [Field; 4] = super::newton_fields(NUMERICS, [1e-3, 1e-5, 1e-4]);

/// The swimmer scenes' `[bem]` keys: those of [`crate::scene::swimmer::swimmer_bem`].
const BEM_FIELDS: [Field; 3] = super::bem_fields(NUMERICS, 3.0);

/// The key of the oscillation period (the explorer's T row, which its ω row writes).
pub const PERIOD_KEY: &str = "protocol.period";

/// `time.ramp_dt`'s rule with the other keys: the number of steps a run plans.
const STEPS_RULE: &str =
    "large enough (with time.steps_per_period) for at most 1000000 steps over the protocol";

/// `geometry.arm_divisions_length`'s rule with the other divisions: the mesh size.
const NODES_RULE: &str = "small enough, with the other divisions, for at most 3000 nodes";

/// E, ν and the remanence; Table 1 by default ([`SWIMMER_FIELDS`] gives the ranges).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SwimmerMaterial {
    /// Young's modulus E (N/mm²).
    pub youngs_modulus: f64,
    /// Poisson's ratio ν.
    pub poisson_ratio: f64,
    /// Remanent magnetization m_r of the magnetic segments (A/mm).
    pub remanence: f64,
}

impl Default for SwimmerMaterial {
    fn default() -> Self {
        SwimmerMaterial {
            youngs_modulus: TABLE1.youngs_modulus,
            poisson_ratio: TABLE1.poisson_ratio,
            remanence: TABLE1.remanence,
        }
    }
}

/// The fluid; Table 1's water by default.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SwimmerFluid {
    /// Dynamic viscosity μ (N·s/mm²).
    pub viscosity: f64,
}

impl Default for SwimmerFluid {
    fn default() -> Self {
        SwimmerFluid {
            viscosity: TABLE1.viscosity,
        }
    }
}

/// The numbers of the paper's protocols A and B (Eqs. 39–41); Table 1 by default
/// ([`SWIMMER_FIELDS`] gives the ranges).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PaperProtocol {
    /// Field intensity b (N/(mm·A)).
    pub field: f64,
    /// End of phase I, the ramp (s).
    pub t_p1: f64,
    /// End of phase II, the oscillation (s).
    pub t_final: f64,
    /// Oscillation period T (s).
    pub period: f64,
    /// Oscillation amplitude α_rot (rad).
    pub alpha_rot: f64,
}

impl Default for PaperProtocol {
    fn default() -> Self {
        PaperProtocol {
            field: TABLE1.field,
            t_p1: TABLE1.t_p1,
            t_final: TABLE1.t_final,
            period: TABLE1.period,
            alpha_rot: TABLE1.alpha_rot,
        }
    }
}

/// The `[protocol]` table: `kind` chooses the paper's protocol A or B, or custom phases.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum ProtocolSpec {
    /// Protocol A: ramp to b(0, 0, −1), then swing about −z; swims towards −z.
    PaperA(PaperProtocol),
    /// Protocol B: protocol A mirrored in z; swims towards +z.
    PaperB(PaperProtocol),
    /// Any sequence of ramps, holds and oscillations.
    Custom { phases: Vec<Phase> },
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
enum ProtocolKindName {
    PaperA,
    PaperB,
    Custom,
}

/// A custom protocol's table as written, the phases still raw (read one by one, so that
/// errors name the entry's index).
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct CustomFile {
    phases: Vec<toml::Table>,
}

impl ProtocolSpec {
    /// The field protocol b(t).
    pub fn to_protocol(&self) -> Protocol {
        let paper = |p: &PaperProtocol| {
            Protocol::paper_protocol_a(p.field, p.t_p1, p.t_final, p.period, p.alpha_rot)
        };
        match self {
            ProtocolSpec::PaperA(p) => paper(p),
            ProtocolSpec::PaperB(p) => paper(p).mirrored_z(),
            ProtocolSpec::Custom { phases } => Protocol {
                phases: phases.clone(),
            },
        }
    }

    /// The end of phase I (s) for the paper's kinds: where plots mark the phase boundary.
    pub fn phase_boundaries(&self) -> Vec<f64> {
        let p = self.to_protocol();
        let mut t = 0.0;
        let mut out = Vec::new();
        for phase in &p.phases[..p.phases.len().saturating_sub(1)] {
            t += phase.duration();
            out.push(t);
        }
        out
    }
}

/// Reads `[protocol]`: its `kind` first, then the rest against that kind's schema.
fn protocol_from_table(mut table: toml::Table) -> Result<ProtocolSpec, PresetError> {
    let allowed = schema_field(SWIMMER_FIELDS, "protocol.kind").describe();
    let Some(kind) = table.remove("kind") else {
        return Err(PresetError::Schema(format!(
            "'protocol.kind': missing (allowed: {allowed})"
        )));
    };
    let kind: ProtocolKindName = kind.try_into().map_err(|e: toml::de::Error| {
        PresetError::Schema(format!(
            "'protocol.kind': {} (allowed: {allowed})",
            e.to_string().trim_end()
        ))
    })?;
    match kind {
        ProtocolKindName::PaperA => {
            deserialize_at(table, "protocol", SWIMMER_FIELDS).map(ProtocolSpec::PaperA)
        }
        ProtocolKindName::PaperB => {
            deserialize_at(table, "protocol", SWIMMER_FIELDS).map(ProtocolSpec::PaperB)
        }
        ProtocolKindName::Custom => {
            let file: CustomFile = deserialize_at(table, "protocol", SWIMMER_FIELDS)?;
            let phases = file
                .phases
                .into_iter()
                .enumerate()
                .map(|(i, t)| deserialize_at(t, &format!("protocol.phases.{i}"), SWIMMER_FIELDS))
                .collect::<Result<Vec<Phase>, _>>()?;
            Ok(ProtocolSpec::Custom { phases })
        }
    }
}

/// How the run steps through the protocol ([`SWIMMER_FIELDS`] gives the ranges and
/// defaults).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TimeSpec {
    /// Step of ramp and hold phases (s).
    pub ramp_dt: f64,
    /// Steps per field period in oscillation phases.
    pub steps_per_period: usize,
    /// Periods skipped before the velocity fit (the start-up transient).
    pub skip_periods: usize,
    /// The structural velocity in the fluid force: "backward-euler" (the paper's, first
    /// order), "bdf2" (second order) or "bdf3" (third order).
    pub scheme: TimeScheme,
    /// Whether oscillation steps start Newton from the periodic prediction.
    pub periodic_predictor: bool,
    /// Whether a mirror-symmetric body and field are solved on the x ≥ 0 half.
    pub mirror_symmetry: bool,
}

impl Default for TimeSpec {
    fn default() -> Self {
        // The time stepping chosen by the convergence study (`magswim study swimmer-dt`);
        // the shipped presets spell the same values out.
        TimeSpec {
            ramp_dt: RECOMMENDED_RAMP_DT,
            steps_per_period: RECOMMENDED_STEPS_PER_PERIOD,
            skip_periods: 2,
            scheme: RECOMMENDED_SCHEME,
            periodic_predictor: true,
            mirror_symmetry: true,
        }
    }
}

/// The Newton options the coupled solver reads; defaults those of [`SwimmerSpec::paper`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SwimmerNewton {
    /// Iterations per step before it is cut.
    pub max_iterations: usize,
    /// Relative residual tolerance.
    pub tol_residual: f64,
    /// Translation correction tolerance relative to the model size.
    pub tol_displacement: f64,
    /// Rotation correction tolerance (rad).
    pub tol_rotation: f64,
}

impl Default for SwimmerNewton {
    fn default() -> Self {
        let swimmer = crate::scene::swimmer::swimmer_newton();
        SwimmerNewton {
            max_iterations: swimmer.max_iterations,
            tol_residual: swimmer.tol_residual,
            tol_displacement: swimmer.tol_displacement,
            tol_rotation: swimmer.tol_rotation,
        }
    }
}

/// The boundary element quadrature of a swimmer run: [`BemOptions`] with the defaults of
/// [`crate::scene::swimmer::swimmer_bem`] (a far ratio of 3, where the resistance scenes
/// keep 4).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SwimmerBem {
    /// See [`BemOptions::far_ratio`].
    pub far_ratio: f64,
    /// See [`BemOptions::max_depth`].
    pub max_depth: usize,
    /// See [`BemOptions::singular_points`].
    pub singular_points: usize,
}

impl Default for SwimmerBem {
    fn default() -> Self {
        let b = crate::scene::swimmer::swimmer_bem();
        SwimmerBem {
            far_ratio: b.far_ratio,
            max_depth: b.max_depth,
            singular_points: b.singular_points,
        }
    }
}

impl SwimmerBem {
    pub fn options(&self) -> BemOptions {
        BemOptions {
            far_ratio: self.far_ratio,
            max_depth: self.max_depth,
            singular_points: self.singular_points,
        }
    }
}

/// What a run writes besides the trace and the summary ([`SWIMMER_FIELDS`] gives the ranges
/// and defaults).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SwimmerOutput {
    /// Deformed shapes drawn in snapshots.png, evenly spaced in time from 0 (0 = none).
    pub snapshots: usize,
    /// Frames of the VTK series, evenly spaced in time (0 = none).
    pub vtk_frames: usize,
    /// Whether to write flow_vz.png (v_z on the plane x = 0 at the final step).
    pub flow_slice: bool,
    /// Grid points per side of the flow slice.
    pub flow_points: usize,
    /// Half the side of the square flow slice (mm); absent: 0.6 × the final swimmer's larger
    /// extent in y and z.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub flow_half_width: Option<f64>,
}

impl Default for SwimmerOutput {
    fn default() -> Self {
        SwimmerOutput {
            snapshots: 8,
            vtk_frames: 60,
            flow_slice: true,
            flow_points: 81,
            flow_half_width: None,
        }
    }
}

/// A validated swimmer preset.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SwimmerPreset {
    /// Identifier and output directory name: non-empty, characters [A-Za-z0-9_-].
    pub name: String,
    /// Free text. Default empty.
    pub description: String,
    /// Always [`Scene::Swimmer`].
    pub scene: Scene,
    pub geometry: SwimmerGeometry,
    /// A shell body from a Gmsh mesh instead of the generator's swimmer (`[body] kind =
    /// "gmsh"`, see `scene::mesh_body`); `[geometry]` is then not used.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub body: Option<Box<BodySpec>>,
    pub material: SwimmerMaterial,
    pub fluid: SwimmerFluid,
    pub protocol: ProtocolSpec,
    pub time: TimeSpec,
    pub newton: SwimmerNewton,
    pub bem: SwimmerBem,
    pub output: SwimmerOutput,
}

/// Every key of the swimmer scene: [`SWIMMER_FIELDS`] and the Gmsh body's
/// (`scene::mesh_body::MESH_BODY_FIELDS`).
pub fn swimmer_fields() -> &'static [Field] {
    static ALL: std::sync::OnceLock<Vec<Field>> = std::sync::OnceLock::new();
    ALL.get_or_init(|| {
        SWIMMER_FIELDS
            .iter()
            .chain(crate::scene::mesh_body::MESH_BODY_FIELDS)
            .copied()
            .collect()
    })
}

/// Where the shell body of a swimmer preset comes from, when not the generator.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum BodySpec {
    /// Physical groups of a Gmsh mesh name the magnetic regions, hinges and clamps.
    Gmsh(MeshBodySpec),
}

/// The top level as written, the protocol still raw.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SwimmerFile {
    name: String,
    #[serde(default)]
    description: String,
    scene: Scene,
    #[serde(default)]
    geometry: SwimmerGeometry,
    #[serde(default)]
    body: Option<Box<BodySpec>>,
    #[serde(default)]
    material: SwimmerMaterial,
    #[serde(default)]
    fluid: SwimmerFluid,
    protocol: toml::Table,
    #[serde(default)]
    time: TimeSpec,
    #[serde(default)]
    newton: SwimmerNewton,
    #[serde(default)]
    bem: SwimmerBem,
    #[serde(default)]
    output: SwimmerOutput,
}

impl SwimmerPreset {
    /// Parses, deserializes and validates swimmer preset text.
    pub fn from_toml_str(text: &str) -> Result<SwimmerPreset, PresetError> {
        SwimmerPreset::from_table(super::parse_table(text)?)
    }

    /// Deserializes (unknown keys rejected) and validates a swimmer preset table.
    pub fn from_table(table: toml::Table) -> Result<SwimmerPreset, PresetError> {
        let file: SwimmerFile = deserialize_at(table, "", swimmer_fields())?;
        let preset = SwimmerPreset {
            name: file.name,
            description: file.description,
            scene: file.scene,
            geometry: file.geometry,
            body: file.body,
            material: file.material,
            fluid: file.fluid,
            protocol: protocol_from_table(file.protocol)?,
            time: file.time,
            newton: file.newton,
            bem: file.bem,
            output: file.output,
        };
        preset.validate()?;
        Ok(preset)
    }

    /// The fully resolved preset (defaults included) as TOML text.
    pub fn to_toml_string(&self) -> Result<String, PresetError> {
        super::to_toml(self)
    }

    /// The swimmer run this preset describes, its body read (for a Gmsh body) relative to
    /// `base_dir`, the preset's directory.
    pub fn to_swimmer_spec_in(&self, base_dir: &Path) -> Result<SwimmerSpec, PresetError> {
        let mut spec = self.to_swimmer_spec();
        if let Some(BodySpec::Gmsh(b)) = self.body.as_deref() {
            spec.body = BodySource::Body(Box::new(b.build(base_dir)?));
        }
        Ok(spec)
    }

    /// The swimmer run this preset describes (the generator's body; see
    /// [`Self::to_swimmer_spec_in`] for Gmsh bodies).
    pub fn to_swimmer_spec(&self) -> SwimmerSpec {
        let n = &self.newton;
        SwimmerSpec {
            body: BodySource::Generator(self.geometry.clone()),
            youngs_modulus: self.material.youngs_modulus,
            poisson_ratio: self.material.poisson_ratio,
            viscosity: self.fluid.viscosity,
            remanence: self.material.remanence,
            protocol: self.protocol.to_protocol(),
            time: TimeStepping {
                ramp_dt: self.time.ramp_dt,
                steps_per_period: self.time.steps_per_period,
                skip_periods: self.time.skip_periods,
                scheme: self.time.scheme,
                periodic_predictor: self.time.periodic_predictor,
                mirror_symmetry: self.time.mirror_symmetry,
            },
            newton: NewtonOptions {
                max_iterations: n.max_iterations,
                tol_residual: n.tol_residual,
                tol_displacement: n.tol_displacement,
                tol_rotation: n.tol_rotation,
                ..NewtonOptions::default()
            },
            bem: self.bem.options(),
        }
    }

    /// Checks every value against its allowed range ([`swimmer_fields`]' checks, then the
    /// rules between keys); the first violation is returned.
    pub fn validate(&self) -> Result<(), PresetError> {
        validate_name("name", &self.name)?;
        check(
            self.scene == Scene::Swimmer,
            "scene",
            "\"swimmer\" for a swimmer preset",
            format!("\"{}\"", self.scene.as_str()),
        )?;
        let mut table = resolved_table(self)?;
        if self.body.is_some() {
            // A Gmsh body does not use the generator's geometry.
            table.remove("geometry");
        }
        verify_table(swimmer_fields(), table)?;
        match self.body.as_deref() {
            Some(BodySpec::Gmsh(b)) => b.validate()?,
            None => {
                self.geometry.validate().map_err(geometry_error)?;
                validate_mesh_size(&self.geometry)?;
            }
        }
        validate_protocol(&self.protocol)?;
        // the step budget is the spec's (`SwimmerSpec::check_step_budget`), checked on the
        // protocol as it runs, after a campaign's edits
        Ok(())
    }
}

/// A geometry error as a preset error on `geometry.<field>`.
fn geometry_error(e: SwimmerError) -> PresetError {
    let SwimmerError::Invalid {
        field,
        allowed,
        got,
    } = e;
    PresetError::Invalid {
        key: format!("geometry.{field}"),
        allowed,
        got,
    }
}

/// At most [`MAX_SWIMMER_NODES`] nodes, bounded from the divisions (the arms' and the middle
/// piece's grids; merging the junctions only removes nodes), so that a mistyped division
/// count is refused before any mesh or matrix is built.
fn validate_mesh_size(g: &SwimmerGeometry) -> Result<(), PresetError> {
    // grid nodes and a centre node per crossed cell (at most one column of ny per piece)
    let grid = |nx: usize, ny: usize| (nx + 1) * (ny + 1) + ny;
    let nodes = 2 * grid(g.arm_divisions_width, g.arm_divisions_length)
        + grid(g.middle_divisions_width, g.middle_divisions_length);
    check(
        nodes <= MAX_SWIMMER_NODES,
        "geometry.arm_divisions_length",
        format!(
            "{NODES_RULE} (the coupled solve holds dense matrices of about 0.4 kB·N²: 3.6 GB at \
             {MAX_SWIMMER_NODES})"
        ),
        format!("{} (about {nodes} nodes)", g.arm_divisions_length),
    )
}

fn validate_protocol(p: &ProtocolSpec) -> Result<(), PresetError> {
    match p {
        ProtocolSpec::PaperA(p) | ProtocolSpec::PaperB(p) => validate_paper_protocol(p),
        ProtocolSpec::Custom { phases } => {
            let protocol = Protocol {
                phases: phases.clone(),
            };
            protocol.validate().map_err(|e| match e {
                ProtocolError::Empty => PresetError::Invalid {
                    key: "protocol.phases".into(),
                    allowed: "at least one [[protocol.phases]] entry".into(),
                    got: "none".into(),
                },
                ProtocolError::Invalid { key, allowed, got } => PresetError::Invalid {
                    key: format!("protocol.{key}"),
                    allowed: allowed.into(),
                    got,
                },
            })
        }
    }
}

/// The paper kinds' rule between keys: t_final > t_p1 (the numbers are checked already).
fn validate_paper_protocol(p: &PaperProtocol) -> Result<(), PresetError> {
    if p.t_final > p.t_p1 {
        return Ok(());
    }
    let f = schema_field(SWIMMER_FIELDS, "protocol.t_final");
    Err(invalid(f.key, f.rule_violation(p.t_p1, p.t_final)))
}

/// A mesh body's error as a preset error, its message kept.
impl From<MeshBodyError> for PresetError {
    fn from(e: MeshBodyError) -> PresetError {
        match e {
            MeshBodyError::Invalid { key, allowed, got } => {
                PresetError::Invalid { key, allowed, got }
            }
            MeshBodyError::Mesh { path, source } => PresetError::Mesh {
                key: "body.file".into(),
                what: format!(
                    "cannot use mesh '{}' (allowed: {FILE_ALLOWED})",
                    path.display()
                ),
                source: Box::new(source),
            },
            other => PresetError::Schema(other.to_string()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::{apply_overrides, parse_table, Preset};
    use super::*;
    use crate::scene::swimmer::ProtocolKind;

    const PAPER_A: &str = include_str!("../../presets/paper-protocol-a.toml");
    const PAPER_B: &str = include_str!("../../presets/paper-protocol-b.toml");
    const MINIMAL: &str = "name = \"m\"\nscene = \"swimmer\"\n[protocol]\nkind = \"paper-a\"\n";

    fn with(text: &str, overrides: &[&str]) -> Result<SwimmerPreset, PresetError> {
        let mut t = parse_table(text)?;
        apply_overrides(&mut t, overrides)?;
        SwimmerPreset::from_table(t)
    }

    fn err(overrides: &[&str]) -> String {
        match with(PAPER_A, overrides) {
            Ok(p) => panic!("expected an error for {overrides:?}, got {p:?}"),
            Err(e) => e.to_string(),
        }
    }

    /// Every number of a spec against `SwimmerSpec::paper` (Table 1 of the paper: L_e = 9,
    /// L_m = 1, W = 2, B = 2, S = 2/3, t0 = 0.1 mm; E = 0.5 N/mm², ν = 0.3; μ = 1e-9
    /// N·s/mm²; b = 2.65e-4 N/(mm·A); m_r = 62.9 A/mm; t_p1 = 1.5 s, t_final = 3.0 s,
    /// T = 0.0375 s, α_rot = π/6 rad).
    fn assert_table_1(spec: &SwimmerSpec, kind: ProtocolKind) {
        let paper = SwimmerSpec::recommended(kind);
        assert_eq!(spec.geometry(), paper.geometry());
        assert_eq!(spec.geometry(), Some(&SwimmerGeometry::default()));
        let numbers =
            |s: &SwimmerSpec| (s.youngs_modulus, s.poisson_ratio, s.viscosity, s.remanence);
        assert_eq!(numbers(spec), (0.5, 0.3, 1e-9, 62.9));
        assert_eq!(numbers(spec), numbers(&paper));
        assert_eq!(spec.protocol, paper.protocol);
        assert_eq!(spec.time, paper.time);
        assert_eq!(spec.newton, paper.newton);
        assert_eq!(spec.bem, paper.bem);
    }

    #[test]
    fn defaults_are_table_1() {
        let p = SwimmerPreset::from_toml_str(MINIMAL).unwrap();
        assert_table_1(&p.to_swimmer_spec(), ProtocolKind::A);
        assert_eq!(p.output, SwimmerOutput::default());
        let d = p.to_swimmer_spec().dimensionless().unwrap();
        assert!((d.l_star - 0.1).abs() < 1e-12, "{d:?}");
        assert!(
            (d.m_n - 100.0).abs() < 1.0 && (d.f_n - 20.0).abs() < 1.0,
            "{d:?}"
        );
    }

    #[test]
    fn shipped_presets_are_table_1() {
        let a = SwimmerPreset::from_toml_str(PAPER_A).unwrap();
        assert_table_1(&a.to_swimmer_spec(), ProtocolKind::A);
        let b = SwimmerPreset::from_toml_str(PAPER_B).unwrap();
        assert_table_1(&b.to_swimmer_spec(), ProtocolKind::B);
        assert_eq!(
            Preset::from_toml_str(PAPER_A).unwrap().scene(),
            Scene::Swimmer
        );
    }

    #[test]
    fn resolved_toml_round_trips_for_every_protocol_kind() {
        let custom = [
            "protocol={kind=\"custom\"}",
            "protocol.phases.0={kind=\"ramp\", duration=0.5, from=[0, 0, 0], to=[0, 0, -1e-4]}",
            "protocol.phases.1={kind=\"hold\", duration=0.2, field=[0, 0, -1e-4]}",
            "protocol.phases.2={kind=\"oscillation\", duration=0.3, amplitude=1e-4, \
             mean_angle=1.5707963267948966, angle_amplitude=0.5, period=0.05}",
        ];
        for overrides in [&["output.flow_half_width=5"][..], &custom[..]] {
            let p = with(PAPER_A, overrides).unwrap();
            let text = p.to_toml_string().unwrap();
            assert_eq!(SwimmerPreset::from_toml_str(&text).unwrap(), p, "{text}");
        }
        let p = with(PAPER_A, &custom).unwrap();
        assert_eq!(p.to_swimmer_spec().protocol.phases.len(), 3);
        assert_eq!(p.protocol.phase_boundaries(), vec![0.5, 0.7]);
    }

    #[test]
    fn validation_messages_name_field_range_and_value() {
        let cases: &[(&str, &str)] = &[
            (
                "geometry.thickness=-0.1",
                "'geometry.thickness' must be in (0, 10000] mm, got -0.1",
            ),
            (
                "geometry.thickness=3",
                "'geometry.thickness' must be finite, > 0 and < arm_width = 2 mm, got 3",
            ),
            (
                "geometry.middle_width=3",
                "'geometry.middle_width' must be ≤ arm_width = 2 mm, got 3",
            ),
            (
                "protocol.t_final=1",
                "'protocol.t_final' must be > t_p1 = 1.5 s, got 1.0",
            ),
            (
                "protocol.alpha_rot=2",
                "'protocol.alpha_rot' must be in [0, π/2] rad, got 2.0",
            ),
            (
                "material.poisson_ratio=0.5",
                "'material.poisson_ratio' must be in [0, 0.5), got 0.5",
            ),
            (
                "material.remanence=-1",
                "'material.remanence' must be ≥ 0 A/mm, got -1.0",
            ),
            (
                "fluid.viscosity=0",
                "'fluid.viscosity' must be > 0 N·s/mm², got 0.0",
            ),
            ("time.ramp_dt=0", "'time.ramp_dt' must be > 0 s, got 0.0"),
            (
                "time.steps_per_period=0",
                "'time.steps_per_period' must be in 1..=10000, got 0",
            ),
            (
                "output.snapshots=25",
                "'output.snapshots' must be in 0..=24, got 25",
            ),
            (
                "output.flow_points=1",
                "'output.flow_points' must be in 2..=400, got 1",
            ),
            ("bem.far_ratio=1", "'bem.far_ratio' must be > 1, got 1.0"),
            (
                "newton.max_iterations=0",
                "'newton.max_iterations' must be in 1..=1000, got 0",
            ),
        ];
        for (arg, expected) in cases {
            assert_eq!(err(&[arg]), *expected, "override {arg}");
        }
        // the step budget is the run's, checked on the protocol as it will run and put on
        // the key to blame (`preset::runnable`)
        let p = with(PAPER_A, &["time.ramp_dt=1e-7"]).unwrap();
        let e = p.check_runnable().unwrap_err().to_string();
        assert!(e.starts_with("'time.ramp_dt' must be large enough"), "{e}");
    }

    #[test]
    fn protocol_errors_name_the_kind_and_the_phase() {
        let e = err(&["protocol.kind=paper-c"]);
        assert!(
            e.starts_with("'protocol.kind': unknown variant `paper-c`"),
            "{e}"
        );
        let e = err(&["protocol={kind=\"custom\", phases=[]}"]);
        assert_eq!(
            e,
            "'protocol.phases' must be at least one [[protocol.phases]] entry, got none"
        );
        let e = err(&[
            "protocol={kind=\"custom\"}",
            "protocol.phases.0={kind=\"hold\", duration=-1, field=[0, 0, 1]}",
        ]);
        assert_eq!(e, "'protocol.phases.0.duration' must be > 0 s, got -1.0");
        let e = err(&[
            "protocol={kind=\"custom\"}",
            "protocol.phases.0={kind=\"hold\", duration=1, feld=[0, 0, 1]}",
        ]);
        assert!(
            e.contains("'protocol.phases.0'") && e.contains("feld"),
            "{e}"
        );
        let text = PAPER_A.replace("kind = \"paper-a\"", "kind = \"paper-a\"\nperiod_s = 1");
        let e = SwimmerPreset::from_toml_str(&text).unwrap_err().to_string();
        assert!(e.contains("in 'protocol': unknown field `period_s`"), "{e}");
    }

    #[test]
    fn spec_carries_every_value() {
        let p = with(
            PAPER_B,
            &[
                "geometry.arm_elastic_length=4",
                "material.youngs_modulus=2",
                "fluid.viscosity=2e-9",
                "protocol.period=0.05",
                "time.ramp_dt=0.1",
                "time.steps_per_period=8",
                "newton.tol_residual=1e-9",
                "bem.singular_points=8",
            ],
        )
        .unwrap();
        let s = p.to_swimmer_spec();
        assert_eq!(s.geometry().unwrap().arm_elastic_length, 4.0);
        assert_eq!((s.youngs_modulus, s.viscosity), (2.0, 2e-9));
        assert_eq!(s.oscillation().unwrap().1, 0.05);
        assert_eq!((s.time.ramp_dt, s.time.steps_per_period), (0.1, 8));
        assert_eq!((s.newton.tol_residual, s.bem.singular_points), (1e-9, 8));
        // protocol B ramps to +z
        assert!(s.protocol.field_at(0.75).z > 0.0);
    }
}
