//! The free-space Stokeslet (Eq. 22): `G_ij = (δ_ij / R + R_i R_j / R³) / (8πμ)`, R = x − y.
//!
//! The assembler integrates the unscaled kernel `S = 8πμ G` and applies `1/(8πμ)` once, so
//! the viscosity enters each matrix as a single factor.

use nalgebra::Vector3;

/// Unscaled Stokeslet `S(R) = I/R + R Rᵀ/R³` as its six distinct entries
/// `[xx, yy, zz, xy, xz, yz]` (1/mm). `r` must be non-zero.
#[inline(always)]
pub fn stokeslet(r: &Vector3<f64>) -> [f64; 6] {
    let r2 = r.norm_squared();
    let inv = 1.0 / r2.sqrt();
    let inv3 = inv / r2;
    let (x, y, z) = (r.x, r.y, r.z);
    [
        inv + x * x * inv3,
        inv + y * y * inv3,
        inv + z * z * inv3,
        x * y * inv3,
        x * z * inv3,
        y * z * inv3,
    ]
}

/// `S(R) f` for a vector `f`: the velocity (times 8πμ) of a point force f at distance R.
#[inline(always)]
pub fn stokeslet_apply(r: &Vector3<f64>, f: &Vector3<f64>) -> Vector3<f64> {
    let r2 = r.norm_squared();
    let inv = 1.0 / r2.sqrt();
    f * inv + r * (r.dot(f) * inv / r2)
}

/// The factor `1/(8πμ)` (mm²/(N·s)) that turns the unscaled kernel into G.
pub fn scale(viscosity: f64) -> f64 {
    1.0 / (8.0 * std::f64::consts::PI * viscosity)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The Stokeslet is divergence-free in R: ∂_j S_ij = 0 (Pozrikidis 1992, Eq. 2.2.8),
    /// checked by central differences.
    #[test]
    fn stokeslet_is_divergence_free_and_symmetric() {
        let r = Vector3::new(0.3, -0.7, 0.45);
        let h = 1e-5;
        let s = |r: Vector3<f64>| {
            let e = stokeslet(&r);
            nalgebra::Matrix3::new(e[0], e[3], e[4], e[3], e[1], e[5], e[4], e[5], e[2])
        };
        for i in 0..3 {
            let mut div = 0.0;
            for j in 0..3 {
                let mut d = Vector3::zeros();
                d[j] = h;
                div += (s(r + d)[(i, j)] - s(r - d)[(i, j)]) / (2.0 * h);
            }
            assert!(div.abs() < 1e-8, "div {div}");
        }
        let f = Vector3::new(1.0, 2.0, -0.5);
        assert!((s(r) * f - stokeslet_apply(&r, &f)).norm() < 1e-14);
    }
}
