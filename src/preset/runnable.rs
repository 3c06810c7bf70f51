//! Whether a valid swimmer preset makes a sensible run, and what that run will be, with
//! each refusal put on the key that caused it.
//!
//! A preset's keys are checked one by one against their ranges ([`super::swimmer`]); their
//! consequences (the step count, the step size, Eq. 42's numbers) are the run's
//! ([`SwimmerSpec::check_runnable`]), and a refusal there names no key. Here it is given
//! the key whose value is the most extreme: the one furthest, by ratio, from Table 1's
//! value in the direction that makes the consequence worse. ω = 1e308 rad/s is then a
//! refused `protocol.period`, `protocol.t_final = 1e308` a refused `protocol.t_final`.

use super::swimmer::{ProtocolSpec, SwimmerPreset};
use super::PresetError;
use crate::scene::swimmer::{
    count, RunPlan, RunnableError, StepBudgetError, MAX_DIMENSIONLESS, MAX_SWIMMER_STEPS,
    MIN_RELATIVE_DT, RECOMMENDED_STEPS_PER_PERIOD,
};
use crate::table1::TABLE1;
use std::path::Path;

impl SwimmerPreset {
    /// [`SwimmerSpec::check_runnable`](crate::scene::swimmer::SwimmerSpec::check_runnable)
    /// of the preset's run, a refusal as the preset error of the key to blame.
    pub fn check_runnable(&self) -> Result<(), PresetError> {
        match self.to_swimmer_spec().check_runnable() {
            Ok(()) => Ok(()),
            Err(e) => Err(self.blame(&e)),
        }
    }

    /// What `magswim run` would do with the preset, without solving: the checks, the body
    /// (a Gmsh file read relative to `base_dir`) and the model built ([`RunPlan`]).
    pub fn plan(&self, base_dir: &Path) -> Result<RunPlan, PresetError> {
        self.check_runnable()?;
        let spec = self.to_swimmer_spec_in(base_dir)?;
        spec.plan()
            .map_err(|e| PresetError::Schema(format!("cannot build the run: {e}")))
    }

    /// The refusal `e` as an error on the key to blame.
    fn blame(&self, e: &RunnableError) -> PresetError {
        match e {
            RunnableError::Steps(budget) => self.blame_steps(budget),
            RunnableError::StepTooShort { dt, periodic, .. } => {
                let allowed = format!(
                    "large enough for a time step of at least {MIN_RELATIVE_DT:e} of the \
                     protocol's end"
                );
                let key = if *periodic {
                    self.oscillation_key()
                } else {
                    ("time.ramp_dt", self.time.ramp_dt, "s")
                };
                invalid(key, allowed, format!(" (Δt = {dt:e} s)"))
            }
            RunnableError::Dimensionless { name, value } => {
                let key = self.dimensionless_key(name);
                let allowed = format!(
                    "a value for which {name} (Eq. 42) is finite and at most \
                     {MAX_DIMENSIONLESS:e} (Table 1: L* = 0.1, M_n = 100, F_n = 20)"
                );
                invalid(key, allowed, format!(" ({name} = {value:e})"))
            }
        }
    }

    fn blame_steps(&self, budget: &StepBudgetError) -> PresetError {
        let planned = budget.ramp_steps + budget.periodic_steps;
        let got = format!(" (giving {} steps)", count(planned));
        if budget.ramps_dominate() {
            let allowed = format!(
                "large enough for at most {MAX_SWIMMER_STEPS} steps over the protocol \
                 (with time.steps_per_period)"
            );
            return invalid(("time.ramp_dt", self.time.ramp_dt, "s"), allowed, got);
        }
        let allowed = format!(
            "such that the oscillations take at most {MAX_SWIMMER_STEPS} steps in all \
             (periods × time.steps_per_period)"
        );
        invalid(self.oscillation_key(), allowed, got)
    }

    /// The key behind too many or too short oscillation steps: of the period (short), the
    /// oscillation's end (long) and the steps per period (many), the one furthest from
    /// Table 1's.
    fn oscillation_key(&self) -> (&'static str, f64, &'static str) {
        let spp = self.time.steps_per_period as f64;
        let steps = ("time.steps_per_period", spp, "");
        let by_steps = (spp / RECOMMENDED_STEPS_PER_PERIOD as f64).ln();
        let (ProtocolSpec::PaperA(p) | ProtocolSpec::PaperB(p)) = &self.protocol else {
            return if by_steps > 0.0 {
                steps
            } else {
                ("protocol.phases.<i>.period", f64::NAN, "s")
            };
        };
        let table_phase_two = TABLE1.t_final - TABLE1.t_p1;
        let candidates = [
            (
                ("protocol.period", p.period, "s"),
                (TABLE1.period / p.period).ln(),
            ),
            (
                ("protocol.t_final", p.t_final, "s"),
                ((p.t_final - p.t_p1) / table_phase_two).ln(),
            ),
            (steps, by_steps),
        ];
        most_extreme(&candidates)
    }

    /// The key behind an Eq. 42 number out of bounds: of its ingredients, the one whose
    /// value is furthest from Table 1's (by ratio, either way).
    fn dimensionless_key(&self, name: &str) -> (&'static str, f64, &'static str) {
        let g = &self.geometry;
        let mut candidates = vec![
            (
                "geometry.arm_elastic_length",
                g.arm_elastic_length,
                TABLE1.arm_elastic_length,
                "mm",
            ),
            (
                "geometry.arm_magnetic_length",
                g.arm_magnetic_length,
                TABLE1.arm_magnetic_length,
                "mm",
            ),
            ("geometry.arm_width", g.arm_width, TABLE1.arm_width, "mm"),
            ("geometry.thickness", g.thickness, TABLE1.thickness, "mm"),
            (
                "material.youngs_modulus",
                self.material.youngs_modulus,
                TABLE1.youngs_modulus,
                "N/mm²",
            ),
        ];
        let paper = match &self.protocol {
            ProtocolSpec::PaperA(p) | ProtocolSpec::PaperB(p) => Some(p),
            ProtocolSpec::Custom { .. } => None,
        };
        if name == "F_n" {
            candidates.push((
                "fluid.viscosity",
                self.fluid.viscosity,
                TABLE1.viscosity,
                "N·s/mm²",
            ));
            if let Some(p) = paper {
                candidates.push(("protocol.period", p.period, TABLE1.period, "s"));
            }
        } else {
            candidates.push((
                "material.remanence",
                self.material.remanence,
                TABLE1.remanence,
                "A/mm",
            ));
            if let Some(p) = paper {
                candidates.push(("protocol.field", p.field, TABLE1.field, "N/(mm·A)"));
            }
        }
        let scored: Vec<_> = candidates
            .iter()
            .map(|&(key, value, table, unit)| ((key, value, unit), (value / table).ln().abs()))
            .collect();
        most_extreme(&scored)
    }
}

/// The candidate with the largest score (a NaN score counts as the largest: an infinite or
/// zero value is the likeliest culprit).
fn most_extreme<K: Copy>(candidates: &[(K, f64)]) -> K {
    let score = |s: f64| if s.is_nan() { f64::INFINITY } else { s };
    candidates
        .iter()
        .copied()
        .fold(None, |best: Option<(K, f64)>, (k, s)| match best {
            Some((_, b)) if b >= score(s) => best,
            _ => Some((k, score(s))),
        })
        .map(|(k, _)| k)
        .expect("at least one candidate")
}

/// The preset error on `key` (its value and unit shown, then `detail`).
fn invalid((key, value, unit): (&str, f64, &str), allowed: String, detail: String) -> PresetError {
    let value = if value.is_nan() {
        String::new()
    } else if unit.is_empty() {
        format!("{value}")
    } else {
        format!("{value:e} {unit}")
    };
    PresetError::Invalid {
        key: key.to_string(),
        allowed,
        got: format!("{value}{detail}").trim().to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::preset::apply_overrides;

    fn preset(overrides: &[&str]) -> SwimmerPreset {
        let mut table: toml::Table = include_str!("../../presets/paper-protocol-a.toml")
            .parse()
            .unwrap();
        apply_overrides(&mut table, overrides).unwrap();
        SwimmerPreset::from_table(table).unwrap()
    }

    fn refusal(overrides: &[&str]) -> String {
        preset(overrides).check_runnable().unwrap_err().to_string()
    }

    #[test]
    fn the_presets_are_runnable() {
        assert!(preset(&[]).check_runnable().is_ok());
    }

    #[test]
    fn an_absurd_value_is_refused_on_its_own_key() {
        // ω = 1e308 rad/s is T = 6.3e-308 s: 1.6e307 periods of phase II
        let e = refusal(&["protocol.period=6.283e-308"]);
        assert!(
            e.starts_with(
                "'protocol.period' must be such that the oscillations take at most 1000000 steps"
            ),
            "{e}"
        );
        let e = refusal(&["protocol.t_final=1e308"]);
        assert!(e.starts_with("'protocol.t_final' must be"), "{e}");
        let e = refusal(&["time.ramp_dt=1e-9"]);
        assert!(
            e.starts_with("'time.ramp_dt' must be large enough for at most"),
            "{e}"
        );
        let e = refusal(&["material.remanence=1e300"]);
        assert!(
            e.starts_with("'material.remanence' must be a value for which M_n (Eq. 42) is finite"),
            "{e}"
        );
        let e = refusal(&["fluid.viscosity=1e300"]);
        assert!(
            e.starts_with("'fluid.viscosity' must be a value for which F_n"),
            "{e}"
        );
    }
}
