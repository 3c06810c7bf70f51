//! The geometrically nonlinear MITC3+ element (paper §2.1; Lee, Lee & Bathe 2014; Jeon et al. 2015).
//!
//! Element-local and pure: given the element's reference data ([`ElementRef`]), its state at the
//! start of the current linearisation ([`ElementKin`]: corner positions and nodal triads, bubble
//! included) and the incremental DOFs `q` since then, it returns the internal force vector and
//! the consistent tangent (material + geometric) over the 17 element DOFs
//! `[u0 α0 β0 | u1 α1 β1 | u2 α2 β2 | α4 β4]` (translations in mm, rotations in rad).
//!
//! Kinematics (Eqs. 1, 5, 7): `x = Σ hᵢ (xᵢ + uᵢ) + ξ/2 Σ aᵢ fᵢ dᵢ` with the second-order director
//! `dᵢ = Vnᵢ − αᵢ V2ᵢ + βᵢ V1ᵢ − ½(αᵢ² + βᵢ²) Vnᵢ`, total-Lagrangian Green–Lagrange strains
//! `E_ij = ½ (g_i·g_j − G_i·G_j)` (Eq. 10), St Venant–Kirchhoff with plane stress in the local
//! frame (Eq. 11), and MITC3+ assumed transverse shear strains from six tying points (Eqs. 12–13).
//! Integration: 7 points in-plane (degree 5), 3 Gauss points through the thickness.

// Index loops mirror the equations (nodes k, components i, tying points t) across several
// arrays at once; iterator chains would hide that correspondence.
#![allow(clippy::needless_range_loop)]

use super::material::Material;
use super::triad::Triad;
use crate::numerics::quadrature::{gauss_legendre_3, triangle_radon7};
use nalgebra::{Matrix3, SMatrix, SVector, Vector3};

/// Number of element DOFs: 3 corners × (3 translations + α, β) + bubble (α, β).
pub const NDOF: usize = 17;
pub type EVec = SVector<f64, NDOF>;
pub type EMat = SMatrix<f64, NDOF, NDOF>;
type Dg = SMatrix<f64, 3, NDOF>;

/// Column of α of rotation node `k` (0..3 corners, 3 = bubble); β is the next column.
#[inline]
pub const fn rot_col(k: usize) -> usize {
    if k < 3 {
        5 * k + 3
    } else {
        15
    }
}

/// MITC3+ tying points A..F (Lee, Lee & Bathe 2014), d = 1/10000.
fn tying_points() -> [(f64, f64); 6] {
    let d = 1e-4;
    [
        (1.0 / 6.0, 2.0 / 3.0),
        (2.0 / 3.0, 1.0 / 6.0),
        (1.0 / 6.0, 1.0 / 6.0),
        (1.0 / 3.0 + d, 1.0 / 3.0 - 2.0 * d),
        (1.0 / 3.0 - 2.0 * d, 1.0 / 3.0 + d),
        (1.0 / 3.0 + d, 1.0 / 3.0 + d),
    ]
}

/// Coefficients of the assumed strains (Eqs. 12–13, with Eq. 13 corrected as in the design
/// notes) in terms of the tying values: `γ_rξ^AS = Σ_t a_r[t] γ_rξ^t + b_r[t] γ_sξ^t` and
/// `γ_sξ^AS = Σ_t a_s[t] γ_rξ^t + b_s[t] γ_sξ^t`, at the point (r, s).
fn assumed_shear_coefficients(r: f64, s: f64) -> [[f64; 6]; 4] {
    const A: usize = 0;
    const B: usize = 1;
    const C: usize = 2;
    const D: usize = 3;
    const E: usize = 4;
    const F: usize = 5;
    let (mut ar, mut br, mut as_, mut bs) = ([0.0; 6], [0.0; 6], [0.0; 6], [0.0; 6]);
    // γ_rξ = 2/3 (γ_rξ^B − ½ γ_sξ^B) + 1/3 (γ_rξ^C + γ_sξ^C) + 1/3 ĉ (3s − 1)
    ar[B] += 2.0 / 3.0;
    br[B] -= 1.0 / 3.0;
    ar[C] += 1.0 / 3.0;
    br[C] += 1.0 / 3.0;
    // γ_sξ = 2/3 (γ_sξ^A − ½ γ_rξ^A) + 1/3 (γ_rξ^C + γ_sξ^C) + 1/3 ĉ (1 − 3r)
    bs[A] += 2.0 / 3.0;
    as_[A] -= 1.0 / 3.0;
    as_[C] += 1.0 / 3.0;
    bs[C] += 1.0 / 3.0;
    // ĉ = γ_rξ^F − γ_rξ^D − γ_sξ^F + γ_sξ^E
    for (w, a, b) in [
        ((3.0 * s - 1.0) / 3.0, &mut ar, &mut br),
        ((1.0 - 3.0 * r) / 3.0, &mut as_, &mut bs),
    ] {
        a[F] += w;
        a[D] -= w;
        b[F] -= w;
        b[E] += w;
    }
    [ar, br, as_, bs]
}

/// Interpolation functions at (r, s): `h` (Eq. 4) derivatives and the rotation functions
/// `f1..f3 = h − f4/3`, `f4 = 27 r s (1 − r − s)` (Eq. 5) with their derivatives.
#[derive(Clone, Copy, Debug)]
struct Shape {
    h_r: [f64; 3],
    h_s: [f64; 3],
    f: [f64; 4],
    f_r: [f64; 4],
    f_s: [f64; 4],
}

fn shape(r: f64, s: f64) -> Shape {
    let h = [1.0 - r - s, r, s];
    let (h_r, h_s) = ([-1.0, 1.0, 0.0], [-1.0, 0.0, 1.0]);
    let f4 = 27.0 * r * s * (1.0 - r - s);
    let f4_r = 27.0 * s * (1.0 - 2.0 * r - s);
    let f4_s = 27.0 * r * (1.0 - r - 2.0 * s);
    let mut f = [0.0; 4];
    let mut f_r = [0.0; 4];
    let mut f_s = [0.0; 4];
    for k in 0..3 {
        f[k] = h[k] - f4 / 3.0;
        f_r[k] = h_r[k] - f4_r / 3.0;
        f_s[k] = h_s[k] - f4_s / 3.0;
    }
    f[3] = f4;
    f_r[3] = f4_r;
    f_s[3] = f4_s;
    Shape {
        h_r,
        h_s,
        f,
        f_r,
        f_s,
    }
}

/// State of an element at the start of the current linearisation: corner positions (mm),
/// the triads of its three corner director slots and of its bubble node, and its thickness.
#[derive(Clone, Copy, Debug)]
pub struct ElementKin {
    pub x: [Vector3<f64>; 3],
    pub triads: [Triad; 4],
    pub thickness: f64,
    pub chart: RotationChart,
}

/// How the incremental rotations (α, β) about (V1, V2) move a director.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum RotationChart {
    /// The exact rotation `exp(θ×) Vn`, θ = α V1 + β V2: unit directors at any angle. Its
    /// second-order Taylor expansion is Eq. 7, so the tangent at θ = 0 is the same (default).
    #[default]
    Exact,
    /// Eq. 7 itself: `Vn − α V2 + β V1 − ½(α² + β²) Vn` (director length 1 + O(θ⁴)).
    SecondOrder,
}

/// Directors and their first and second derivatives at the four rotation nodes.
pub(crate) struct Directors {
    pub(crate) d: [Vector3<f64>; 4],
    pub(crate) da: [Vector3<f64>; 4],
    pub(crate) db: [Vector3<f64>; 4],
    /// `∂²d/∂α²`, `∂²d/∂β²`, `∂²d/∂α∂β`.
    pub(crate) daa: [Vector3<f64>; 4],
    pub(crate) dbb: [Vector3<f64>; 4],
    pub(crate) dab: [Vector3<f64>; 4],
}

impl Directors {
    /// `[w·∂²d/∂α², w·∂²d/∂β², w·∂²d/∂α∂β]` at node `n`.
    #[inline(always)]
    fn hess(&self, n: usize, w: &Vector3<f64>) -> [f64; 3] {
        [
            w.dot(&self.daa[n]),
            w.dot(&self.dbb[n]),
            w.dot(&self.dab[n]),
        ]
    }
}

/// `S = sin t / t` and its derivatives with respect to `s = t²`: `[S, dS/ds, d²S/ds²]`
/// (series for small t, where the closed forms cancel).
fn sinc_derivatives(t: f64) -> [f64; 3] {
    let s = t * t;
    if t < 0.1 {
        // S = Σ (−s)^n / (2n+1)!
        let s0 = 1.0 - s / 6.0 + s * s / 120.0 - s * s * s / 5040.0 + s * s * s * s / 362880.0;
        let s1 = -1.0 / 6.0 + s / 60.0 - s * s / 1680.0 + s * s * s / 90720.0;
        let s2 = 1.0 / 60.0 - s / 840.0 + s * s / 30240.0 - s * s * s / 1995840.0;
        [s0, s1, s2]
    } else {
        let (sn, cs) = t.sin_cos();
        [
            sn / t,
            (t * cs - sn) / (2.0 * t * s),
            (3.0 * sn - 3.0 * t * cs - s * sn) / (4.0 * s * s * t),
        ]
    }
}

#[inline(always)]
pub(crate) fn directors(kin: &ElementKin, q: &EVec) -> Directors {
    let z = [Vector3::zeros(); 4];
    let mut out = Directors {
        d: z,
        da: z,
        db: z,
        daa: z,
        dbb: z,
        dab: z,
    };
    for k in 0..4 {
        let t = &kin.triads[k];
        let (a, b) = (q[rot_col(k)], q[rot_col(k) + 1]);
        // u = θ × Vn = −α V2 + β V1
        let u = t.v1 * b - t.v2 * a;
        match kin.chart {
            RotationChart::SecondOrder => {
                // Eq. 7: director increment −α V2 + β V1 − ½(α² + β²) Vn
                out.d[k] = t.vn * (1.0 - 0.5 * (a * a + b * b)) + u;
                out.da[k] = -t.v2 - t.vn * a;
                out.db[k] = t.v1 - t.vn * b;
                out.daa[k] = -t.vn;
                out.dbb[k] = -t.vn;
            }
            RotationChart::Exact => {
                // d = cos t Vn + S(t²) u with S = sin t / t; ∂cos t/∂α = −α S
                let tt = (a * a + b * b).sqrt();
                let [sv, s1, s2] = sinc_derivatives(tt);
                out.d[k] = t.vn * tt.cos() + u * sv;
                out.da[k] = t.vn * (-a * sv) + u * (2.0 * a * s1) - t.v2 * sv;
                out.db[k] = t.vn * (-b * sv) + u * (2.0 * b * s1) + t.v1 * sv;
                out.daa[k] = t.vn * -(sv + 2.0 * a * a * s1) + u * (2.0 * s1 + 4.0 * a * a * s2)
                    - t.v2 * (4.0 * a * s1);
                out.dbb[k] = t.vn * -(sv + 2.0 * b * b * s1)
                    + u * (2.0 * s1 + 4.0 * b * b * s2)
                    + t.v1 * (4.0 * b * s1);
                out.dab[k] =
                    t.vn * (-2.0 * a * b * s1) + u * (4.0 * a * b * s2) + t.v1 * (2.0 * a * s1)
                        - t.v2 * (2.0 * b * s1);
            }
        }
    }
    out
}

/// Corner positions `xᵢ + uᵢ` at the incremental DOFs `q` (mm).
#[inline(always)]
fn corner_positions(kin: &ElementKin, q: &EVec) -> [Vector3<f64>; 3] {
    std::array::from_fn(|k| kin.x[k] + Vector3::new(q[5 * k], q[5 * k + 1], q[5 * k + 2]))
}

/// Adds a 2×2 rotation Hessian block `h = [αα, ββ, αβ]` of node `n` to the element matrix.
#[inline(always)]
fn add_rot_hess_k(k: &mut EMat, n: usize, h: [f64; 3]) {
    let col = rot_col(n);
    k[(col, col)] += h[0];
    k[(col + 1, col + 1)] += h[1];
    k[(col, col + 1)] += h[2];
    k[(col + 1, col)] += h[2];
}

/// Covariant base vectors `g_r, g_s, g_ξ` at one point, their derivatives with respect to the
/// element DOFs, and the coefficients `c2[c][k]` with `∂²g_c/∂α_k² = ∂²g_c/∂β_k² = −c2 Vn_k`.
struct PointKin {
    g: [Vector3<f64>; 3],
    dg: [Dg; 3],
    c2: [[f64; 4]; 3],
}

fn point_kin(
    kin: &ElementKin,
    dir: &Directors,
    xbar: &[Vector3<f64>; 3],
    sh: &Shape,
    xi: f64,
) -> PointKin {
    let half_a = 0.5 * kin.thickness;
    let mut g = [Vector3::zeros(); 3];
    let mut dg = [Dg::zeros(); 3];
    for k in 0..3 {
        g[0] += xbar[k] * sh.h_r[k];
        g[1] += xbar[k] * sh.h_s[k];
        for i in 0..3 {
            dg[0][(i, 5 * k + i)] = sh.h_r[k];
            dg[1][(i, 5 * k + i)] = sh.h_s[k];
        }
    }
    let mut c2 = [[0.0; 4]; 3];
    for k in 0..4 {
        let coef = [
            xi * half_a * sh.f_r[k],
            xi * half_a * sh.f_s[k],
            half_a * sh.f[k],
        ];
        let col = rot_col(k);
        for c in 0..3 {
            g[c] += dir.d[k] * coef[c];
            dg[c].set_column(col, &(dir.da[k] * coef[c]));
            dg[c].set_column(col + 1, &(dir.db[k] * coef[c]));
            c2[c][k] = coef[c];
        }
    }
    PointKin { g, dg, c2 }
}

/// `∂(g_c·g_d)/∂q` as a row vector.
fn metric_gradient(p: &PointKin, c: usize, d: usize) -> SMatrix<f64, 1, NDOF> {
    p.g[c].transpose() * p.dg[d] + p.g[d].transpose() * p.dg[c]
}

/// Reference data of one integration point: the metric `G_rr, G_ss, G_rs` of the undeformed
/// configuration and `w J C_cov`, the constitutive matrix in covariant components
/// `[E_rr, E_ss, 2E_rs, 2E_rξ, 2E_sξ]` times the integration weight and volume Jacobian.
#[derive(Clone, Copy, Debug)]
struct IpRef {
    metric: [f64; 3],
    c: SMatrix<f64, 5, 5>,
}

/// How the in-plane Green–Lagrange strains vary through the thickness.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ThicknessStrain {
    /// First order in ξ: `E(ξ) = E⁰ + ξ E¹`, the ξ² term of Eq. 10 dropped as in shell theory.
    /// The moment–curvature law is then exactly linear (M = EI κ), as in the Euler–Bernoulli
    /// and elastica references; the transverse shear strains are linear in ξ either way (default).
    #[default]
    Linear,
    /// The complete Green–Lagrange strain of the 3-D kinematics (Eq. 10), quadratic in ξ. With
    /// St Venant–Kirchhoff it softens bending by ≈ 0.3 (κh)² (≈ 8e-4 in the full roll-up).
    Full,
}

/// Reference data of one in-plane point for the first-order path: reference metric values at
/// ξ = 0 and their ξ-slopes, and the thickness moments `C^m = Σ_l w_l ξ_l^m J_l C_l`, m = 0, 1, 2.
#[derive(Clone, Copy, Debug)]
struct LinearRef {
    p0: [f64; 3],
    p1: [f64; 3],
    c: [SMatrix<f64, 5, 5>; 3],
}

/// Precomputed reference data of one element (depends only on the undeformed geometry).
#[derive(Clone, Debug)]
pub struct ElementRef {
    pub strain: ThicknessStrain,
    lin: [LinearRef; 7],
    /// Whether `C¹` vanishes (flat element with uniform director), so cross terms are skipped.
    c1_zero: bool,
    /// Whether additionally `C⁰`, `C²` have no in-plane–shear coupling (flat element with
    /// directors along its normal), so the material tangent takes the structured kernel.
    block_diagonal: bool,
    /// Reference `[x_c·dir]` and `[dir_c·dir]` at the tying points (first-order path).
    tying_lin: [[[f64; 2]; 2]; 6],
    ip: [[IpRef; 3]; 7],
    /// Reference `G_r·G_ξ`, `G_s·G_ξ` at the tying points, per thickness level.
    tying_metric: [[[f64; 2]; 6]; 3],
    /// Undeformed mid-surface area (mm²).
    pub area: f64,
}

/// Shape data shared by all elements.
struct Tables {
    ip: [(Shape, f64, [[f64; 6]; 4]); 7],
    tying: [Shape; 6],
    levels: [(f64, f64); 3],
}

fn tables() -> &'static Tables {
    static T: std::sync::OnceLock<Tables> = std::sync::OnceLock::new();
    T.get_or_init(|| {
        // in-plane: Radon's 7 points (r, s) = (ζ₂, ζ₁), weights on the reference area ½
        let r7 = triangle_radon7();
        let ty = tying_points();
        Tables {
            ip: std::array::from_fn(|p| {
                let [_, s, r] = r7.bary[p];
                let w = 0.5 * r7.weight[p];
                (shape(r, s), w, assumed_shear_coefficients(r, s))
            }),
            tying: std::array::from_fn(|t| shape(ty[t].0, ty[t].1)),
            levels: gauss_legendre_3(),
        }
    })
}

/// Transformation from covariant strain components `[E_rr, E_ss, 2E_rs, 2E_rξ, 2E_sξ]` to the
/// local Cartesian `[ε11, ε22, γ12, γ13, γ23]` (e₃ along `G_ξ`); `E_ξξ` is not part of the
/// plane-stress model. Returns the matrix and the volume Jacobian `G_r · (G_s × G_ξ)`.
fn local_transformation(
    gr: &Vector3<f64>,
    gs: &Vector3<f64>,
    gx: &Vector3<f64>,
) -> (SMatrix<f64, 5, 5>, f64) {
    let jac = Matrix3::from_columns(&[*gr, *gs, *gx]);
    let det = jac.determinant();
    let inv = jac.try_inverse().unwrap_or_else(Matrix3::zeros);
    let e3 = gx.normalize();
    let e1 = (gr - e3 * gr.dot(&e3)).normalize();
    let e2 = e3.cross(&e1);
    let e = [e1, e2, e3];
    // c[i][a] = G^i · e_a, with G^i the rows of the inverse Jacobian
    let c: [[f64; 3]; 3] =
        std::array::from_fn(|i| std::array::from_fn(|a| inv.row(i).transpose().dot(&e[a])));
    let pairs = [(0, 0), (1, 1), (0, 1), (0, 2), (1, 2)];
    let mut t = SMatrix::<f64, 5, 5>::zeros();
    for (row, &(a, b)) in pairs.iter().enumerate() {
        let eng = if a == b { 1.0 } else { 2.0 };
        let sym = |i: usize, j: usize| 0.5 * (c[i][a] * c[j][b] + c[j][a] * c[i][b]);
        t[(row, 0)] = eng * c[0][a] * c[0][b];
        t[(row, 1)] = eng * c[1][a] * c[1][b];
        t[(row, 2)] = eng * sym(0, 1);
        t[(row, 3)] = eng * sym(0, 2);
        t[(row, 4)] = eng * sym(1, 2);
    }
    (t, det)
}

impl ElementRef {
    /// Reference data from the undeformed element state (`kin` at the reference configuration).
    pub fn new(kin: &ElementKin, material: &Material, strain: ThicknessStrain) -> ElementRef {
        let tb = tables();
        let q = EVec::zeros();
        let dir = directors(kin, &q);
        let d = material.local_matrix();
        let ip = std::array::from_fn(|p| {
            let (sh, w, _) = &tb.ip[p];
            std::array::from_fn(|l| {
                let (xi, wl) = tb.levels[l];
                let pk = point_kin(kin, &dir, &kin.x, sh, xi);
                let (t, det) = local_transformation(&pk.g[0], &pk.g[1], &pk.g[2]);
                IpRef {
                    metric: [
                        pk.g[0].norm_squared(),
                        pk.g[1].norm_squared(),
                        pk.g[0].dot(&pk.g[1]),
                    ],
                    c: t.transpose() * d * t * (w * wl * det),
                }
            })
        });
        let tying_metric = std::array::from_fn(|l| {
            std::array::from_fn(|t| {
                let pk = point_kin(kin, &dir, &kin.x, &tb.tying[t], tb.levels[l].0);
                [pk.g[0].dot(&pk.g[2]), pk.g[1].dot(&pk.g[2])]
            })
        });
        let area = 0.5 * (kin.x[1] - kin.x[0]).cross(&(kin.x[2] - kin.x[0])).norm();
        let lin: [LinearRef; 7] = std::array::from_fn(|p| {
            let m = mid_kin(kin, &dir, &kin.x, &tb.ip[p].0);
            let (p0, p1) = inplane_metric(&m);
            let ipp: &[IpRef; 3] = &ip[p];
            let c = std::array::from_fn(|pow| {
                (0..3)
                    .map(|l| ipp[l].c * tb.levels[l].0.powi(pow as i32))
                    .sum::<SMatrix<f64, 5, 5>>()
            });
            LinearRef { p0, p1, c }
        });
        let scale = lin.iter().map(|l| l.c[0].amax()).fold(0.0, f64::max);
        let c1_zero = lin.iter().all(|l| l.c[1].amax() <= 1e-13 * scale);
        let decoupled = |c: &SMatrix<f64, 5, 5>| {
            (0..3).all(|a| (3..5).all(|b| c[(a, b)].abs() <= 1e-13 * scale))
        };
        let block_diagonal =
            c1_zero && lin.iter().all(|l| decoupled(&l.c[0]) && decoupled(&l.c[2]));
        let tying_lin = std::array::from_fn(|t| {
            let m = mid_kin(kin, &dir, &kin.x, &tb.tying[t]);
            [
                [m.x[0].dot(&m.dir), m.x[1].dot(&m.dir)],
                [m.dc[0].dot(&m.dir), m.dc[1].dot(&m.dir)],
            ]
        });
        ElementRef {
            strain,
            lin,
            c1_zero,
            block_diagonal,
            tying_lin,
            ip,
            tying_metric,
            area,
        }
    }
}

/// Strains of one tying point at one level: the values `[γ_rξ, γ_sξ]`, their gradients, and
/// the point kinematics (kept for the geometric stiffness).
struct TyingEval {
    gamma: [f64; 2],
    grad: [SMatrix<f64, 1, NDOF>; 2],
    pk: PointKin,
}

/// Internal force `f = ∂W/∂q` and, when `want_tangent`, the consistent tangent `K = ∂f/∂q`
/// (material + geometric) of the element at incremental DOFs `q` (Eqs. 15 and 17).
pub fn internal_force(
    eref: &ElementRef,
    kin: &ElementKin,
    q: &EVec,
    want_tangent: bool,
) -> (EVec, EMat) {
    match eref.strain {
        ThicknessStrain::Linear => internal_force_linear(eref, kin, q, want_tangent),
        ThicknessStrain::Full => internal_force_full(eref, kin, q, want_tangent),
    }
}

/// The complete-strain path: every one of the 7 × 3 points evaluated on its own.
fn internal_force_full(
    eref: &ElementRef,
    kin: &ElementKin,
    q: &EVec,
    want_tangent: bool,
) -> (EVec, EMat) {
    let tb = tables();
    let dir = directors(kin, q);
    let xbar = corner_positions(kin, q);
    let mut f = EVec::zeros();
    let mut k = EMat::zeros();
    // tying weights W[l][t] = [∂W/∂γ_rξ^t, ∂W/∂γ_sξ^t] accumulated over the integration points
    let mut tw = [[[0.0f64; 2]; 6]; 3];
    let mut tyings: Vec<[TyingEval; 6]> = Vec::with_capacity(3);
    for l in 0..3 {
        let xi = tb.levels[l].0;
        tyings.push(std::array::from_fn(|t| {
            let pk = point_kin(kin, &dir, &xbar, &tb.tying[t], xi);
            let gm = eref.tying_metric[l][t];
            TyingEval {
                gamma: [pk.g[0].dot(&pk.g[2]) - gm[0], pk.g[1].dot(&pk.g[2]) - gm[1]],
                grad: [metric_gradient(&pk, 0, 2), metric_gradient(&pk, 1, 2)],
                pk,
            }
        }));
    }
    for p in 0..7 {
        let (sh, _, coef) = &tb.ip[p];
        let [ar, br, as_, bs] = coef;
        for l in 0..3 {
            let ipr = &eref.ip[p][l];
            let pk = point_kin(kin, &dir, &xbar, sh, tb.levels[l].0);
            let ty = &tyings[l];
            let mut e = SVector::<f64, 5>::zeros();
            let mut b = SMatrix::<f64, 5, NDOF>::zeros();
            e[0] = 0.5 * (pk.g[0].norm_squared() - ipr.metric[0]);
            e[1] = 0.5 * (pk.g[1].norm_squared() - ipr.metric[1]);
            e[2] = pk.g[0].dot(&pk.g[1]) - ipr.metric[2];
            b.set_row(0, &(pk.g[0].transpose() * pk.dg[0]));
            b.set_row(1, &(pk.g[1].transpose() * pk.dg[1]));
            b.set_row(2, &metric_gradient(&pk, 0, 1));
            let mut row_r = SMatrix::<f64, 1, NDOF>::zeros();
            let mut row_s = SMatrix::<f64, 1, NDOF>::zeros();
            for t in 0..6 {
                e[3] += ar[t] * ty[t].gamma[0] + br[t] * ty[t].gamma[1];
                e[4] += as_[t] * ty[t].gamma[0] + bs[t] * ty[t].gamma[1];
                row_r += ty[t].grad[0] * ar[t] + ty[t].grad[1] * br[t];
                row_s += ty[t].grad[0] * as_[t] + ty[t].grad[1] * bs[t];
            }
            b.set_row(3, &row_r);
            b.set_row(4, &row_s);
            let s = ipr.c * e; // weighted stress conjugate to e
            f += b.transpose() * s;
            if !want_tangent {
                continue;
            }
            let cb = ipr.c * b;
            k.gemm_tr(1.0, &b, &cb, 1.0);
            add_inplane_geometric(&mut k, &pk, &dir, [s[0], s[1], s[2]]);
            for t in 0..6 {
                tw[l][t][0] += s[3] * ar[t] + s[4] * as_[t];
                tw[l][t][1] += s[3] * br[t] + s[4] * bs[t];
            }
        }
    }
    if want_tangent {
        add_shear_geometric(&mut k, &tyings, &tw, &dir);
    }
    (f, k)
}

/// Geometric stiffness of the in-plane strains: `Σ τ_cd Dg_cᵀ Dg_d` plus the second-order
/// director terms on the rotation diagonal, τ = [[S_rr, S_rs], [S_rs, S_ss]].
fn add_inplane_geometric(k: &mut EMat, pk: &PointKin, dir: &Directors, s: [f64; 3]) {
    let tau = [[s[0], s[2]], [s[2], s[1]]];
    let m_r = pk.dg[0] * tau[0][0] + pk.dg[1] * tau[0][1];
    let m_s = pk.dg[0] * tau[1][0] + pk.dg[1] * tau[1][1];
    k.gemm_tr(1.0, &pk.dg[0], &m_r, 1.0);
    k.gemm_tr(1.0, &pk.dg[1], &m_s, 1.0);
    for n in 0..4 {
        let mut acc = [0.0; 3];
        for c in 0..2 {
            let h = dir.hess(n, &pk.g[c]);
            for d in 0..2 {
                let w = tau[c][d] * pk.c2[d][n];
                for i in 0..3 {
                    acc[i] += w * h[i];
                }
            }
        }
        add_rot_hess_k(k, n, acc);
    }
}

/// Geometric stiffness of the assumed transverse shear strains, through the tying points:
/// `Σ_t W_t ∂²(g_c·g_ξ)^t`, with `Dg_ξ` independent of ξ so the levels are summed first.
fn add_shear_geometric(
    k: &mut EMat,
    tyings: &[[TyingEval; 6]],
    tw: &[[[f64; 2]; 6]; 3],
    dir: &Directors,
) {
    for t in 0..6 {
        let mut m = Dg::zeros();
        let mut acc = [[0.0f64; 3]; 4];
        for l in 0..3 {
            let pk = &tyings[l][t].pk;
            let [wr, ws] = tw[l][t];
            m += pk.dg[0] * wr + pk.dg[1] * ws;
            for n in 0..4 {
                let h1 = dir.hess(n, &(pk.g[0] * wr + pk.g[1] * ws));
                let h2 = dir.hess(n, &pk.g[2]);
                let w2 = wr * pk.c2[0][n] + ws * pk.c2[1][n];
                for i in 0..3 {
                    acc[n][i] += pk.c2[2][n] * h1[i] + w2 * h2[i];
                }
            }
        }
        let dgx = &tyings[0][t].pk.dg[2];
        k.gemm_tr(1.0, dgx, &m, 1.0);
        k.gemm_tr(1.0, &m, dgx, 1.0);
        for n in 0..4 {
            add_rot_hess_k(k, n, acc[n]);
        }
    }
}

/// Rotation-DOF part of a derivative: column `j = 2k + {0: α, 1: β}` of rotation node k.
type Rot = SMatrix<f64, 3, 8>;
type Row = SMatrix<f64, 1, NDOF>;

/// Element column of rotation index `j`.
#[inline]
fn rot_dof(j: usize) -> usize {
    rot_col(j / 2) + j % 2
}

/// Mid-surface kinematics at one point, split by powers of ξ: `g_c(ξ) = x_c + ξ dc_c`
/// (c = r, s) and `g_ξ = dir`, with their DOF derivatives (`x_c` depends on translations only
/// through `h_kc`; `dc_c` and `dir` on rotations only, through `rd_c` and `r0`), and the
/// second-derivative coefficients: `∂²dc_c/∂α_k² = −c2d[c][k] Vn_k`, `∂²dir/∂α_k² = −c2x[k] Vn_k`.
struct MidKin {
    x: [Vector3<f64>; 2],
    dc: [Vector3<f64>; 2],
    dir: Vector3<f64>,
    rd: [Rot; 2],
    r0: Rot,
    h: [[f64; 3]; 2],
    c2d: [[f64; 4]; 2],
    c2x: [f64; 4],
}

#[inline(always)]
fn mid_kin(kin: &ElementKin, dir: &Directors, xbar: &[Vector3<f64>; 3], sh: &Shape) -> MidKin {
    let half_a = 0.5 * kin.thickness;
    let mut m = MidKin {
        x: [Vector3::zeros(); 2],
        dc: [Vector3::zeros(); 2],
        dir: Vector3::zeros(),
        rd: [Rot::zeros(); 2],
        r0: Rot::zeros(),
        h: [sh.h_r, sh.h_s],
        c2d: [[0.0; 4]; 2],
        c2x: [0.0; 4],
    };
    for k in 0..3 {
        m.x[0] += xbar[k] * sh.h_r[k];
        m.x[1] += xbar[k] * sh.h_s[k];
    }
    for k in 0..4 {
        let coef = [half_a * sh.f_r[k], half_a * sh.f_s[k], half_a * sh.f[k]];
        for c in 0..2 {
            m.dc[c] += dir.d[k] * coef[c];
            m.rd[c].set_column(2 * k, &(dir.da[k] * coef[c]));
            m.rd[c].set_column(2 * k + 1, &(dir.db[k] * coef[c]));
            m.c2d[c][k] = coef[c];
        }
        m.dir += dir.d[k] * coef[2];
        m.r0.set_column(2 * k, &(dir.da[k] * coef[2]));
        m.r0.set_column(2 * k + 1, &(dir.db[k] * coef[2]));
        m.c2x[k] = coef[2];
    }
    m
}

/// `vᵀ T_c`: the row of `v · ∂x_c/∂q` (translation columns only).
#[inline(always)]
fn t_row(h: &[f64; 3], v: &Vector3<f64>) -> Row {
    let mut r = Row::zeros();
    for k in 0..3 {
        for i in 0..3 {
            r[5 * k + i] = h[k] * v[i];
        }
    }
    r
}

/// `vᵀ R`: the row of `v · ∂w/∂q` for a rotation-only derivative `R` (rotation columns only).
#[inline(always)]
fn r_row(rot: &Rot, v: &Vector3<f64>) -> Row {
    let vr = v.transpose() * rot;
    let mut r = Row::zeros();
    for j in 0..8 {
        r[rot_dof(j)] = vr[j];
    }
    r
}

/// In-plane metric values `[P_rr, P_ss, P_rs]` at ξ = 0 and their ξ-slopes, as strain
/// components `[E_rr, E_ss, 2E_rs]` use them (`½ g_r·g_r`, `½ g_s·g_s`, `g_r·g_s`).
#[inline(always)]
fn inplane_metric(m: &MidKin) -> ([f64; 3], [f64; 3]) {
    (
        [
            0.5 * m.x[0].norm_squared(),
            0.5 * m.x[1].norm_squared(),
            m.x[0].dot(&m.x[1]),
        ],
        [
            m.x[0].dot(&m.dc[0]),
            m.x[1].dot(&m.dc[1]),
            m.x[0].dot(&m.dc[1]) + m.dc[0].dot(&m.x[1]),
        ],
    )
}

/// Tying-point strains of the first-order path: `γ_c = γ⁰_c + ξ γ¹_c` (c = r, s) and gradients.
struct TyingLin {
    g0: [f64; 2],
    g1: [f64; 2],
    b0: [Row; 2],
    b1: [Row; 2],
    m: MidKin,
}

/// Strains and gradients `e = e⁰ + ξ e¹`, `B = B⁰ + ξ B¹` of one in-plane point, with the
/// MITC3+ assumed transverse shear (rows 3, 4) interpolated from the tying points.
#[inline(always)]
fn point_strains_linear(
    lr: &LinearRef,
    m: &MidKin,
    coef: &[[f64; 6]; 4],
    ty: &[TyingLin; 6],
    grads: Option<(&mut SMatrix<f64, 5, NDOF>, &mut SMatrix<f64, 5, NDOF>)>,
) -> (SVector<f64, 5>, SVector<f64, 5>) {
    let (p0, p1) = inplane_metric(m);
    let mut e0 = SVector::<f64, 5>::zeros();
    let mut e1 = SVector::<f64, 5>::zeros();
    for c in 0..3 {
        e0[c] = p0[c] - lr.p0[c];
        e1[c] = p1[c] - lr.p1[c];
    }
    let [ar, br, as_, bs] = coef;
    for t in 0..6 {
        e0[3] += ar[t] * ty[t].g0[0] + br[t] * ty[t].g0[1];
        e0[4] += as_[t] * ty[t].g0[0] + bs[t] * ty[t].g0[1];
        e1[3] += ar[t] * ty[t].g1[0] + br[t] * ty[t].g1[1];
        e1[4] += as_[t] * ty[t].g1[0] + bs[t] * ty[t].g1[1];
    }
    // every row of both gradients is overwritten, so the caller's buffers need no clearing
    if let Some((b0, b1)) = grads {
        let [hr, hs] = &m.h;
        b0.set_row(0, &t_row(hr, &m.x[0]));
        b0.set_row(1, &t_row(hs, &m.x[1]));
        b0.set_row(2, &(t_row(hs, &m.x[0]) + t_row(hr, &m.x[1])));
        b1.set_row(0, &(r_row(&m.rd[0], &m.x[0]) + t_row(hr, &m.dc[0])));
        b1.set_row(1, &(r_row(&m.rd[1], &m.x[1]) + t_row(hs, &m.dc[1])));
        b1.set_row(
            2,
            &(r_row(&m.rd[1], &m.x[0])
                + t_row(hr, &m.dc[1])
                + r_row(&m.rd[0], &m.x[1])
                + t_row(hs, &m.dc[0])),
        );
        let (mut s0r, mut s0s, mut s1r, mut s1s) =
            (Row::zeros(), Row::zeros(), Row::zeros(), Row::zeros());
        for t in 0..6 {
            s0r += ty[t].b0[0] * ar[t] + ty[t].b0[1] * br[t];
            s0s += ty[t].b0[0] * as_[t] + ty[t].b0[1] * bs[t];
            s1r += ty[t].b1[0] * ar[t] + ty[t].b1[1] * br[t];
            s1s += ty[t].b1[0] * as_[t] + ty[t].b1[1] * bs[t];
        }
        b0.set_row(3, &s0r);
        b0.set_row(4, &s0s);
        b1.set_row(3, &s1r);
        b1.set_row(4, &s1s);
    }
    (e0, e1)
}

/// Tying-point strains of the first-order path, filled in place (the array is large enough
/// that building it by value costs a measurable copy per element).
#[inline(always)]
fn tyings_linear(
    ty: &mut [TyingLin; 6],
    eref: &ElementRef,
    kin: &ElementKin,
    dir: &Directors,
    xbar: &[Vector3<f64>; 3],
) {
    let tb = tables();
    for (t, out) in ty.iter_mut().enumerate() {
        out.m = mid_kin(kin, dir, xbar, &tb.tying[t]);
        let m = &out.m;
        let r = &eref.tying_lin[t];
        out.g0 = [m.x[0].dot(&m.dir) - r[0][0], m.x[1].dot(&m.dir) - r[0][1]];
        out.g1 = [m.dc[0].dot(&m.dir) - r[1][0], m.dc[1].dot(&m.dir) - r[1][1]];
        for c in 0..2 {
            out.b0[c] = t_row(&m.h[c], &m.dir) + r_row(&m.r0, &m.x[c]);
            out.b1[c] = r_row(&m.r0, &m.dc[c]) + r_row(&m.rd[c], &m.dir);
        }
    }
}

impl TyingLin {
    fn zero() -> Self {
        let z = Vector3::zeros();
        TyingLin {
            g0: [0.0; 2],
            g1: [0.0; 2],
            b0: [Row::zeros(); 2],
            b1: [Row::zeros(); 2],
            m: MidKin {
                x: [z; 2],
                dc: [z; 2],
                dir: z,
                rd: [Rot::zeros(); 2],
                r0: Rot::zeros(),
                h: [[0.0; 3]; 2],
                c2d: [[0.0; 4]; 2],
                c2x: [0.0; 4],
            },
        }
    }
}

/// Geometric-stiffness accumulator in blocks: translation–translation (9×9), translation–
/// rotation (9×8) and rotation–rotation (8×8); scattered into the element matrix at the end.
struct GeoBlocks {
    tt: SMatrix<f64, 9, 9>,
    tr: SMatrix<f64, 9, 8>,
    rr: SMatrix<f64, 8, 8>,
    /// `Σ M_c` of the translation–rotation terms `T_cᵀ M_c`: T_c holds the derivatives of the
    /// linear shape functions, the same at every point, so it is applied once in `scatter`.
    mt: [Rot; 2],
}

impl GeoBlocks {
    fn new() -> Self {
        Self {
            tt: SMatrix::zeros(),
            tr: SMatrix::zeros(),
            rr: SMatrix::zeros(),
            mt: [Rot::zeros(); 2],
        }
    }

    /// `Σ_c T_cᵀ M_c` into the translation–rotation block (`M_c` rotation-only, 3×8).
    fn add_tr(&mut self, h: &[f64; 3], mc: &Rot) {
        for k in 0..3 {
            for i in 0..3 {
                for j in 0..8 {
                    self.tr[(3 * k + i, j)] += h[k] * mc[(i, j)];
                }
            }
        }
    }

    fn add_rot_hess(&mut self, n: usize, h: [f64; 3]) {
        self.rr[(2 * n, 2 * n)] += h[0];
        self.rr[(2 * n + 1, 2 * n + 1)] += h[1];
        self.rr[(2 * n, 2 * n + 1)] += h[2];
        self.rr[(2 * n + 1, 2 * n)] += h[2];
    }

    fn scatter(&mut self, k: &mut EMat) {
        // ∂h/∂r and ∂h/∂s of Eq. 4
        let h = [[-1.0, 1.0, 0.0], [-1.0, 0.0, 1.0]];
        let mt = self.mt;
        for c in 0..2 {
            self.add_tr(&h[c], &mt[c]);
        }
        let tcol = |a: usize| 5 * (a / 3) + a % 3;
        for a in 0..9 {
            for b in 0..9 {
                k[(tcol(a), tcol(b))] += self.tt[(a, b)];
            }
            for j in 0..8 {
                k[(tcol(a), rot_dof(j))] += self.tr[(a, j)];
                k[(rot_dof(j), tcol(a))] += self.tr[(a, j)];
            }
        }
        for i in 0..8 {
            for j in 0..8 {
                k[(rot_dof(i), rot_dof(j))] += self.rr[(i, j)];
            }
        }
    }
}

/// In-plane geometric stiffness of one point: `σ⁰_cd T_cᵀT_d + σ¹_cd (T_cᵀ rd_d + rd_dᵀ T_c)`
/// plus the second-order director diagonal `−σ¹_cd c2d_d[k] (x_c·Vn_k)`.
#[inline(always)]
fn geo_inplane(
    g: &mut GeoBlocks,
    m: &MidKin,
    dir: &Directors,
    t0: &SVector<f64, 5>,
    t1: &SVector<f64, 5>,
) {
    let s0 = [[t0[0], t0[2]], [t0[2], t0[1]]];
    let s1 = [[t1[0], t1[2]], [t1[2], t1[1]]];
    for k in 0..3 {
        for j in 0..3 {
            let mut v = 0.0;
            for c in 0..2 {
                for d in 0..2 {
                    v += s0[c][d] * m.h[c][k] * m.h[d][j];
                }
            }
            for i in 0..3 {
                g.tt[(3 * k + i, 3 * j + i)] += v;
            }
        }
    }
    for c in 0..2 {
        g.mt[c] += m.rd[0] * s1[c][0] + m.rd[1] * s1[c][1];
    }
    for n in 0..4 {
        let mut acc = [0.0; 3];
        for c in 0..2 {
            let h = dir.hess(n, &m.x[c]);
            for d in 0..2 {
                let w = s1[c][d] * m.c2d[d][n];
                for i in 0..3 {
                    acc[i] += w * h[i];
                }
            }
        }
        g.add_rot_hess(n, acc);
    }
}

/// Shear geometric stiffness through the tying points, with tying weights `w0[t][c]`, `w1[t][c]`
/// conjugate to `γ⁰_c`, `γ¹_c`: `Σ_c w0_c ∂²(x_c·dir) + w1_c ∂²(dc_c·dir)`.
#[inline(always)]
fn geo_shear(
    g: &mut GeoBlocks,
    ty: &[TyingLin; 6],
    dir: &Directors,
    w0: &[[f64; 2]; 6],
    w1: &[[f64; 2]; 6],
) {
    for t in 0..6 {
        let m = &ty[t].m;
        for c in 0..2 {
            g.mt[c] += m.r0 * w0[t][c];
        }
        let mw = m.rd[0] * w1[t][0] + m.rd[1] * w1[t][1];
        let rr = mw.transpose() * m.r0;
        g.rr += rr + rr.transpose();
        for n in 0..4 {
            let mut acc = [0.0; 3];
            let hd = dir.hess(n, &m.dir);
            for c in 0..2 {
                let hx = dir.hess(n, &m.x[c]);
                let hc = dir.hess(n, &m.dc[c]);
                for i in 0..3 {
                    acc[i] += w0[t][c] * m.c2x[n] * hx[i]
                        + w1[t][c] * (m.c2x[n] * hc[i] + m.c2d[c][n] * hd[i]);
                }
            }
            g.add_rot_hess(n, acc);
        }
    }
}

/// The first-order-in-ξ path (default): the three thickness points enter only through the
/// moments `C⁰, C¹, C²`, which is exact 3-point integration of the quadratic-in-ξ integrands.
fn internal_force_linear(
    eref: &ElementRef,
    kin: &ElementKin,
    q: &EVec,
    want_tangent: bool,
) -> (EVec, EMat) {
    let tb = tables();
    let dir = directors(kin, q);
    let xbar = corner_positions(kin, q);
    let mut ty: [TyingLin; 6] = std::array::from_fn(|_| TyingLin::zero());
    tyings_linear(&mut ty, eref, kin, &dir, &xbar);
    let mut f = EVec::zeros();
    let mut k = EMat::zeros();
    let mut geo = GeoBlocks::new();
    let mut kmat_upper = [[0.0f64; NDOF]; NDOF];
    let mut b0 = SMatrix::<f64, 5, NDOF>::zeros();
    let mut b1 = SMatrix::<f64, 5, NDOF>::zeros();
    let (mut w0, mut w1) = ([[0.0f64; 2]; 6], [[0.0f64; 2]; 6]);
    for p in 0..7 {
        let lr = &eref.lin[p];
        let (sh, _, coef) = &tb.ip[p];
        let m = mid_kin(kin, &dir, &xbar, sh);
        let (e0, e1) = point_strains_linear(lr, &m, coef, &ty, Some((&mut b0, &mut b1)));
        let [c0, c1, c2] = &lr.c;
        // thickness moments of the stress: τᵐ = Σ_l w_l ξ_lᵐ S(ξ_l)
        let t0 = c0 * e0 + c1 * e1;
        let t1 = c1 * e0 + c2 * e1;
        f += b0.transpose() * t0 + b1.transpose() * t1;
        if !want_tangent {
            continue;
        }
        if eref.block_diagonal {
            add_material_blocks(&mut kmat_upper, c0, &b0, true);
            add_material_blocks(&mut kmat_upper, c2, &b1, false);
        } else {
            k.gemm_tr(1.0, &b0, &(c0 * b0), 1.0);
            k.gemm_tr(1.0, &b1, &(c2 * b1), 1.0);
            if !eref.c1_zero {
                let cross = b0.transpose() * (c1 * b1);
                k += cross + cross.transpose();
            }
        }
        geo_inplane(&mut geo, &m, &dir, &t0, &t1);
        let [ar, br, as_, bs] = coef;
        for t in 0..6 {
            w0[t][0] += t0[3] * ar[t] + t0[4] * as_[t];
            w0[t][1] += t0[3] * br[t] + t0[4] * bs[t];
            w1[t][0] += t1[3] * ar[t] + t1[4] * as_[t];
            w1[t][1] += t1[3] * br[t] + t1[4] * bs[t];
        }
    }
    if want_tangent {
        geo_shear(&mut geo, &ty, &dir, &w0, &w1);
        geo.scatter(&mut k);
        for i in 0..NDOF {
            k[(i, i)] += kmat_upper[i][i];
            for j in i + 1..NDOF {
                k[(i, j)] += kmat_upper[i][j];
                k[(j, i)] += kmat_upper[i][j];
            }
        }
    }
    (f, k)
}

/// Upper triangle of `Bᵀ C B` for a block-diagonal C (in-plane rows 0–2, shear rows 3–4),
/// accumulated as rank-1 row updates over contiguous columns. `membrane` marks `B⁰`, whose
/// in-plane rows have no rotation entries.
#[inline(always)]
fn add_material_blocks(
    kup: &mut [[f64; NDOF]; NDOF],
    c: &SMatrix<f64, 5, 5>,
    b: &SMatrix<f64, 5, NDOF>,
    membrane: bool,
) {
    let mut cb = [[0.0f64; NDOF]; 5];
    for j in 0..NDOF {
        let col = b.column(j);
        for a in 0..5 {
            let range = if a < 3 { 0..3 } else { 3..5 };
            cb[a][j] = range.map(|m| c[(a, m)] * col[m]).sum();
        }
    }
    for m in 0..5 {
        let cm = &cb[m];
        for i in 0..NDOF {
            let bi = b[(m, i)];
            // B⁰'s in-plane rows only touch translations; skip the rotation columns
            if bi == 0.0 || (membrane && m < 3 && i % 5 >= 3) {
                continue;
            }
            let row = &mut kup[i];
            for j in i..NDOF {
                row[j] += bi * cm[j];
            }
        }
    }
}

fn strain_energy_linear(eref: &ElementRef, kin: &ElementKin, q: &EVec) -> f64 {
    let tb = tables();
    let dir = directors(kin, q);
    let xbar = corner_positions(kin, q);
    let mut ty: [TyingLin; 6] = std::array::from_fn(|_| TyingLin::zero());
    tyings_linear(&mut ty, eref, kin, &dir, &xbar);
    let mut w = 0.0;
    for p in 0..7 {
        let lr = &eref.lin[p];
        let m = mid_kin(kin, &dir, &xbar, &tb.ip[p].0);
        let (e0, e1) = point_strains_linear(lr, &m, &tb.ip[p].2, &ty, None);
        w += 0.5
            * (e0.dot(&(lr.c[0] * e0)) + 2.0 * e0.dot(&(lr.c[1] * e1)) + e1.dot(&(lr.c[2] * e1)));
    }
    w
}

/// Strain energy of the element (N·mm) at `q`, for tests: `½ Σ w eᵀ C e`.
pub fn strain_energy(eref: &ElementRef, kin: &ElementKin, q: &EVec) -> f64 {
    if eref.strain == ThicknessStrain::Linear {
        return strain_energy_linear(eref, kin, q);
    }
    let tb = tables();
    let dir = directors(kin, q);
    let xbar = corner_positions(kin, q);
    let mut w = 0.0;
    for l in 0..3 {
        let xi = tb.levels[l].0;
        let gam: [[f64; 2]; 6] = std::array::from_fn(|t| {
            let pk = point_kin(kin, &dir, &xbar, &tb.tying[t], xi);
            let gm = eref.tying_metric[l][t];
            [pk.g[0].dot(&pk.g[2]) - gm[0], pk.g[1].dot(&pk.g[2]) - gm[1]]
        });
        for p in 0..7 {
            let (sh, _, [ar, br, as_, bs]) = &tb.ip[p];
            let ipr = &eref.ip[p][l];
            let pk = point_kin(kin, &dir, &xbar, sh, xi);
            let mut e = SVector::<f64, 5>::zeros();
            e[0] = 0.5 * (pk.g[0].norm_squared() - ipr.metric[0]);
            e[1] = 0.5 * (pk.g[1].norm_squared() - ipr.metric[1]);
            e[2] = pk.g[0].dot(&pk.g[1]) - ipr.metric[2];
            for t in 0..6 {
                e[3] += ar[t] * gam[t][0] + br[t] * gam[t][1];
                e[4] += as_[t] * gam[t][0] + bs[t] * gam[t][1];
            }
            w += 0.5 * e.dot(&(ipr.c * e));
        }
    }
    w
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shell::triad::rotation_matrix;

    fn reference_kin() -> ElementKin {
        let t = Triad::from_director(Vector3::z());
        ElementKin {
            x: [
                Vector3::new(0.0, 0.0, 0.0),
                Vector3::new(1.2, 0.1, 0.0),
                Vector3::new(0.3, 0.9, 0.0),
            ],
            triads: [t; 4],
            thickness: 0.1,
            chart: RotationChart::Exact,
        }
    }

    fn material() -> Material {
        Material::new(1.0e3, 0.3)
    }

    /// A strongly deformed, rotated state: curved corner directors, stretched positions.
    fn deformed_kin() -> ElementKin {
        let r = rotation_matrix(&Vector3::new(0.7, -1.1, 0.4));
        let mut kin = reference_kin();
        let bumps = [
            Vector3::new(0.05, -0.02, 0.1),
            Vector3::new(-0.03, 0.04, -0.2),
            Vector3::new(0.02, 0.01, 0.15),
        ];
        let tilts = [
            Vector3::new(0.3, -0.2, 0.0),
            Vector3::new(-0.25, 0.1, 0.0),
            Vector3::new(0.1, 0.35, 0.0),
        ];
        for k in 0..3 {
            kin.x[k] = r * (kin.x[k] + bumps[k]) + Vector3::new(3.0, -1.0, 2.0);
            kin.triads[k] = Triad::from_director(r * (Vector3::z() + tilts[k]));
        }
        kin.triads[3] = Triad::from_director(r * Vector3::new(0.05, 0.1, 1.0));
        kin
    }

    fn some_q(scale: f64) -> EVec {
        EVec::from_fn(|i, _| {
            scale
                * ((i as f64 * 1.7).sin() * 0.05
                    + if i % 5 >= 3 || i >= 15 {
                        0.3 * (i as f64).cos()
                    } else {
                        0.0
                    })
        })
    }

    const MODES: [ThicknessStrain; 2] = [ThicknessStrain::Linear, ThicknessStrain::Full];

    #[test]
    fn rigid_motion_gives_zero_strain_energy_and_force() {
        for mode in MODES {
            rigid_motion_case(mode);
        }
    }

    fn rigid_motion_case(mode: ThicknessStrain) {
        let kin0 = reference_kin();
        let eref = ElementRef::new(&kin0, &material(), mode);
        // large rigid rotation (≈ 2.3 rad) and translation applied to the state
        let r = rotation_matrix(&Vector3::new(1.3, -0.9, 1.6));
        let mut kin = kin0;
        for k in 0..3 {
            kin.x[k] = r * kin0.x[k] + Vector3::new(10.0, -4.0, 7.0);
        }
        for k in 0..4 {
            kin.triads[k] = Triad::from_director(r * kin0.triads[k].vn);
        }
        let (f, _) = internal_force(&eref, &kin, &EVec::zeros(), false);
        let w = strain_energy(&eref, &kin, &EVec::zeros());
        // scale: the force that a 1% strain would produce on this element
        let f_scale = 1.0e3 * 0.1 * 1.0 * 0.01;
        assert!(
            f.norm() < 1e-12 * f_scale,
            "internal force under rigid motion: {:e}",
            f.norm()
        );
        assert!(w.abs() < 1e-20, "strain energy under rigid motion: {w:e}");
    }

    #[test]
    fn force_is_energy_gradient_and_tangent_is_force_derivative() {
        for mode in MODES {
            tangent_case(mode);
        }
    }

    fn tangent_case(mode: ThicknessStrain) {
        for chart in [RotationChart::Exact, RotationChart::SecondOrder] {
            tangent_case_chart(mode, chart);
        }
    }

    fn tangent_case_chart(mode: ThicknessStrain, chart: RotationChart) {
        // rotations of ~0.3 rad (closed forms of the exact chart) and ~0.03 rad (its series)
        for scale in [1.0, 0.1] {
            tangent_case_scaled(mode, chart, scale);
        }
    }

    fn tangent_case_scaled(mode: ThicknessStrain, chart: RotationChart, scale: f64) {
        let kin = ElementKin {
            chart,
            ..deformed_kin()
        };
        let eref = ElementRef::new(&reference_kin(), &material(), mode);
        let q = some_q(scale);
        let (f, k) = internal_force(&eref, &kin, &q, true);
        let h = 1e-6;
        let mut k_fd = EMat::zeros();
        let mut f_fd = EVec::zeros();
        for j in 0..NDOF {
            let mut qp = q;
            let mut qm = q;
            qp[j] += h;
            qm[j] -= h;
            let (fp, _) = internal_force(&eref, &kin, &qp, false);
            let (fm, _) = internal_force(&eref, &kin, &qm, false);
            k_fd.set_column(j, &((fp - fm) / (2.0 * h)));
            f_fd[j] =
                (strain_energy(&eref, &kin, &qp) - strain_energy(&eref, &kin, &qm)) / (2.0 * h);
        }
        let ek = (k - k_fd).norm() / k.norm();
        let ef = (f - f_fd).norm() / f.norm();
        assert!(ek < 1e-6, "tangent vs finite differences: {ek:e}");
        assert!(ef < 1e-6, "force vs energy gradient: {ef:e}");
        assert!(
            (k - k.transpose()).norm() < 1e-10 * k.norm(),
            "tangent not symmetric"
        );
    }
}
