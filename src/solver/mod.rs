//! Solvers: the static load-stepping Newton–Raphson driver over a sparse global system, and
//! the monolithic fluid–structure time stepping.
//!
//! `static_` holds the load stepping with step cutting; `coupled` the backward-Euler FSI
//! steps (Eqs. 43–45); `linalg` is the thin facade over faer; `allocator` the heap settings
//! that keep their large dense blocks from being faulted in afresh every step.

pub mod allocator;
pub mod condense;
pub mod coupled;
pub mod linalg;
pub mod static_;

pub use static_::{solve_static, NewtonOptions, RunStats, SolveError, StaticRun, StepReport};
