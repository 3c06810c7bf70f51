//! What a transient solve is doing inside its current time step, for a monitor on another
//! thread: a step of a heavy mesh takes seconds (the fluid matrices, then the Newton
//! iterations, Eqs. 43–45), and the explorer's status line says which part it is in rather
//! than only how long it has waited.
//!
//! The solver writes it with relaxed atomics and never reads it; a reader may see the time of
//! one step with the stage of the next, which is harmless for a status line.

use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};

/// The part of a time step under way.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Stage {
    /// No step has begun.
    Idle,
    /// Assembling and factoring the fluid's H and forming K_f = M H⁻¹/Δt (Eq. 44).
    FluidMatrices,
    /// Newton iteration `iteration` (0 the first) of the step, the relative residual of the
    /// last one whose residual is known (`None` before the first).
    Newton {
        iteration: usize,
        residual: Option<f64>,
    },
}

/// A step's activity, shared between the solver (writer) and a monitor (reader).
#[derive(Debug, Default)]
pub struct StepActivity {
    /// t_{n+1} of the step being solved (s, as f64 bits).
    time: AtomicU64,
    /// 0 idle, 1 the fluid matrices, 2 + k Newton iteration k.
    stage: AtomicUsize,
    /// The last relative residual (f64 bits; NaN when none yet).
    residual: AtomicU64,
}

impl StepActivity {
    /// A step towards `time` (s) begins: with a fluid it forms its matrices first.
    pub fn begin(&self, time: f64, fluid: bool) {
        self.time.store(time.to_bits(), Ordering::Relaxed);
        self.residual.store(f64::NAN.to_bits(), Ordering::Relaxed);
        let stage = if fluid { 1 } else { 2 };
        self.stage.store(stage, Ordering::Relaxed);
    }

    /// Newton iteration `iteration` is under way; `residual` is the relative residual at its
    /// start when known.
    pub fn newton(&self, iteration: usize, residual: Option<f64>) {
        let bits = residual.unwrap_or(f64::NAN).to_bits();
        self.residual.store(bits, Ordering::Relaxed);
        self.stage.store(2 + iteration, Ordering::Relaxed);
    }

    /// The step's target time (s; 0 before any) and its stage.
    pub fn read(&self) -> (f64, Stage) {
        let time = f64::from_bits(self.time.load(Ordering::Relaxed));
        let residual = f64::from_bits(self.residual.load(Ordering::Relaxed));
        let stage = match self.stage.load(Ordering::Relaxed) {
            0 => Stage::Idle,
            1 => Stage::FluidMatrices,
            k => Stage::Newton {
                iteration: k - 2,
                residual: residual.is_finite().then_some(residual),
            },
        };
        (time, stage)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_step_goes_from_the_fluid_matrices_through_its_iterations() {
        let a = StepActivity::default();
        assert_eq!(a.read(), (0.0, Stage::Idle));
        a.begin(0.25, true);
        assert_eq!(a.read(), (0.25, Stage::FluidMatrices));
        a.newton(0, None);
        let first = Stage::Newton {
            iteration: 0,
            residual: None,
        };
        assert_eq!(a.read(), (0.25, first));
        a.newton(3, Some(2e-5));
        let third = Stage::Newton {
            iteration: 3,
            residual: Some(2e-5),
        };
        assert_eq!(a.read().1, third);
        // without a fluid a step starts in its iterations
        a.begin(0.5, false);
        assert_eq!(a.read(), (0.5, first));
    }
}
