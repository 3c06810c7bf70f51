//! The geometrically nonlinear MITC3+ shell (paper §2.1).
