//! Numerical building blocks with no physics in them: quadrature rules ([`quadrature`]), the
//! facade over faer's sparse factorizations and the dense in-place LU ([`linalg`]), and the
//! heap settings that keep the solvers' large dense blocks from being faulted in afresh
//! ([`allocator`]), a seeded random number generator ([`random`]) and the derivative-free
//! CMA-ES minimiser that design optimisation uses ([`cmaes`]).

pub mod allocator;
pub mod cmaes;
pub mod linalg;
pub mod quadrature;
pub mod random;
