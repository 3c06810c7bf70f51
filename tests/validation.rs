//! The validation suite as a test: every case of `magswim validate` must pass its tolerance.
//!
//! References (see `magswim::reference`): Sze, Liu & Lo (2004) §3.1 table and the
//! inextensible elastica (Mattiasson 1981) for the end shear; the closed-form roll-up of the
//! shell model and the Euler–Bernoulli roll-up (paper Eqs. 46–47) for the end moment; Stokes'
//! law for the sphere drag, Goldman, Cox & Brenner (1967) for the sphere near a wall and the
//! thin disk's closed form (Lamb 1932 §339; Happel & Brenner 1965 §4.26).

use magswim::campaign::validate;

#[test]
fn every_validation_case_passes() {
    let results = validate::run(false);
    assert!(
        results.len() >= 30,
        "the suite lost cases: {}",
        results.len()
    );
    let failed: Vec<String> = results
        .iter()
        .filter(|r| !r.pass)
        .map(|r| {
            format!(
                "{} / {}: {:.3e} > {:.1e}",
                r.case, r.quantity, r.rel_error, r.tolerance
            )
        })
        .collect();
    assert!(failed.is_empty(), "failed validation cases: {failed:#?}");
}
