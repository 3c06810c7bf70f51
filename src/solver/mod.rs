//! Solvers: the static load-stepping Newton–Raphson driver over a sparse global system, and
//! the monolithic fluid–structure time stepping.
//!
//! `static_` holds the load stepping with step cutting; `control` the same with a displacement
//! prescribed instead of the load factor; `coupled` the backward-Euler and
//! BDF2 FSI steps (Eqs. 43–45); `condense` the tangent solve with the rotations condensed
//! out; `activity` what a running step is doing, for a monitor on another thread. Their
//! linear algebra is in `numerics::linalg`.

pub mod activity;
pub mod condense;
pub mod control;
pub mod coupled;
pub mod static_;

pub use static_::{solve_static, NewtonOptions, RunStats, SolveError, StaticRun, StepReport};
