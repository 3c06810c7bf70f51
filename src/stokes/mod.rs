//! Stokes flow by a boundary element method (paper §2.2, Eqs. 19–33).
//!
//! The pieces, kept apart as in bempp-rs (kernel × integrand × assembler):
//! - [`kernel`]: the free-space Stokeslet G (Eq. 22);
//! - [`options`]: the quadrature options ([`BemOptions`]);
//! - [`quadrature`]: triangle rules: regular, singular (polar/Duffy at a vertex) and adaptive
//!   near-singular subdivision, as point/weight lists for any integrand;
//! - [`assembly`]: the collocation matrix H (Eq. 29), row-parallel with rayon, the
//!   traction-to-force matrix M (Eq. 33) and traction resultants;
//! - [`scene`]: rigid-body resistance problems (moving bodies and still walls), solved by
//!   dense LU, with force and torque per body;
//! - [`resistance_matrix`]: the 6N × 6N resistance matrix of the moving bodies, from the
//!   scene's one factorisation, with its reciprocity and positive-definiteness checks;
//! - [`field`]: the velocity `u(x) = −∫ G t dA` off the surface (Eq. 25).
//!
//! Units: lengths mm, viscosity N·s/mm², velocity mm/s, traction N/mm², force N.

#![allow(clippy::needless_range_loop)]

pub mod assembly;
pub mod field;
pub mod kernel;
pub mod options;
pub mod quadrature;
pub mod resistance_matrix;
pub mod scene;

pub use options::BemOptions;
pub use scene::{Body, BodyResult, Motion, ResistanceScene, ResistanceSolution, StokesError};
