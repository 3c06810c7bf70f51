//! Triangle quadrature for the single-layer integrals `∫ S(x − y) N(y) dA_y` (Eq. 29).
//!
//! Three regimes, chosen per (point, triangle) pair:
//! - **regular**: the 7-point degree-5 rule of Radon (Stroud T2:5-1) when the point is far,
//!   i.e. `|x − c| ≥ η r` (c the centroid, r the largest centroid–vertex distance,
//!   η = [`BemOptions::far_ratio`]); the 3-point degree-2 rule (Stroud T2:2-1) beyond `3 η r`.
//!   Both rules' errors for a 1/R kernel fall like `(r/d)^(p+1)`; the tiers keep them alike:
//!   (1/η)⁶ ≈ (1/(3η))³.
//! - **singular**: the point is a vertex of the triangle (the collocation node of its own
//!   elements). Polar coordinates about the vertex in the Duffy form
//!   `y = x + u [(a − x) + v (b − x)]`, `dA = 2A u du dv`: the Jacobian's factor u cancels the
//!   kernel's 1/R, the integrand is linear in u (two Gauss points suffice; three are used)
//!   and smooth in the angle-like v ([`BemOptions::singular_points`] Gauss points). This is
//!   the paper's polar rule (after Pozrikidis 1992 §5.2.2) with 3 × 16 = 48 points against the
//!   paper's 50.
//! - **near-singular**: otherwise the triangle is split into four by its edge midpoints and
//!   each child is tested again, down to [`BemOptions::max_depth`] levels; at that depth the
//!   regular rule is used whatever the distance. A point that lies in the plane of the
//!   triangle and inside it (a field point on the surface) first splits the triangle into
//!   three with the point as a common vertex, each then integrated by the singular rule.
//!
//! Quadrature points are handed to a caller's closure as (y, weight in mm², barycentric
//! coordinates of y in the *original* triangle), so one scheme serves the H rows and the
//! flow field.

use super::options::BemOptions;
use crate::numerics::quadrature::{
    gauss_legendre_01, triangle_radon7, triangle_three, TriangleRule as Rule,
};
use nalgebra::Vector3;

/// Geometry of one flat triangle, precomputed once per element.
#[derive(Clone, Copy, Debug)]
pub struct Triangle {
    pub corners: [Vector3<f64>; 3],
    pub centroid: Vector3<f64>,
    /// Largest centroid–vertex distance (mm).
    pub radius: f64,
    /// Area (mm²).
    pub area: f64,
    /// Unit normal `(b − a) × (c − a) / |…|`.
    pub normal: Vector3<f64>,
}

impl Triangle {
    pub fn new(corners: [Vector3<f64>; 3]) -> Triangle {
        let centroid = (corners[0] + corners[1] + corners[2]) / 3.0;
        let radius = corners
            .iter()
            .map(|p| (p - centroid).norm())
            .fold(0.0, f64::max);
        let n = (corners[1] - corners[0]).cross(&(corners[2] - corners[0]));
        let area = 0.5 * n.norm();
        Triangle {
            corners,
            centroid,
            radius,
            area,
            normal: n / (2.0 * area),
        }
    }
}

/// The singular rule about vertex 0: barycentric `(1 − u, u (1 − v), u v)` with weight
/// `2 u w_u w_v` (the Duffy Jacobian over the area).
fn rule_duffy(n_angle: usize) -> Rule {
    let gu = gauss_legendre_01(3);
    let gv = gauss_legendre_01(n_angle.max(1));
    let mut bary = Vec::new();
    let mut weight = Vec::new();
    for &(u, wu) in &gu {
        for &(v, wv) in &gv {
            bary.push([1.0 - u, u * (1.0 - v), u * v]);
            weight.push(2.0 * u * wu * wv);
        }
    }
    Rule { bary, weight }
}

/// The three rules, built once per options.
#[derive(Clone, Debug)]
pub struct Quadrature {
    options: BemOptions,
    regular: Rule,
    far: Rule,
    singular: Rule,
}

/// A sub-triangle in the recursion: physical corners and their barycentric coordinates in
/// the original triangle.
#[derive(Clone, Copy)]
struct Piece {
    corners: [Vector3<f64>; 3],
    bary: [[f64; 3]; 3],
}

impl Piece {
    fn whole(t: &Triangle) -> Piece {
        Piece {
            corners: t.corners,
            bary: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        }
    }

    fn area(&self) -> f64 {
        let c = &self.corners;
        0.5 * (c[1] - c[0]).cross(&(c[2] - c[0])).norm()
    }

    /// The piece rotated so that its corner `k` comes first (orientation kept).
    fn starting_at(&self, k: usize) -> Piece {
        let i = [k, (k + 1) % 3, (k + 2) % 3];
        Piece {
            corners: i.map(|j| self.corners[j]),
            bary: i.map(|j| self.bary[j]),
        }
    }

    fn children(&self) -> [Piece; 4] {
        let mid = |a: usize, b: usize| {
            (
                0.5 * (self.corners[a] + self.corners[b]),
                std::array::from_fn(|k| 0.5 * (self.bary[a][k] + self.bary[b][k])),
            )
        };
        let (m01, b01) = mid(0, 1);
        let (m12, b12) = mid(1, 2);
        let (m20, b20) = mid(2, 0);
        let [p0, p1, p2] = self.corners;
        let [q0, q1, q2] = self.bary;
        [
            Piece {
                corners: [p0, m01, m20],
                bary: [q0, b01, b20],
            },
            Piece {
                corners: [m01, p1, m12],
                bary: [b01, q1, b12],
            },
            Piece {
                corners: [m20, m12, p2],
                bary: [b20, b12, q2],
            },
            Piece {
                corners: [m12, m20, m01],
                bary: [b12, b20, b01],
            },
        ]
    }
}

/// Cheap statistics of one integration, for tests and tuning.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct QuadratureCount {
    /// Quadrature points handed to the integrand.
    pub points: usize,
    /// Pieces integrated by a regular (7- or 3-point) rule after subdivision.
    pub subdivided_pieces: usize,
}

impl Quadrature {
    pub fn new(options: BemOptions) -> Quadrature {
        Quadrature {
            options,
            regular: triangle_radon7(),
            far: triangle_three(),
            singular: rule_duffy(options.singular_points),
        }
    }

    pub fn options(&self) -> &BemOptions {
        &self.options
    }

    /// Integrates over triangle `t` for the point `x` whose kernel is singular at
    /// `singular_vertex` (its index among the corners) when `x` is that vertex, calling
    /// `f(y, weight, barycentric)` at every quadrature point.
    #[inline]
    pub fn integrate<F: FnMut(&Vector3<f64>, f64, &[f64; 3])>(
        &self,
        x: &Vector3<f64>,
        t: &Triangle,
        singular_vertex: Option<usize>,
        f: &mut F,
    ) {
        if let Some(k) = singular_vertex {
            self.apply(&self.singular, &Piece::whole(t).starting_at(k), t.area, f);
            return;
        }
        let d = (x - t.centroid).norm();
        if d >= 3.0 * self.options.far_ratio * t.radius {
            self.apply(&self.far, &Piece::whole(t), t.area, f);
        } else if d >= self.options.far_ratio * t.radius || self.options.max_depth == 0 {
            self.apply(&self.regular, &Piece::whole(t), t.area, f);
        } else if let Some(pieces) = split_at_foot(x, t) {
            for p in pieces.iter().flatten() {
                self.apply(&self.singular, p, p.area(), f);
            }
        } else {
            self.subdivide(x, &Piece::whole(t), 0, f);
        }
    }

    /// As [`Quadrature::integrate`] for a point given only by position: a corner within
    /// 1e-10 of the triangle's size counts as the singular vertex.
    pub fn integrate_at<F: FnMut(&Vector3<f64>, f64, &[f64; 3])>(
        &self,
        x: &Vector3<f64>,
        t: &Triangle,
        f: &mut F,
    ) {
        let tol = 1e-10 * t.radius;
        let vertex = (0..3).find(|&k| (x - t.corners[k]).norm() <= tol);
        self.integrate(x, t, vertex, f);
    }

    /// Counts the quadrature points [`Quadrature::integrate_at`] would use.
    pub fn count(&self, x: &Vector3<f64>, t: &Triangle) -> QuadratureCount {
        let mut c = QuadratureCount::default();
        self.integrate_at(x, t, &mut |_, _, _| c.points += 1);
        c
    }

    fn subdivide<F: FnMut(&Vector3<f64>, f64, &[f64; 3])>(
        &self,
        x: &Vector3<f64>,
        piece: &Piece,
        depth: usize,
        f: &mut F,
    ) {
        for child in piece.children() {
            let c = (child.corners[0] + child.corners[1] + child.corners[2]) / 3.0;
            let r = child
                .corners
                .iter()
                .map(|p| (p - c).norm())
                .fold(0.0, f64::max);
            let d = (x - c).norm();
            if d >= self.options.far_ratio * r || depth + 1 >= self.options.max_depth {
                self.apply(&self.regular, &child, child.area(), f);
            } else {
                self.subdivide(x, &child, depth + 1, f);
            }
        }
    }

    #[inline(always)]
    fn apply<F: FnMut(&Vector3<f64>, f64, &[f64; 3])>(
        &self,
        rule: &Rule,
        piece: &Piece,
        area: f64,
        f: &mut F,
    ) {
        let [p0, p1, p2] = piece.corners;
        let [q0, q1, q2] = piece.bary;
        for (l, &w) in rule.bary.iter().zip(&rule.weight) {
            let y = p0 * l[0] + p1 * l[1] + p2 * l[2];
            let b = [
                q0[0] * l[0] + q1[0] * l[1] + q2[0] * l[2],
                q0[1] * l[0] + q1[1] * l[1] + q2[1] * l[2],
                q0[2] * l[0] + q1[2] * l[1] + q2[2] * l[2],
            ];
            f(&y, w * area, &b);
        }
    }
}

/// When `x` lies in the plane of `t` (within 1e-10 of its size) and inside it, the three
/// sub-triangles with `x` as their first corner (a sub-triangle of zero area, x on an edge,
/// is left out). `None` otherwise.
fn split_at_foot(x: &Vector3<f64>, t: &Triangle) -> Option<[Option<Piece>; 3]> {
    let tol = 1e-10 * t.radius;
    if (x - t.centroid).dot(&t.normal).abs() > tol {
        return None;
    }
    // barycentric coordinates of x from the signed sub-areas
    let [a, b, c] = t.corners;
    let twice = 2.0 * t.area;
    let l = [
        (b - x).cross(&(c - x)).dot(&t.normal) / twice,
        (c - x).cross(&(a - x)).dot(&t.normal) / twice,
        (a - x).cross(&(b - x)).dot(&t.normal) / twice,
    ];
    if l.iter().any(|&v| v < -1e-12) {
        return None;
    }
    let unit = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    Some(std::array::from_fn(|k| {
        let (i, j) = ((k + 1) % 3, (k + 2) % 3);
        (l[k] > 1e-12).then(|| Piece {
            corners: [*x, t.corners[i], t.corners[j]],
            bary: [l, unit[i], unit[j]],
        })
    }))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tri() -> Triangle {
        Triangle::new([
            Vector3::new(0.0, 0.0, 0.0),
            Vector3::new(1.0, 0.1, 0.0),
            Vector3::new(0.3, 0.8, 0.0),
        ])
    }

    /// ∫ 1/|x − y| dA over a triangle seen from a point at height δ above the foot point p
    /// (inside it): split at p and integrate in polar coordinates, where the radial integral
    /// is exact, ∫₀^ρm ρ/√(ρ²+δ²) dρ = √(ρm²+δ²) − δ, and the angular one is smooth (400
    /// Gauss points). δ = 0 gives the weakly singular on-surface value.
    fn inverse_distance_reference(t: &Triangle, p: Vector3<f64>, delta: f64) -> f64 {
        let g = gauss_legendre_01(400);
        let mut sum = 0.0;
        for k in 0..3 {
            let (a, b) = (t.corners[k], t.corners[(k + 1) % 3]);
            // edge a→b at distance h from p; angle φ measured from the foot of the normal
            let e = (b - a).normalize();
            let foot = a + e * (p - a).dot(&e);
            let h = (foot - p).norm();
            if h < 1e-14 {
                continue; // p on this edge: it subtends no angle
            }
            let (sa, sb) = ((a - foot).dot(&e), (b - foot).dot(&e));
            let (pa, pb) = ((sa / h).atan(), (sb / h).atan());
            for &(s, w) in &g {
                let phi = pa + (pb - pa) * s;
                let rho = h / phi.cos();
                sum += w * (pb - pa) * ((rho * rho + delta * delta).sqrt() - delta);
            }
        }
        sum
    }

    fn integrate_scalar(q: &Quadrature, x: &Vector3<f64>, t: &Triangle) -> f64 {
        let mut s = 0.0;
        q.integrate_at(x, t, &mut |y, w, _| s += w / (x - y).norm());
        s
    }

    #[test]
    fn singular_rule_matches_the_analytic_vertex_integral() {
        let t = tri();
        let q = Quadrature::new(BemOptions::default());
        for k in 0..3 {
            let x = t.corners[k];
            let num = integrate_scalar(&q, &x, &t);
            // the polar reference from a vertex: the two edges through it contribute nothing
            let exact = inverse_distance_reference(&t, x + (t.centroid - x) * 1e-9, 0.0);
            assert!(
                (num / exact - 1.0).abs() < 1e-7,
                "vertex {k}: {num} vs {exact}"
            );
        }
    }

    #[test]
    fn on_surface_point_splits_into_singular_pieces() {
        let t = tri();
        let q = Quadrature::new(BemOptions::default());
        for p in [
            t.centroid,
            Vector3::new(0.5, 0.3, 0.0),
            Vector3::new(0.5, 0.05, 0.0),
        ] {
            let num = integrate_scalar(&q, &p, &t);
            let exact = inverse_distance_reference(&t, p, 0.0);
            // 16 angular points: ~1e-7 where a piece has an obtuse angle at p
            assert!((num / exact - 1.0).abs() < 1e-6, "{p:?}: {num} vs {exact}");
        }
    }

    #[test]
    fn near_singular_subdivision_converges_with_the_far_ratio() {
        let t = tri();
        let p = Vector3::new(0.45, 0.3, 0.0);
        for delta in [0.2, 0.03, 3e-3, 3e-4] {
            let x = p + Vector3::new(0.0, 0.0, delta);
            let exact = inverse_distance_reference(&t, p, delta);
            let mut last = f64::INFINITY;
            for (eta, tol) in [(2.0, 3e-3), (4.0, 2e-4), (8.0, 5e-6)] {
                let q = Quadrature::new(BemOptions {
                    far_ratio: eta,
                    max_depth: 20,
                    ..Default::default()
                });
                let err = (integrate_scalar(&q, &x, &t) / exact - 1.0).abs();
                assert!(err < tol, "δ = {delta}, η = {eta}: error {err:e}");
                assert!(err < last.max(1e-13));
                last = err;
            }
        }
    }

    #[test]
    fn barycentrics_reproduce_positions() {
        let t = tri();
        let q = Quadrature::new(BemOptions::default());
        let x = Vector3::new(0.4, 0.35, 0.02);
        let mut area = 0.0;
        q.integrate_at(&x, &t, &mut |y, w, b| {
            let z = t.corners[0] * b[0] + t.corners[1] * b[1] + t.corners[2] * b[2];
            assert!((z - y).norm() < 1e-14);
            area += w;
        });
        assert!((area / t.area - 1.0).abs() < 1e-13);
    }
}
