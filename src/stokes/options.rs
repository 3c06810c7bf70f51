//! The quadrature options of the boundary element method ([`super::quadrature`] reads them,
//! presets set them).

/// Quadrature options of the boundary element method. Dimensionless.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BemOptions {
    /// A triangle (or sub-triangle) is integrated by the regular 7-point rule when the distance
    /// from the evaluation point to its centroid is at least `far_ratio` times its radius (the
    /// largest centroid–vertex distance); closer ones are split into four and tested again.
    /// Default 4.
    pub far_ratio: f64,
    /// Deepest subdivision level of the near-singular rule (each level splits a triangle into
    /// four); at this depth the regular rule is used whatever the distance. 0 turns the
    /// near-singular rule off (the paper's scheme: regular rule for every non-singular pair).
    /// Default 10.
    pub max_depth: usize,
    /// Gauss points across the angle of the singular (Duffy/polar) rule for a triangle that has
    /// the collocation node as a vertex. Default 16.
    pub singular_points: usize,
}

impl Default for BemOptions {
    fn default() -> Self {
        BemOptions {
            far_ratio: 4.0,
            max_depth: 10,
            singular_points: 16,
        }
    }
}
