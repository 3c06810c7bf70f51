//! Runnable problems, reference solutions and the validation suite.

pub mod cantilever;
pub mod convergence;
pub mod dimensionless;
pub mod drag;
pub mod magnetic_strip;
pub mod mesh_body;
pub mod paper;
pub mod param_sweep;
pub mod reference;
pub mod self_intersection;
pub mod sweep;
pub mod swimmer;
pub mod swimmer_convergence;
pub mod validate;
