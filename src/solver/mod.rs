//! Solvers: the static load-stepping Newton–Raphson driver over a sparse global system.
//!
//! `static_` holds the load stepping with step cutting; `linalg` is the thin facade over faer.

pub mod linalg;
pub mod static_;

pub use static_::{solve_static, NewtonOptions, RunStats, SolveError, StaticRun, StepReport};
