//! Thin facade over faer's sparse LU.
