//! Numerical building blocks with no physics in them: quadrature rules ([`quadrature`]), the
//! facade over faer's sparse factorizations and the dense in-place LU ([`linalg`]), and the
//! heap settings that keep the solvers' large dense blocks from being faulted in afresh
//! ([`allocator`]).

pub mod allocator;
pub mod linalg;
pub mod quadrature;
