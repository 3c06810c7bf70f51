//! St Venant–Kirchhoff material with plane stress in the local shell frame (paper Eq. 11).

use nalgebra::SMatrix;

/// Isotropic linear elastic law between Green–Lagrange strain and 2nd Piola–Kirchhoff stress,
/// with the plane-stress condition σ₃₃ = 0 imposed in the local frame (e₃ along the director).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Material {
    /// Young's modulus E (N/mm²).
    pub youngs_modulus: f64,
    /// Poisson's ratio ν, in [0, 0.5).
    pub poisson_ratio: f64,
    /// Transverse shear correction factor k (Reissner–Mindlin); 5/6 by default.
    pub shear_factor: f64,
}

impl Material {
    pub fn new(youngs_modulus: f64, poisson_ratio: f64) -> Self {
        Self {
            youngs_modulus,
            poisson_ratio,
            shear_factor: 5.0 / 6.0,
        }
    }

    /// The 5×5 local constitutive matrix for `[ε11, ε22, γ12, γ13, γ23]` (engineering shears).
    pub fn local_matrix(&self) -> SMatrix<f64, 5, 5> {
        let (e, nu) = (self.youngs_modulus, self.poisson_ratio);
        let c = e / (1.0 - nu * nu);
        let g = e / (2.0 * (1.0 + nu));
        let mut d = SMatrix::<f64, 5, 5>::zeros();
        d[(0, 0)] = c;
        d[(1, 1)] = c;
        d[(0, 1)] = c * nu;
        d[(1, 0)] = c * nu;
        d[(2, 2)] = g;
        d[(3, 3)] = self.shear_factor * g;
        d[(4, 4)] = self.shear_factor * g;
        d
    }
}
