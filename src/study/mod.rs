//! Runnable problems, reference solutions and the validation suite.

pub mod cantilever;
