//! Field protocols (Eqs. 39–41): the uniform external field b(t) as a sequence of phases.
//!
//! The field is in N/(mm·A) (so that `m_r m × b`, with m_r in A/mm, is a couple per unit
//! volume in N/mm²), times in s. Phases run back to back from t = 0; after the last one its
//! final field holds.
//!
//! The paper's loading protocol A (§3, Table 1) is a ramp to b(0, 0, −1) over t_p1 (phase I)
//! followed by an oscillation of the field direction in the y–z plane about −z (phase II,
//! Eqs. 39–41); protocol B is the same mirrored in z ([`Protocol::paper_protocol_b`]).

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};
use std::f64::consts::{FRAC_PI_2, PI};

/// One phase of a field protocol; `kind = "ramp" | "hold" | "oscillation"` in a preset.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum Phase {
    /// The field vector moves linearly from `from` to `to` over `duration`.
    Ramp {
        /// Duration (s, > 0).
        duration: f64,
        /// Field at the start of the phase (N/(mm·A)).
        from: [f64; 3],
        /// Field at its end (N/(mm·A)).
        to: [f64; 3],
    },
    /// A constant field.
    Hold {
        /// Duration (s, > 0).
        duration: f64,
        /// The field (N/(mm·A)).
        field: [f64; 3],
    },
    /// A field of constant intensity whose direction swings in the y–z plane (Eqs. 39–41):
    /// `b = amplitude (0, cos θ, −sin θ)`, `θ(τ) = mean_angle + angle_amplitude
    /// sin(2π τ / period)`, τ the time since the phase began. Protocol A's phase II is
    /// mean_angle = π/2 (the field along −z) and angle_amplitude = α_rot. With `mirror_z`
    /// the z component changes sign: `b = amplitude (0, cos θ, sin θ)` (protocol B).
    Oscillation {
        /// Duration (s, > 0).
        duration: f64,
        /// Field intensity b (N/(mm·A)).
        amplitude: f64,
        /// Mean angle of the field direction from +y towards −z (rad).
        mean_angle: f64,
        /// Amplitude of the angular swing, α_rot (rad).
        angle_amplitude: f64,
        /// Period T of the swing (s, > 0).
        period: f64,
        /// Mirror the field in z (default false).
        #[serde(default)]
        mirror_z: bool,
    },
    /// A field of constant intensity turning in the y–z plane at a constant rate, one turn
    /// per period: `b = amplitude (0, cos θ, −sin θ)`, `θ(τ) = start_angle + 2π τ / period`
    /// (from +y towards −z; start_angle = π/2 starts along −z, where protocol A's ramp
    /// ends). The rotating field that drives most magnetic micro-swimmers. With `mirror_z`
    /// the z component changes sign.
    Rotation {
        /// Duration (s, > 0).
        duration: f64,
        /// Field intensity b (N/(mm·A)).
        amplitude: f64,
        /// Angle of the field direction at the start, from +y towards −z (rad).
        start_angle: f64,
        /// Period T of one turn (s, > 0).
        period: f64,
        /// Mirror the field in z (default false).
        #[serde(default)]
        mirror_z: bool,
    },
}

impl Phase {
    /// Duration of the phase (s).
    pub fn duration(&self) -> f64 {
        match *self {
            Phase::Ramp { duration, .. }
            | Phase::Hold { duration, .. }
            | Phase::Oscillation { duration, .. }
            | Phase::Rotation { duration, .. } => duration,
        }
    }

    /// The field at time `tau` (s) since the phase began (N/(mm·A)). Not clamped: `tau`
    /// outside [0, duration] extrapolates the phase's formula.
    pub fn field_at(&self, tau: f64) -> Vector3<f64> {
        match *self {
            Phase::Ramp { duration, from, to } => {
                let s = tau / duration;
                // exact at both ends: from at s = 0, to at s = 1
                Vector3::from(from) * (1.0 - s) + Vector3::from(to) * s
            }
            Phase::Hold { field, .. } => Vector3::from(field),
            Phase::Oscillation {
                amplitude,
                mean_angle,
                angle_amplitude,
                period,
                mirror_z,
                ..
            } => {
                let theta = mean_angle + angle_amplitude * (2.0 * PI * tau / period).sin();
                in_yz_plane(amplitude, theta, mirror_z)
            }
            Phase::Rotation {
                amplitude,
                start_angle,
                period,
                mirror_z,
                ..
            } => in_yz_plane(amplitude, start_angle + 2.0 * PI * tau / period, mirror_z),
        }
    }

    /// Whether the field stays in the y–z plane throughout the phase (no x component):
    /// then it is mirror symmetric about x = 0 like the paper's swimmer.
    pub fn in_yz_plane(&self) -> bool {
        match *self {
            Phase::Ramp { from, to, .. } => from[0] == 0.0 && to[0] == 0.0,
            Phase::Hold { field, .. } => field[0] == 0.0,
            Phase::Oscillation { .. } | Phase::Rotation { .. } => true,
        }
    }

    /// The period T (s) of a periodic phase (an oscillation), `None` for ramps and holds.
    /// Everything periodic follows from it: the time step (`steps_per_period` per T), the
    /// periodic predictor, the periodic points of the velocity fit (paper Fig. 7) and the
    /// frequency sweeps.
    pub fn period(&self) -> Option<f64> {
        match *self {
            Phase::Oscillation { period, .. } | Phase::Rotation { period, .. } => Some(period),
            Phase::Ramp { .. } | Phase::Hold { .. } => None,
        }
    }

    /// Whether the phase repeats with a period.
    pub fn is_periodic(&self) -> bool {
        self.period().is_some()
    }

    /// Gives a periodic phase the period `new` (s), its duration unchanged; `false` (and no
    /// change) for a phase that has none.
    pub fn set_period(&mut self, new: f64) -> bool {
        match self {
            Phase::Oscillation { period, .. } | Phase::Rotation { period, .. } => {
                *period = new;
                true
            }
            Phase::Ramp { .. } | Phase::Hold { .. } => false,
        }
    }

    /// What the dimensionless numbers (Eq. 42) read of a periodic phase: its field intensity
    /// b, period T and swing amplitude α_rot.
    pub fn swing(&self) -> Option<Swing> {
        match *self {
            Phase::Oscillation {
                amplitude,
                angle_amplitude,
                period,
                ..
            } => Some(Swing {
                intensity: amplitude,
                period,
                angle_amplitude,
            }),
            // a field turning through every direction pulls with its full strength:
            // sin α_rot = 1 in M_n
            Phase::Rotation {
                amplitude, period, ..
            } => Some(Swing {
                intensity: amplitude,
                period,
                angle_amplitude: FRAC_PI_2,
            }),
            Phase::Ramp { .. } | Phase::Hold { .. } => None,
        }
    }

    /// Shortens the phase to `duration` (s) without changing its field history: a ramp keeps
    /// its rate and ends at the field it had reached.
    pub fn set_duration(&mut self, new: f64) {
        let end = self.field_at(new);
        match self {
            Phase::Ramp { duration, to, .. } => {
                *duration = new;
                *to = [end.x, end.y, end.z];
            }
            Phase::Hold { duration, .. }
            | Phase::Oscillation { duration, .. }
            | Phase::Rotation { duration, .. } => *duration = new,
        }
    }

    /// The phase with its field mirrored in z (b_z → −b_z at every time).
    pub fn mirrored_z(&self) -> Phase {
        let flip = |v: [f64; 3]| [v[0], v[1], -v[2]];
        match self.clone() {
            Phase::Ramp { duration, from, to } => Phase::Ramp {
                duration,
                from: flip(from),
                to: flip(to),
            },
            Phase::Hold { duration, field } => Phase::Hold {
                duration,
                field: flip(field),
            },
            Phase::Oscillation {
                duration,
                amplitude,
                mean_angle,
                angle_amplitude,
                period,
                mirror_z,
            } => Phase::Oscillation {
                duration,
                amplitude,
                mean_angle,
                angle_amplitude,
                period,
                mirror_z: !mirror_z,
            },
            Phase::Rotation {
                duration,
                amplitude,
                start_angle,
                period,
                mirror_z,
            } => Phase::Rotation {
                duration,
                amplitude,
                start_angle,
                period,
                mirror_z: !mirror_z,
            },
        }
    }
}

/// `amplitude (0, cos θ, ∓sin θ)`: a field of that intensity in the y–z plane at angle θ
/// from +y towards −z (towards +z when mirrored).
fn in_yz_plane(amplitude: f64, theta: f64, mirror_z: bool) -> Vector3<f64> {
    let z = if mirror_z { theta.sin() } else { -theta.sin() };
    Vector3::new(0.0, amplitude * theta.cos(), amplitude * z)
}

/// The field intensity, period and swing amplitude of a periodic phase (Eq. 42's b, T and
/// α_rot).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Swing {
    /// Field intensity b (N/(mm·A)).
    pub intensity: f64,
    /// Period T (s).
    pub period: f64,
    /// Amplitude of the field direction's swing α_rot (rad).
    pub angle_amplitude: f64,
}

/// A field protocol: phases run back to back from t = 0.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Protocol {
    /// The phases, in order; at least one.
    pub phases: Vec<Phase>,
}

/// A phase's number as validation sees it: its key, value, allowed range in words, and
/// whether it must also be > 0.
type Scalar = (&'static str, f64, &'static str, bool);

/// An invalid protocol: the message names the field (`phases.<i>.<field>`) and its range.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ProtocolError {
    #[error("'phases' must hold at least one phase, got none")]
    Empty,
    #[error("'{key}' must be {allowed}, got {got}")]
    Invalid {
        key: String,
        allowed: &'static str,
        got: String,
    },
}

impl Protocol {
    /// The paper's loading protocol A (Eqs. 39–41, Table 1): phase I ramps the field from 0
    /// to `b (0, 0, −1)` over `t_p1`; phase II, to `t_final`, is
    /// `b (0, cos(π/2 + α_rot sin(2π(t − t_p1)/T)), −sin(π/2 + α_rot sin(2π(t − t_p1)/T)))`
    /// with `period` T and `alpha_rot` α_rot. `b` in N/(mm·A), times in s, α_rot in rad. Not
    /// validated here: call [`Protocol::validate`] (t_final must exceed t_p1).
    pub fn paper_protocol_a(
        b: f64,
        t_p1: f64,
        t_final: f64,
        period: f64,
        alpha_rot: f64,
    ) -> Protocol {
        Protocol {
            phases: vec![
                Phase::Ramp {
                    duration: t_p1,
                    from: [0.0; 3],
                    to: [0.0, 0.0, -b],
                },
                Phase::Oscillation {
                    duration: t_final - t_p1,
                    amplitude: b,
                    mean_angle: FRAC_PI_2,
                    angle_amplitude: alpha_rot,
                    period,
                    mirror_z: false,
                },
            ],
        }
    }

    /// The paper's loading protocol B: protocol A mirrored in z (the field ramps to +z and
    /// swings about it; the swimmer swims towards +z).
    pub fn paper_protocol_b(
        b: f64,
        t_p1: f64,
        t_final: f64,
        period: f64,
        alpha_rot: f64,
    ) -> Protocol {
        Protocol::paper_protocol_a(b, t_p1, t_final, period, alpha_rot).mirrored_z()
    }

    /// The same protocol with the field mirrored in z: b(t) → diag(1, 1, −1) b(t), exactly.
    pub fn mirrored_z(&self) -> Protocol {
        Protocol {
            phases: self.phases.iter().map(Phase::mirrored_z).collect(),
        }
    }

    /// Total duration (s).
    pub fn duration(&self) -> f64 {
        self.phases.iter().map(Phase::duration).sum()
    }

    /// The index of the first periodic phase, if any.
    pub fn first_periodic(&self) -> Option<usize> {
        self.phases.iter().position(Phase::is_periodic)
    }

    /// The first periodic phase.
    pub fn first_swing(&self) -> Option<Swing> {
        self.phases.iter().find_map(Phase::swing)
    }

    /// The phases before the first periodic one (protocol A's phase I): what runs at several
    /// frequencies share. Empty when the protocol starts periodic or has no periodic phase.
    pub fn prefix(&self) -> &[Phase] {
        &self.phases[..self.first_periodic().unwrap_or(0)]
    }

    /// The start time (s) of phase `i`.
    pub fn phase_start(&self, i: usize) -> f64 {
        self.phases[..i].iter().map(Phase::duration).sum()
    }

    /// The time (s) `n` periods into the first periodic phase, `None` without one.
    pub fn time_after_periods(&self, n: usize) -> Option<f64> {
        let i = self.first_periodic()?;
        Some(self.phase_start(i) + n as f64 * self.phases[i].period()?)
    }

    /// The protocol with every periodic phase lasting `n` of its periods; the other phases
    /// unchanged.
    pub fn with_periods(&self, n: usize) -> Protocol {
        let mut out = self.clone();
        for phase in &mut out.phases {
            if let Some(period) = phase.period() {
                phase.set_duration(n as f64 * period);
            }
        }
        out
    }

    /// The protocol with every periodic phase given the period `period` (s) (a frequency
    /// sweep's point), its duration unchanged; `None` without a periodic phase.
    pub fn with_period(&self, period: f64) -> Option<Protocol> {
        let mut out = self.clone();
        let mut found = false;
        for phase in &mut out.phases {
            found |= phase.set_period(period);
        }
        found.then_some(out)
    }

    /// The protocol cut off at `t_end` (s): phases after it dropped, the one across it
    /// shortened without changing its field history ([`Phase::set_duration`]).
    pub fn truncated(&self, t_end: f64) -> Protocol {
        let mut start = 0.0;
        let mut phases = Vec::new();
        for phase in &self.phases {
            if start >= t_end {
                break;
            }
            let mut phase = phase.clone();
            let d = phase.duration();
            if start + d > t_end {
                phase.set_duration(t_end - start);
            }
            start += d;
            phases.push(phase);
        }
        Protocol { phases }
    }

    /// The phase running at time `t` (s) and the time since it began: `(index, local time)`.
    /// Phase i covers [start_i, start_i + duration_i); a time on a boundary belongs to the
    /// later phase. Before 0 this is the first phase at local time 0, from the end on the last
    /// phase at its full duration. `None` for a protocol without phases.
    pub fn phase_at(&self, t: f64) -> Option<(usize, f64)> {
        let last = self.phases.len().checked_sub(1)?;
        if t <= 0.0 {
            return Some((0, 0.0));
        }
        let mut start = 0.0;
        for (i, phase) in self.phases.iter().enumerate() {
            let end = start + phase.duration();
            if t < end {
                return Some((i, t - start));
            }
            start = end;
        }
        Some((last, self.phases[last].duration()))
    }

    /// The field at time `t` (s from the start, N/(mm·A)); the last phase's final field holds
    /// after the end, the first phase's initial field before 0, and a protocol without phases
    /// gives zero.
    pub fn field_at(&self, t: f64) -> Vector3<f64> {
        match self.phase_at(t) {
            Some((i, tau)) => self.phases[i].field_at(tau),
            None => Vector3::zeros(),
        }
    }

    /// The periodic times of the oscillation phases, start + kT for k = `skip`, `skip` + 1,
    /// … up to the phase's end (within a relative 1e-9 of a period, so a whole number of
    /// periods ends on a point): the points through which the swimming velocity is fitted
    /// (paper Fig. 7), the first `skip` periods of each phase (its start-up) left out.
    /// Several oscillation phases contribute in order.
    pub fn periodic_times(&self, skip: usize) -> Vec<f64> {
        self.periodic_times_until(skip, f64::INFINITY)
    }

    /// [`Protocol::periodic_times`] up to `t_max` (s; within a relative 1e-9 of a period):
    /// the points a run that has reached `t_max` can fit through. The list grows one point
    /// at a time and stops at `t_max`, so a protocol of absurdly many periods costs only the
    /// points reached.
    pub fn periodic_times_until(&self, skip: usize, t_max: f64) -> Vec<f64> {
        let mut times = Vec::new();
        let mut start = 0.0;
        for phase in &self.phases {
            if let Some(period) = phase.period() {
                // k stays exact in f64 below 2^53
                let periods = (phase.duration() / period + 1e-9).floor().min(9e15);
                let mut k = skip as f64;
                while k <= periods {
                    let t = start + k * period;
                    if t > t_max + 1e-9 * period {
                        return times;
                    }
                    times.push(t);
                    k += 1.0;
                }
            }
            start += phase.duration();
        }
        times
    }

    /// Checks every phase: durations and periods finite and > 0, field components, amplitudes
    /// and angles finite. The error names the first bad value as `phases.<i>.<field>`.
    pub fn validate(&self) -> Result<(), ProtocolError> {
        if self.phases.is_empty() {
            return Err(ProtocolError::Empty);
        }
        let bad = |i: usize, field: &str, allowed: &'static str, got: f64| {
            Err(ProtocolError::Invalid {
                key: format!("phases.{i}.{field}"),
                allowed,
                got: got.to_string(),
            })
        };
        const POSITIVE: &str = "finite and > 0 (s)";
        const FIELD: &str = "finite (N/(mm·A))";
        const ANGLE: &str = "finite (rad)";
        for (i, phase) in self.phases.iter().enumerate() {
            let duration = phase.duration();
            if !(duration.is_finite() && duration > 0.0) {
                return bad(i, "duration", POSITIVE, duration);
            }
            let (vectors, scalars): (Vec<(&str, [f64; 3])>, Vec<Scalar>) = match *phase {
                Phase::Ramp { from, to, .. } => (vec![("from", from), ("to", to)], vec![]),
                Phase::Hold { field, .. } => (vec![("field", field)], vec![]),
                Phase::Oscillation {
                    amplitude,
                    mean_angle,
                    angle_amplitude,
                    period,
                    ..
                } => (
                    vec![],
                    vec![
                        ("amplitude", amplitude, FIELD, false),
                        ("mean_angle", mean_angle, ANGLE, false),
                        ("angle_amplitude", angle_amplitude, ANGLE, false),
                        ("period", period, POSITIVE, true),
                    ],
                ),
                Phase::Rotation {
                    amplitude,
                    start_angle,
                    period,
                    ..
                } => (
                    vec![],
                    vec![
                        ("amplitude", amplitude, FIELD, false),
                        ("start_angle", start_angle, ANGLE, false),
                        ("period", period, POSITIVE, true),
                    ],
                ),
            };
            for (name, x, allowed, positive) in scalars {
                if !x.is_finite() || (positive && x <= 0.0) {
                    return bad(i, name, allowed, x);
                }
            }
            for (name, v) in vectors {
                for (k, &c) in v.iter().enumerate() {
                    if !c.is_finite() {
                        return bad(i, &format!("{name}[{k}]"), FIELD, c);
                    }
                }
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::table1::TABLE1;

    const B: f64 = TABLE1.field;
    const T_P1: f64 = TABLE1.t_p1;
    const T_FINAL: f64 = TABLE1.t_final;
    const T: f64 = TABLE1.period;
    const ALPHA: f64 = TABLE1.alpha_rot;

    fn a() -> Protocol {
        Protocol::paper_protocol_a(B, T_P1, T_FINAL, T, ALPHA)
    }

    fn b() -> Protocol {
        Protocol::paper_protocol_b(B, T_P1, T_FINAL, T, ALPHA)
    }

    fn assert_near(got: Vector3<f64>, want: Vector3<f64>) {
        assert!(
            (got - want).norm() <= 1e-12 * B,
            "got {got:?}, want {want:?}"
        );
    }

    #[test]
    fn protocol_a_phase_one_ramps_to_minus_z() {
        let p = a();
        assert_eq!(p.field_at(0.0), Vector3::zeros());
        assert_near(p.field_at(0.75), Vector3::new(0.0, 0.0, -B / 2.0));
        assert_near(p.field_at(0.3), Vector3::new(0.0, 0.0, -0.2 * B));
        assert_eq!(p.phases[0].field_at(T_P1), Vector3::new(0.0, 0.0, -B));
    }

    #[test]
    fn protocol_a_phase_two_by_hand() {
        let p = a();
        let s3 = 3f64.sqrt() / 2.0;
        // quarter period: θ = π/2 + π/6 = 2π/3 → (0, cos 2π/3, −sin 2π/3) = (0, −1/2, −√3/2)
        assert_near(
            p.field_at(T_P1 + T / 4.0),
            Vector3::new(0.0, -0.5 * B, -s3 * B),
        );
        // three quarters: θ = π/2 − π/6 = π/3 → (0, 1/2, −√3/2)
        assert_near(
            p.field_at(T_P1 + 0.75 * T),
            Vector3::new(0.0, 0.5 * B, -s3 * B),
        );
        // half period and whole periods: θ = π/2 → (0, 0, −1)
        assert_near(p.field_at(T_P1 + T / 2.0), Vector3::new(0.0, 0.0, -B));
        assert_near(p.field_at(T_P1 + 7.0 * T), Vector3::new(0.0, 0.0, -B));
        // T/12: sin(π/6) = 1/2, θ = π/2 + π/12 → (0, −sin(π/12), −cos(π/12))
        let (s, c) = (PI / 12.0).sin_cos();
        assert_near(
            p.field_at(T_P1 + T / 12.0),
            Vector3::new(0.0, -s * B, -c * B),
        );
        // intensity constant throughout phase II
        for k in 0..50 {
            let t = T_P1 + k as f64 * 0.0311;
            assert!((p.field_at(t).norm() - B).abs() <= 1e-15 * B);
            assert_eq!(p.field_at(t).x, 0.0);
        }
    }

    #[test]
    fn protocol_a_is_continuous_at_t_p1() {
        let p = a();
        let end_of_ramp = p.phases[0].field_at(p.phases[0].duration());
        let start_of_swing = p.phases[1].field_at(0.0);
        assert_eq!(end_of_ramp, Vector3::new(0.0, 0.0, -B));
        // cos(π/2) rounds to 6e-17, not 0
        assert_near(start_of_swing, end_of_ramp);
        assert_eq!(p.phase_at(T_P1), Some((1, 0.0)));
        let eps = 1e-9;
        assert!((p.field_at(T_P1 - eps) - p.field_at(T_P1 + eps)).norm() < 1e-6 * B);
    }

    #[test]
    fn protocols_a_and_b_mirror_each_other_exactly() {
        let (pa, pb) = (a(), b());
        let mirror = Vector3::new(1.0, 1.0, -1.0);
        for k in 0..=400 {
            let t = -0.1 + k as f64 * 0.008_3;
            let (fa, fb) = (pa.field_at(t), pb.field_at(t));
            assert_eq!(fa, fb.component_mul(&mirror), "t = {t}");
        }
        // B ramps to +z
        assert_eq!(pb.field_at(T_P1 / 2.0), Vector3::new(0.0, 0.0, B / 2.0));
        assert_eq!(pb.mirrored_z(), pa);
        assert_eq!(pa.mirrored_z().mirrored_z(), pa);
    }

    #[test]
    fn ramp_is_linear_and_hold_constant() {
        let p = Protocol {
            phases: vec![
                Phase::Ramp {
                    duration: 2.0,
                    from: [1.0, -2.0, 0.5],
                    to: [3.0, 2.0, -0.5],
                },
                Phase::Hold {
                    duration: 1.0,
                    field: [0.1, 0.2, 0.3],
                },
            ],
        };
        assert_eq!(p.duration(), 3.0);
        let f = |t: f64| p.field_at(t);
        assert_eq!(f(0.0), Vector3::new(1.0, -2.0, 0.5));
        assert!((f(0.5) - Vector3::new(1.5, -1.0, 0.25)).norm() < 1e-15);
        for k in 0..19 {
            let t = 0.1 * k as f64;
            let second = f(t) - 2.0 * f(t + 0.05) + f(t + 0.1);
            assert!(second.norm() < 1e-14, "not linear at {t}");
        }
        assert_eq!(f(2.0), Vector3::new(0.1, 0.2, 0.3));
        assert_eq!(f(2.7), Vector3::new(0.1, 0.2, 0.3));
        // after the end the last field holds, before 0 the first
        assert_eq!(f(10.0), Vector3::new(0.1, 0.2, 0.3));
        assert_eq!(f(-1.0), Vector3::new(1.0, -2.0, 0.5));
    }

    #[test]
    fn phase_at_and_the_end() {
        let p = a();
        assert_eq!(p.duration(), T_FINAL);
        assert_eq!(p.phase_at(0.75), Some((0, 0.75)));
        assert_eq!(p.phase_at(-2.0), Some((0, 0.0)));
        assert_eq!(p.phase_at(2.0), Some((1, 0.5)));
        assert_eq!(p.phase_at(T_FINAL), Some((1, 1.5)));
        assert_eq!(p.phase_at(99.0), Some((1, 1.5)));
        assert_eq!(p.field_at(99.0), p.phases[1].field_at(1.5));
        let empty = Protocol { phases: vec![] };
        assert_eq!(empty.phase_at(1.0), None);
        assert_eq!(empty.field_at(1.0), Vector3::zeros());
    }

    #[test]
    fn table1_periodic_times() {
        let times = a().periodic_times(0);
        // (3.0 − 1.5)/0.0375 = 40 periods → 41 points
        assert_eq!(
            times.len(),
            ((T_FINAL - T_P1) / T + 1e-9).floor() as usize + 1
        );
        assert_eq!(times.len(), 41);
        assert_eq!(times[0], T_P1);
        assert!((times[40] - T_FINAL).abs() < 1e-12);
        for w in times.windows(2) {
            assert!((w[1] - w[0] - T).abs() < 1e-12);
        }
        assert_eq!(b().periodic_times(0), times);
        // a partial period at the end adds no point
        let p = Protocol::paper_protocol_a(B, T_P1, T_FINAL + 0.5 * T, T, ALPHA);
        assert_eq!(p.periodic_times(0).len(), 41);
    }

    #[test]
    fn protocol_operations_keep_the_field_history() {
        let p = a();
        assert!(p.phases[1].is_periodic() && !p.phases[0].is_periodic());
        assert_eq!(p.first_periodic(), Some(1));
        assert_eq!(p.prefix(), &p.phases[..1]);
        assert_eq!(p.phase_start(1), T_P1);
        // six periods into phase II: t_p1 + 6T
        assert_eq!(p.time_after_periods(6), Some(T_P1 + 6.0 * T));
        let six = p.with_periods(6);
        assert_eq!(six.phases[1].duration(), 6.0 * T);
        assert_eq!(six.phases[0], p.phases[0]);
        // truncation keeps b(t) wherever the cut protocol runs, a ramp cut mid-way too
        for cut in [0.7, T_P1 + 2.5 * T] {
            let short = p.truncated(cut);
            assert!((short.duration() - cut).abs() < 1e-12);
            for k in 0..50 {
                let t = cut * k as f64 / 50.0;
                assert_near(short.field_at(t), p.field_at(t));
            }
        }
        let fast = p.with_period(T / 4.0).unwrap();
        assert_eq!(fast.phases[1].period(), Some(T / 4.0));
        assert_eq!(fast.phases[1].duration(), p.phases[1].duration());
        let ramp_only = Protocol {
            phases: p.phases[..1].to_vec(),
        };
        assert_eq!(ramp_only.with_period(1.0), None);
        assert_eq!(ramp_only.time_after_periods(3), None);
        assert!(ramp_only.prefix().is_empty());
        let swing = p.first_swing().unwrap();
        assert_eq!(
            (swing.intensity, swing.period, swing.angle_amplitude),
            (B, T, ALPHA)
        );
    }

    #[test]
    fn a_rotation_turns_the_field_once_per_period_at_constant_intensity() {
        let turn = Phase::Rotation {
            duration: 2.0 * T,
            amplitude: B,
            start_angle: FRAC_PI_2,
            period: T,
            mirror_z: false,
        };
        // starts along −z, where protocol A's ramp ends; a quarter turn later along −y
        assert_near(turn.field_at(0.0), Vector3::new(0.0, 0.0, -B));
        assert_near(turn.field_at(0.25 * T), Vector3::new(0.0, -B, 0.0));
        assert_near(turn.field_at(0.5 * T), Vector3::new(0.0, 0.0, B));
        for k in 0..40 {
            let tau = k as f64 * T / 20.0;
            assert!((turn.field_at(tau).norm() - B).abs() < 1e-15 * B);
            assert_near(turn.field_at(tau + T), turn.field_at(tau));
            let m = turn.mirrored_z().field_at(tau);
            let f = turn.field_at(tau);
            assert_near(m, Vector3::new(f.x, f.y, -f.z));
        }
        assert_eq!(turn.period(), Some(T));
        assert_eq!(turn.swing().unwrap().angle_amplitude, FRAC_PI_2);
        let mut still = turn.clone();
        still.set_period(0.0);
        let bad = Protocol {
            phases: vec![still],
        };
        assert_eq!(
            message(&bad),
            "'phases.0.period' must be finite and > 0 (s), got 0"
        );
        let text = "kind = \"rotation\"\nduration = 1.0\namplitude = 1e-4\nstart_angle = 0.0\nperiod = 0.1\n";
        let read: Phase = toml::from_str(text).unwrap();
        assert_eq!(read.period(), Some(0.1));
    }

    fn message(p: &Protocol) -> String {
        p.validate().expect_err("invalid protocol").to_string()
    }

    #[test]
    fn validation_names_the_field() {
        assert!(a().validate().is_ok());
        assert_eq!(
            message(&Protocol { phases: vec![] }),
            "'phases' must hold at least one phase, got none"
        );
        // t_final before t_p1
        assert_eq!(
            message(&Protocol::paper_protocol_a(B, 1.5, 1.0, T, ALPHA)),
            "'phases.1.duration' must be finite and > 0 (s), got -0.5"
        );
        assert_eq!(
            message(&Protocol::paper_protocol_a(B, 0.0, 1.0, T, ALPHA)),
            "'phases.0.duration' must be finite and > 0 (s), got 0"
        );
        assert_eq!(
            message(&Protocol::paper_protocol_a(B, 1.5, 3.0, -T, ALPHA)),
            "'phases.1.period' must be finite and > 0 (s), got -0.0375"
        );
        assert_eq!(
            message(&Protocol::paper_protocol_a(f64::NAN, 1.5, 3.0, T, ALPHA)),
            "'phases.0.to[2]' must be finite (N/(mm·A)), got NaN"
        );
        let mut p = a();
        if let Phase::Oscillation { amplitude, .. } = &mut p.phases[1] {
            *amplitude = f64::INFINITY;
        }
        assert_eq!(
            message(&p),
            "'phases.1.amplitude' must be finite (N/(mm·A)), got inf"
        );
        let p = Protocol::paper_protocol_a(B, 1.5, 3.0, T, f64::NAN);
        assert_eq!(
            message(&p),
            "'phases.1.angle_amplitude' must be finite (rad), got NaN"
        );
        let p = Protocol {
            phases: vec![Phase::Hold {
                duration: f64::INFINITY,
                field: [0.0; 3],
            }],
        };
        assert_eq!(
            message(&p),
            "'phases.0.duration' must be finite and > 0 (s), got inf"
        );
    }

    #[test]
    fn serde_kebab_tags() {
        let text = r#"
            [[phases]]
            kind = "ramp"
            duration = 1.5
            from = [0.0, 0.0, 0.0]
            to = [0.0, 0.0, -2.65e-4]

            [[phases]]
            kind = "oscillation"
            duration = 1.5
            amplitude = 2.65e-4
            mean_angle = 1.5707963267948966
            angle_amplitude = 0.5235987755982989
            period = 0.0375
        "#;
        let p: Protocol = toml::from_str(text).unwrap();
        assert_eq!(p, a());
        let back: Protocol = toml::from_str(&toml::to_string(&b()).unwrap()).unwrap();
        assert_eq!(back, b());
        let hold = "[[phases]]\nkind = \"hold\"\nduration = 1.0\nfield = [0.0, 0.0, 1.0]\n";
        let p: Protocol = toml::from_str(hold).unwrap();
        assert_eq!(p.field_at(0.5), Vector3::z());
        let unknown = format!("{hold}colour = 3\n");
        let err = toml::from_str::<Protocol>(&unknown)
            .unwrap_err()
            .to_string();
        assert!(err.contains("colour"), "{err}");
        let bad_kind = hold.replace("hold", "spin");
        assert!(toml::from_str::<Protocol>(&bad_kind).is_err());
    }
}
