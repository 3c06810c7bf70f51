//! Flat square plate, optionally graded towards its centre.

use super::{Diagonal, Mesh};
use nalgebra::Vector3;

impl Mesh {
    /// Square plate of side `side` (mm) centred at `center`, in the plane z = `center.z`,
    /// normal +z (counter-clockwise triangles seen from +z), n × n cells with alternating
    /// diagonals (from [`Mesh::rectangle`]).
    ///
    /// Grading: with ρ = max(|x|, |y|) measured from the centre and R = side/2, every node
    /// (x, y) moves to (x, y)·g(ρ)/ρ with g(ρ) = R·(e^{kρ/R} − 1)/(e^k − 1). g(R) = R, so the
    /// outline stays exactly square, and k ≥ 0 solves g'(0) = k/(e^k − 1) = `ratio`: the central
    /// cells are `ratio` × the uniform size side/n, growing smoothly outwards. `ratio` ∈ (0, 1];
    /// 1 is the uniform mesh (k = 0, identity map).
    ///
    /// Sets: those of [`Mesh::rectangle`] (`left`, `right`, `bottom`, `top`, each ordered by
    /// increasing coordinate) plus `boundary`: the node loop counter-clockwise from the corner
    /// (−R, −R) and its closed edge loop (interior on the left, matching the triangles).
    pub fn square_plate(center: Vector3<f64>, side: f64, n: usize, ratio: f64) -> Mesh {
        assert!(
            side.is_finite() && side > 0.0,
            "square_plate side must be finite and > 0 mm, got {side}"
        );
        assert!(n > 0, "square_plate needs n ≥ 1 cells per side, got {n}");
        assert!(
            ratio > 0.0 && ratio <= 1.0,
            "square_plate ratio must be in (0, 1] (central cell size / uniform size), got {ratio}"
        );
        let r = 0.5 * side;
        let mut mesh = Mesh::rectangle(-r, -r, side, side, n, n, Diagonal::Alternate);
        let k = grading_exponent(ratio);
        // Exactly symmetric lattice coordinates, so ρ and the outline are exact.
        let lattice = |i: usize| -> f64 {
            if i == 0 {
                -r
            } else if i == n {
                r
            } else if 2 * i == n {
                0.0
            } else if 2 * i < n {
                -r * (n - 2 * i) as f64 / n as f64
            } else {
                r * (2 * i - n) as f64 / n as f64
            }
        };
        for j in 0..=n {
            for i in 0..=n {
                let (x, y) = (lattice(i), lattice(j));
                let rho = x.abs().max(y.abs());
                let s = if rho > 0.0 {
                    radial_scale(k, rho / r)
                } else {
                    1.0
                };
                mesh.nodes[j * (n + 1) + i] = center + Vector3::new(x * s, y * s, 0.0);
            }
        }
        let id = |i: usize, j: usize| j * (n + 1) + i;
        let mut ring: Vec<usize> = (0..n).map(|i| id(i, 0)).collect();
        ring.extend((0..n).map(|j| id(n, j)));
        ring.extend((1..=n).rev().map(|i| id(i, n)));
        ring.extend((1..=n).rev().map(|j| id(0, j)));
        let edges = (0..ring.len())
            .map(|a| [ring[a], ring[(a + 1) % ring.len()]])
            .collect();
        mesh.edge_sets.insert("boundary".to_string(), edges);
        mesh.node_sets.insert("boundary".to_string(), ring);
        mesh
    }
}

/// k ≥ 0 with k/(e^k − 1) = ratio (ratio ∈ (0, 1]; ratio = 1 → k = 0).
fn grading_exponent(ratio: f64) -> f64 {
    // f(k) = k/(e^k − 1) falls monotonically from 1 (k → 0) to 0 (k → ∞).
    let f = |k: f64| {
        if k < 1e-8 {
            1.0 - 0.5 * k
        } else {
            k / k.exp_m1()
        }
    };
    if ratio >= 1.0 {
        return 0.0;
    }
    let (mut lo, mut hi) = (0.0, 1.0);
    while f(hi) > ratio {
        lo = hi;
        hi *= 2.0;
    }
    // bisection to full precision: ≤ ~60 cheap steps, no derivative trouble near k = 0
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        if f(mid) > ratio {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// g(ρ)/ρ for ρ = s·R: (e^{ks} − 1)/(s·(e^k − 1)), equal to 1 at s = 1 and for k = 0.
fn radial_scale(k: f64, s: f64) -> f64 {
    if s == 1.0 || k == 0.0 {
        return 1.0;
    }
    if k < 1e-6 {
        // series to O(k²): (1 + ks/2 + k²s²/6) / (1 + k/2 + k²/6)
        return (1.0 + k * s / 2.0 + k * k * s * s / 6.0) / (1.0 + k / 2.0 + k * k / 6.0);
    }
    (k * s).exp_m1() / (s * k.exp_m1())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn center() -> Vector3<f64> {
        Vector3::new(2.0, -1.0, 0.75)
    }

    fn cell_edge_at_centre(m: &Mesh, c: Vector3<f64>) -> f64 {
        // shortest edge among edges touching the node nearest the centre
        let mid = (0..m.nodes.len())
            .min_by(|&a, &b| (m.nodes[a] - c).norm().total_cmp(&(m.nodes[b] - c).norm()))
            .unwrap();
        m.edges()
            .iter()
            .filter(|e| e.contains(&mid))
            .map(|&[p, q]| (m.nodes[p] - m.nodes[q]).norm())
            .fold(f64::INFINITY, f64::min)
    }

    #[test]
    fn grading_exponent_solves_the_slope_condition() {
        assert_eq!(grading_exponent(1.0), 0.0);
        for ratio in [0.999_999, 0.9, 0.5, 0.2, 0.05, 1e-3] {
            let k = grading_exponent(ratio);
            assert!(k > 0.0);
            assert!(
                (k / k.exp_m1() - ratio).abs() < 1e-12 * ratio.max(1e-3),
                "{ratio}"
            );
        }
        assert!((radial_scale(1e-9, 0.3) - 1.0).abs() < 1e-9);
        assert!(
            (radial_scale(1e-5, 0.3) - (1e-5 * 0.3f64).exp_m1() / (0.3 * 1e-5f64.exp_m1())).abs()
                < 1e-14
        );
    }

    #[test]
    fn plate_area_outline_orientation_and_sets() {
        let side = 3.0;
        for n in [1, 4, 7, 16] {
            for ratio in [1.0, 0.6, 0.2] {
                let m = Mesh::square_plate(center(), side, n, ratio);
                assert_eq!(m.triangles.len(), 2 * n * n);
                assert_eq!(m.nodes.len(), (n + 1) * (n + 1));
                m.check().unwrap();
                assert!((m.total_area() - side * side).abs() < 1e-12 * side * side);
                for e in 0..m.triangles.len() {
                    assert!(m.triangle_area_vector(e).z > 0.0, "+z normal");
                }
                for p in &m.nodes {
                    assert_eq!(p.z, center().z);
                }
                // outline exactly square: boundary nodes on x = ±R or y = ±R, interior inside
                let bset = m.node_set("boundary").unwrap();
                assert_eq!(bset.len(), 4 * n);
                for (i, p) in m.nodes.iter().enumerate() {
                    let d = p - center();
                    let rho = d.x.abs().max(d.y.abs());
                    if bset.contains(&i) {
                        assert!((rho - side / 2.0).abs() < 1e-14);
                    } else {
                        assert!(rho < side / 2.0);
                    }
                }
                // the four sides are exactly straight
                let r = side / 2.0;
                let c = center();
                for (name, axis, value) in [
                    ("left", 0, c.x - r),
                    ("right", 0, c.x + r),
                    ("bottom", 1, c.y - r),
                    ("top", 1, c.y + r),
                ] {
                    for &i in m.node_set(name).unwrap() {
                        assert_eq!(m.nodes[i][axis], value, "{name}");
                    }
                }
                let corner = m.nodes[0] - center();
                assert_eq!((corner.x, corner.y), (-side / 2.0, -side / 2.0));
                // boundary edge loop = the topological boundary, same direction
                let mut loop_edges = m.edge_set("boundary").unwrap().to_vec();
                let mut topo = m.boundary_edges();
                loop_edges.sort_unstable();
                topo.sort_unstable();
                assert_eq!(loop_edges, topo);
                assert_eq!(m.euler_characteristic(), 1);
                assert_eq!(m.node_set("top").unwrap().len(), n + 1);
            }
        }
    }

    #[test]
    fn uniform_plate_matches_rectangle() {
        let (side, n) = (2.0, 6);
        let m = Mesh::square_plate(Vector3::zeros(), side, n, 1.0);
        let r = Mesh::rectangle(-1.0, -1.0, side, side, n, n, Diagonal::Alternate);
        assert_eq!(m.triangles, r.triangles);
        for (p, q) in m.nodes.iter().zip(&r.nodes) {
            assert!((p - q).norm() < 1e-15);
        }
    }

    #[test]
    fn central_cells_are_ratio_times_uniform() {
        let (side, n) = (4.0, 40);
        let h = side / n as f64;
        for ratio in [1.0, 0.5, 0.25, 0.1] {
            let m = Mesh::square_plate(center(), side, n, ratio);
            let hc = cell_edge_at_centre(&m, center());
            // first cell spans g(h) = R·expm1(k h/R)/expm1(k) ≈ ratio·h·(1 + k h/(2R))
            let k = grading_exponent(ratio);
            let r = side / 2.0;
            let expect = if k > 0.0 {
                r * (k * h / r).exp_m1() / k.exp_m1()
            } else {
                h
            };
            assert!(
                (hc - expect).abs() < 1e-12 * expect,
                "{ratio}: {hc} vs {expect}"
            );
            // ≈ ratio·side/n up to the first-order growth k·h/(2R) across the first cell
            assert!((hc / (ratio * h) - 1.0).abs() < 0.1);
            // cells grow monotonically from the centre to the edge along the x axis
            let mut xs: Vec<f64> = m
                .nodes
                .iter()
                .filter(|p| (p.y - center().y).abs() < 1e-14 && p.x >= center().x)
                .map(|p| p.x - center().x)
                .collect();
            xs.sort_by(f64::total_cmp);
            assert_eq!(xs.len(), n / 2 + 1);
            let widths: Vec<f64> = xs.windows(2).map(|w| w[1] - w[0]).collect();
            assert!(widths.windows(2).all(|w| w[1] >= w[0] * (1.0 - 1e-12)));
        }
    }
}
