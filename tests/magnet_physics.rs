//! Magnetic body couples (paper §2.3) against the magnetoelastic elastica, a semi-analytic
//! solution derived and solved independently of the shell code
//! (`magswim::reference::magnetic_strip_tip_angle`: Euler–Bernoulli rod with the couple
//! m_r A b sin(ψ − φ) per length, the model of Lum et al. 2016 and Zhao et al. 2019, solved by
//! shooting). Run with `cargo test --release`.

use magswim::scene::magnetic_strip::{run, MagneticStripSpec, CASES, TIP_ANGLE_TOLERANCE};

#[test]
fn magnetized_strip_tip_angle_matches_the_elastica() {
    for &(lambda, fraction, psi) in &CASES {
        let r = run(&MagneticStripSpec::paper_like(lambda, fraction, psi)).unwrap();
        assert!(
            r.rel_error <= TIP_ANGLE_TOLERANCE,
            "λ = {lambda}, fraction {fraction}, ψ = {psi}: tip {} vs {} ({:.2e})",
            r.tip_angle,
            r.reference,
            r.rel_error
        );
        // the tip turns towards the field but not past it
        assert!(r.tip_angle > 0.0 && r.tip_angle < psi);
    }
}

/// Reversing the field bends the strip the other way by the same angle (the couple is odd in
/// b), and no field leaves it flat.
#[test]
fn magnetized_strip_is_odd_in_the_field() {
    let up = run(&MagneticStripSpec::paper_like(
        5.0,
        1.0,
        std::f64::consts::FRAC_PI_2,
    ))
    .unwrap();
    let down = run(&MagneticStripSpec::paper_like(
        5.0,
        1.0,
        -std::f64::consts::FRAC_PI_2,
    ));
    let down = down.unwrap();
    assert!(
        (up.tip_angle + down.tip_angle).abs() < 1e-9,
        "{} {}",
        up.tip_angle,
        down.tip_angle
    );
    let flat = run(&MagneticStripSpec::paper_like(0.0, 1.0, 1.0)).unwrap();
    assert!(flat.tip_angle.abs() < 1e-12);
}

/// Newton converges quadratically also when the field has a component along the directors
/// (q·Vn ≠ 0): the couple's tangent carries the rotation terms of the director chart
/// (without them this case needs 152 iterations instead of 57 and converges linearly).
#[test]
fn newton_is_quadratic_with_an_oblique_field() {
    use magswim::shell::loads::LoadCase;
    use magswim::solver::{solve_static, NewtonOptions};
    use nalgebra::Vector3;
    // the whole strip magnetized (fraction 1), 40 cells
    let mut spec = MagneticStripSpec::paper_like(5.0, 1.0, 1.0);
    spec.nx = 40;
    let mut model = magswim::scene::magnetic_strip::build(&spec).unwrap();
    let loads = LoadCase {
        field: Vector3::new(0.3, 0.6, 0.7).normalize() * spec.field_strength(),
        ..LoadCase::default()
    };
    let run = solve_static(
        &mut model,
        &loads,
        10,
        &NewtonOptions::default(),
        &mut |_, _| {},
    )
    .unwrap();
    // measured: 57 iterations over the 10 steps with the rotation terms, 152 without
    let iterations: usize = run.reports.iter().map(|r| r.iterations).sum();
    assert!(iterations <= 80, "{iterations} Newton iterations");
    // and each step ends quadratically: some iteration cuts the residual by 1e3 or more
    // (measured 0.04 → 9.7e-6 → 1.7e-9 in the last step; linear convergence here is ~0.15)
    for history in &run.residual_history {
        let fast = history.windows(2).any(|w| w[1] <= 1e-3 * w[0]);
        assert!(fast, "{history:?}");
    }
}
