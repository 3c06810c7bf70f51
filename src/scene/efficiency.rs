//! The swimmer's hydrodynamic efficiency (Lighthill 1952; Purcell 1977, "Life at low Reynolds
//! number"): the power needed to tow the swimmer's time-averaged shape rigidly at its
//! swimming velocity V, divided by the mean power the swimmer spends on the fluid,
//!
//!   η = P_tow / P̄,   P̄ = (1/τ) ∫ ∫ t·u dA dt over the fitted periods,
//!   P_tow = F_tow · V for the mean shape towed at V (a resistance problem, Eq. 31).
//!
//! Both come from the BEM the run already has: the step's power is the discrete ∫ t·u dA of
//! its fluid force and Eq. 43's velocity ([`crate::solver::coupled::fluid_power`]); the mean
//! shape is the nodes' mean position relative to the tracked point over the same periods.
//! Sums run over whole periods only (from the first fitted periodic point to the last one
//! reached), where the sum of a periodic quantity's step-end values times Δt is the
//! trapezoid rule.

use super::swimmer::SwimmerSpec;
use crate::mesh::Mesh;
use crate::shell::ShellModel;
use crate::solver::coupled::{towing_power, Fluid, TimeStepReport};
use crate::stokes::StokesError;
use nalgebra::Vector3;

/// What [`PowerMeter`] measured.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Efficiency {
    /// The stroke amplitude (mm): half the diagonal of the box the arm tip's path spans in
    /// the y–z plane relative to the tracked point over the fitted periods (a folded arm
    /// swings its tip mostly along y, an open one along z); the tip is the node farthest
    /// along the arm (largest y in the undeformed shape).
    pub stroke_mm: f64,
    /// P̄ (N·mm/s).
    pub swimming_power: f64,
    /// P_tow (N·mm/s).
    pub towing_power: f64,
    /// η = P_tow / P̄.
    pub efficiency: f64,
}

/// Running sums over the fitted window.
#[derive(Clone, Debug, Default)]
struct Sums {
    time: f64,
    work: f64,
    /// Σ Δt (x_k − x_tracked) per node.
    shape: Vec<Vector3<f64>>,
}

/// Watches a run's steps and measures its efficiency once it has passed two periodic points
/// after the skipped periods.
pub struct PowerMeter {
    times: Vec<f64>,
    next: usize,
    sums: Sums,
    /// Whether the first periodic point is reached (the sums start there), and the sums at
    /// the latest one reached after it.
    started: bool,
    last: Option<Sums>,
    triangles: Vec<[usize; 3]>,
    mirror: bool,
    /// The tip node, and the box its (y, z) relative to the tracked point spans (mm): the
    /// lower and the upper corner.
    tip: usize,
    stroke: ([f64; 2], [f64; 2]),
    /// The box at the latest periodic point.
    last_stroke: ([f64; 2], [f64; 2]),
}

impl PowerMeter {
    pub fn new(spec: &SwimmerSpec) -> PowerMeter {
        PowerMeter {
            times: spec.protocol.periodic_times(spec.time.skip_periods),
            next: 0,
            sums: Sums::default(),
            started: false,
            last: None,
            triangles: Vec::new(),
            mirror: false,
            tip: 0,
            stroke: ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]),
            last_stroke: ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]),
        }
    }

    /// Takes one converged step and the model at its end.
    pub fn step(&mut self, r: &TimeStepReport, model: &ShellModel) {
        let Some(&start) = self.times.first() else {
            return;
        };
        let eps = 1e-9 * r.time.abs().max(1.0);
        if self.started && r.time > start + eps {
            // the frame moves with the tracked point in y and z only: plane nodes of a mirror
            // half keep x = 0 exactly, as the mirrored fluid needs
            let tracked = Vector3::new(0.0, r.tracked[1], r.tracked[2]);
            let s = &mut self.sums;
            if s.shape.len() != model.x.len() {
                s.shape = vec![Vector3::zeros(); model.x.len()];
            }
            let tip = model.x[self.tip];
            let rel = [tip.y - r.tracked[1], tip.z - r.tracked[2]];
            for (k, v) in rel.into_iter().enumerate() {
                self.stroke.0[k] = self.stroke.0[k].min(v);
                self.stroke.1[k] = self.stroke.1[k].max(v);
            }
            s.time += r.dt;
            s.work += r.fluid_power * r.dt;
            for (sum, x) in s.shape.iter_mut().zip(&model.x) {
                *sum += r.dt * (x - tracked);
            }
        }
        while self
            .times
            .get(self.next)
            .is_some_and(|&t| t <= r.time + eps)
        {
            self.next += 1;
            if !self.started {
                self.started = true;
                self.triangles = model.mesh.triangles.clone();
                self.mirror = model.is_mirror_half();
                // along the arm in the flat reference shape: a folded arm's tip is no longer
                // the node of largest y
                let reference = &model.mesh.nodes;
                self.tip = (0..reference.len())
                    .max_by(|&a, &b| reference[a].y.total_cmp(&reference[b].y))
                    .unwrap_or(0);
            } else {
                self.last = Some(self.sums.clone());
                self.last_stroke = self.stroke;
            }
        }
    }

    /// The efficiency at swimming velocity `velocity` (mm/s along z); `None` before two
    /// periodic points, or when the swimmer does not move or spends no power.
    pub fn finish(&self, velocity: f64, fluid: &Fluid) -> Result<Option<Efficiency>, StokesError> {
        let Some(last) = &self.last else {
            return Ok(None);
        };
        let span = last.time;
        let power = last.work / span;
        if !(span > 0.0 && power > 0.0 && velocity != 0.0) {
            return Ok(None);
        }
        let mean = Mesh {
            nodes: last.shape.iter().map(|x| x / span).collect(),
            triangles: self.triangles.clone(),
            ..Default::default()
        };
        let tow = towing_power(&mean, Vector3::new(0.0, 0.0, velocity), fluid, self.mirror)?;
        Ok(Some(Efficiency {
            stroke_mm: {
                let (lo, hi) = self.last_stroke;
                0.5 * (hi[0] - lo[0]).hypot(hi[1] - lo[1])
            },
            swimming_power: power,
            towing_power: tow,
            efficiency: tow / power,
        }))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::swimmer::{build, ProtocolKind};
    use std::f64::consts::TAU;

    #[test]
    fn the_mean_power_spans_whole_fitted_periods_only() {
        // steps of T/8 with power 1 + sin(2π t'/T) after phase I (t' from its end), a large
        // power in the skipped periods and a partial period at the end: the mean over the
        // whole fitted periods is exactly 1 (sampled at 8 points a period, the sine sums to
        // zero), and the shape still rests, so its mean is the flat swimmer
        let spec = crate::scene::swimmer::SwimmerSpec::recommended(ProtocolKind::A);
        let (model, tracked, _) = build(&spec).unwrap();
        let (_, period, _) = spec.oscillation().unwrap();
        let t_p1 = spec.protocol.phases[0].duration();
        let skip = spec.time.skip_periods as f64;
        let mut meter = PowerMeter::new(&spec);
        let dt = period / 8.0;
        let x = model.x[tracked];
        for k in 1..=(8 * (spec.time.skip_periods + 3) + 5) {
            let t = t_p1 + k as f64 * dt;
            let phase = (t - t_p1) / period;
            let r = TimeStepReport {
                time: t,
                dt,
                tracked: [x.x, x.y, x.z],
                fluid_power: if phase <= skip + 1e-9 {
                    50.0
                } else if phase > skip + 3.0 + 1e-9 {
                    -7.0
                } else {
                    1.0 + (TAU * phase).sin()
                },
                ..TimeStepReport::default()
            };
            meter.step(&r, &model);
        }
        let fluid = spec.fluid();
        let e = meter.finish(-5.0, &fluid).unwrap().unwrap();
        assert!(
            (e.swimming_power - 1.0).abs() < 1e-12,
            "{}",
            e.swimming_power
        );
        let flat: Vec<Vector3<f64>> = model
            .x
            .iter()
            .map(|p| p - Vector3::new(0.0, x.y, x.z))
            .collect();
        let surface = Mesh {
            nodes: flat,
            triangles: model.mesh.triangles.clone(),
            ..Default::default()
        };
        let tow = towing_power(
            &surface,
            Vector3::new(0.0, 0.0, -5.0),
            &fluid,
            model.is_mirror_half(),
        )
        .unwrap();
        assert!(
            (e.towing_power - tow).abs() < 1e-9 * tow,
            "{} vs {tow}",
            e.towing_power
        );
        assert!((e.efficiency - tow).abs() < 1e-9 * tow);
        assert_eq!(e.stroke_mm, 0.0, "the shape did not move");
        // before two fitted points there is nothing to report
        let early = PowerMeter::new(&spec);
        assert_eq!(early.finish(-5.0, &fluid).unwrap(), None);
    }
}
