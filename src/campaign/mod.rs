//! Campaigns: anything that runs many scenes and compares them.
//!
//! - [`runner`]: the one runner every campaign hands its points to (jobs, cancel, early
//!   stop, a shared phase I, one point record);
//! - [`progress`]: how far each point under way has got, for a monitor on another thread;
//! - [`sweep`]: the swimming velocity against the field frequency, with the step-out;
//! - [`param_sweep`]: sweeps of any swimmer preset fields, shards, a shared phase I;
//! - [`optimize`]: the preset fields that maximise a swimmer objective (CMA-ES over two
//!   accuracy levels, improvements counted only beyond the error estimates, resumable);
//! - [`paper`]: the paper's studies (Figs. 7–11) as point lists;
//! - [`convergence`]: any preset over mesh × time-step levels, Richardson estimates and the
//!   Pareto front of wall time against error;
//! - [`swimmer_convergence`]: the swimmer's velocity against time step and mesh;
//! - [`cost_model`]: the cost of a coupled step against the mesh size, part by part;
//! - [`drag_studies`]: the sphere's drag against the mesh, and the sphere near a wall;
//! - [`validate`]: the validation suite against published references.

pub mod convergence;
pub mod cost_model;
pub mod drag_studies;
pub mod optimize;
pub mod paper;
pub mod param_sweep;
pub mod progress;
pub mod runner;
pub mod sweep;
pub mod swimmer_convergence;
pub mod validate;
