//! Magnetic body couples (paper §2.3) against the magnetoelastic elastica, a semi-analytic
//! solution derived and solved independently of the shell code
//! (`magswim::study::reference::magnetic_strip_tip_angle`: Euler–Bernoulli rod with the couple
//! m_r A b sin(ψ − φ) per length, the model of Lum et al. 2016 and Zhao et al. 2019, solved by
//! shooting). Run with `cargo test --release`.

use magswim::study::magnetic_strip::{run, MagneticStripSpec, CASES, TIP_ANGLE_TOLERANCE};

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
