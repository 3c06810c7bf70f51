//! Runnable problems, reference solutions and the validation suite.

pub mod cantilever;
pub mod reference;
pub mod validate;
