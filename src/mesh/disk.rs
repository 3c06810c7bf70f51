//! Flat circular disk of concentric node rings, graded towards its rim.
//!
//! Why graded: the traction jump across an infinitely thin plate moving in Stokes flow is
//! singular at the free edge, ∝ d^(−1/2) at distance d from it (the disk's closed-form
//! solution: Lamb 1932 §339, Happel & Brenner 1965 §4.26). Linear elements of one size h
//! resolve that rim layer poorly, and the force on a uniform mesh converges only at first
//! order in h; rings packed towards the rim restore a faster rate (docs/validation.md,
//! "Thin disk"). The rings are circles, so the outline is the circle itself at the nodes.

use super::Mesh;
use nalgebra::Vector3;
use std::f64::consts::PI;

/// Fewest nodes on a ring (the first ring around the centre node: six triangles).
const MIN_RING_NODES: usize = 6;

impl Mesh {
    /// Disk of radius `radius` (mm) centred at `center`, in the plane z = `center.z`, normal
    /// +z (counter-clockwise triangles seen from +z): a centre node and `rings` concentric
    /// rings of nodes, ring i at the radius [`disk_ring_radii`] gives (the law
    /// r_i = a·(1 − (1 − i/n)^p), p = `grading`; p = 1 spaces the rings uniformly, larger p
    /// packs them towards the rim, where the spacing is a·n^(−p)).
    ///
    /// Ring node counts come from [`disk_ring_nodes`]: multiples of 6, 6·i when p = 1 (the
    /// classic hexagonal disk), and in general as many as keep the arc spacing near the local
    /// ring spacing but not below the rim's 2πa/(6n): the thin rim strip's triangles are
    /// stretched along the rim (aspect ≈ 1.05·n^(p−1)), where the traction varies slowly.
    /// Every ring starts at angle 0 (the +x axis); consecutive rings are stitched by angle
    /// ([`stitch`]), so the mesh is mirror-symmetric about the xz plane (y → −y).
    ///
    /// Sets: node set `center` (the centre node); node set and edge loop `boundary` (the
    /// rim, counter-clockwise from +x, interior on the left, matching the triangles).
    ///
    /// Panics unless `radius` is finite and > 0, `rings` ≥ 1 and `grading` finite and ≥ 1
    /// (the preset layer checks the ranges first).
    pub fn disk(center: Vector3<f64>, radius: f64, rings: usize, grading: f64) -> Mesh {
        assert!(
            radius.is_finite() && radius > 0.0,
            "disk radius must be finite and > 0 mm, got {radius}"
        );
        assert!(rings >= 1, "disk needs rings ≥ 1, got {rings}");
        assert!(
            grading.is_finite() && grading >= 1.0,
            "disk grading exponent must be finite and ≥ 1, got {grading}"
        );
        let radii = disk_ring_radii(radius, rings, grading);
        let counts = disk_ring_nodes(&radii);
        let mut mesh = Mesh {
            nodes: vec![center],
            ..Mesh::default()
        };
        let mut inner = vec![0];
        for (&r, &m) in radii[1..].iter().zip(&counts[1..]) {
            let first = mesh.nodes.len();
            mesh.nodes
                .extend((0..m).map(|k| center + ring_point(r, k, m)));
            let outer: Vec<usize> = (first..first + m).collect();
            stitch(&inner, &outer, &mut mesh.triangles);
            inner = outer;
        }
        let rim = inner;
        let loop_edges = (0..rim.len())
            .map(|k| [rim[k], rim[(k + 1) % rim.len()]])
            .collect();
        mesh.edge_sets.insert("boundary".into(), loop_edges);
        mesh.node_sets.insert("boundary".into(), rim);
        mesh.node_sets.insert("center".into(), vec![0]);
        mesh
    }
}

/// The ring radii r_0 = 0 < r_1 < … < r_n = a (mm) of [`Mesh::disk`]:
/// r_i = a·(1 − (1 − i/n)^p), with the rim exactly at a.
pub fn disk_ring_radii(radius: f64, rings: usize, grading: f64) -> Vec<f64> {
    (0..=rings)
        .map(|i| {
            if i == rings {
                radius
            } else {
                let s = 1.0 - i as f64 / rings as f64;
                radius * (1.0 - s.powf(grading))
            }
        })
        .collect()
}

/// Nodes on each ring for `radii` from [`disk_ring_radii`] (entry 0, the centre, is 1).
///
/// Ring i gets m_i = 6·max(1, round(2π r_i / (6 s_i))) nodes with s_i the larger of the
/// local ring spacing ((r_{i+1} − r_{i−1})/2, r_n − r_{n−1} at the rim) and the uniform mesh's
/// rim arc 2π a/(6n): near-equilateral triangles where the rings are far apart, 6n nodes on
/// the rim. For uniform rings this is m_i = 6i.
pub fn disk_ring_nodes(radii: &[f64]) -> Vec<usize> {
    let n = radii.len() - 1;
    let a = radii[n];
    let rim_arc = 2.0 * PI * a / (MIN_RING_NODES * n) as f64;
    let mut counts = vec![1];
    for i in 1..=n {
        let spacing = if i < n {
            0.5 * (radii[i + 1] - radii[i - 1])
        } else {
            radii[n] - radii[n - 1]
        };
        let arc = spacing.max(rim_arc);
        let sixths = (2.0 * PI * radii[i] / (MIN_RING_NODES as f64 * arc)).round();
        counts.push(MIN_RING_NODES * (sixths as usize).max(1));
    }
    counts
}

/// Node `k` of `m` on the ring of radius `r` (mm), relative to the centre: angle 2πk/m.
fn ring_point(r: f64, k: usize, m: usize) -> Vector3<f64> {
    let theta = 2.0 * PI * k as f64 / m as f64;
    Vector3::new(r * theta.cos(), r * theta.sin(), 0.0)
}

/// Triangulates the annulus between two node rings (each counter-clockwise from angle 0;
/// `inner` may be the single centre node), appending counter-clockwise triangles.
///
/// Every arc between consecutive nodes of one ring becomes one triangle whose apex is the
/// other ring's node nearest in angle to the arc's midpoint: the arcs of both rings taken in
/// order of their midpoint angle. Ties (an inner and an outer arc with the same midpoint)
/// take the inner arc first above the x axis and the outer one below, which keeps the
/// triangulation mirror-symmetric about it (no tie falls on the axis: the counts are even).
fn stitch(inner: &[usize], outer: &[usize], triangles: &mut Vec<[usize; 3]>) {
    let (mi, mo) = (inner.len(), outer.len());
    let inner_arcs = if mi == 1 { 0 } else { mi };
    let (mut a, mut b) = (0, 0);
    while a < inner_arcs || b < mo {
        // midpoint angles (2a+1)/(2 mi) and (2b+1)/(2 mo) turns, compared exactly
        let take_inner = if a == inner_arcs {
            false
        } else if b == mo {
            true
        } else {
            let lhs = (2 * a + 1) * mo;
            let rhs = (2 * b + 1) * mi;
            lhs < rhs || (lhs == rhs && 2 * a + 1 < mi)
        };
        let (p, q) = (inner[a % mi], outer[b % mo]);
        if take_inner {
            triangles.push([p, q, inner[(a + 1) % mi]]);
            a += 1;
        } else {
            triangles.push([p, q, outer[(b + 1) % mo]]);
            b += 1;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn center() -> Vector3<f64> {
        Vector3::new(0.5, -2.0, 0.25)
    }

    #[test]
    fn uniform_rings_are_the_hexagonal_disk() {
        let radii = disk_ring_radii(2.0, 5, 1.0);
        for (i, r) in radii.iter().enumerate() {
            assert!((r - 0.4 * i as f64).abs() < 1e-14, "{radii:?}");
        }
        let counts = disk_ring_nodes(&radii);
        assert_eq!(counts, [1, 6, 12, 18, 24, 30]);
        let m = Mesh::disk(center(), 2.0, 5, 1.0);
        assert_eq!(m.nodes.len(), 1 + 3 * 5 * 6);
        assert_eq!(m.triangles.len(), 6 * 5 * 5);
    }

    #[test]
    fn graded_rings_pack_towards_the_rim() {
        let (a, n, p) = (1.0, 10, 2.0);
        let radii = disk_ring_radii(a, n, p);
        assert_eq!((radii[0], radii[n]), (0.0, a));
        let gaps: Vec<f64> = radii.windows(2).map(|w| w[1] - w[0]).collect();
        assert!(gaps.windows(2).all(|g| g[1] < g[0]), "{gaps:?}");
        assert!((gaps[n - 1] - a / (n * n) as f64).abs() < 1e-14);
        let counts = disk_ring_nodes(&radii);
        assert!(counts.iter().skip(1).all(|m| m % 6 == 0));
        assert!(counts.windows(2).all(|w| w[1] >= w[0]), "{counts:?}");
        assert_eq!(
            counts[n],
            6 * n,
            "the rim keeps the uniform disk's 6n nodes"
        );
    }

    #[test]
    fn disk_area_outline_orientation_and_sets() {
        let a = 1.5;
        for rings in [1, 2, 3, 8, 13] {
            for grading in [1.0, 1.5, 2.0, 3.0] {
                let m = Mesh::disk(center(), a, rings, grading);
                m.check().unwrap();
                assert_eq!(m.euler_characteristic(), 1);
                for e in 0..m.triangles.len() {
                    assert!(m.triangle_area_vector(e).z > 0.0, "+z normal");
                }
                for p in &m.nodes {
                    assert_eq!(p.z, center().z);
                }
                let rim = m.node_set("boundary").unwrap();
                assert_eq!(rim.len(), 6 * rings);
                for (i, p) in m.nodes.iter().enumerate() {
                    let r = (p - center()).norm();
                    if rim.contains(&i) {
                        assert!((r - a).abs() < 1e-14, "rim node {i} at r = {r}");
                    } else {
                        assert!(r < a);
                    }
                }
                assert_eq!(m.node_set("center").unwrap(), [0]);
                assert_eq!(m.nodes[0], center());
                // inscribed 6n-gon: area π a² · sin(2π/m)/(2π/m)
                let sides = (6 * rings) as f64;
                let polygon = 0.5 * sides * a * a * (2.0 * PI / sides).sin();
                assert!((m.total_area() - polygon).abs() < 1e-12 * polygon);
                let mut loop_edges = m.edge_set("boundary").unwrap().to_vec();
                let mut topo = m.boundary_edges();
                loop_edges.sort_unstable();
                topo.sort_unstable();
                assert_eq!(loop_edges, topo, "the rim loop runs with the triangles");
            }
        }
    }

    #[test]
    fn area_tends_to_the_circle() {
        let errors: Vec<f64> = [4, 8, 16, 32]
            .iter()
            .map(|&n| 1.0 - Mesh::disk(Vector3::zeros(), 1.0, n, 2.0).total_area() / PI)
            .collect();
        assert!(errors[3] < 2e-4, "{errors:?}");
        for w in errors.windows(2) {
            assert!((w[0] / w[1] - 4.0).abs() < 0.1, "second order: {errors:?}");
        }
    }

    #[test]
    fn disk_is_mirror_symmetric_about_the_xz_plane() {
        for grading in [1.0, 1.7, 2.0, 3.0] {
            let m = Mesh::disk(Vector3::zeros(), 1.0, 9, grading);
            let key = |p: Vector3<f64>| ((p.x * 1e9).round() as i64, (p.y * 1e9).round() as i64);
            let index: std::collections::HashMap<_, _> = m
                .nodes
                .iter()
                .enumerate()
                .map(|(i, &p)| (key(p), i))
                .collect();
            let mirror = |i: usize| {
                let p = m.nodes[i];
                index[&key(Vector3::new(p.x, -p.y, 0.0))]
            };
            let mut tris: Vec<[usize; 3]> = m.triangles.iter().map(sorted).collect();
            let mut mirrored: Vec<[usize; 3]> =
                m.triangles.iter().map(|t| sorted(&t.map(mirror))).collect();
            tris.sort_unstable();
            mirrored.sort_unstable();
            assert_eq!(tris, mirrored, "grading {grading}");
        }
    }

    fn sorted(t: &[usize; 3]) -> [usize; 3] {
        let mut s = *t;
        s.sort_unstable();
        s
    }

    #[test]
    fn triangles_stay_well_shaped() {
        // the worst aspect (longest edge² / (2·area)·…) stays bounded by the rim strip's
        // stretch ≈ 1.05·n^(p−1)
        for (rings, grading) in [(10, 1.0), (10, 2.0), (20, 1.5)] {
            let m = Mesh::disk(Vector3::zeros(), 1.0, rings, grading);
            let worst = (0..m.triangles.len())
                .map(|e| {
                    let [a, b, c] = m.triangles[e].map(|k| m.nodes[k]);
                    let longest = [(a - b).norm(), (b - c).norm(), (c - a).norm()]
                        .into_iter()
                        .fold(0.0, f64::max);
                    longest * longest / (2.0 * m.triangle_area(e))
                })
                .fold(0.0, f64::max);
            let stretch = 1.05 * (rings as f64).powf(grading - 1.0);
            assert!(worst < 3.0 * stretch.max(1.0), "{rings} {grading}: {worst}");
        }
    }
}
