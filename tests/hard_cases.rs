//! Hard cases: problems that break naive solvers. Each one either converges, with its accuracy
//! asserted against an analytic or published reference or an invariant, or stops with a
//! specific error; none may panic, put a NaN in its output or hang. Run with
//! `cargo test --release --test hard_cases` (about 50 s on two cores).
//!
//! The swimmer cases (2–6) are short runs of `presets/paper-protocol-a.toml`: phase I (the
//! ramp) shortened to t_p1 = 0.2 s, phase II to four field periods, on the paper's width
//! (3 uniform cells across each arm, a 1 × 2 middle piece: not the presets' resolved mesh)
//! with 10 uniform cells along each arm (124 triangles), BDF2 at T/32; the velocity is fitted through the periodic points k = 2…4.
//! "Baseline" is that run with Table 1's numbers: V = −4.883 mm/s (BDF3 at T/32). Every swimmer case also
//! asserts finite traces and a net fluid force below 1e-8 of the nodal ones (measured 2e-13
//! to 5e-9: the free swimmer is force-free). "Lag" is the largest angle between a magnetic
//! element and the field in phase II (`swimmer::max_misalignment`).
//!
//! | # | case | outcome (measured) | asserted against |
//! |---|---|---|---|
//! | 1 | end-moment roll-up to the full circle in 5 load steps | converges (6 step cuts, 141 Newton iterations); max tip error 4.02e-4 L against the shell closed form (as with 100 steps), 8.60e-4 L against Eqs. 46–47 | `end_moment_shell` ≤ 5e-4 L, Eqs. 46–47 ≤ 1e-3 L |
//! | 2 | field 10× Table 1 (b = 2.65e-3) | converges; V = −5.269 mm/s, 7.9% from the baseline; lag 0.24° against 1.30° | V < 0 and within 10% of the baseline (the tips already follow the field, whose swing sets the stroke); a smaller lag |
//! | 3 | ω 10× Table 1 (T = 0.00375 s) | converges; V = −21.68 mm/s, 0.081 mm per period against the baseline's 0.183 | V < 0; a smaller stroke per period than the baseline (ten times the viscous load) |
//! | 4 | arm spacing B = 0.5 | converges; the folded arms face each other 0.50 mm apart, half an arm cell (1 × 0.67 mm); V = −5.327 mm/s; a far ratio of 6 and near-singular depth 14 leave its five digits | V < 0; V independent of the quadrature within 1e-4 |
//! | 5 | L* = 1: arm_elastic_length = 0 (arms 1 mm long, all magnetic), and also with L_m = 10 | converges; V = −0.0065 and −0.0114 mm/s (1.3e-3 and 2.3e-3 of the baseline); lag 0.13° and 0.15° | scallop theorem: arms magnetic throughout follow the field on free hinges, a reciprocal stroke, so \|V\| ≤ 1% of the baseline; lag < 0.5° and < 5° |
//! | 6 | Δt = T/4 and T/400 | both converge; T/400: V = −4.847 mm/s, 0.7% from T/32 (BDF3's time error at T/32, docs/validation.md, "BDF3"); T/4: V = −8.983 mm/s, 84% from T/32 | T/400 within 6% of T/32; T/4 of the right sign, with a larger error than T/400's |
//! | 7 | sphere at h/a = 1.02 from a wall (gap 0.02a; wall cells 0.02a under it, the sphere's at its pole 0.15 of the icosphere's; 4480 triangles) | F* = 3.0552, 0.33% above the lubrication asymptote 3.0452 | GCB lubrication asymptote −(8/15) ln(δ/a) + 0.9588 within [−0.5%, +2%] (it lies 1.5% below the exact value at h/a = 1.045, less at smaller gaps); above GCB's 2.64754 at h/a = 1.04534; drag against the motion |
//! | 8 | one node moved towards the opposite edge of its triangle: a sliver | end-shear strip with an aspect-3.5e3 sliver: converges, w_tip within 1.2e-4 and −u_tip within 3.6e-5 of the elastica (1.5e-4 and 1.9e-4 without it); aspect 3.5e6: refused, `invalid model: triangle 63 (nodes [32, 97, 96]) is a sliver: …` (before: `Newton did not converge at load factor 0.000110 …; last residual 9.165e3`); sphere drag with an aspect-1.1e6 sliver: 1.41e-3 from Stokes' law (1.39e-3 without) | the elastica at P L²/EI = 4 (≤ 2e-3), the exact message, Stokes' law (≤ 2e-3) |
//! | 9 | ν = 0.4999 | the preset as shipped (128 × 1): `Newton did not converge at load factor 0.397…` (below); 64 × 8 cells: converges, the bending stiffness M L/(θ_tip EI) rises from 1.019 to 1.134 as the anticlastic curvature is suppressed, 1.6–1.9% above the Searle–Ashwell reference (1.002 to 1.114): the clamp, which prevents the anticlastic curvature at the root (the excess halves at twice the length) | `anticlastic_stiffness_ratio` within [0, +2.5%] at every step |
//! | 10 | presets with t0 = 0 (swimmer, cantilever), a magnetic segment beyond the arm, unknown keys | refused; the exact messages are in `hard_case_10_bad_presets_name_the_field`, the files in `tests/bad-presets/` | the exact message, naming the field |
//!
//! Why case 9 stops on the one-cell-wide strip: the clamped strip under an end couple of
//! fixed direction loses stability during the roll-up. On the 128 × 1 preset with ν = 0 the
//! lowest eigenvalue of the tangent crosses zero near load factor 0.81 (mode: lateral u_y,
//! largest towards the tip); the circular path goes on because nothing breaks the symmetry.
//! With ν > 0 the single row of alternating diagonals, which is not mirror-symmetric across
//! the width, couples the roll-up to such a mode and the tangent turns singular earlier: its
//! lowest eigenvalue falls linearly to zero at about 0.70 for ν = 0.3 and 0.40 for
//! ν = 0.4999, and the load stepping stops just before, at 0.6995 and 0.3974 (256 × 1: 0.402),
//! where Newton converges only linearly. 128 × 2, 64 × 4 and 64 × 8, symmetric across the
//! width, pass.

use magswim::campaign::validate;
use magswim::mesh::Mesh;
use magswim::preset::Preset;
use magswim::reference;
use magswim::scene::cantilever::{self, CantileverSpec};
use magswim::scene::drag::{self, NearWallMesh};
use magswim::scene::swimmer::{self, swimming_velocity, SwimmerRun, SwimmerSpec};
use magswim::solver::{solve_static, SolveError};
use magswim::stokes::{BemOptions, Body, Motion, ResistanceScene};
use magswim::table1::TABLE1;
use nalgebra::Vector3;
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::sync::OnceLock;

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

// ---------------------------------------------------------------------------------------------
// Swimmers (cases 2–6)
// ---------------------------------------------------------------------------------------------

/// Phase I of the short swimmer runs (s).
const SHORT_T_P1: f64 = 0.2;
/// Field periods of phase II.
const SHORT_PERIODS: f64 = 4.0;

/// A short swimmer run and what the cases check on it.
struct Short {
    spec: SwimmerSpec,
    run: SwimmerRun,
    /// The fitted swimming velocity (mm/s).
    velocity: f64,
    /// The largest angle between a magnetic segment and the field in phase II (deg).
    max_lag_deg: f64,
}

/// `presets/paper-protocol-a.toml` shortened (phase I to [`SHORT_T_P1`], phase II to
/// [`SHORT_PERIODS`] periods of `period`), the paper's width with 10 cells along each arm,
/// with `extra` overrides.
fn short_swimmer(period: f64, extra: &[&str]) -> Short {
    let mut overrides = vec![
        format!("protocol.t_p1={SHORT_T_P1}"),
        format!("protocol.period={period}"),
        format!("protocol.t_final={}", SHORT_T_P1 + SHORT_PERIODS * period),
        // the paper's width (3 cells across, a 1 × 2 middle piece), 10 cells along
        "geometry.arm_divisions_length=10".to_string(),
        "geometry.arm_divisions_width=3".to_string(),
        "geometry.middle_divisions_width=1".to_string(),
        "geometry.middle_divisions_length=2".to_string(),
        "geometry.edge_grading=1".to_string(),
    ];
    overrides.extend(extra.iter().map(|s| s.to_string()));
    let path = Path::new(ROOT).join("presets/paper-protocol-a.toml");
    let spec = match Preset::load_with_overrides(&path, &overrides) {
        Ok(Preset::Swimmer(p)) => p.to_swimmer_spec(),
        other => panic!("{overrides:?}: not a swimmer preset: {:?}", other.err()),
    };
    let mut max_lag: f64 = 0.0;
    let run = swimmer::run(
        &spec,
        &mut |step, model| {
            if step.time > SHORT_T_P1 + 1e-9 {
                max_lag = max_lag.max(swimmer::max_misalignment(model).unwrap_or(0.0));
            }
        },
        &AtomicBool::new(false),
    )
    .unwrap_or_else(|e| panic!("{overrides:?}: {e}"));
    let velocity = swimming_velocity(&run.steps, &spec.protocol, spec.time.skip_periods)
        .unwrap_or_else(|| panic!("{overrides:?}: no swimming velocity"))
        .mm_per_s;
    let short = Short {
        spec,
        run,
        velocity,
        max_lag_deg: max_lag.to_degrees(),
    };
    assert_sane(&overrides, &short);
    // the measured values docs/validation.md quotes (`--nocapture` shows them)
    eprintln!(
        "{overrides:?}: V = {:.4} mm/s, lag {:.3}°",
        short.velocity, short.max_lag_deg
    );
    short
}

/// Every traced value finite, the free swimmer force-free at every step (the net fluid force
/// at round-off against the nodal ones), the run reaching t_final.
fn assert_sane(label: &[String], s: &Short) {
    for step in &s.run.steps {
        let values = step.tracked.iter().chain(&step.field).chain([
            &step.time,
            &step.residual,
            &step.net_fluid_force,
            &step.max_nodal_fluid_force,
        ]);
        for v in values {
            assert!(
                v.is_finite(),
                "{label:?}: non-finite value at t = {}",
                step.time
            );
        }
    }
    // against the run's largest nodal fluid force: a step of a swimmer at rest (the end of
    // phase I) has nodal forces near round-off themselves
    let (net, _) = s.run.max_net_fluid_force();
    let nodal = s
        .run
        .steps
        .iter()
        .map(|r| r.max_nodal_fluid_force)
        .fold(0.0, f64::max);
    let relative = net / nodal;
    assert!(
        relative <= 1e-8,
        "{label:?}: net fluid force {relative:e} of the largest nodal one"
    );
    let t_final = s
        .spec
        .protocol
        .phases
        .iter()
        .map(|p| p.duration())
        .sum::<f64>();
    let last = s.run.steps.last().expect("steps").time;
    assert!(
        (last - t_final).abs() <= 1e-9,
        "{label:?}: stopped at {last} s"
    );
    assert!(s.velocity.is_finite(), "{label:?}: V = {}", s.velocity);
}

/// Table 1's swimmer in the short run, shared by the cases that compare with it.
fn baseline() -> &'static Short {
    static BASELINE: OnceLock<Short> = OnceLock::new();
    BASELINE.get_or_init(|| short_swimmer(TABLE1.period, &[]))
}

#[test]
fn hard_case_2_field_ten_times_table_1() {
    let base = baseline();
    let strong = short_swimmer(TABLE1.period, &["protocol.field=2.65e-3"]);
    assert!(
        base.velocity < 0.0 && strong.velocity < 0.0,
        "{} {}",
        base.velocity,
        strong.velocity
    );
    // the tips already follow the field at Table 1's intensity, so the stroke, set by the
    // field's swing, barely changes; the lag of the magnetic segments behind the field, which
    // the magnetic couple m_r b sin(lag) must balance, shrinks like 1/b
    let change = (strong.velocity / base.velocity - 1.0).abs();
    assert!(change <= 0.1, "V {} vs {}", strong.velocity, base.velocity);
    assert!(
        strong.max_lag_deg < base.max_lag_deg,
        "lag {}° vs {}°",
        strong.max_lag_deg,
        base.max_lag_deg
    );
}

#[test]
fn hard_case_3_frequency_ten_times_table_1() {
    let period = TABLE1.period / 10.0;
    let fast = short_swimmer(period, &[]);
    let base = baseline();
    assert!(fast.velocity < 0.0, "V = {}", fast.velocity);
    // ten times the viscous load against the same elastic and magnetic couples: the arms swing
    // less, so each period covers less ground
    let stroke = (fast.velocity * period).abs();
    let base_stroke = (base.velocity * TABLE1.period).abs();
    assert!(
        stroke < base_stroke,
        "{stroke} mm vs {base_stroke} mm per period"
    );
}

#[test]
fn hard_case_4_arms_half_a_millimetre_apart() {
    let close = short_swimmer(TABLE1.period, &["geometry.middle_length=0.5"]);
    assert!(close.velocity < 0.0, "V = {}", close.velocity);
    // the folded arms face each other 0.5 mm apart, closer than an arm cell (1 × 0.67 mm):
    // near-singular quadrature throughout; a finer rule must not change the answer
    let fine = short_swimmer(
        TABLE1.period,
        &[
            "geometry.middle_length=0.5",
            "bem.far_ratio=6",
            "bem.max_depth=14",
        ],
    );
    let change = (fine.velocity / close.velocity - 1.0).abs();
    assert!(change <= 1e-4, "V {} vs {}", fine.velocity, close.velocity);
}

#[test]
fn hard_case_5_fully_magnetic_arms() {
    let base = baseline();
    // L_e = 0: the arm is its 1 mm magnetic segment; then as long as Table 1's arm
    for (extra, max_lag_deg) in [
        // (the largest lag of any magnetic element: 0.036° on the checkerboard mesh, 0.13°
        // on the mirror mesh, whose crossed cells on this 1 mm arm have aspect ratios near
        // 7; either is a hundredth of the 1.5° lag of Table 1's elastic arms)
        (vec!["geometry.arm_elastic_length=0"], 0.5),
        (
            vec![
                "geometry.arm_elastic_length=0",
                "geometry.arm_magnetic_length=10",
            ],
            5.0,
        ),
    ] {
        let magnet = short_swimmer(TABLE1.period, &extra);
        // arms magnetic throughout align with the field on their free hinges and stay nearly
        // straight: the shape is (nearly) a function of the field angle alone, a reciprocal
        // stroke, which cannot swim (Purcell's scallop theorem)
        assert!(
            magnet.max_lag_deg < max_lag_deg,
            "{extra:?}: lag {}°",
            magnet.max_lag_deg
        );
        assert!(
            magnet.velocity.abs() <= 0.01 * base.velocity.abs(),
            "{extra:?}: V = {} against {}",
            magnet.velocity,
            base.velocity
        );
    }
}

#[test]
fn hard_case_6_time_steps_of_a_quarter_and_a_400th_period() {
    // the long run first: the baseline is meanwhile computed by the other cases
    let fine = short_swimmer(TABLE1.period, &["time.steps_per_period=400"]);
    let coarse = short_swimmer(TABLE1.period, &["time.steps_per_period=4"]);
    let base = baseline();
    // BDF2 at T/32 is about 4% from the converged velocity (docs/validation.md, Swimmer convergence)
    let fine_error = (base.velocity / fine.velocity - 1.0).abs();
    assert!(
        fine_error <= 0.06,
        "T/32 {} vs T/400 {}",
        base.velocity,
        fine.velocity
    );
    // four steps a period: converges, with the right sign and a larger error
    let coarse_error = (coarse.velocity / base.velocity - 1.0).abs();
    assert!(coarse.velocity < 0.0, "T/4: V = {}", coarse.velocity);
    assert!(
        coarse_error > fine_error && coarse_error < 1.0,
        "T/4 error {coarse_error}"
    );
}

// ---------------------------------------------------------------------------------------------
// Shells (cases 1, 8, 9)
// ---------------------------------------------------------------------------------------------

#[test]
fn hard_case_1_roll_up_in_five_steps() {
    let spec = validate::preset_spec(validate::END_MOMENT_PRESET, &["steps=5"]).unwrap();
    let run = cantilever::run(&spec, &mut |_| {}).unwrap();
    assert_eq!(run.load_factors.len(), 5);
    assert!(run.tip.iter().flatten().all(|v| v.is_finite()));
    let shell = validate::end_moment_error_against(&spec, &run, validate::end_moment_shell_tip);
    let beam = validate::end_moment_error(&spec, &run);
    assert!(
        shell.max_error_over_length <= validate::END_MOMENT_TOLERANCE,
        "{shell:?}"
    );
    assert!(
        beam.max_error_over_length <= validate::END_MOMENT_EB_TOLERANCE,
        "{beam:?}"
    );
}

/// The strip of `spec` on `mesh` (its `left` nodes clamped, its `right` edge loaded), solved
/// to the full load; the mean tip displacement at load factor 1.
fn solve_strip(spec: &CantileverSpec, mesh: Mesh) -> Result<Vector3<f64>, SolveError> {
    let (mut model, loads, tip) = cantilever::build_on(spec, mesh)?;
    solve_static(&mut model, &loads, spec.steps, &spec.newton, &mut |_, _| {})?;
    Ok(model.mean_displacement(&tip))
}

/// Moves node `p` towards the midpoint M of the opposite edge of its first triangle, to
/// M + ε (p − M): that triangle becomes a sliver of height ε times its old one (the node stays
/// inside its star, so no triangle turns over). Returns the largest aspect ratio
/// ℓ²/(2A) of the mesh.
fn make_sliver(mesh: &mut Mesh, p: usize, eps: f64) -> f64 {
    let t = *mesh
        .triangles
        .iter()
        .find(|t| t.contains(&p))
        .expect("node in a triangle");
    let k = t.iter().position(|&n| n == p).expect("corner");
    let (q, r) = (t[(k + 1) % 3], t[(k + 2) % 3]);
    let m = (mesh.nodes[q] + mesh.nodes[r]) / 2.0;
    mesh.nodes[p] = m + (mesh.nodes[p] - m) * eps;
    (0..mesh.triangles.len())
        .map(|e| {
            let t = mesh.triangles[e];
            let longest = (0..3)
                .map(|k| (mesh.nodes[t[(k + 1) % 3]] - mesh.nodes[t[k]]).norm_squared())
                .fold(0.0, f64::max);
            longest / (2.0 * mesh.triangle_area(e))
        })
        .fold(0.0, f64::max)
}

/// The end-shear strip of `presets/cantilever-end-shear.toml` (64 × 2 cells, P L²/EI = 4) in
/// 10 steps, with a sliver of height `eps` at the middle row's node 32 (x = 5 mm).
fn end_shear_with_sliver(eps: f64) -> (CantileverSpec, Mesh, f64) {
    let spec = validate::preset_spec(validate::END_SHEAR_PRESET, &["steps=10"]).unwrap();
    let mut mesh = cantilever::strip_mesh(&spec);
    let aspect = make_sliver(&mut mesh, (spec.nx + 1) + spec.nx / 2, eps);
    (spec, mesh, aspect)
}

#[test]
fn hard_case_8_sliver_triangles() {
    // shell: one sliver of aspect ratio 3.5e3 in the end-shear strip
    let (spec, mesh, aspect) = end_shear_with_sliver(1e-3);
    assert!((3e3..4e3).contains(&aspect), "aspect {aspect}");
    let tip = solve_strip(&spec, mesh).unwrap();
    let elastica = reference::elastica_tip_load(validate::shear_load_parameter(&spec));
    let w_error = (tip.z / spec.length / elastica.w_over_l - 1.0).abs();
    let u_error = (-tip.x / spec.length / elastica.minus_u_over_l - 1.0).abs();
    assert!(
        w_error <= validate::ELASTICA_TOLERANCE && u_error <= validate::ELASTICA_TOLERANCE,
        "w {w_error:e}, u {u_error:e}"
    );

    // fluid: the sphere-drag benchmark (icosphere, 1280 triangles) with a sliver of aspect
    // ratio 1e6 against Stokes' law (0.14% without it)
    let (a, u, mu) = (0.1, 0.5, 2.0);
    let mut sphere = Mesh::icosphere(Vector3::zeros(), a, 3);
    let aspect = make_sliver(&mut sphere, 100, 1e-6);
    assert!(aspect > 1e6, "aspect {aspect}");
    let scene = ResistanceScene {
        viscosity: mu,
        bodies: vec![Body {
            name: "sphere".into(),
            mesh: sphere,
            motion: Motion::Rigid {
                velocity: Vector3::new(u, 0.0, 0.0),
                angular_velocity: Vector3::zeros(),
                center: Vector3::zeros(),
            },
        }],
        options: BemOptions::default(),
    };
    let f = scene.solve().unwrap().bodies[0].force;
    let stokes = reference::stokes_drag(mu, a, u);
    assert!(
        (-f[0] / stokes - 1.0).abs() <= 2e-3,
        "F_x = {} vs {stokes}",
        f[0]
    );
    assert!(f[1].abs().max(f[2].abs()) <= 1e-4 * f[0].abs(), "{f:?}");
}

/// Regression: a shell on a mesh with an extreme sliver (aspect ratio 3.5e6) failed in Newton
/// at the first load increment ("Newton did not converge at load factor 0.000110 …, last
/// residual 9.2e3": the first correction flips the sliver across its long edge) without a
/// word about the mesh. It is now refused when the model is built, naming the triangle.
#[test]
fn sliver_triangle_failed_newton_without_naming_the_triangle() {
    let (spec, mesh, aspect) = end_shear_with_sliver(1e-6);
    assert!(aspect > 1e6, "aspect {aspect}");
    let err = solve_strip(&spec, mesh).unwrap_err().to_string();
    let expected = "invalid model: triangle 63 (nodes [32, 97, 96]) is a sliver: its longest edge \
                    is 3.513e6 times its height, more than the 1e4 a shell can be solved on; \
                    remesh or move its nodes";
    assert_eq!(err, expected);
}

/// The tip rotation of a uniformly curved arc of `length` from its tip displacement: the
/// chord of an arc through θ makes the angle θ/2 with the tangent at the root.
fn arc_angle(length: f64, tip: [f64; 3]) -> f64 {
    let half = tip[2].atan2(length + tip[0]);
    2.0 * if half < 0.0 {
        half + std::f64::consts::PI
    } else {
        half
    }
}

#[test]
fn hard_case_9_nearly_incompressible_shell() {
    // the preset as shipped: the one-cell-wide strip folds (see the table above)
    let nu = "material.poisson_ratio=0.4999";
    let spec = validate::preset_spec(validate::END_MOMENT_PRESET, &["steps=20", nu]).unwrap();
    match cantilever::run(&spec, &mut |_| {}) {
        Err(e @ SolveError::StepTooSmall { load_factor, .. }) => {
            assert!((0.39..0.41).contains(&load_factor), "{e}");
            assert!(
                e.to_string()
                    .starts_with("Newton did not converge at load factor 0.39"),
                "{e}"
            );
        }
        other => panic!(
            "expected the fold near 0.397, got {:?}",
            other.map(|r| r.tip)
        ),
    }

    // 64 × 8 cells, mirror-symmetric across the width: the bending stiffness rises with the
    // curvature as the anticlastic curvature −νκ is suppressed (Searle's parameter b²κ/h
    // reaches 5.2), from EI towards EI/(1 − ν²) = 1.33 EI
    let cells = ["steps=10", nu, "mesh.nx=64", "mesh.ny=8"];
    let spec = validate::preset_spec(validate::END_MOMENT_PRESET, &cells).unwrap();
    let run = cantilever::run(&spec, &mut |_| {}).unwrap();
    assert_eq!(run.load_factors.len(), 10);
    let ei = validate::bending_stiffness(&spec);
    for (&lambda, &tip) in run.load_factors.iter().zip(&run.tip) {
        assert!(tip.iter().all(|v| v.is_finite()), "λ = {lambda}: {tip:?}");
        let m_over_ei = lambda * spec.magnitude / ei;
        let shell = m_over_ei * spec.length / arc_angle(spec.length, tip);
        // the curvature κ of M = EI r(κ) κ, by fixed point (r varies slowly)
        let mut kappa = m_over_ei;
        for _ in 0..100 {
            let r = reference::anticlastic_stiffness_ratio(
                spec.poisson_ratio,
                spec.thickness,
                spec.width,
                kappa,
            );
            kappa = m_over_ei / r;
        }
        let theory = m_over_ei / kappa;
        // the clamp suppresses the anticlastic curvature near the root: a stiffer stretch of
        // about half the width, +1.6% at L = 12 (+0.8% at L = 24)
        let excess = shell / theory - 1.0;
        assert!(
            (0.0..=0.025).contains(&excess),
            "λ = {lambda}: stiffness {shell} vs {theory}"
        );
    }
}

// ---------------------------------------------------------------------------------------------
// Fluid (case 7)
// ---------------------------------------------------------------------------------------------

#[test]
fn hard_case_7_sphere_two_percent_of_its_radius_from_a_wall() {
    let h = 1.02;
    // the benchmark's meshes with the wall's central cells at the gap's size (0.02a) and the
    // sphere's pole cells at 0.15 of the icosphere's
    let mesh = NearWallMesh {
        wall_ratio: 0.025,
        sphere_ratio: 0.15,
        ..drag::NEAR_WALL_MESH
    };
    let r = drag::sphere_near_wall(h, mesh, BemOptions::default()).unwrap();
    // f_star = −F_x / (6πμaU): positive when the drag opposes the motion
    assert!(r.f_star.is_finite() && r.f_star > 0.0, "F* = {}", r.f_star);
    assert!(r.f_star > reference::goldman_cox_brenner(1.04534).unwrap());
    let asymptote = reference::goldman_cox_brenner_lubrication(h);
    let deviation = r.f_star / asymptote - 1.0;
    assert!(
        (-0.005..=0.02).contains(&deviation),
        "F* = {} vs the asymptote {asymptote}",
        r.f_star
    );
}

// ---------------------------------------------------------------------------------------------
// Presets (case 10)
// ---------------------------------------------------------------------------------------------

/// The message of the innermost error of the chain (the one naming the field).
fn innermost(e: &dyn std::error::Error) -> String {
    let mut e = e;
    while let Some(source) = e.source() {
        e = source;
    }
    e.to_string()
}

#[test]
fn hard_case_10_bad_presets_name_the_field() {
    let cases = [
        (
            "swimmer-zero-thickness",
            "'geometry.thickness' must be in (0, 10000] mm, got 0.0",
        ),
        (
            "zero-thickness",
            "'geometry.thickness' must be > 0 mm, got 0.0",
        ),
        (
            "swimmer-magnetic-start-past-tip",
            "'geometry.magnetic_start' must be in [0, arm_elastic_length] = [0, 9] mm, so that \
             the magnetic segment [start, start + 1] lies within the arm, got 9.5",
        ),
        (
            "swimmer-whole-arm-magnetic-start",
            "'geometry.magnetic_start' must be in [0, arm_elastic_length] = [0, 0] mm, so that \
             the magnetic segment [start, start + 1] lies within the arm, got 0.5",
        ),
        (
            "swimmer-negative-elastic-length",
            "'geometry.arm_elastic_length' must be in [0, 10000] mm, got -2.0",
        ),
        (
            "swimmer-unknown-key",
            "in 'geometry': unknown field `arm_lenght`, expected one of `arm_elastic_length`, \
             `arm_magnetic_length`, `arm_width`, `middle_length`, `middle_width`, `thickness`, \
             `arm_divisions_width`, `arm_divisions_length`, `middle_divisions_width`, \
             `middle_divisions_length`, `hinge_plus`, `hinge_minus`, `hinge_offset`, \
             `magnetic_start`, `mesh_pattern`, `edge_grading`, `side_grading`",
        ),
        (
            "swimmer-unknown-protocol-key",
            "in 'protocol': unknown field `omega`, expected one of `field`, `t_p1`, `t_final`, \
             `period`, `alpha_rot`",
        ),
    ];
    for (name, expected) in cases {
        let path: PathBuf = Path::new(ROOT).join(format!("tests/bad-presets/{name}.toml"));
        let err = Preset::load(&path).expect_err(name);
        assert!(
            err.to_string().contains(&path.display().to_string()),
            "{name}: {err}"
        );
        assert_eq!(innermost(&err), expected, "{name}");
    }
}
