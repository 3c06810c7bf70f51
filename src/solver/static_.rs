//! Quasi-static load stepping with Newton–Raphson and automatic step cutting.

/// Newton–Raphson and load-stepping options. Defaults are the ones every preset starts from.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct NewtonOptions {
    /// Maximum Newton iterations per increment before the increment is cut. Default 20.
    pub max_iterations: usize,
    /// Converged when ‖r‖ ≤ tol_residual · max(‖f_ext‖, ‖f_int‖ scale) (relative). Default 1e-9.
    pub tol_residual: f64,
    /// Converged when the translation correction ‖du‖∞ ≤ tol_displacement · L_ref. Default 1e-9.
    pub tol_displacement: f64,
    /// Converged when the rotation correction ‖dθ‖∞ ≤ tol_rotation (rad). Default 1e-9.
    pub tol_rotation: f64,
    /// Largest incremental rotation (rad) accepted at any node within one increment; a larger
    /// one cuts the increment, because Eq. 7 is only second-order accurate. Default 0.15 rad.
    pub max_rotation_increment: f64,
    /// Smallest increment, as a fraction of one requested load step, before giving up. Default 1e-4.
    pub min_step_fraction: f64,
}

impl Default for NewtonOptions {
    fn default() -> Self {
        Self {
            max_iterations: 20,
            tol_residual: 1e-9,
            tol_displacement: 1e-9,
            tol_rotation: 1e-9,
            max_rotation_increment: 0.15,
            min_step_fraction: 1e-4,
        }
    }
}

/// What can go wrong in a static solve.
#[derive(Debug, thiserror::Error)]
pub enum SolveError {
    #[error("invalid model: {0}")]
    Setup(String),
    #[error("Newton did not converge at load factor {load_factor:.6}: increment cut below the floor ({min_step_fraction} of a step); last residual {residual:.3e}")]
    StepTooSmall { load_factor: f64, min_step_fraction: f64, residual: f64 },
    #[error("singular tangent at load factor {load_factor:.6}: {detail}")]
    Singular { load_factor: f64, detail: String },
    #[error("cancelled at load factor {load_factor:.6}")]
    Cancelled { load_factor: f64 },
}

/// Progress of one converged increment, as streamed to a progress line.
#[derive(Clone, Debug)]
pub struct StepReport {
    /// Index of the requested load step (1-based) and the number of requested steps.
    pub step: usize,
    pub steps: usize,
    pub load_factor: f64,
    pub iterations: usize,
    pub residual: f64,
}

/// Counters and timers of a whole run (seconds).
#[derive(Clone, Debug, Default, serde::Serialize)]
pub struct RunStats {
    pub wall_time_s: f64,
    pub assembly_time_s: f64,
    pub solve_time_s: f64,
    pub element_evaluations: usize,
    pub newton_iterations: usize,
    pub increments: usize,
    pub step_cuts: usize,
}
