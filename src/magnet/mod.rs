//! Magnetism (paper §2.3): field protocols and the body couples `q = m_r m × b` on magnetic
//! regions of a shell.
//!
//! - [`protocol`]: the external field b(t) as a sequence of phases (paper Eqs. 39–41);
//! - [`couple`]: the couples on the rotation DOFs and their tangent (Eqs. 34–38).

#![allow(clippy::needless_range_loop)]

pub mod couple;
pub mod protocol;
