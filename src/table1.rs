//! Table 1 of Özdemir 2019 (the foldable swimmer's parameters), the one place its values are
//! written: the swimmer generator's and the presets' defaults, the preset schema's, the
//! paper's protocols and studies all read [`TABLE1`]. Units mm, N, s.

use std::f64::consts::FRAC_PI_6;

/// The parameters of the paper's swimmer (Özdemir 2019, Table 1; Fig. 1 for the geometry,
/// Eqs. 39–41 for the protocol).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Table1 {
    /// Elastic length of each arm L_e (mm).
    pub arm_elastic_length: f64,
    /// Magnetic length of each arm L_m (mm).
    pub arm_magnetic_length: f64,
    /// Arm width W (mm).
    pub arm_width: f64,
    /// Middle-piece length B (mm).
    pub middle_length: f64,
    /// Middle-piece width S (mm).
    pub middle_width: f64,
    /// Shell thickness t0 (mm).
    pub thickness: f64,
    /// Young's modulus E (N/mm²).
    pub youngs_modulus: f64,
    /// Poisson's ratio ν.
    pub poisson_ratio: f64,
    /// Dynamic viscosity μ (N·s/mm²; 1 mPa·s, water).
    pub viscosity: f64,
    /// Field intensity b (N/(mm·A); 1 T = 1e-3 N/(mm·A)).
    pub field: f64,
    /// Remanent magnetization m_r of the magnetic segments (A/mm).
    pub remanence: f64,
    /// End of phase I, the ramp (s).
    pub t_p1: f64,
    /// End of phase II, the oscillation (s).
    pub t_final: f64,
    /// Oscillation period T (s).
    pub period: f64,
    /// Oscillation amplitude α_rot (rad).
    pub alpha_rot: f64,
}

/// Özdemir 2019, Table 1.
pub const TABLE1: Table1 = Table1 {
    arm_elastic_length: 9.0,
    arm_magnetic_length: 1.0,
    arm_width: 2.0,
    middle_length: 2.0,
    middle_width: 2.0 / 3.0,
    thickness: 0.1,
    youngs_modulus: 0.5,
    poisson_ratio: 0.3,
    viscosity: 1e-9,
    field: 2.65e-4,
    remanence: 62.9,
    t_p1: 1.5,
    t_final: 3.0,
    period: 0.0375,
    alpha_rot: FRAC_PI_6,
};

impl Table1 {
    /// The arm length L = L_e + L_m (mm).
    pub const fn arm_length(&self) -> f64 {
        self.arm_elastic_length + self.arm_magnetic_length
    }
}
