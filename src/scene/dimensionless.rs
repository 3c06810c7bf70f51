//! The paper's dimensionless numbers of the foldable swimmer (Eq. 42): how magnetic and how
//! viscous a design is against its elasticity.
//!
//! M_n is Eq. 42 as printed, evaluated in mm: it carries a unit (1/mm). The Appendix's
//! Eq. 52 (magnetic over elastic pre-multiplier of Eq. 51) is dimensionless and L/(1 mm)
//! times larger (1000.1 against 100.01 for Table 1); the paper's quoted values (M_n ≈ 100,
//! Fig. 8's three curves) are Eq. 42's, so that is the one reported (docs/theory.md, "What
//! the model assumes").

use crate::mesh::SwimmerGeometry;
use serde::{Deserialize, Serialize};

/// The paper's dimensionless numbers (Eq. 42).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Dimensionless {
    /// Magnetic length fraction L* = L_m / L.
    pub l_star: f64,
    /// Magnetic number M_n = (12 m_r b / E)(L² / (t² W))(L_m / L) sin α_rot.
    pub m_n: f64,
    /// Fluid number F_n = 12 μ ω L⁴ / (E W t³), ω = 2π / T.
    pub f_n: f64,
}

impl Dimensionless {
    /// The dimensionless numbers of Eq. 42 for the swimmer `geometry` (L = L_e + L_m, t = thickness,
    /// W = arm width) with remanent magnetization `m_r` (A/mm), field intensity `b`
    /// (N/(mm·A)), Young's modulus `e` (N/mm²), viscosity `mu` (N·s/mm²), field period
    /// `period` (s, ω = 2π/T) and oscillation amplitude `alpha_rot` (rad).
    pub fn of(
        geometry: &SwimmerGeometry,
        m_r: f64,
        b: f64,
        e: f64,
        mu: f64,
        period: f64,
        alpha_rot: f64,
    ) -> Dimensionless {
        let l = geometry.arm_length();
        let (t, w, l_m) = (
            geometry.thickness,
            geometry.arm_width,
            geometry.arm_magnetic_length,
        );
        let l_star = l_m / l;
        let omega = 2.0 * std::f64::consts::PI / period;
        Dimensionless {
            l_star,
            m_n: 12.0 * m_r * b / e * (l * l / (t * t * w)) * l_star * alpha_rot.sin(),
            f_n: 12.0 * mu * omega * l.powi(4) / (e * w * t.powi(3)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64, rel: f64) -> bool {
        (a - b).abs() <= rel * a.abs().max(b.abs())
    }

    #[test]
    fn table1_dimensionless_numbers() {
        let g = SwimmerGeometry::default();
        let pi = std::f64::consts::PI;
        let d = Dimensionless::of(&g, 62.9, 2.65e-4, 0.5, 1e-9, 0.0375, pi / 6.0);
        // L* = 1/10; M_n = (12·62.9·2.65e-4/0.5)(100/(0.01·2))(0.1)(0.5) = 100.011;
        // F_n = 12·1e-9·(2π/0.0375)·1e4/(0.5·2·1e-3) = 6.4π = 20.106
        assert!(close(d.l_star, 0.1, 1e-15));
        assert!(close(d.m_n, 100.011, 1e-5));
        assert!(close(d.f_n, 6.4 * pi, 1e-13));
        // the paper's rounded values, to 5 %
        assert!(close(d.m_n, 100.0, 0.05));
        assert!(close(d.f_n, 20.0, 0.05));
    }
}
