//! The validation suite: the shipped cantilever presets and the Stokes resistance benchmarks
//! against published references.
//!
//! References (see `reference`): Sze, Liu & Lo (2004) §3.1 table for the end shear, the
//! inextensible elastica at P·L²/EI = 4, and the exact circular roll-up for the end moment
//! (paper Eqs. 46–47); Stokes' law for the sphere drag, Goldman, Cox & Brenner (1967) for
//! the sphere near a wall and the thin disk's closed form (Lamb 1932 §339) for a flat body.
//! The same comparisons feed `magswim run`'s `summary.json` and plots.

use crate::mesh::Mesh;
use crate::preset::shell::ShellPreset;
use crate::preset::{apply_overrides, parse_table, CantileverPreset, PresetError};
use crate::reference;
use crate::scene::cantilever::{self, CantileverRun, CantileverSpec, EndLoad};
use crate::scene::drag::{self, DiskMotion, SphereMesh};
use crate::scene::magnetic_strip;
use crate::scene::shell as shell_scene;
use crate::scene::swimmer::{self, ProtocolKind, SwimmerSpec};
use crate::stokes::{BemOptions, Body, ResistanceScene};
use crate::table1::TABLE1;
use nalgebra::Vector3;
use std::time::Instant;

/// The end-moment preset text, embedded so the suite runs from any directory.
pub const END_MOMENT_PRESET: &str = include_str!("../../presets/cantilever-end-moment.toml");
/// The end-shear preset text.
pub const END_SHEAR_PRESET: &str = include_str!("../../presets/cantilever-end-shear.toml");

/// Tolerance on max |u_tip − exact| / L for the end-moment roll-up against the closed-form
/// solution of the shell model itself (`reference::end_moment_shell`): the discretisation error.
pub const END_MOMENT_TOLERANCE: f64 = 5e-4;
/// Tolerance on max |u_tip − exact| / L against the inextensible Euler–Bernoulli solution
/// (Eqs. 46–47). It must admit the model difference κ²h²/6 = 4.6e-4 at the full roll-up of the
/// L/h = 120 strip, which no Green–Lagrange shell removes, on top of the discretisation error.
pub const END_MOMENT_EB_TOLERANCE: f64 = 1e-3;
/// Tolerance on the relative error against Sze's tabulated tip displacements.
pub const SZE_TOLERANCE: f64 = 1e-2;
/// Tolerance on the relative error against the inextensible elastica at P = Pmax.
pub const ELASTICA_TOLERANCE: f64 = 2e-3;
/// Sze's −u_tip values at or below this (mm) are too small for a relative comparison.
pub const SZE_MIN_U: f64 = 0.1;
/// Sze's table holds for P·L²/EI = this value at load factor 1.
pub const SZE_LOAD_PARAMETER: f64 = 4.0;
/// Sze's strip length (mm); the table scales with L for the same load parameter.
pub const SZE_LENGTH: f64 = 10.0;

/// One checked quantity of one validation case.
///
/// For an error norm (the end-moment cases) `value` is the norm itself, `reference` is 0 and
/// `rel_error` equals `value`. Otherwise `value` and `reference` are taken at the worst point
/// and `rel_error = |value − reference| / |reference|`.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct CaseResult {
    pub case: String,
    pub quantity: String,
    pub value: f64,
    pub reference: f64,
    pub rel_error: f64,
    pub tolerance: f64,
    pub pass: bool,
    /// Wall time of the solve behind this case (s); cases from one solve share it.
    pub wall_time_s: f64,
    /// Why the case could not be evaluated (the solve failed), if it could not.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
}

impl CaseResult {
    fn new(
        case: &str,
        quantity: &str,
        value: f64,
        reference: f64,
        rel_error: f64,
        tolerance: f64,
    ) -> Self {
        CaseResult {
            case: case.into(),
            quantity: quantity.into(),
            value,
            reference,
            rel_error,
            tolerance,
            pass: rel_error <= tolerance,
            wall_time_s: 0.0,
            error: None,
        }
    }

    fn failed(case: &str, quantity: &str, tolerance: f64, error: String) -> Self {
        let mut r = CaseResult::new(case, quantity, f64::NAN, f64::NAN, f64::NAN, tolerance);
        r.pass = false;
        r.error = Some(error);
        r
    }
}

/// A computed value against its reference at one load fraction.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct PointError {
    /// Load factor λ = P/Pmax (or M/Mmax) of the point.
    pub load_fraction: f64,
    pub value: f64,
    pub reference: f64,
    /// |value − reference| / |reference|, or the absolute error when `reference` is 0.
    pub rel_error: f64,
}

/// The end-moment error: max over steps of the 2-norm of the (u_x, u_z) tip error over L.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct MomentError {
    /// max_k |u_tip(λ_k) − u_exact(λ_k)| / L (dimensionless).
    pub max_error_over_length: f64,
    /// The load factor where the maximum occurs.
    pub load_fraction: f64,
}

/// The end-shear comparison with Sze's table (worst points).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct ShearComparison {
    /// Worst relative error of w_tip over all tabulated points.
    pub w_tip: PointError,
    /// Worst relative error of −u_tip over the points where Sze's −u_tip > 0.1 mm (scaled).
    pub minus_u_tip: PointError,
}

/// Bending stiffness EI = E·width·thickness³/12 (N·mm²).
pub fn bending_stiffness(spec: &CantileverSpec) -> f64 {
    spec.youngs_modulus * spec.width * spec.thickness.powi(3) / 12.0
}

/// Exact tip displacement `[u_x, u_z]` (mm) of the end-moment roll-up at load factor `λ`
/// (paper Eqs. 46–47: u_x/L = sin θ/θ − 1, u_z/L = (1 − cos θ)/θ, θ = λ·M·L/EI).
pub fn end_moment_tip(spec: &CantileverSpec, load_fraction: f64) -> [f64; 2] {
    let m_over_m0 = load_fraction * spec.magnitude * spec.length / bending_stiffness(spec);
    reference::end_moment_exact(spec.length, m_over_m0)
}

/// Tip displacement `[u_x, u_z]` (mm) of the shell model's own closed-form roll-up solution
/// (`reference::end_moment_shell`) at load factor `λ`.
pub fn end_moment_shell_tip(spec: &CantileverSpec, load_fraction: f64) -> [f64; 2] {
    let m_over_m0 = load_fraction * spec.magnitude * spec.length / bending_stiffness(spec);
    reference::end_moment_shell(spec.length, spec.thickness, m_over_m0)
}

/// Max over the converged steps of |(u_x, u_z) − exact| / L against Eqs. 46–47.
pub fn end_moment_error(spec: &CantileverSpec, run: &CantileverRun) -> MomentError {
    end_moment_error_against(spec, run, end_moment_tip)
}

/// Max over the converged steps of |(u_x, u_z) − reference(λ)| / L.
pub fn end_moment_error_against(
    spec: &CantileverSpec,
    run: &CantileverRun,
    reference: fn(&CantileverSpec, f64) -> [f64; 2],
) -> MomentError {
    let mut worst = MomentError {
        max_error_over_length: 0.0,
        load_fraction: 0.0,
    };
    for (&lambda, tip) in run.load_factors.iter().zip(&run.tip) {
        let [ux, uz] = reference(spec, lambda);
        let err = (tip[0] - ux).hypot(tip[2] - uz) / spec.length;
        if err.is_nan() || err > worst.max_error_over_length {
            worst = MomentError {
                max_error_over_length: err,
                load_fraction: lambda,
            };
        }
    }
    worst
}

/// The end-shear load parameter k = P·L²/EI at load factor 1 (dimensionless).
pub fn shear_load_parameter(spec: &CantileverSpec) -> f64 {
    spec.magnitude * spec.length.powi(2) / bending_stiffness(spec)
}

/// Whether Sze's end-shear table describes `spec`: a shear load with P·L²/EI = 4 and ν = 0.
pub fn sze_applies(spec: &CantileverSpec) -> bool {
    let parameter = shear_load_parameter(spec);
    spec.load == EndLoad::Shear
        && spec.poisson_ratio == 0.0
        && (parameter - SZE_LOAD_PARAMETER).abs() <= 1e-6 * SZE_LOAD_PARAMETER
}

/// Sze's table scaled to `spec`'s length: `(P/Pmax, −u_tip, w_tip)` in mm.
pub fn sze_table(spec: &CantileverSpec) -> Vec<(f64, f64, f64)> {
    let scale = spec.length / SZE_LENGTH;
    reference::sze_end_shear_table()
        .iter()
        .map(|p| (p.load_fraction, p.minus_u_tip * scale, p.w_tip * scale))
        .collect()
}

/// The computed tip displacement at load factor `λ`: exact where `λ` is a converged step,
/// otherwise quadratic (3-point Lagrange) interpolation through the nearest steps, the
/// unloaded state counting as the step λ = 0. `None` outside [0, last load factor].
///
/// Quadratic, not linear: with 50 steps (Δλ = 0.02) Sze's points at λ = 0.05, 0.15, ... fall
/// between steps, and −u_tip ∝ λ² there; linear interpolation would be ~0.5% off.
pub fn tip_at(run: &CantileverRun, load_fraction: f64) -> Option<[f64; 3]> {
    let mut xs = vec![0.0];
    xs.extend(&run.load_factors);
    let mut ys = vec![[0.0; 3]];
    ys.extend(&run.tip);
    let tol = 1e-12;
    let last = xs[xs.len() - 1];
    if load_fraction.is_nan() || load_fraction < -tol || load_fraction > last + tol {
        return None;
    }
    let j = xs.iter().position(|&x| x >= load_fraction - tol)?;
    if (xs[j] - load_fraction).abs() <= tol || xs.len() < 3 {
        return Some(ys[j]);
    }
    // λ lies in (xs[j−1], xs[j]); the third point is the nearer of xs[j−2] and xs[j+1].
    let before = j.checked_sub(2).map(|i| load_fraction - xs[i]);
    let after = xs.get(j + 1).map(|x| x - load_fraction);
    let first = match (before, after) {
        (Some(b), Some(a)) if a < b => j - 1,
        (_, None) => j - 2,
        (None, _) => j - 1,
        _ => j - 2,
    };
    let (x, y) = (&xs[first..first + 3], &ys[first..first + 3]);
    let w = lagrange_weights([x[0], x[1], x[2]], load_fraction);
    Some(std::array::from_fn(|c| {
        w[0] * y[0][c] + w[1] * y[1][c] + w[2] * y[2][c]
    }))
}

/// Weights of the quadratic Lagrange interpolant through `x` evaluated at `t`.
fn lagrange_weights(x: [f64; 3], t: f64) -> [f64; 3] {
    std::array::from_fn(|i| {
        let (a, b) = ((i + 1) % 3, (i + 2) % 3);
        (t - x[a]) * (t - x[b]) / ((x[i] - x[a]) * (x[i] - x[b]))
    })
}

fn point_error(load_fraction: f64, value: f64, reference: f64) -> PointError {
    let diff = (value - reference).abs();
    let rel_error = if reference != 0.0 {
        diff / reference.abs()
    } else {
        diff
    };
    PointError {
        load_fraction,
        value,
        reference,
        rel_error,
    }
}

fn worse(a: Option<PointError>, b: PointError) -> Option<PointError> {
    match a {
        Some(a) if a.rel_error >= b.rel_error => Some(a),
        _ => Some(b),
    }
}

/// The worst relative errors against Sze's table, or `None` when the table does not apply
/// (see [`sze_applies`]) or the trace does not reach its points.
pub fn end_shear_comparison(spec: &CantileverSpec, run: &CantileverRun) -> Option<ShearComparison> {
    if !sze_applies(spec) {
        return None;
    }
    let (mut w_worst, mut u_worst) = (None, None);
    for (f, minus_u, w) in sze_table(spec) {
        let tip = tip_at(run, f)?;
        w_worst = worse(w_worst, point_error(f, tip[2], w));
        if minus_u > SZE_MIN_U * spec.length / SZE_LENGTH {
            u_worst = worse(u_worst, point_error(f, -tip[0], minus_u));
        }
    }
    Some(ShearComparison {
        w_tip: w_worst?,
        minus_u_tip: u_worst?,
    })
}

/// The single reference error `magswim run` reports, with what it measures; `None` when no
/// reference applies to `spec`.
pub fn max_error(spec: &CantileverSpec, run: &CantileverRun) -> Option<(f64, &'static str)> {
    match spec.load {
        EndLoad::Moment => Some((
            end_moment_error(spec, run).max_error_over_length,
            "max over steps of |(u_x, u_z) - exact| / L (Sze 2004 §3.2, paper Eqs. 46-47)",
        )),
        EndLoad::Shear => end_shear_comparison(spec, run).map(|c| {
            (
                c.w_tip.rel_error,
                "max relative error of w_tip over Sze's 20 tabulated points (Sze 2004 §3.1; trace interpolated quadratically between steps)",
            )
        }),
    }
}

/// Runs the suite: the full set, or with `quick` a subset that takes a few seconds
/// (the 10-step roll-up and the end shear).
pub fn run(quick: bool) -> Vec<CaseResult> {
    let mut results = Vec::new();
    if !quick {
        results.extend(end_moment_case(100));
    }
    results.extend(end_moment_case(10));
    results.extend(end_shear_cases());
    results.extend(drag_cases(SphereMesh::Icosphere, 3, DRAG_TOLERANCE));
    results.extend(resistance_matrix_cases());
    results.extend(near_wall_cases(quick));
    results.extend(disk_cases(quick));
    results.extend(magnetic_strip_cases(quick));
    results.extend(shell_benchmark_cases(quick));
    results.extend(swimmer_cases(quick));
    if !quick {
        results.extend(drag_cases(SphereMesh::Perturbed, 3, DRAG_TOLERANCE));
        results.extend(drag_cases(SphereMesh::Icosphere, 4, DRAG_FINE_TOLERANCE));
    }
    results
}

/// Sphere drag against Stokes' law with ≤ 1,300 triangles.
pub const DRAG_TOLERANCE: f64 = 1e-2;
/// Sphere drag on the finest mesh of the table (5,120 triangles).
pub const DRAG_FINE_TOLERANCE: f64 = 3e-3;
/// Spurious transverse force |F_y|, |F_z| relative to F_x on structured meshes.
pub const TRANSVERSE_TOLERANCE: f64 = 1e-3;
/// Near-wall tolerances by h/a (issue 3; the paper loses accuracy below 1.1276).
pub const NEAR_WALL_TOLERANCES: [(f64, f64); 4] = [
    (1.54308, 1e-2),
    (2.35241, 1e-2),
    (1.12763, 2e-2),
    (1.04534, 3e-2),
];

/// Thin-disk translations against 16 μ a U and (32/3) μ a U on [`drag::DISK_RINGS`] rings
/// (measured 0.048% both; the rim-graded mesh converges at second order).
pub const DISK_TRANSLATION_TOLERANCE: f64 = 1e-3;
/// Thin-disk rotations against (32/3) μ a³ Ω, same mesh (measured 0.14% both).
pub const DISK_ROTATION_TOLERANCE: f64 = 2e-3;

/// The thin disk in its four motions (`quick`: the two translations).
fn disk_cases(quick: bool) -> Vec<CaseResult> {
    let motions = if quick {
        &DiskMotion::ALL[..2]
    } else {
        &DiskMotion::ALL[..]
    };
    motions
        .iter()
        .map(|&motion| {
            let (quantity, tol) = match motion {
                DiskMotion::Broadside => ("F_z vs 16 mu a U", DISK_TRANSLATION_TOLERANCE),
                DiskMotion::Edgewise => ("F_x vs (32/3) mu a U", DISK_TRANSLATION_TOLERANCE),
                DiskMotion::AxialRotation => {
                    ("T_z vs (32/3) mu a^3 Omega", DISK_ROTATION_TOLERANCE)
                }
                DiskMotion::DiametralRotation => {
                    ("T_x vs (32/3) mu a^3 Omega", DISK_ROTATION_TOLERANCE)
                }
            };
            let name = format!("thin disk, {}", motion.label());
            match drag::thin_disk(
                motion,
                drag::DISK_RINGS,
                drag::DISK_GRADING,
                BemOptions::default(),
            ) {
                Ok(r) => {
                    let case = format!(
                        "{name}, {} rings p = {}, {} tri",
                        r.rings, r.grading, r.elements
                    );
                    let mut c =
                        CaseResult::new(&case, quantity, r.value, r.reference, r.rel_error, tol);
                    c.wall_time_s = r.wall_time_s;
                    c
                }
                Err(e) => CaseResult::failed(&name, quantity, tol, e.to_string()),
            }
        })
        .collect()
}

fn magnetic_strip_cases(quick: bool) -> Vec<CaseResult> {
    let cases: &[(f64, f64, f64)] = if quick {
        &magnetic_strip::CASES[4..5]
    } else {
        &magnetic_strip::CASES
    };
    let quantity = "tip angle vs magnetoelastic elastica";
    let tol = magnetic_strip::TIP_ANGLE_TOLERANCE;
    cases
        .iter()
        .map(|&(lambda, fraction, psi)| {
            let spec = magnetic_strip::MagneticStripSpec::paper_like(lambda, fraction, psi);
            let case = format!(
                "magnetized strip, lambda = {lambda}, {:.0}% magnetic, psi = {:.0} deg",
                100.0 * fraction,
                psi.to_degrees()
            );
            match magnetic_strip::run(&spec) {
                Ok(r) => {
                    let mut c = CaseResult::new(
                        &case,
                        quantity,
                        r.tip_angle,
                        r.reference,
                        r.rel_error,
                        tol,
                    );
                    c.wall_time_s = r.wall_time_s;
                    c
                }
                Err(e) => CaseResult::failed(&case, quantity, tol, e.to_string()),
            }
        })
        .collect()
}

/// A shipped shell-scene benchmark: the preset's text and its Gmsh mesh, embedded so the
/// suite runs from any directory.
struct ShellBenchmark {
    preset: &'static str,
    mesh: &'static str,
    /// The mesh's path in the preset, for messages.
    file: &'static str,
    /// Part of the quick suite (a fraction of a second).
    quick: bool,
}

/// The shell scene's benchmarks (issue 19): their references and sources are in each preset.
const SHELL_BENCHMARKS: [ShellBenchmark; 4] = [
    ShellBenchmark {
        preset: include_str!("../../presets/pinched-cylinder.toml"),
        mesh: include_str!("../../presets/meshes/pinched-cylinder-octant.msh"),
        file: "meshes/pinched-cylinder-octant.msh",
        quick: true,
    },
    ShellBenchmark {
        preset: include_str!("../../presets/magnetic-strip.toml"),
        mesh: include_str!("../../presets/meshes/magnetic-strip.msh"),
        file: "meshes/magnetic-strip.msh",
        quick: false,
    },
    ShellBenchmark {
        preset: include_str!("../../presets/shell-cantilever-end-shear.toml"),
        mesh: include_str!("../../presets/meshes/cantilever-10x1-64x2.msh"),
        file: "meshes/cantilever-10x1-64x2.msh",
        quick: false,
    },
    ShellBenchmark {
        preset: include_str!("../../presets/shell-cantilever-end-moment.toml"),
        mesh: include_str!("../../presets/meshes/cantilever-12x1-128x1.msh"),
        file: "meshes/cantilever-12x1-128x1.msh",
        quick: false,
    },
];

/// Each shell benchmark run through the shell scene, a case per reference check of its preset.
fn shell_benchmark_cases(quick: bool) -> Vec<CaseResult> {
    SHELL_BENCHMARKS
        .iter()
        .filter(|b| b.quick || !quick)
        .flat_map(shell_benchmark)
        .collect()
}

fn shell_benchmark(b: &ShellBenchmark) -> Vec<CaseResult> {
    let preset = match ShellPreset::from_toml_str(b.preset) {
        Ok(p) => p,
        Err(e) => return vec![CaseResult::failed(b.file, "preset", 0.0, e.to_string())],
    };
    let case = format!("{} (shell scene, {})", preset.name, b.file);
    let fail = |message: String| -> Vec<CaseResult> {
        preset
            .checks
            .iter()
            .map(|c| CaseResult::failed(&case, &c.source, c.tolerance, message.clone()))
            .collect()
    };
    let mesh = match Mesh::from_gmsh_str(b.mesh, b.file).and_then(|m| m.check().map(|_| m)) {
        Ok(m) => m,
        Err(e) => return fail(e.to_string()),
    };
    let start = Instant::now();
    let run = match shell_scene::run(&preset.spec_on(mesh), &mut |_| {}) {
        Ok(run) => run,
        Err(e) => return fail(e.to_string()),
    };
    let wall = start.elapsed().as_secs_f64();
    preset
        .reference_checks(&run)
        .into_iter()
        .map(|c| {
            let mut r = match (c.value, c.rel_error) {
                (Some(v), Some(e)) => {
                    CaseResult::new(&case, &c.quantity, v, c.reference, e, c.tolerance)
                }
                _ => CaseResult::failed(
                    &case,
                    &c.quantity,
                    c.tolerance,
                    "the run stopped below the check's load factor".into(),
                ),
            };
            r.wall_time_s = wall;
            r
        })
        .collect()
}

/// Phase I must fold the arms to within this angle of the field by t_p1 (issue 4), deg.
pub const FOLD_TOLERANCE_DEG: f64 = 5.0;
/// The net fluid force on the free swimmer relative to its largest nodal fluid force.
pub const FORCE_FREE_TOLERANCE: f64 = 1e-8;
/// max_t |z_A + z_B| relative to the arm length L = L_e + L_m.
pub const MIRROR_TOLERANCE: f64 = 1e-6;

/// The paper's swimmer under protocols A and B (Table 1): phase I with a 0.15 s step, then
/// (not `quick`) three periods of phase II at 16 steps per period, on the paper's mesh (3 × 20
/// uniform cells per arm). Checks physics that hold at any resolution: the arms fold onto
/// the field, the free swimmer is force-free (no external force: Σ f_f = 0), A and B are
/// mirror images in z, and A swims −z, B +z.
fn swimmer_cases(quick: bool) -> Vec<CaseResult> {
    let run = |kind| {
        let mut spec = SwimmerSpec::paper(kind, 0.15, 16);
        spec.body = swimmer::BodySource::Generator(crate::mesh::SwimmerGeometry::paper_mesh());
        spec.cut_to_periods(if quick { 0 } else { 3 });
        spec.time.skip_periods = 0;
        let mut fold = None;
        let start = std::time::Instant::now();
        let out = swimmer::run(
            &spec,
            &mut |r, m| {
                if (r.time - TABLE1.t_p1).abs() < 1e-9 {
                    fold = swimmer::max_misalignment(m);
                }
            },
            &std::sync::atomic::AtomicBool::new(false),
        );
        out.map(|o| (o, fold, spec, start.elapsed().as_secs_f64()))
    };
    let name = "swimmer, Table 1";
    let (a, b) = match (run(ProtocolKind::A), run(ProtocolKind::B)) {
        (Ok(a), Ok(b)) => (a, b),
        (Err(e), _) | (_, Err(e)) => {
            return vec![CaseResult::failed(name, "coupled run", 0.0, e.to_string())]
        }
    };
    let wall = a.3 + b.3;
    let with_wall = |mut c: CaseResult| {
        c.wall_time_s = wall;
        c
    };
    let mut cases = Vec::new();
    for (label, (run, fold, _, _)) in [("A", &a), ("B", &b)] {
        let deg = fold.map_or(f64::NAN, f64::to_degrees);
        cases.push(with_wall(CaseResult::new(
            &format!("{name}, protocol {label}, phase I"),
            "max angle(m, b) at t_p1 (deg)",
            deg,
            0.0,
            deg,
            FOLD_TOLERANCE_DEG,
        )));
        let ratio = run.max_net_fluid_force().1;
        cases.push(with_wall(CaseResult::new(
            &format!("{name}, protocol {label}"),
            "max |sum f_f| / max |f_f,k|",
            ratio,
            0.0,
            ratio,
            FORCE_FREE_TOLERANCE,
        )));
    }
    let arm = 10.0;
    let mirror =
        a.0.steps
            .iter()
            .zip(&b.0.steps)
            .map(|(sa, sb)| (sa.tracked[2] + sb.tracked[2]).abs() / arm)
            .fold(0.0, f64::max);
    let mirror = if a.0.steps.len() == b.0.steps.len() {
        mirror
    } else {
        f64::INFINITY
    };
    cases.push(with_wall(CaseResult::new(
        &format!("{name}, protocols A and B"),
        "max |z_A + z_B| / L",
        mirror,
        0.0,
        mirror,
        MIRROR_TOLERANCE,
    )));
    if !quick {
        for (label, (run, _, spec, _), sign) in [("A", &a, -1.0), ("B", &b, 1.0)] {
            let v = swimmer::swimming_velocity(&run.steps, &spec.protocol, 0)
                .map_or(f64::NAN, |v| v.mm_per_s);
            let wrong = if v * sign > 0.0 { 0.0 } else { 1.0 };
            cases.push(with_wall(CaseResult::new(
                &format!("{name}, protocol {label}, 3 periods"),
                "V (mm/s): direction (A −z, B +z)",
                v,
                sign,
                wrong,
                0.0,
            )));
        }
    }
    cases
}

fn drag_cases(mesh: SphereMesh, level: usize, tolerance: f64) -> Vec<CaseResult> {
    let name = format!("sphere drag, {mesh:?} level {level}").to_lowercase();
    let quantity = "F_x vs 6 pi mu a U";
    let r = match drag::sphere_drag(mesh, level, BemOptions::default()) {
        Ok(r) => r,
        Err(e) => {
            return vec![CaseResult::failed(
                &name,
                quantity,
                tolerance,
                e.to_string(),
            )]
        }
    };
    let case = format!("sphere drag, {mesh:?}, {} tri", r.elements).to_lowercase();
    let mut out = vec![CaseResult::new(
        &case,
        quantity,
        r.drag,
        r.reference,
        r.rel_error,
        tolerance,
    )];
    if mesh != SphereMesh::Perturbed {
        for (q, v) in [("|F_y| / F_x", r.fy_over_fx), ("|F_z| / F_x", r.fz_over_fx)] {
            out.push(CaseResult::new(&case, q, v, 0.0, v, TRANSVERSE_TOLERANCE));
        }
    }
    for c in &mut out {
        c.wall_time_s = r.wall_time_s;
    }
    out
}

/// Off-diagonal entries of the sphere's resistance matrix relative to √(R_ii R_jj): zero by
/// symmetry (round-off on the symmetric icosphere: 1.4e-15).
pub const MATRIX_COUPLING_TOLERANCE: f64 = 1e-3;

/// The sphere's 6 × 6 resistance matrix from one factorisation (level-3 icosphere, 1,280
/// triangles): its translation and rotation diagonals against 6πμa and 8πμa³, the largest
/// coupling, the asymmetry (Lorentz reciprocity) and positive definiteness (its smallest
/// scaled eigenvalue against 1, the exact matrix's).
fn resistance_matrix_cases() -> Vec<CaseResult> {
    let (a, mu) = (drag::PAPER_RADIUS, drag::PAPER_VISCOSITY);
    let name = "sphere resistance matrix, icosphere level 3";
    let start = std::time::Instant::now();
    let scene = ResistanceScene {
        viscosity: mu,
        bodies: vec![Body {
            name: "sphere".into(),
            mesh: SphereMesh::Icosphere.build(3, Vector3::zeros(), a),
            motion: drag::translation(Vector3::zeros(), Vector3::zeros()),
        }],
        options: BemOptions::default(),
    };
    let solved = scene.solve_with_resistance();
    let wall = start.elapsed().as_secs_f64();
    let r = match solved.map(|s| (s.bodies[0].elements, s.resistance)) {
        Ok((elements, Some(r))) => (elements, r),
        Ok((_, None)) => {
            let message = "no resistance matrix for a moving sphere".to_string();
            return vec![CaseResult::failed(name, "R", DRAG_TOLERANCE, message)];
        }
        Err(e) => return vec![CaseResult::failed(name, "R", DRAG_TOLERANCE, e.to_string())],
    };
    let (elements, r) = r;
    let case = format!("sphere resistance matrix, icosphere, {elements} tri");
    let t = reference::stokes_drag(mu, a, 1.0);
    let w = reference::stokes_rotation_torque(mu, a, 1.0);
    let worst = |range: std::ops::Range<usize>, exact: f64| {
        range
            .map(|i| r.at(i, i))
            .max_by(|x, y| (x - exact).abs().total_cmp(&(y - exact).abs()))
            .unwrap_or(f64::NAN)
    };
    let (rt, rw) = (worst(0..3, t), worst(3..6, w));
    let coupling = (0..6)
        .flat_map(|i| (0..6).filter(move |&j| j != i).map(move |j| (i, j)))
        .map(|(i, j)| r.at(i, j).abs() / (r.at(i, i) * r.at(j, j)).sqrt())
        .fold(0.0, f64::max);
    let eig = r.min_scaled_eigenvalue;
    let mut out = vec![
        CaseResult::new(
            &case,
            "R_UU diagonal vs 6 pi mu a",
            rt,
            t,
            (rt - t).abs() / t,
            DRAG_TOLERANCE,
        ),
        CaseResult::new(
            &case,
            "R_WW diagonal vs 8 pi mu a^3",
            rw,
            w,
            (rw - w).abs() / w,
            DRAG_TOLERANCE,
        ),
        CaseResult::new(
            &case,
            "max |R_ij| / sqrt(R_ii R_jj), i != j",
            coupling,
            0.0,
            coupling,
            MATRIX_COUPLING_TOLERANCE,
        ),
        CaseResult::new(
            &case,
            "asymmetry (Lorentz reciprocity)",
            r.asymmetry,
            0.0,
            r.asymmetry,
            MATRIX_COUPLING_TOLERANCE,
        ),
        CaseResult::new(
            &case,
            "smallest scaled eigenvalue (positive definite)",
            eig,
            1.0,
            (eig - 1.0).abs(),
            MATRIX_COUPLING_TOLERANCE,
        ),
    ];
    for c in &mut out {
        c.wall_time_s = wall;
    }
    out
}

fn near_wall_cases(quick: bool) -> Vec<CaseResult> {
    let (cases, mesh): (&[(f64, f64)], _) = if quick {
        (&NEAR_WALL_TOLERANCES[2..3], drag::NEAR_WALL_MESH_COARSE)
    } else {
        (&NEAR_WALL_TOLERANCES, drag::NEAR_WALL_MESH)
    };
    let quantity = "F/(6 pi mu a U) vs Goldman-Cox-Brenner";
    cases
        .iter()
        .map(|&(h, tol)| {
            let name = format!("sphere near wall, h/a = {h}");
            match drag::sphere_near_wall(h, mesh, BemOptions::default()) {
                Ok(r) => {
                    let case = format!("{name}, {} tri", r.elements);
                    let reference = r.reference.unwrap_or(f64::NAN);
                    let err = r.rel_error.unwrap_or(f64::NAN);
                    let mut c = CaseResult::new(&case, quantity, r.f_star, reference, err, tol);
                    c.wall_time_s = r.wall_time_s;
                    c
                }
                Err(e) => CaseResult::failed(&name, quantity, tol, e.to_string()),
            }
        })
        .collect()
}

/// The spec of a shipped preset text with `overrides` applied.
pub fn preset_spec(text: &str, overrides: &[&str]) -> Result<CantileverSpec, PresetError> {
    let mut table = parse_table(text)?;
    apply_overrides(&mut table, overrides)?;
    Ok(CantileverPreset::from_table(table)?.to_cantilever_spec())
}

/// Solves `spec`, returning the run and its wall time (s), or the error text.
fn timed_run(
    spec: Result<CantileverSpec, PresetError>,
) -> Result<(CantileverSpec, CantileverRun, f64), String> {
    let spec = spec.map_err(|e| e.to_string())?;
    let start = Instant::now();
    let run = cantilever::run(&spec, &mut |_| {}).map_err(|e| e.to_string())?;
    Ok((spec, run, start.elapsed().as_secs_f64()))
}

fn case_name(kind: &str, spec_steps: usize, triangles: usize) -> String {
    format!("{kind}, {triangles} tri, {spec_steps} steps")
}

fn end_moment_case(steps: usize) -> Vec<CaseResult> {
    let set = format!("steps={steps}");
    let quantity = "max |u_tip - exact shell solution| / L";
    let solved = timed_run(preset_spec(END_MOMENT_PRESET, &[&set]));
    let (spec, run, time) = match solved {
        Ok(ok) => ok,
        Err(e) => {
            return vec![CaseResult::failed(
                &format!("end moment, {steps} steps"),
                quantity,
                END_MOMENT_TOLERANCE,
                e,
            )]
        }
    };
    let case = case_name("end moment", steps, 2 * spec.nx * spec.ny);
    let shell = end_moment_error_against(&spec, &run, end_moment_shell_tip).max_error_over_length;
    let eb = end_moment_error(&spec, &run).max_error_over_length;
    let mut a = CaseResult::new(&case, quantity, shell, 0.0, shell, END_MOMENT_TOLERANCE);
    a.wall_time_s = time;
    let b = CaseResult::new(
        &case,
        "max |u_tip - Euler-Bernoulli (Eqs. 46-47)| / L",
        eb,
        0.0,
        eb,
        END_MOMENT_EB_TOLERANCE,
    );
    vec![a, b]
}

const SHEAR_QUANTITIES: [(&str, f64); 4] = [
    ("w_tip vs Sze table (worst point)", SZE_TOLERANCE),
    ("-u_tip vs Sze table (worst point, -u > 0.1)", SZE_TOLERANCE),
    ("w/L at P = Pmax vs elastica", ELASTICA_TOLERANCE),
    ("-u/L at P = Pmax vs elastica", ELASTICA_TOLERANCE),
];

fn end_shear_cases() -> Vec<CaseResult> {
    let (spec, run, time) = match timed_run(preset_spec(END_SHEAR_PRESET, &[])) {
        Ok(ok) => ok,
        Err(e) => {
            let failed =
                |(q, tol): &(&str, f64)| CaseResult::failed("end shear", q, *tol, e.clone());
            return SHEAR_QUANTITIES.iter().map(failed).collect();
        }
    };
    let case = case_name("end shear", spec.steps, 2 * spec.nx * spec.ny);
    let mut results = shear_results(&case, &spec, &run);
    for r in &mut results {
        r.wall_time_s = time;
    }
    results
}

fn shear_results(case: &str, spec: &CantileverSpec, run: &CantileverRun) -> Vec<CaseResult> {
    let from_point = |i: usize, p: Option<PointError>| {
        let (q, tol) = SHEAR_QUANTITIES[i];
        match p {
            Some(p) => CaseResult::new(case, q, p.value, p.reference, p.rel_error, tol),
            None => CaseResult::failed(
                case,
                q,
                tol,
                "the trace does not reach the reference points".into(),
            ),
        }
    };
    let sze = end_shear_comparison(spec, run);
    let elastica = reference::elastica_tip_load(shear_load_parameter(spec));
    let (w_ref, u_ref) = (elastica.w_over_l, elastica.minus_u_over_l);
    let last = tip_at(run, 1.0);
    let l = spec.length;
    vec![
        from_point(0, sze.map(|c| c.w_tip)),
        from_point(1, sze.map(|c| c.minus_u_tip)),
        from_point(2, last.map(|t| point_error(1.0, t[2] / l, w_ref))),
        from_point(3, last.map(|t| point_error(1.0, -t[0] / l, u_ref))),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::solver::RunStats;

    fn fake_run(load_factors: Vec<f64>, tip: Vec<[f64; 3]>) -> CantileverRun {
        CantileverRun {
            newton_iterations: vec![1; tip.len()],
            residual_history: vec![Vec::new(); tip.len()],
            load_factors,
            tip,
            elements: 256,
            nodes: 165,
            dofs: 825,
            stats: RunStats::default(),
        }
    }

    #[test]
    fn the_exact_roll_up_closes_the_circle() {
        let spec = preset_spec(END_MOMENT_PRESET, &[]).unwrap();
        let [ux, uz] = end_moment_tip(&spec, 1.0);
        assert!((ux + 12.0).abs() < 1e-9 && uz.abs() < 1e-9, "{ux} {uz}");
        let [ux, uz] = end_moment_tip(&spec, 0.25);
        assert!(
            (ux + 4.361).abs() < 1e-3 && (uz - 7.639).abs() < 1e-3,
            "{ux} {uz}"
        );
    }

    #[test]
    fn a_trace_on_the_exact_curve_has_no_moment_error() {
        let spec = preset_spec(END_MOMENT_PRESET, &["steps=4"]).unwrap();
        let lambdas = vec![0.25, 0.5, 0.75, 1.0];
        let tips = lambdas
            .iter()
            .map(|&l| end_moment_tip(&spec, l))
            .map(|[x, z]| [x, 0.0, z])
            .collect();
        let mut run = fake_run(lambdas, tips);
        assert!(end_moment_error(&spec, &run).max_error_over_length < 1e-12);
        run.tip[2][2] += 0.012;
        let err = end_moment_error(&spec, &run);
        assert!((err.max_error_over_length - 1e-3).abs() < 1e-12 && err.load_fraction == 0.75);
    }

    /// A 50-step trace sampled from the elastica: `scale` multiplies the displacements.
    fn elastica_run(spec: &CantileverSpec, scale: f64) -> CantileverRun {
        let k = shear_load_parameter(spec);
        let lambdas: Vec<f64> = (1..=50).map(|i| i as f64 / 50.0).collect();
        let tip = |l: f64| {
            let e = reference::elastica_tip_load(k * l);
            let s = scale * spec.length;
            [-s * e.minus_u_over_l, 0.0, s * e.w_over_l]
        };
        let tips = lambdas.iter().map(|&l| tip(l)).collect();
        fake_run(lambdas, tips)
    }

    /// Sze's table agrees with the elastica to < 0.1% in w and < 0.6% in −u (−u > 0.1), so a
    /// trace on the elastica passes, also at the table points between the 50 steps (where the
    /// quadratic interpolation adds ≈ 1e-4).
    #[test]
    fn an_elastica_trace_matches_sze_within_its_accuracy() {
        let spec = preset_spec(END_SHEAR_PRESET, &[]).unwrap();
        assert!(sze_applies(&spec));
        let c = end_shear_comparison(&spec, &elastica_run(&spec, 1.0)).unwrap();
        assert!(c.w_tip.rel_error < 1.5e-3, "{c:?}");
        assert!(c.minus_u_tip.rel_error < 6e-3, "{c:?}");
        assert!(c.minus_u_tip.reference > 0.1);
        let c = end_shear_comparison(&spec, &elastica_run(&spec, 1.02)).unwrap();
        assert!(
            c.w_tip.rel_error > 0.019 && c.w_tip.rel_error < 0.022,
            "{c:?}"
        );
        let results = shear_results("c", &spec, &elastica_run(&spec, 1.0));
        assert_eq!(results.len(), 4);
        assert!(results.iter().all(|r| r.pass), "{results:?}");
        assert!(results[2].rel_error < 1e-12 && results[3].rel_error < 1e-12);
    }

    #[test]
    fn sze_does_not_apply_to_other_load_parameters() {
        assert!(!sze_applies(
            &preset_spec(END_SHEAR_PRESET, &["load.magnitude=2"]).unwrap()
        ));
        assert!(!sze_applies(&preset_spec(END_MOMENT_PRESET, &[]).unwrap()));
    }

    #[test]
    fn tip_interpolation_is_exact_at_steps_and_for_quadratics() {
        let f = |l: f64| [3.0 * l * l - l, 0.5 * l, 2.0 - (1.0 - l) * (1.0 - l) * 2.0];
        let lambdas: Vec<f64> = (1..=50).map(|i| i as f64 / 50.0).collect();
        let run = fake_run(lambdas.clone(), lambdas.iter().map(|&l| f(l)).collect());
        for t in [0.0, 0.01, 0.05, 0.15, 0.5, 0.95, 0.99, 1.0] {
            let got = tip_at(&run, t).unwrap();
            let want = f(t);
            assert!(
                (0..3).all(|c| (got[c] - want[c]).abs() < 1e-12),
                "{t}: {got:?} vs {want:?}"
            );
        }
        assert_eq!(tip_at(&run, 0.04), Some(f(0.04)));
        assert_eq!(tip_at(&run, 1.5), None);
        assert_eq!(tip_at(&run, -0.1), None);
        let short = fake_run(vec![1.0], vec![[1.0, 2.0, 3.0]]);
        assert_eq!(tip_at(&short, 1.0), Some([1.0, 2.0, 3.0]));
    }

    #[test]
    fn case_results_serialize_with_the_documented_fields() {
        let r = CaseResult::new("c", "q", 1.0, 2.0, 0.5, 0.1);
        let json = serde_json::to_value(&r).unwrap();
        for key in [
            "case",
            "quantity",
            "value",
            "reference",
            "rel_error",
            "tolerance",
            "pass",
            "wall_time_s",
        ] {
            assert!(json.get(key).is_some(), "{key} missing in {json}");
        }
        assert_eq!(json["pass"], false);
        assert!(json.get("error").is_none());
    }
}
