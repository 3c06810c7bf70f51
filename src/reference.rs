//! Reference solutions for the cantilever benchmarks (units mm, N, N·mm).
//!
//! - [`sze_end_shear_table`]: Sze, Liu & Lo (2004), "Popular benchmark problems for geometric
//!   nonlinear analysis of shells", *Finite Elem. Anal. Des.* 40:1551–1569, §3.1 — the tip
//!   displacements of the end-shear cantilever strip from their 16×1 S4R mesh.
//! - [`end_moment_exact`]: the exact tip displacement of an inextensible Euler–Bernoulli
//!   cantilever under an end moment (Sze et al. 2004 §3.2, Eqs. 46–47; the beam bends into a
//!   circular arc of curvature M/EI).
//! - [`elastica_tip_load`]: the inextensible elastica of a cantilever with a tip force of fixed
//!   direction perpendicular to the undeformed beam, in the elliptic-integral form of Bisshopp &
//!   Drucker (1945), *Q. Appl. Math.* 3:272–275 (tabulated by Mattiasson 1981, *Int. J. Numer.
//!   Meth. Engng* 17:145–153), evaluated with Carlson's symmetric elliptic integrals (Carlson
//!   1995, *Numer. Algorithms* 10:13–26; DLMF §19.16, §19.25, §19.36).
//!
//! - [`anticlastic_stiffness_ratio`]: the bending stiffness of a strip with ν > 0 in pure
//!   bending, between the beam's EI (free anticlastic curvature) and the plate's EI/(1 − ν²),
//!   from the shallow-shell edge-zone analysis of Searle and Ashwell (derived here).
//! - [`goldman_cox_brenner_lubrication`]: the lubrication asymptote of the sphere translating
//!   parallel to a wall (Goldman, Cox & Brenner 1967), for gaps below the table's.
//! - [`thin_disk_resistance`]: the closed-form force and torque on an infinitely thin disk
//!   translating and rotating in Stokes flow (Lamb 1932 §339; Happel & Brenner 1965 §4.26).
//!
//! Everything here is a pure function; nothing depends on the rest of the crate.

use crate::numerics::quadrature::{gauss_legendre_01, integrate_gauss_legendre};
use std::f64::consts::{FRAC_PI_2, FRAC_PI_4};
use std::sync::OnceLock;

// ---------------------------------------------------------------------------------------------
// 1. Sze, Liu & Lo (2004) §3.1: cantilever strip under end shear
// ---------------------------------------------------------------------------------------------

/// Maximum total tip shear force P_max (N) of Sze et al. (2004) §3.1.
///
/// The strip is L = 10 mm long, b = 1 mm wide, h = 0.1 mm thick, E = 1.2e6 N/mm², ν = 0, so
/// EI = E b h³ / 12 = 100 N·mm² and P_max L² / EI = 4.
pub const SZE_END_SHEAR_PMAX: f64 = 4.0;

/// One row of the Sze et al. (2004) §3.1 end-shear reference (16×1 S4R mesh).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct SzePoint {
    /// P / P_max (dimensionless).
    pub load_fraction: f64,
    /// Tip shortening −u_tip (mm), along the undeformed axis.
    pub minus_u_tip: f64,
    /// Tip deflection w_tip (mm), in the direction of the force.
    pub w_tip: f64,
}

const fn sze(load_fraction: f64, minus_u_tip: f64, w_tip: f64) -> SzePoint {
    SzePoint {
        load_fraction,
        minus_u_tip,
        w_tip,
    }
}

/// Sze, Liu & Lo (2004) §3.1 Table (reference-data.md §1), transcribed row by row.
static SZE_END_SHEAR: [SzePoint; 20] = [
    sze(0.05, 0.026, 0.663),
    sze(0.10, 0.103, 1.309),
    sze(0.15, 0.224, 1.922),
    sze(0.20, 0.381, 2.493),
    sze(0.25, 0.563, 3.015),
    sze(0.30, 0.763, 3.488),
    sze(0.35, 0.971, 3.912),
    sze(0.40, 1.184, 4.292),
    sze(0.45, 1.396, 4.631),
    sze(0.50, 1.604, 4.933),
    sze(0.55, 1.807, 5.202),
    sze(0.60, 2.002, 5.444),
    sze(0.65, 2.190, 5.660),
    sze(0.70, 2.370, 5.855),
    sze(0.75, 2.541, 6.031),
    sze(0.80, 2.705, 6.190),
    sze(0.85, 2.861, 6.335),
    sze(0.90, 3.010, 6.467),
    sze(0.95, 3.151, 6.588),
    sze(1.00, 3.286, 6.698),
];

/// The 20 rows of the Sze et al. (2004) §3.1 end-shear reference, by increasing load fraction.
///
/// Displacements in mm for the strip of [`SZE_END_SHEAR_PMAX`]. Being a coarse-mesh FE result,
/// it is itself good to only ~0.1 % (compare [`elastica_tip_load`] at k = 4 P/P_max).
pub fn sze_end_shear_table() -> &'static [SzePoint] {
    &SZE_END_SHEAR
}

// ---------------------------------------------------------------------------------------------
// 2. End moment: circular arc
// ---------------------------------------------------------------------------------------------

/// Exact tip displacement `[u_x, u_z]` (mm) of a cantilever of `length` (mm) under an end
/// moment M, given `m_over_m0` = M / M0 with M0 = EI / L.
///
/// The inextensible Euler–Bernoulli beam bends into a circular arc of curvature M/EI, so the
/// tip angle is φ = M/M0 and (Sze et al. 2004, Eqs. 46–47)
/// `u_x/L = sin φ / φ − 1`, `u_z/L = (1 − cos φ) / φ`.
/// Both are evaluated without cancellation and are continuous through φ = 0 (value [0, 0]);
/// a negative moment rolls the beam towards −z.
pub fn end_moment_exact(length: f64, m_over_m0: f64) -> [f64; 2] {
    [
        length * sinc_minus_one(m_over_m0),
        length * versine_over(m_over_m0),
    ]
}

/// Below this |φ| the end-moment functions use their Maclaurin series.
const SERIES_SWITCH: f64 = 1.0;

/// sin φ / φ − 1 = Σ_{n≥1} (−1)ⁿ φ²ⁿ / (2n+1)!  (series for |φ| < 1, where the direct form
/// cancels; |value| ≥ 1 − sin 1 > 0.15 otherwise).
fn sinc_minus_one(phi: f64) -> f64 {
    if phi.abs() >= SERIES_SWITCH {
        return phi.sin() / phi - 1.0;
    }
    let p2 = phi * phi;
    let mut term = -p2 / 6.0;
    let mut sum = term;
    for n in 1..12 {
        let n = n as f64;
        term *= -p2 / ((2.0 * n + 2.0) * (2.0 * n + 3.0));
        sum += term;
    }
    sum
}

/// (1 − cos φ) / φ = Σ_{n≥1} (−1)ⁿ⁺¹ φ²ⁿ⁻¹ / (2n)!  (series for |φ| < 1; otherwise the
/// cancellation-free 2 sin²(φ/2) / φ).
fn versine_over(phi: f64) -> f64 {
    if phi.abs() >= SERIES_SWITCH {
        let s = (0.5 * phi).sin();
        return 2.0 * s * s / phi;
    }
    let p2 = phi * phi;
    let mut term = 0.5 * phi;
    let mut sum = term;
    for n in 1..12 {
        let n = n as f64;
        term *= -p2 / ((2.0 * n + 1.0) * (2.0 * n + 2.0));
        sum += term;
    }
    sum
}

/// Exact tip displacement `[u_x, u_z]` (mm) of the end-moment roll-up for the shell model that
/// magswim solves (Green–Lagrange strain first order through the thickness, St Venant–Kirchhoff,
/// ν = 0), given `m_over_m0` = M/M0 with M0 = EI/L and the thickness h.
///
/// Derivation (ours): in the uniform state a fibre at height z has the strain
/// `E = ½(λ² − 1) + z λ φ'`, λ the mid-surface stretch and φ' = dφ/dS the rotation rate. The
/// energy per length `½E b (h ε² + h³/12 λ² φ'²)` is stationary in λ when
/// `λ² = 1 − h² φ'² / 6` (the mid-surface shortens) and gives `M = EI φ' (1 − h² φ'²/6)`. With
/// Φ = φ'L the strip is an arc of current length λL, so `u_x/L = λ sin Φ / Φ − 1`,
/// `u_z/L = λ (1 − cos Φ) / Φ`. As h/L → 0 this is Eqs. 46–47; at the full roll-up with
/// L/h = 120 the two differ by κ²h²/6 ≈ 4.6e-4 relative.
pub fn end_moment_shell(length: f64, thickness: f64, m_over_m0: f64) -> [f64; 2] {
    let c = (thickness / length).powi(2) / 6.0;
    // Newton on Φ (1 − c Φ²) = m from Φ = m; c Φ² ≪ 1 for any physical strip
    let mut phi = m_over_m0;
    for _ in 0..50 {
        let g = phi * (1.0 - c * phi * phi) - m_over_m0;
        let step = g / (1.0 - 3.0 * c * phi * phi);
        phi -= step;
        if step.abs() <= 1e-15 * phi.abs().max(1e-300) {
            break;
        }
    }
    let stretch = (1.0 - c * phi * phi).sqrt();
    let [ux, uz] = end_moment_exact(1.0, phi);
    // end_moment_exact gives sinΦ/Φ − 1 and (1 − cos Φ)/Φ for a unit length
    [length * (stretch * (ux + 1.0) - 1.0), length * stretch * uz]
}

/// Bending stiffness of a strip of `width` b and `thickness` h (mm) with Poisson's ratio ν,
/// bent to the longitudinal `curvature` κ (1/mm), relative to the beam value:
/// M / (EI κ) with EI = E b h³ / 12. 1 for ν = 0 or κ → 0 (the anticlastic curvature −νκ is
/// free), tending to the plate value 1/(1 − ν²) for wide strips, where it is suppressed but
/// in edge zones; E drops out.
///
/// Derivation (ours; the shallow-shell analysis of Searle 1908 and Ashwell 1950, *J. R.
/// Aeronaut. Soc.* 54:708–715): let u(y), y ∈ [−b/2, b/2], be the section's deflection
/// towards the centre of curvature, mean-free. A fibre there shortens by κu, so with free edges
/// (N_y = 0) N_x = −E h κ u, which, curved by κ, presses on the plate with N_x κ. The
/// section is a beam on an elastic foundation, `D u'''' + E h κ² u = 0` (D = E h³/(12(1 − ν²)),
/// decay rate λ⁴ = 3(1 − ν²) κ² / h²), with free edges `M_y = D(u'' + νκ) = 0` and
/// `u''' = 0`, so `u = A cosh λy cos λy + B sinh λy sin λy`. The moment about the transverse
/// axis is `M = ∫ [D(κ + ν u'') + E h κ u²] dy` (the bending moments and the lever of the
/// fibre forces). For small κ, M/(EIκ) = 1 + ν² κ² b⁴ / (30 h²) + O(κ⁴), i.e. ν² β²/30 in
/// Searle's parameter β = b²κ/h. ∫u² by Gauss–Legendre on unit panels of λ(b/2 − |y|); for
/// λb/2 > 300 the plate value is returned (the edge zones then change it by < 3e-4).
pub fn anticlastic_stiffness_ratio(
    poisson_ratio: f64,
    thickness: f64,
    width: f64,
    curvature: f64,
) -> f64 {
    let (nu, h, c, kappa) = (poisson_ratio, thickness, 0.5 * width, curvature.abs());
    let plate = 1.0 / (1.0 - nu * nu);
    if nu == 0.0 || kappa == 0.0 {
        return 1.0;
    }
    let lambda = (3.0 * (1.0 - nu * nu)).sqrt().sqrt() * (kappa / h).sqrt();
    let x = lambda * c;
    if x > 300.0 {
        return plate;
    }
    let (ch, sh, co, si) = (x.cosh(), x.sinh(), x.cos(), x.sin());
    // u''(c) = 2λ²(−A sh si + B ch co) = −νκ and
    // u'''(c) = 2λ³(−A(ch si + sh co) + B(sh co − ch si)) = 0
    let (a11, a12, r1) = (-sh * si, ch * co, -nu * kappa / (2.0 * lambda * lambda));
    let (a21, a22) = (-(ch * si + sh * co), sh * co - ch * si);
    let det = a11 * a22 - a12 * a21;
    let (a, b) = (r1 * a22 / det, -r1 * a21 / det);
    let u = |y: f64| {
        let t = lambda * y;
        a * t.cosh() * t.cos() + b * t.sinh() * t.sin()
    };
    let du_edge = lambda * (a * (sh * co - ch * si) + b * (ch * si + sh * co));
    // u is even: ∫u² = 2 ∫₀^c u², on panels of unit length in λ(c − y)
    let panels = x.ceil().max(1.0) as usize;
    let step = c / panels as f64;
    let u2: f64 = 2.0
        * (0..panels)
            .map(|k| gauss_legendre(k as f64 * step, (k + 1) as f64 * step, |y| u(y).powi(2)))
            .sum::<f64>();
    // M/(EIκ) = [∫(κ + ν u'') / (1 − ν²) + 12 κ ∫u² / h²] / (b κ), with ∫u'' = 2 u'(c)
    ((kappa * width + 2.0 * nu * du_edge) * plate + 12.0 * kappa * u2 / (h * h)) / (width * kappa)
}

// ---------------------------------------------------------------------------------------------
// 3. Elastica: cantilever with a tip force of fixed direction
// ---------------------------------------------------------------------------------------------

/// Tip of the inextensible cantilever elastica under a perpendicular tip force (dimensionless).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Elastica {
    /// Tip deflection w / L in the direction of the force.
    pub w_over_l: f64,
    /// Tip shortening −u / L along the undeformed axis.
    pub minus_u_over_l: f64,
    /// Tip rotation θ_tip (rad).
    pub tip_angle: f64,
}

/// Below this |k| the linear-beam result is returned: w/L = k/3, θ_tip = k/2, −u/L = k²/15.
/// w and θ_tip are odd in k and −u even, so the neglected terms are relatively O(k²) ≤ 1e-16.
const ELASTICA_LINEAR_K: f64 = 1e-8;

/// Bracket of the root-finding parameter τ (see [`TipState`]). τ = −40 gives k ≈ 1e-17 (below
/// [`ELASTICA_LINEAR_K`]); τ = 200 gives k ≈ 4.0e4, beyond which the tip angle is π/2 to double
/// precision (π/2 − θ_tip ≈ 8 e^{−√k − 0.88}) and the solution is evaluated at τ = 200.
const TAU_MIN: f64 = -40.0;
const TAU_MAX: f64 = 200.0;

/// Elastica of a cantilever (clamped at s = 0, length L, EI constant) carrying at its tip a
/// force P of fixed direction, perpendicular to the undeformed beam; k = P L² / EI.
///
/// With s ∈ [0, 1] the arc length over L and θ the rotation, θ'' = −k cos θ, θ(0) = 0,
/// θ'(1) = 0 (no tip moment), x' = cos θ, z' = sin θ. The first integral is
/// θ'² = 2k (sin α − sin θ), α = θ_tip. The substitution 1 + sin θ = 2p² sin²φ, p² =
/// (1 + sin α)/2 (Bisshopp & Drucker 1945) turns ds = dθ/θ' into dφ / (√k Δ(φ)),
/// Δ = √(1 − p² sin²φ), φ ∈ [φ₀, π/2], sin φ₀ = 1/(p√2); with ψ = π/2 − φ and
/// ψ₀ = π/2 − φ₀ (sin²ψ₀ = sin α / (1 + sin α)) every integral runs over ψ ∈ [0, ψ₀] with the
/// smooth weight 1/√(p'² + p² sin²ψ), p'² = 1 − p² = (1 − sin α)/2:
///
/// - length: √k = ∫₀^{ψ₀} dψ / √(p'² + p² sin²ψ) = sin ψ₀ R_F(p'² cos²ψ₀, ½, p'²);
/// - deflection: √k w/L = sin α √k − 2p² ∫₀^{ψ₀} sin²ψ dψ / √(…), the last integral being
///   (p'² sin³ψ₀ / 3) R_D(p'² cos²ψ₀, ½, p'²) (DLMF 19.25.13 scaled by homogeneity);
/// - abscissa: x/L = ∫₀^α cos θ dθ / θ' = √(2 sin α / k) (also the root moment θ'(0) = k x).
///
/// α is found by a safeguarded Illinois regula falsi in τ, α = (π/2) / (1 + e^{−τ}), which keeps
/// both α and π/2 − α to full relative precision (the latter ≈ e^{−√k} at large k). For
/// sin α ≤ ½ the shortening is integrated (32-point Gauss–Legendre, integrand analytic in a
/// wide neighbourhood of [0, ψ₀]) as −u/L = k^{−1/2} ∫ sin²θ / (1 + cos θ) dψ / √(…) with
/// sin θ = sin α cos²ψ − sin²ψ and cos θ = 2p cos ψ √(…), which avoids the cancellation in
/// 1 − x/L when k is small. Accuracy ≈ 1e-14 relative for all outputs.
///
/// Valid for any finite k: negative k mirrors the solution (w and θ_tip change sign);
/// |k| < 1e-8 returns linear beam theory, exact to double precision there.
pub fn elastica_tip_load(k: f64) -> Elastica {
    assert!(
        k.is_finite(),
        "elastica_tip_load: load parameter k = {k} is not finite"
    );
    if k < 0.0 {
        let e = elastica_tip_load(-k);
        return Elastica {
            w_over_l: -e.w_over_l,
            tip_angle: -e.tip_angle,
            ..e
        };
    }
    if k < ELASTICA_LINEAR_K {
        return Elastica {
            w_over_l: k / 3.0,
            minus_u_over_l: k * k / 15.0,
            tip_angle: k / 2.0,
        };
    }
    let tip = TipState::from_tau(solve_tip_parameter(k));
    let sqrt_k = k.sqrt();
    Elastica {
        w_over_l: tip.deflection(sqrt_k),
        minus_u_over_l: tip.shortening(sqrt_k),
        tip_angle: tip.alpha,
    }
}

/// [`elastica_tip_load`] at each load parameter of `ks`.
pub fn elastica_tip_load_curve(ks: &[f64]) -> Vec<Elastica> {
    ks.iter().map(|&k| elastica_tip_load(k)).collect()
}

/// The tip angle α and the two quantities the elliptic forms need, each to full relative
/// precision: sin α and 1 − sin α = 2p'².
#[derive(Clone, Copy, Debug)]
struct TipState {
    alpha: f64,
    sin_alpha: f64,
    one_minus_sin: f64,
}

impl TipState {
    /// α = (π/2) / (1 + e^{−τ}) and β = π/2 − α = (π/2) / (1 + e^{τ}), both computed directly.
    fn from_tau(tau: f64) -> Self {
        let alpha = FRAC_PI_2 / (1.0 + (-tau).exp());
        let beta = FRAC_PI_2 / (1.0 + tau.exp());
        let sin_alpha = if alpha <= FRAC_PI_4 {
            alpha.sin()
        } else {
            beta.cos()
        };
        let one_minus_sin = if beta <= FRAC_PI_4 {
            let h = (0.5 * beta).sin();
            2.0 * h * h
        } else {
            1.0 - sin_alpha
        };
        Self {
            alpha,
            sin_alpha,
            one_minus_sin,
        }
    }

    /// sin²ψ₀ = sin α / (1 + sin α).
    fn sin2_psi0(&self) -> f64 {
        self.sin_alpha / (1.0 + self.sin_alpha)
    }

    /// The arguments (p'² cos²ψ₀, ½, p'²) of R_F and R_D; cos²ψ₀ = 1 / (1 + sin α).
    fn carlson_args(&self) -> (f64, f64, f64) {
        let pc2 = 0.5 * self.one_minus_sin;
        (pc2 / (1.0 + self.sin_alpha), 0.5, pc2)
    }

    /// √k implied by this tip angle (the length condition).
    fn length_integral(&self) -> f64 {
        let (x, y, z) = self.carlson_args();
        self.sin2_psi0().sqrt() * carlson_rf(x, y, z)
    }

    /// w/L = sin α − (1 + sin α) D / √k, D = ∫₀^{ψ₀} sin²ψ dψ / √(p'² + p² sin²ψ).
    fn deflection(&self, sqrt_k: f64) -> f64 {
        let (x, y, z) = self.carlson_args();
        let s2 = self.sin2_psi0();
        let d = z * s2 * s2.sqrt() / 3.0 * carlson_rd(x, y, z);
        self.sin_alpha - (1.0 + self.sin_alpha) * d / sqrt_k
    }

    /// −u/L = 1 − x/L: quadrature for sin α ≤ ½, else 1 − √(2 sin α) / √k.
    fn shortening(&self, sqrt_k: f64) -> f64 {
        if self.sin_alpha <= 0.5 {
            self.shortening_quadrature(sqrt_k)
        } else {
            1.0 - (2.0 * self.sin_alpha).sqrt() / sqrt_k
        }
    }

    /// −u/L = k^{−1/2} ∫₀^{ψ₀} (1 − cos θ) dψ / Δ with 1 − cos θ = sin²θ / (1 + cos θ),
    /// sin θ = sin α cos²ψ − sin²ψ, cos θ = 2p cos ψ Δ, Δ = √(p'² + p² sin²ψ).
    fn shortening_quadrature(&self, sqrt_k: f64) -> f64 {
        let p2 = 0.5 * (1.0 + self.sin_alpha);
        let pc2 = 0.5 * self.one_minus_sin;
        let p = p2.sqrt();
        let psi0 = self.sin2_psi0().sqrt().asin();
        let integrand = |psi: f64| {
            let (s, c) = psi.sin_cos();
            let delta = (pc2 + p2 * s * s).sqrt();
            let sin_theta = self.sin_alpha * c * c - s * s;
            let cos_theta = 2.0 * p * c * delta;
            sin_theta * sin_theta / ((1.0 + cos_theta) * delta)
        };
        gauss_legendre(0.0, psi0, integrand) / sqrt_k
    }
}

/// The root τ of ln(√k implied by α(τ)) = ½ ln k, by a safeguarded Illinois regula falsi on
/// [TAU_MIN, TAU_MAX] (the left side is monotone increasing in τ). Clamps to TAU_MAX when k is so
/// large that α = π/2 to double precision.
fn solve_tip_parameter(k: f64) -> f64 {
    let half_ln_k = 0.5 * k.ln();
    let f = |tau: f64| TipState::from_tau(tau).length_integral().ln() - half_ln_k;
    let fb = f(TAU_MAX);
    if fb <= 0.0 {
        return TAU_MAX;
    }
    bracketed_root(f, TAU_MIN, f(TAU_MIN), TAU_MAX, fb)
}

/// Root of an increasing function on [a, b] with f(a) < 0 < f(b): Illinois regula falsi, with
/// a bisection step whenever three consecutive steps failed to halve the bracket or the secant
/// point is not strictly inside it.
fn bracketed_root(f: impl Fn(f64) -> f64, mut a: f64, mut fa: f64, mut b: f64, mut fb: f64) -> f64 {
    debug_assert!(
        a < b && fa < 0.0 && fb > 0.0,
        "bracketed_root: no sign change"
    );
    let mut kept = 0_i8; // which end was kept last time: −1 = a, +1 = b
    let mut width_before = b - a;
    for iter in 1..=300 {
        let width = b - a;
        if width <= 4.0 * f64::EPSILON * (1.0 + a.abs().max(b.abs())) {
            break;
        }
        let secant = a - fa * width / (fb - fa);
        let stalled = iter % 3 == 0 && width > 0.5 * width_before;
        if iter % 3 == 0 {
            width_before = width;
        }
        let c = if stalled || !(secant > a && secant < b) {
            0.5 * (a + b)
        } else {
            secant
        };
        let fc = f(c);
        if fc == 0.0 {
            return c;
        }
        if fc < 0.0 {
            a = c;
            fa = fc;
            if kept == 1 {
                fb *= 0.5;
            }
            kept = 1;
        } else {
            b = c;
            fb = fc;
            if kept == -1 {
                fa *= 0.5;
            }
            kept = -1;
        }
    }
    if -fa < fb {
        a
    } else {
        b
    }
}

// ---------------------------------------------------------------------------------------------
// 4. Stokes flow: sphere drag, sphere near a wall, thin disk
// ---------------------------------------------------------------------------------------------

/// Stokes' law F = 6πμaU (N) for a sphere of radius a (mm) translating at U (mm/s) in
/// unbounded fluid of viscosity μ (N·s/mm²) (Stokes 1851; the paper's appendix).
pub fn stokes_drag(viscosity: f64, radius: f64, speed: f64) -> f64 {
    6.0 * std::f64::consts::PI * viscosity * radius * speed
}

/// The torque T = 8πμa³Ω (N·mm) on a sphere of radius a (mm) rotating at Ω (rad/s) in
/// unbounded fluid of viscosity μ (N·s/mm²), opposing the rotation (Lamb 1932,
/// *Hydrodynamics* §334; Happel & Brenner 1965 §5-2).
pub fn stokes_rotation_torque(viscosity: f64, radius: f64, angular_speed: f64) -> f64 {
    8.0 * std::f64::consts::PI * viscosity * radius.powi(3) * angular_speed
}

/// Stokes' law for the one sphere of the scene, when it applies.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct StokesReference {
    pub definition: String,
    /// The sphere's radius a (mm).
    pub radius: f64,
    /// The drag on the sphere, −6πμaU (N): opposing the motion, the same sign convention as
    /// the bodies' `force` (the fluid's force on the body).
    pub stokes_drag_n: [f64; 3],
    /// |F_x − F_ref,x| / |F_ref,x|; `null` when the sphere does not move along x.
    pub rel_error_fx: Option<f64>,
    /// |F − F_ref| / |F_ref|.
    pub rel_error_force: f64,
}

/// Stokes' law −6πμaU for a sphere of radius `radius` (mm) translating at `velocity` (mm/s)
/// without rotating in a fluid of viscosity `viscosity` (N·s/mm²), against the computed
/// force `force` (N) on it.
pub fn stokes_law_reference(
    viscosity: f64,
    radius: f64,
    velocity: [f64; 3],
    force: [f64; 3],
) -> StokesReference {
    let factor = -stokes_drag(viscosity, radius, 1.0);
    // `+ 0.0` turns −0 (from zero components) into 0.
    let reference = velocity.map(|u| factor * u + 0.0);
    let diff = nalgebra::Vector3::from(force) - nalgebra::Vector3::from(reference);
    StokesReference {
        definition: "Stokes' law F = -6 pi mu a U for a sphere of radius a translating \
                     with velocity U in an unbounded fluid"
            .into(),
        radius,
        stokes_drag_n: reference,
        rel_error_fx: (reference[0] != 0.0)
            .then(|| ((force[0] - reference[0]) / reference[0]).abs()),
        rel_error_force: diff.norm() / nalgebra::Vector3::from(reference).norm(),
    }
}

/// Goldman, Cox & Brenner (1967) Table 2: F*_t = F / (6πμaU) for a sphere translating (not
/// rotating) parallel to a plane wall, against h/a (h the centre-to-wall distance), from
/// O'Neill's exact bispherical series (`reference-data.md` §4).
pub const GOLDMAN_COX_BRENNER: [(f64, f64); 6] = [
    (1.04534, 2.64754),
    (1.12763, 2.15148),
    (1.54308, 1.56746),
    (2.35241, 1.30785),
    (3.76220, 1.17381),
    (10.06766, 1.05906),
];

/// The tabulated GCB value at `h_over_a` when it is one of the table's distances (to 1e-4),
/// else `None` (no interpolation: the values are the reference, not a curve fit).
pub fn goldman_cox_brenner(h_over_a: f64) -> Option<f64> {
    GOLDMAN_COX_BRENNER
        .iter()
        .find(|(h, _)| (h - h_over_a).abs() <= 1e-4)
        .map(|&(_, f)| f)
}

/// The lubrication asymptote of the same problem as [`GOLDMAN_COX_BRENNER`] as the gap
/// δ = h − a closes (Goldman, Cox & Brenner 1967, from O'Neill & Stewartson 1967):
/// `F*_t ≈ −(8/15) ln(δ/a) + 0.9588`. Its error shrinks with the gap: it lies below the exact
/// values by 4.4% at h/a = 1.12763 and by 1.5% at 1.04534.
pub fn goldman_cox_brenner_lubrication(h_over_a: f64) -> f64 {
    -(8.0 / 15.0) * (h_over_a - 1.0).ln() + 0.9588
}

/// Faxén's far-field series for the same problem:
/// `F*_t ≈ [1 − 9/16 (a/h) + 1/8 (a/h)³ − 45/256 (a/h)⁴ − 1/16 (a/h)⁵]⁻¹`, within 0.1% of the
/// exact values for h/a ≥ 2.35 (`reference-data.md` §4).
pub fn faxen_wall_drag(h_over_a: f64) -> f64 {
    let s = 1.0 / h_over_a;
    1.0 / (1.0 - 9.0 / 16.0 * s + s.powi(3) / 8.0 - 45.0 / 256.0 * s.powi(4) - s.powi(5) / 16.0)
}

/// Broadside drag coefficient of an infinitely thin disk: F = 16 μ a U for a disk of radius a
/// translating along its normal (Lamb 1932, *Hydrodynamics* §339; Happel & Brenner 1965, *Low
/// Reynolds Number Hydrodynamics* §4.26; Kim & Karrila 1991, *Microhydrodynamics* §3.3, the
/// oblate spheroid's limit of zero thickness).
pub const DISK_BROADSIDE: f64 = 16.0;
/// Edgewise drag coefficient of the thin disk: F = (32/3) μ a U for translation in its plane
/// (same sources).
pub const DISK_EDGEWISE: f64 = 32.0 / 3.0;
/// Rotational coefficient of the thin disk: T = (32/3) μ a³ Ω about its axis (Jeffery 1915) and
/// about any diameter (Kim & Karrila 1991 §3.3): the same value both ways.
pub const DISK_ROTATION: f64 = 32.0 / 3.0;

/// The closed-form resistance of an infinitely thin disk, against the computed force and
/// torque on it.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct ThinDiskReference {
    pub definition: String,
    /// The disk's radius a (mm).
    pub radius: f64,
    /// −μ a (16 U_n n + (32/3) U_t) (N): U_n the velocity along the unit normal n, U_t the
    /// rest; the fluid's force on the disk, as the bodies' `force`.
    pub force_n: [f64; 3],
    /// −(32/3) μ a³ Ω (N·mm), about the disk's centre.
    pub torque_n_mm: [f64; 3],
    /// |F − F_ref| / |F_ref|; `null` when the disk does not translate.
    pub rel_error_force: Option<f64>,
    /// |T − T_ref| / |T_ref|; `null` when the disk does not rotate.
    pub rel_error_torque: Option<f64>,
}

/// The thin-disk resistance (N, N·mm) of a disk of radius `radius` (mm) with unit normal
/// `normal`, translating at `velocity` (mm/s) and rotating at `angular_velocity` (rad/s)
/// about its centre in a fluid of viscosity `viscosity` (N·s/mm²): the disk is
/// centrosymmetric, so translation and rotation do not couple and the two superpose.
pub fn thin_disk_resistance(
    viscosity: f64,
    radius: f64,
    normal: [f64; 3],
    velocity: [f64; 3],
    angular_velocity: [f64; 3],
) -> ([f64; 3], [f64; 3]) {
    let n = nalgebra::Vector3::from(normal).normalize();
    let u = nalgebra::Vector3::from(velocity);
    let un = n * n.dot(&u);
    let force = -viscosity * radius * (DISK_BROADSIDE * un + DISK_EDGEWISE * (u - un));
    let torque =
        -viscosity * radius.powi(3) * DISK_ROTATION * nalgebra::Vector3::from(angular_velocity);
    // `+ 0.0` turns −0 (from zero components) into 0.
    (
        force.map(|f| f + 0.0).into(),
        torque.map(|t| t + 0.0).into(),
    )
}

/// [`thin_disk_resistance`] against the computed `force` (N) and `torque` (N·mm, about the
/// centre) on the disk.
pub fn thin_disk_reference(
    viscosity: f64,
    radius: f64,
    normal: [f64; 3],
    velocity: [f64; 3],
    angular_velocity: [f64; 3],
    (force, torque): ([f64; 3], [f64; 3]),
) -> ThinDiskReference {
    let (force_ref, torque_ref) =
        thin_disk_resistance(viscosity, radius, normal, velocity, angular_velocity);
    let rel = |value: [f64; 3], reference: [f64; 3]| {
        let r = nalgebra::Vector3::from(reference);
        (r.norm() > 0.0).then(|| (nalgebra::Vector3::from(value) - r).norm() / r.norm())
    };
    ThinDiskReference {
        definition: "infinitely thin disk of radius a in an unbounded Stokes fluid: F = -16 mu \
                     a U broadside, -(32/3) mu a U edgewise, T = -(32/3) mu a^3 Omega about the \
                     axis or a diameter (Lamb 1932 §339; Happel & Brenner 1965 §4.26)"
            .into(),
        radius,
        force_n: force_ref,
        torque_n_mm: torque_ref,
        rel_error_force: rel(force, force_ref),
        rel_error_torque: rel(torque, torque_ref),
    }
}

// ---------------------------------------------------------------------------------------------
// 5. Magnetoelastic elastica: a cantilever with a magnetized segment in a uniform field
// ---------------------------------------------------------------------------------------------

/// Tip angle φ(L) (rad) of an inextensible Euler–Bernoulli cantilever whose segment
/// `s ∈ [(1 − fraction) L, L]` carries remanent magnetization along its tangent, in a uniform
/// field at angle ψ from the undeformed axis (in the bending plane).
///
/// Derivation (ours; the hard-magnetic rod model of Lum et al. 2016 and Zhao et al. 2019):
/// the couple per length `m_r A b sin(ψ − φ)` acts on the magnetized part (A = W t the
/// cross-section; m = tangent because m follows the mid-surface), and with no distributed
/// force and a free end the internal force vanishes, so moment balance is
/// `EI φ'' + m_r A b χ(s) sin(ψ − φ) = 0`, φ(0) = 0, φ'(L) = 0. In s̃ = s/L:
/// `φ'' = −λ χ sin(ψ − φ)` with `λ = m_r A b L² / EI = 12 m_r b L² / (E t²)`. Solved by shooting
/// from the tip (φ(1) = φ_tip, φ'(1) = 0, integrated to s̃ = 0 by classical RK4 with 4000
/// steps, the grid aligned with the segment's start) and bisection for φ(0) = 0 on the
/// branch nearest ψ (0 < ψ ≤ π).
pub fn magnetic_strip_tip_angle(lambda: f64, psi: f64, fraction: f64) -> f64 {
    // φ(0) from the tip state (φ_tip, 0), integrating s̃ from 1 down to 0 in two stretches
    // (magnetized, then bare) so that χ is constant within each RK4 stretch
    let base = |tip: f64| -> f64 {
        let march = |y: [f64; 2], length: f64, chi: f64, n: usize| -> [f64; 2] {
            let rhs = |y: [f64; 2]| [y[1], -lambda * chi * (psi - y[0]).sin()];
            let h = -length / n as f64;
            let mut y = y;
            for _ in 0..n {
                let k1 = rhs(y);
                let k2 = rhs([y[0] + 0.5 * h * k1[0], y[1] + 0.5 * h * k1[1]]);
                let k3 = rhs([y[0] + 0.5 * h * k2[0], y[1] + 0.5 * h * k2[1]]);
                let k4 = rhs([y[0] + h * k3[0], y[1] + h * k3[1]]);
                for i in 0..2 {
                    y[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
                }
            }
            y
        };
        let steps = |length: f64| ((4000.0 * length).ceil() as usize).max(1);
        let y = march([tip, 0.0], fraction, 1.0, steps(fraction));
        let y = if fraction < 1.0 {
            march(y, 1.0 - fraction, 0.0, steps(1.0 - fraction))
        } else {
            y
        };
        y[0]
    };
    // The physical root is the one nearest ψ: going back from the tip, φ falls away from ψ
    // (φ = ψ is a saddle of φ'' = λ sin(φ − ψ)), and for large λ trajectories that start
    // further from ψ swing past 0 and back, so φ(0) is not monotone in φ_tip. Scan the
    // distance δ = ψ − φ_tip upwards on a log grid from 1e-15 ψ for the first sign change,
    // then bisect inside it.
    let at = |delta: f64| base(psi - delta);
    let mut lo = 1e-15 * psi;
    let mut hi = lo;
    let mut found = false;
    for k in 1..=240 {
        let next = psi * 10f64.powf(-15.0 + 15.0 * k as f64 / 240.0);
        if at(next) <= 0.0 {
            hi = next;
            found = true;
            break;
        }
        lo = next;
    }
    if !found {
        return 0.0; // no bending (ψ = 0 or λ = 0)
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if at(mid) > 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi - lo <= 1e-16 * psi {
            break;
        }
    }
    psi - 0.5 * (lo + hi)
}

// ---------------------------------------------------------------------------------------------
// Numerical building blocks
// ---------------------------------------------------------------------------------------------

/// Stop the duplication once every argument is within this relative distance of the mean: the
/// truncated Taylor series is then accurate to ≈ ε⁶ (Carlson 1995, §2).
const CARLSON_TOL: f64 = 1e-3;

/// Carlson's R_F(x, y, z) = ½ ∫₀^∞ dt / √((t+x)(t+y)(t+z)), x, y, z ≥ 0, at most one zero.
///
/// Duplication theorem R_F(x, y, z) = R_F((x+λ)/4, (y+λ)/4, (z+λ)/4), λ = √x√y + √y√z + √z√x,
/// until the arguments nearly coincide, then the fifth-order expansion about their mean A:
/// R_F ≈ A^{−1/2} (1 − E₂/10 + E₃/14 + E₂²/24 − 3E₂E₃/44) (Carlson 1995; DLMF 19.36.1).
fn carlson_rf(mut x: f64, mut y: f64, mut z: f64) -> f64 {
    debug_assert!(
        x >= 0.0 && y >= 0.0 && z >= 0.0,
        "carlson_rf: negative argument"
    );
    for _ in 0..200 {
        let a = (x + y + z) / 3.0;
        let dx = 1.0 - x / a;
        let dy = 1.0 - y / a;
        let dz = 1.0 - z / a;
        if dx.abs().max(dy.abs()).max(dz.abs()) < CARLSON_TOL {
            let dz = -(dx + dy);
            let e2 = dx * dy - dz * dz;
            let e3 = dx * dy * dz;
            return (1.0 - e2 / 10.0 + e3 / 14.0 + e2 * e2 / 24.0 - 3.0 * e2 * e3 / 44.0)
                / a.sqrt();
        }
        let (sx, sy, sz) = (x.sqrt(), y.sqrt(), z.sqrt());
        let lambda = sx * sy + sy * sz + sz * sx;
        x = 0.25 * (x + lambda);
        y = 0.25 * (y + lambda);
        z = 0.25 * (z + lambda);
    }
    unreachable!("carlson_rf: duplication did not converge")
}

/// Carlson's R_D(x, y, z) = (3/2) ∫₀^∞ dt / ((t+z) √((t+x)(t+y)(t+z))), x, y ≥ 0 (not both
/// zero), z > 0.
///
/// Duplication R_D(x, y, z) = 3 / (√z (z+λ)) + ¼ R_D((x+λ)/4, (y+λ)/4, (z+λ)/4) (scaled by
/// 4^{−m} at step m), then the expansion about A = (x + y + 3z)/5:
/// A^{−3/2} (1 − 3E₂/14 + E₃/6 + 9E₂²/88 − 3E₄/22 − 9E₂E₃/52 + 3E₅/26) (DLMF 19.36.2).
fn carlson_rd(mut x: f64, mut y: f64, mut z: f64) -> f64 {
    debug_assert!(x >= 0.0 && y >= 0.0 && z > 0.0, "carlson_rd: bad argument");
    let mut sum = 0.0;
    let mut scale = 1.0;
    for _ in 0..200 {
        let a = (x + y + 3.0 * z) / 5.0;
        let dx = 1.0 - x / a;
        let dy = 1.0 - y / a;
        let dz = 1.0 - z / a;
        if dx.abs().max(dy.abs()).max(dz.abs()) < CARLSON_TOL {
            let dz = -(dx + dy) / 3.0;
            let xy = dx * dy;
            let zz = dz * dz;
            let e2 = xy - 6.0 * zz;
            let e3 = (3.0 * xy - 8.0 * zz) * dz;
            let e4 = 3.0 * (xy - zz) * zz;
            let e5 = xy * zz * dz;
            let series = 1.0 - 3.0 * e2 / 14.0 + e3 / 6.0 + 9.0 * e2 * e2 / 88.0
                - 3.0 * e4 / 22.0
                - 9.0 * e2 * e3 / 52.0
                + 3.0 * e5 / 26.0;
            return 3.0 * sum + scale * series / (a * a.sqrt());
        }
        let (sx, sy, sz) = (x.sqrt(), y.sqrt(), z.sqrt());
        let lambda = sx * sy + sy * sz + sz * sx;
        sum += scale / (sz * (z + lambda));
        scale *= 0.25;
        x = 0.25 * (x + lambda);
        y = 0.25 * (y + lambda);
        z = 0.25 * (z + lambda);
    }
    unreachable!("carlson_rd: duplication did not converge")
}

/// ∫ₐᵇ f by the 32-point Gauss–Legendre rule (for integrands analytic near [a, b]).
fn gauss_legendre(a: f64, b: f64, f: impl Fn(f64) -> f64) -> f64 {
    static RULE: OnceLock<Vec<(f64, f64)>> = OnceLock::new();
    let rule = RULE.get_or_init(|| gauss_legendre_01(32));
    integrate_gauss_legendre(rule, a, b, f)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(actual: f64, expected: f64, tol: f64, what: &str) {
        assert!(
            (actual - expected).abs() <= tol,
            "{what}: got {actual:.15e}, expected {expected:.15e} (tol {tol:e})"
        );
    }

    // ----- Sze table -----

    #[test]
    fn sze_table_shape() {
        let t = sze_end_shear_table();
        assert_eq!(t.len(), 20);
        assert!(t
            .windows(2)
            .all(|w| w[1].load_fraction > w[0].load_fraction));
        assert!(t.windows(2).all(|w| w[1].minus_u_tip > w[0].minus_u_tip));
        assert!(t.windows(2).all(|w| w[1].w_tip > w[0].w_tip));
        assert_eq!(
            t[0],
            SzePoint {
                load_fraction: 0.05,
                minus_u_tip: 0.026,
                w_tip: 0.663
            }
        );
        assert_eq!(
            t[19],
            SzePoint {
                load_fraction: 1.0,
                minus_u_tip: 3.286,
                w_tip: 6.698
            }
        );
        assert_eq!(SZE_END_SHEAR_PMAX, 4.0);
    }

    /// Sze's S4R 16×1 result against the elastica at k = P L²/EI = 4 P/P_max (L = 10, EI =
    /// 100): the coarse FE reference should agree to its ~0.1 % quality (observed ≤ 0.0035 mm).
    #[test]
    fn sze_table_matches_elastica() {
        let length = 10.0;
        for row in sze_end_shear_table() {
            let e = elastica_tip_load(4.0 * row.load_fraction);
            close(
                row.w_tip,
                length * e.w_over_l,
                0.005,
                "Sze w_tip vs elastica",
            );
            close(
                row.minus_u_tip,
                length * e.minus_u_over_l,
                0.005,
                "Sze -u_tip vs elastica",
            );
        }
    }

    // ----- end moment -----

    /// reference-data.md §2 (Sze et al. 2004 §3.2): L = 12, M_max = 2π M0.
    #[test]
    fn end_moment_reference_values() {
        let cases = [
            (0.25, -4.361, 7.639),
            (0.5, -12.000, 7.639),
            (0.75, -14.546, 2.546),
            (1.0, -12.000, 0.000),
        ];
        for (fraction, ux, uz) in cases {
            let [x, z] = end_moment_exact(12.0, 2.0 * std::f64::consts::PI * fraction);
            close(x, ux, 1e-3, "end moment u_x");
            close(z, uz, 1e-3, "end moment u_z");
        }
    }

    #[test]
    fn end_moment_small_moment_limit() {
        assert_eq!(end_moment_exact(12.0, 0.0), [0.0, 0.0]);
        // Continuity across the series switch at φ = 1 and against the direct formula.
        for phi in [1.0 - 1e-12, 1.0, 1.0 + 1e-12, 0.3, -0.7, 1e-3, -2.5] {
            let [x, z] = end_moment_exact(1.0, phi);
            close(x, phi.sin() / phi - 1.0, 1e-15, "u_x/L vs direct");
            let half = (0.5 * phi).sin();
            close(z, 2.0 * half * half / phi, 1e-15, "u_z/L vs direct");
        }
        // Leading terms u_x/L → −φ²/6, u_z/L → φ/2, next terms relatively −φ²/20 and −φ²/12.
        for phi in [1e-4, 1e-8, -1e-12, 1e-300] {
            let [x, z] = end_moment_exact(1.0, phi);
            let rel = 1e-15 + phi * phi / 10.0;
            close(x, -phi * phi / 6.0, rel * phi * phi, "u_x/L small φ");
            close(z, 0.5 * phi, rel * phi.abs(), "u_z/L small φ");
        }
    }

    // ----- Carlson integrals and quadrature -----

    /// Test values from Carlson (1995) §3 and the complete integrals K, E at m = ½
    /// (K = Γ(¼)²/(4√π)).
    #[test]
    fn carlson_integrals() {
        close(
            carlson_rf(1.0, 2.0, 0.0),
            1.311_028_777_146_1,
            1e-13,
            "R_F(1,2,0)",
        );
        close(
            carlson_rf(2.0, 3.0, 4.0),
            0.584_082_841_677_15,
            1e-13,
            "R_F(2,3,4)",
        );
        close(
            carlson_rd(0.0, 2.0, 1.0),
            1.797_210_352_103_4,
            1e-13,
            "R_D(0,2,1)",
        );
        close(
            carlson_rd(2.0, 3.0, 4.0),
            0.165_105_272_942_61,
            1e-13,
            "R_D(2,3,4)",
        );
        let k = carlson_rf(0.0, 0.5, 1.0);
        let e = k - carlson_rd(0.0, 0.5, 1.0) / 6.0;
        close(k, 1.854_074_677_301_372, 1e-14, "K(1/2)");
        close(e, 1.350_643_881_047_675, 1e-14, "E(1/2)");
    }

    // ----- elastica -----

    /// Sze et al. (2004) / Mattiasson (1981): k = 4 gives w/L = 0.669964, −u/L = 0.328941.
    #[test]
    fn elastica_k4_tabulated() {
        let e = elastica_tip_load(4.0);
        close(e.w_over_l, 0.669_964, 1e-6, "w/L at k=4");
        close(e.minus_u_over_l, 0.328_941, 1e-6, "-u/L at k=4");
    }

    /// Linear beam theory: w/L = k/3, θ_tip = k/2, −u/L = k²/15, relative errors O(k²).
    #[test]
    fn elastica_small_k_is_linear() {
        let k = 1e-3;
        let e = elastica_tip_load(k);
        close(e.w_over_l / (k / 3.0), 1.0, 1e-5, "w/L relative");
        close(e.tip_angle / (k / 2.0), 1.0, 1e-5, "tip angle relative");
        close(
            e.minus_u_over_l / (k * k / 15.0),
            1.0,
            1e-5,
            "-u/L relative",
        );
        // Continuity across the switch to the linear formulas at k = 1e-8.
        for k in [0.999e-8, 1.001e-8, 1e-6] {
            let e = elastica_tip_load(k);
            close(e.w_over_l / (k / 3.0), 1.0, 1e-12, "w/L near switch");
            close(e.tip_angle / (k / 2.0), 1.0, 1e-12, "angle near switch");
            close(
                e.minus_u_over_l / (k * k / 15.0),
                1.0,
                1e-9,
                "-u/L near switch",
            );
        }
        assert_eq!(
            elastica_tip_load(0.0),
            Elastica {
                w_over_l: 0.0,
                minus_u_over_l: 0.0,
                tip_angle: 0.0
            }
        );
    }

    /// Large k: the beam turns within a boundary layer of length O(k^{-1/2}) at the clamp, so
    /// x/L = √(2/k) and 1 − w/L = (2 − √2)/√k up to terms O(e^{−2√k}).
    #[test]
    fn elastica_large_k_asymptote() {
        for k in [1000.0, 1e5] {
            let e = elastica_tip_load(k);
            close(
                e.w_over_l,
                1.0 - (2.0 - 2f64.sqrt()) / k.sqrt(),
                1e-13,
                "w/L asymptote",
            );
            close(
                e.minus_u_over_l,
                1.0 - (2.0 / k).sqrt(),
                1e-13,
                "-u/L asymptote",
            );
            close(e.tip_angle, FRAC_PI_2, 1e-12, "tip angle asymptote");
        }
    }

    #[test]
    fn elastica_is_odd_in_k() {
        let (p, m) = (elastica_tip_load(2.5), elastica_tip_load(-2.5));
        assert_eq!(
            (p.w_over_l, p.minus_u_over_l, p.tip_angle),
            (-m.w_over_l, m.minus_u_over_l, -m.tip_angle)
        );
    }

    /// The two ways of computing −u/L agree where both are accurate (sin α ≈ ½, k ≈ 1.1).
    #[test]
    fn elastica_shortening_branches_agree() {
        for tau in [-0.9, -0.7, -0.5, -0.3] {
            let tip = TipState::from_tau(tau);
            let sqrt_k = tip.length_integral();
            let direct = 1.0 - (2.0 * tip.sin_alpha).sqrt() / sqrt_k;
            close(
                tip.shortening_quadrature(sqrt_k),
                direct,
                2e-15,
                "quadrature vs closed form",
            );
        }
    }

    /// Independent check: integrate θ'' = −k cos θ, x' = cos θ, z' = sin θ from the clamp with
    /// θ(0) = 0, θ'(0) = k x_tip = √(2k sin α) by classical RK4 and compare the tip.
    #[test]
    fn elastica_matches_shooting() {
        for k in [0.3, 1.0, 4.0, 16.0, 60.0] {
            let e = elastica_tip_load(k);
            let steps = 40_000;
            let h = 1.0 / steps as f64;
            let rhs = |y: [f64; 4]| [y[1], -k * y[0].cos(), y[0].cos(), y[0].sin()];
            let mut y = [0.0, (2.0 * k * e.tip_angle.sin()).sqrt(), 0.0, 0.0];
            let axpy = |y: [f64; 4], a: f64, d: [f64; 4]| std::array::from_fn(|i| y[i] + a * d[i]);
            for _ in 0..steps {
                let k1 = rhs(y);
                let k2 = rhs(axpy(y, 0.5 * h, k1));
                let k3 = rhs(axpy(y, 0.5 * h, k2));
                let k4 = rhs(axpy(y, h, k3));
                y = std::array::from_fn(|i| {
                    y[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
                });
            }
            close(y[0], e.tip_angle, 1e-9, "θ(1)");
            close(y[1], 0.0, 1e-7 * k, "θ'(1)");
            close(1.0 - y[2], e.minus_u_over_l, 1e-9, "-u/L");
            close(y[3], e.w_over_l, 1e-9, "w/L");
        }
    }

    #[test]
    fn elastica_curve_is_monotone() {
        let ks: Vec<f64> = (0..=200).map(|i| 5.0 * i as f64).collect();
        let curve = elastica_tip_load_curve(&ks);
        assert_eq!(curve.len(), ks.len());
        for w in curve.windows(2) {
            assert!(w[1].w_over_l > w[0].w_over_l);
            assert!(w[1].minus_u_over_l > w[0].minus_u_over_l);
            assert!(w[1].tip_angle > w[0].tip_angle && w[1].tip_angle < FRAC_PI_2);
        }
    }

    /// Prints the elastica at a few load parameters (`cargo test --release reference -- --nocapture`).
    #[test]
    fn elastica_print_table() {
        for k in [1.0, 2.0, 4.0, 8.0, 16.0, 100.0, 1000.0] {
            let e = elastica_tip_load(k);
            println!(
                "k = {k:7.1}: w/L = {:.12}, -u/L = {:.12}, tip angle = {:.12} rad",
                e.w_over_l, e.minus_u_over_l, e.tip_angle
            );
        }
    }

    #[test]
    fn end_moment_shell_reduces_to_euler_bernoulli_for_thin_strips() {
        // h → 0: the shell closed form tends to Eqs. 46–47
        let eb = end_moment_exact(12.0, 2.0);
        let thin = end_moment_shell(12.0, 1e-6, 2.0);
        assert!((eb[0] - thin[0]).abs() < 1e-12 && (eb[1] - thin[1]).abs() < 1e-12);
        // L/h = 120 at the full roll-up: the tip misses the clamp by about L·κ²h²/6
        let full = end_moment_shell(12.0, 0.1, 2.0 * std::f64::consts::PI);
        let gap = (12.0 + full[0]).hypot(full[1]) / 12.0;
        let kh = 2.0 * std::f64::consts::PI / 120.0;
        assert!((gap / (kh * kh / 6.0) - 1.0).abs() < 0.02, "gap {gap:e}");
    }

    #[test]
    fn faxen_agrees_with_the_exact_table_far_from_the_wall() {
        for &(h, f) in &GOLDMAN_COX_BRENNER[3..] {
            assert!((faxen_wall_drag(h) / f - 1.0).abs() < 1e-3, "h/a = {h}");
        }
        assert_eq!(goldman_cox_brenner(1.12763), Some(2.15148));
        assert_eq!(goldman_cox_brenner(1.2), None);
        assert!((stokes_drag(2.0, 0.1, 0.5) - 1.88496).abs() < 1e-5);
    }

    #[test]
    fn lubrication_asymptote_approaches_the_table_from_below() {
        let below =
            |h: f64| 1.0 - goldman_cox_brenner_lubrication(h) / goldman_cox_brenner(h).unwrap();
        let (near, far) = (below(1.04534), below(1.12763));
        assert!(near > 0.0 && far > near, "{near} {far}");
        close(near, 0.0147, 1e-3, "below the table at h/a = 1.04534");
        close(far, 0.0440, 1e-3, "below the table at h/a = 1.12763");
    }

    #[test]
    fn anticlastic_stiffness_goes_from_beam_to_plate() {
        let nu = 0.3;
        assert_eq!(anticlastic_stiffness_ratio(0.0, 0.1, 1.0, 0.5), 1.0);
        // small curvature: 1 + ν² β² / 30 with Searle's β = b²κ/h
        let (h, b, kappa) = (0.1, 1.0, 0.01);
        let beta = b * b * kappa / h;
        let small = nu * nu * beta * beta / 30.0;
        let r = anticlastic_stiffness_ratio(nu, h, b, kappa);
        close((r - 1.0) / small, 1.0, 1e-3, "small-curvature ratio");
        // wide strips: the plate value, less edge zones of relative width ~ 1/β
        let plate = 1.0 / (1.0 - nu * nu);
        let wide = anticlastic_stiffness_ratio(nu, 0.1, 50.0, 0.5);
        assert!(
            wide < plate && plate - wide < 1e-3 * plate,
            "{wide} vs {plate}"
        );
        assert_eq!(anticlastic_stiffness_ratio(nu, 0.1, 1000.0, 0.5), plate);
        // monotone in κ between the two
        let mut last = 1.0;
        for k in 1..=20 {
            let kappa = 0.05 * k as f64;
            let r = anticlastic_stiffness_ratio(nu, 0.1, 1.0, kappa);
            assert!(r > last && r < plate, "κ = {kappa}: {r}");
            last = r;
        }
    }

    #[test]
    fn magnetic_strip_reduces_to_linear_theory_and_aligns_in_strong_fields() {
        // small λ, full magnetization, ψ = π/2: φ'' = −λ, φ(0) = 0, φ'(1) = 0 → φ(1) = λ/2
        let lambda = 1e-4;
        let tip = magnetic_strip_tip_angle(lambda, std::f64::consts::FRAC_PI_2, 1.0);
        assert!((tip / (0.5 * lambda) - 1.0).abs() < 1e-3, "{tip}");
        // tip segment of length f: φ' = λ min(f, 1 − s̃), so φ(1) = λ (f − f²/2) at small λ
        let f = 0.1;
        let tip = magnetic_strip_tip_angle(lambda, std::f64::consts::FRAC_PI_2, f);
        let linear = lambda * (f - 0.5 * f * f);
        assert!((tip / linear - 1.0).abs() < 1e-3, "{tip} vs {linear}");
        // a strong field aligns the tip with it
        let tip = magnetic_strip_tip_angle(200.0, 1.0, 1.0);
        assert!((tip - 1.0).abs() < 1e-3, "{tip}");
    }

    #[test]
    fn thin_disk_resistance_splits_normal_and_in_plane_motion() {
        // μ = 2 N·s/mm², a = 0.5 mm, normal +z: broadside 16·2·0.5 = 16 N per mm/s, edgewise
        // 32/3 N per mm/s, rotation (32/3)·2·0.125 = 8/3 N·mm per rad/s.
        let (f, t) =
            thin_disk_resistance(2.0, 0.5, [0.0, 0.0, 3.0], [1.0, 0.0, 2.0], [0.0, 1.0, 3.0]);
        let expect_f = [-32.0 / 3.0, 0.0, -32.0];
        let expect_t = [0.0, -8.0 / 3.0, -8.0];
        for k in 0..3 {
            assert!((f[k] - expect_f[k]).abs() < 1e-12, "{f:?}");
            assert!((t[k] - expect_t[k]).abs() < 1e-12, "{t:?}");
        }
        let r = thin_disk_reference(
            2.0,
            0.5,
            [0.0, 0.0, 1.0],
            [0.0, 0.0, 1.0],
            [0.0; 3],
            ([0.0, 0.0, -16.16], [0.0; 3]),
        );
        assert!((r.rel_error_force.unwrap() - 0.01).abs() < 1e-12, "{r:?}");
        assert_eq!(r.rel_error_torque, None);
        assert_eq!(r.torque_n_mm, [0.0; 3]);
    }
}
