//! The geometrically nonlinear MITC3+ shell (paper §2.1).
//!
//! - [`material`]: St Venant–Kirchhoff, plane stress in the local frame (Eq. 11);
//! - [`triad`]: nodal triads and director updates (Eqs. 6, 8, 9, 18);
//! - [`element`]: the element force and consistent tangent (Eqs. 1–17), element-local;
//! - [`loads`]: supports, nodal and consistent edge loads;
//! - [`pressure`]: follower pressure, dead pressure and body forces;
//! - [`resultants`]: membrane forces and moments of the deformed shell, for output;
//! - [`model`]: DOF numbering (hinge nodes, `mesh::hinge`, get one director slot per side),
//!   state, parallel assembly with bubble condensation, element loads, updates.

pub mod element;
pub mod material;
pub mod triad;

pub use material::Material;
pub use triad::Triad;
pub mod loads;
pub mod model;
pub mod pressure;
pub mod resultants;

pub use model::{DirectorUpdate, ShellModel};
