//! Sphere surface meshes: icosphere, cube sphere, perturbed (unstructured) and graded
//! icospheres.
//!
//! All generators take the centre (mm) and radius (mm), put every node exactly on the sphere
//! (up to rounding) and orient the triangles outward: `(b − a) × (c − a)` points away from the
//! centre.

use super::Mesh;
use nalgebra::{Rotation3, Vector3};
use std::collections::HashMap;
use std::f64::consts::{FRAC_PI_4, PI};

impl Mesh {
    /// Subdivided icosahedron: each of `subdivisions` = k levels splits every triangle into four
    /// at its edge midpoints (shared between neighbours), projected onto the sphere.
    ///
    /// 20·4^k triangles, 10·4^k + 2 nodes, outward orientation. One icosahedron vertex sits at
    /// `center + radius·ẑ` and one at `center − radius·ẑ`. k = 3 gives 1280 triangles.
    pub fn icosphere(center: Vector3<f64>, radius: f64, subdivisions: usize) -> Mesh {
        assert_radius(radius);
        let (units, triangles) = unit_icosphere(subdivisions);
        place_on_sphere(units, triangles, center, radius)
    }

    /// Cube sphere: each face of the cube [−1, 1]³ is split into n × n cells by the equal-angle
    /// map (grid lines at equal angles, cube coordinate `tan(φ)`, φ ∈ [−π/4, π/4]), each
    /// cell into two triangles (diagonals pointing to the face centre), then projected onto the
    /// sphere. Nodes on cube edges and corners are shared.
    ///
    /// 12·n² triangles, 6·n² + 2 nodes, outward orientation.
    pub fn cube_sphere(center: Vector3<f64>, radius: f64, n: usize) -> Mesh {
        assert_radius(radius);
        assert!(
            n > 0,
            "cube_sphere needs n ≥ 1 cells per face edge, got {n}"
        );
        // Cube-surface lattice points (i, j, k) ∈ {0..=n}³ with one coordinate 0 or n.
        let coord = |c: usize| -> f64 {
            if c == 0 {
                -1.0
            } else if c == n {
                1.0
            } else if 2 * c == n {
                0.0
            } else if 2 * c < n {
                -(FRAC_PI_4 * (n - 2 * c) as f64 / n as f64).tan()
            } else {
                (FRAC_PI_4 * (2 * c - n) as f64 / n as f64).tan()
            }
        };
        let mut index: HashMap<[usize; 3], usize> = HashMap::new();
        let mut units: Vec<Vector3<f64>> = Vec::with_capacity(6 * n * n + 2);
        let mut node = |p: [usize; 3]| -> usize {
            *index.entry(p).or_insert_with(|| {
                let v = Vector3::new(coord(p[0]), coord(p[1]), coord(p[2]));
                units.push(v.normalize());
                units.len() - 1
            })
        };
        let mut triangles = Vec::with_capacity(12 * n * n);
        for axis in 0..3 {
            let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
            for fixed in [0, n] {
                let lattice = |i: usize, j: usize| {
                    let mut p = [0; 3];
                    p[axis] = fixed;
                    p[u] = i;
                    p[v] = j;
                    p
                };
                for j in 0..n {
                    for i in 0..n {
                        let a = node(lattice(i, j));
                        let b = node(lattice(i + 1, j));
                        let c = node(lattice(i + 1, j + 1));
                        let d = node(lattice(i, j + 1));
                        // Union-jack pattern: the diagonal through the corner nearest the face
                        // centre, so each face is symmetric.
                        let (ci, cj) = (2 * i + 1, 2 * j + 1);
                        let main = (ci < n) == (cj < n);
                        if main {
                            triangles.push([a, b, c]);
                            triangles.push([a, c, d]);
                        } else {
                            triangles.push([a, b, d]);
                            triangles.push([b, c, d]);
                        }
                    }
                }
            }
        }
        orient_each_outward(&units, &mut triangles);
        place_on_sphere(units, triangles, center, radius)
    }

    /// Unstructured icosphere: [`Mesh::icosphere`] with every node moved tangentially by a
    /// random offset, uniform in a disc of radius `amplitude` × the shortest edge at that node,
    /// then projected back onto the sphere. `amplitude` ∈ [0, 0.3] (0 = icosphere); `seed`
    /// makes the perturbation reproducible (self-contained splitmix64 generator). Same counts
    /// and connectivity as the icosphere; orientation stays outward.
    pub fn perturbed_icosphere(
        center: Vector3<f64>,
        radius: f64,
        subdivisions: usize,
        amplitude: f64,
        seed: u64,
    ) -> Mesh {
        assert_radius(radius);
        assert!(
            (0.0..=0.3).contains(&amplitude),
            "perturbed_icosphere amplitude must be in [0, 0.3] (fraction of the local edge \
             length), got {amplitude}"
        );
        let (units, triangles) = unit_icosphere(subdivisions);
        let mut shortest = vec![f64::INFINITY; units.len()];
        for t in &triangles {
            for k in 0..3 {
                let (p, q) = (t[k], t[(k + 1) % 3]);
                let len = (units[q] - units[p]).norm();
                shortest[p] = shortest[p].min(len);
                shortest[q] = shortest[q].min(len);
            }
        }
        let mut rng = SplitMix64(seed);
        let moved = units
            .iter()
            .zip(&shortest)
            .map(|(u, &h)| {
                let (e1, e2) = tangent_basis(u);
                let r = amplitude * h * rng.uniform().sqrt();
                let phi = 2.0 * PI * rng.uniform();
                (u + (e1 * phi.cos() + e2 * phi.sin()) * r).normalize()
            })
            .collect();
        place_on_sphere(moved, triangles, center, radius)
    }

    /// Icosphere graded towards the direction `pole` (any non-zero vector; normalised): the
    /// icosahedron is first rotated so that one vertex lies on `pole`, then each node is moved
    /// along its meridian by the polar-angle map θ' = θ·(ratio + (1 − ratio)·θ/π), θ measured
    /// from `pole`. Near the pole the map scales lengths by `ratio` in both directions, so
    /// those elements are `ratio` × the icosphere's; the opposite pole is fixed and elements
    /// there grow to (2 − ratio) ×. `ratio` ∈ (0, 1]; 1 gives the (rotated) icosphere. Use it to
    /// refine the side of a sphere facing a wall. Same counts, outward orientation.
    pub fn graded_icosphere(
        center: Vector3<f64>,
        radius: f64,
        subdivisions: usize,
        pole: Vector3<f64>,
        ratio: f64,
    ) -> Mesh {
        assert_radius(radius);
        assert!(
            ratio > 0.0 && ratio <= 1.0,
            "graded_icosphere ratio must be in (0, 1], got {ratio}"
        );
        let p_len = pole.norm();
        assert!(
            p_len.is_finite() && p_len > 0.0,
            "graded_icosphere pole must be a finite non-zero vector, got {pole:?}"
        );
        let p = pole / p_len;
        let rot = Rotation3::rotation_between(&Vector3::z(), &p)
            .unwrap_or_else(|| Rotation3::from_axis_angle(&Vector3::x_axis(), PI));
        let (units, triangles) = unit_icosphere(subdivisions);
        let graded = units
            .iter()
            .map(|u| {
                let u = rot * u;
                let c = u.dot(&p);
                let perp = u - p * c;
                let s = perp.norm();
                if s < 1e-14 {
                    // on the pole or its antipode, both fixed points of the map
                    return u.normalize();
                }
                let theta = s.atan2(c);
                let t2 = theta * (ratio + (1.0 - ratio) * theta / PI);
                (p * t2.cos() + perp * (t2.sin() / s)).normalize()
            })
            .collect();
        place_on_sphere(graded, triangles, center, radius)
    }
}

fn assert_radius(radius: f64) {
    assert!(
        radius.is_finite() && radius > 0.0,
        "sphere radius must be finite and > 0 mm, got {radius}"
    );
}

/// Scales unit-sphere nodes to `radius` about `center`.
fn place_on_sphere(
    units: Vec<Vector3<f64>>,
    triangles: Vec<[usize; 3]>,
    center: Vector3<f64>,
    radius: f64,
) -> Mesh {
    Mesh {
        nodes: units.into_iter().map(|u| center + u * radius).collect(),
        triangles,
        ..Default::default()
    }
}

/// Flips triangles of a star-shaped (about the origin) surface whose normal points inward.
fn orient_each_outward(nodes: &[Vector3<f64>], triangles: &mut [[usize; 3]]) {
    for t in triangles {
        let (a, b, c) = (nodes[t[0]], nodes[t[1]], nodes[t[2]]);
        if (b - a).cross(&(c - a)).dot(&(a + b + c)) < 0.0 {
            t.swap(1, 2);
        }
    }
}

/// Regular icosahedron on the unit sphere with vertices at ±ẑ, outward triangles.
fn icosahedron() -> (Vec<Vector3<f64>>, Vec<[usize; 3]>) {
    let z = 1.0 / 5f64.sqrt();
    let r = 2.0 * z;
    let mut v = vec![Vector3::new(0.0, 0.0, 1.0)];
    for k in 0..5 {
        let a = 2.0 * PI * k as f64 / 5.0;
        v.push(Vector3::new(r * a.cos(), r * a.sin(), z));
    }
    for k in 0..5 {
        let a = 2.0 * PI * (k as f64 + 0.5) / 5.0;
        v.push(Vector3::new(r * a.cos(), r * a.sin(), -z));
    }
    v.push(Vector3::new(0.0, 0.0, -1.0));
    // Faces are exactly the triples of mutually adjacent vertices (edge length ≈ 1.0515).
    let edge = (v[0] - v[1]).norm();
    let adjacent = |i: usize, j: usize| ((v[i] - v[j]).norm() - edge).abs() < 1e-9;
    let mut t = Vec::with_capacity(20);
    for i in 0..12 {
        for j in i + 1..12 {
            for k in j + 1..12 {
                if adjacent(i, j) && adjacent(j, k) && adjacent(i, k) {
                    t.push([i, j, k]);
                }
            }
        }
    }
    debug_assert_eq!(t.len(), 20);
    orient_each_outward(&v, &mut t);
    (v, t)
}

/// Unit icosphere after `levels` midpoint subdivisions.
fn unit_icosphere(levels: usize) -> (Vec<Vector3<f64>>, Vec<[usize; 3]>) {
    assert!(
        levels <= 10,
        "icosphere subdivisions must be ≤ 10 (20·4^k triangles), got {levels}"
    );
    let (mut nodes, mut tris) = icosahedron();
    for _ in 0..levels {
        let mut mid: HashMap<(usize, usize), usize> = HashMap::with_capacity(tris.len() * 3 / 2);
        let mut midpoint = |p: usize, q: usize, nodes: &mut Vec<Vector3<f64>>| -> usize {
            *mid.entry((p.min(q), p.max(q))).or_insert_with(|| {
                nodes.push((nodes[p] + nodes[q]).normalize());
                nodes.len() - 1
            })
        };
        let mut next = Vec::with_capacity(4 * tris.len());
        for &[a, b, c] in &tris {
            let ab = midpoint(a, b, &mut nodes);
            let bc = midpoint(b, c, &mut nodes);
            let ca = midpoint(c, a, &mut nodes);
            next.extend([[a, ab, ca], [ab, b, bc], [ca, bc, c], [ab, bc, ca]]);
        }
        tris = next;
    }
    (nodes, tris)
}

/// Two unit vectors completing the unit vector `u` to a right-handed orthonormal frame.
fn tangent_basis(u: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
    let helper = if u.x.abs() < 0.9 {
        Vector3::x()
    } else {
        Vector3::y()
    };
    let e1 = u.cross(&helper).normalize();
    (e1, u.cross(&e1))
}

/// splitmix64 (Steele, Lea & Flood 2014): tiny deterministic generator, good enough for mesh
/// jitter.
struct SplitMix64(u64);

impl SplitMix64 {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1).
    fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const R: f64 = 2.5;

    fn center() -> Vector3<f64> {
        Vector3::new(1.0, -3.0, 7.5)
    }

    /// Every node on the sphere, closed, outward triangle by triangle, Euler characteristic 2,
    /// no duplicate nodes, valid.
    fn assert_sphere(m: &Mesh, c: Vector3<f64>, r: f64) {
        for p in &m.nodes {
            assert!(
                ((p - c).norm() - r).abs() <= 1e-12 * r,
                "node off the sphere"
            );
        }
        assert!(m.is_closed(), "not a closed, consistently oriented surface");
        assert_eq!(m.euler_characteristic(), 2);
        for e in 0..m.triangles.len() {
            let [a, b, d] = m.triangles[e];
            let centroid = (m.nodes[a] + m.nodes[b] + m.nodes[d]) / 3.0 - c;
            assert!(
                m.triangle_area_vector(e).dot(&centroid) > 0.0,
                "inward triangle {e}"
            );
        }
        m.check().unwrap();
        let mut keys: Vec<[i64; 3]> = m
            .nodes
            .iter()
            .map(|p| [p.x, p.y, p.z].map(|x| (x * 1e9).round() as i64))
            .collect();
        keys.sort_unstable();
        keys.dedup();
        assert_eq!(keys.len(), m.nodes.len(), "duplicate nodes");
    }

    #[test]
    fn icosphere_counts_geometry_and_convergence() {
        let exact_v = 4.0 / 3.0 * PI * R.powi(3);
        let exact_a = 4.0 * PI * R * R;
        let mut prev: Option<(f64, f64)> = None;
        for k in 0..=5 {
            let m = Mesh::icosphere(center(), R, k);
            let p = 4usize.pow(k as u32);
            assert_eq!(m.triangles.len(), 20 * p);
            assert_eq!(m.nodes.len(), 10 * p + 2);
            assert_eq!(m.edges().len(), 30 * p);
            assert_sphere(&m, center(), R);
            let v = m.signed_volume();
            let a = m.total_area();
            assert!(v > 0.0 && v < exact_v, "volume from below");
            assert!(a < exact_a, "area from below");
            let (ev, ea) = (exact_v - v, exact_a - a);
            if let Some((pv, pa)) = prev {
                assert!(ev < pv && ea < pa, "monotone convergence");
                // second order in h ∝ 2^-k: errors shrink ~4× per level
                if k >= 2 {
                    assert!((3.7..4.3).contains(&(pv / ev)), "volume rate {}", pv / ev);
                    assert!((3.7..4.3).contains(&(pa / ea)), "area rate {}", pa / ea);
                }
            }
            prev = Some((ev, ea));
        }
        assert_eq!(Mesh::icosphere(center(), R, 3).triangles.len(), 1280);
    }

    #[test]
    fn icosphere_pole_vertices() {
        let m = Mesh::icosphere(Vector3::zeros(), 1.0, 2);
        assert_eq!(m.nodes[0], Vector3::z());
        assert_eq!(m.nodes[11], -Vector3::z());
    }

    #[test]
    fn cube_sphere_counts_geometry_and_convergence() {
        let exact_a = 4.0 * PI * R * R;
        let exact_v = 4.0 / 3.0 * PI * R.powi(3);
        let mut prev: Option<(f64, f64)> = None;
        for n in [1, 3, 5, 2, 4, 8, 16, 32] {
            let m = Mesh::cube_sphere(center(), R, n);
            assert_eq!(m.triangles.len(), 12 * n * n);
            assert_eq!(m.nodes.len(), 6 * n * n + 2);
            assert_sphere(&m, center(), R);
            let (ev, ea) = (exact_v - m.signed_volume(), exact_a - m.total_area());
            assert!(ev > 0.0 && ea > 0.0);
            if let (true, Some((pv, pa))) = (n >= 8, prev) {
                // doubling n: second order → errors shrink ~4× (3.6 at n = 4, 3.9 at n = 8)
                assert!((3.7..4.3).contains(&(pv / ev)), "volume rate {}", pv / ev);
                assert!((3.7..4.3).contains(&(pa / ea)), "area rate {}", pa / ea);
            }
            prev = Some((ev, ea));
        }
    }

    #[test]
    fn cube_sphere_equal_angle_grid() {
        // Along the equator of the +x face the grid angles are equally spaced.
        let n = 6;
        let m = Mesh::cube_sphere(Vector3::zeros(), 1.0, n);
        let mut angles: Vec<f64> = m
            .nodes
            .iter()
            .filter(|p| p.z.abs() < 1e-12 && p.x > 0.0 && p.x >= p.y.abs() - 1e-12)
            .map(|p| p.y.atan2(p.x))
            .collect();
        angles.sort_by(f64::total_cmp);
        assert_eq!(angles.len(), n + 1);
        for (i, a) in angles.iter().enumerate() {
            let expect = -FRAC_PI_4 + PI / 2.0 * i as f64 / n as f64;
            assert!((a - expect).abs() < 1e-14, "{a} vs {expect}");
        }
    }

    #[test]
    fn perturbed_icosphere_is_valid_reproducible_and_unstructured() {
        let base = Mesh::icosphere(center(), R, 3);
        for amp in [0.0, 0.1, 0.3] {
            let m = Mesh::perturbed_icosphere(center(), R, 3, amp, 42);
            assert_eq!(m.triangles, base.triangles);
            assert_eq!(m.nodes.len(), base.nodes.len());
            assert_sphere(&m, center(), R);
            let max_shift = m
                .nodes
                .iter()
                .zip(&base.nodes)
                .map(|(p, q)| (p - q).norm())
                .fold(0.0, f64::max);
            // ≤ amplitude × shortest local edge (projection only shortens the chord)
            assert!(max_shift <= amp * base.max_edge_length() + 1e-12);
            if amp > 0.0 {
                assert!(max_shift > 0.3 * amp * base.min_edge_length());
                let v = m.signed_volume();
                assert!(v > 0.0 && v < 4.0 / 3.0 * PI * R.powi(3));
            }
        }
        let a = Mesh::perturbed_icosphere(center(), R, 2, 0.2, 7);
        let b = Mesh::perturbed_icosphere(center(), R, 2, 0.2, 7);
        let c = Mesh::perturbed_icosphere(center(), R, 2, 0.2, 8);
        assert_eq!(a.nodes, b.nodes);
        assert_ne!(a.nodes, c.nodes);
        // area still converges to the sphere's at second order
        let exact = 4.0 * PI * R * R;
        let e3 = exact - Mesh::perturbed_icosphere(center(), R, 3, 0.3, 1).total_area();
        let e5 = exact - Mesh::perturbed_icosphere(center(), R, 5, 0.3, 1).total_area();
        assert!(e3 > 0.0 && e5 > 0.0);
        assert!((10.0..22.0).contains(&(e3 / e5)), "rate {}", e3 / e5);
    }

    /// Mean edge length of the edges at the node closest to direction `dir`.
    fn fan_edge(m: &Mesh, c: Vector3<f64>, dir: Vector3<f64>) -> f64 {
        let pole = (0..m.nodes.len())
            .max_by(|&i, &j| {
                (m.nodes[i] - c)
                    .dot(&dir)
                    .total_cmp(&(m.nodes[j] - c).dot(&dir))
            })
            .unwrap();
        let lens: Vec<f64> = m
            .edges()
            .iter()
            .filter(|e| e.contains(&pole))
            .map(|&[p, q]| (m.nodes[p] - m.nodes[q]).norm())
            .collect();
        assert_eq!(lens.len(), 5, "icosahedron vertex has five neighbours");
        lens.iter().sum::<f64>() / lens.len() as f64
    }

    #[test]
    fn graded_icosphere_refines_towards_the_pole() {
        let pole = Vector3::new(1.0, 2.0, -2.0);
        let dir = pole.normalize();
        let k = 4;
        let uniform = Mesh::icosphere(center(), R, k);
        let h = fan_edge(&uniform, center(), Vector3::z());
        for ratio in [1.0, 0.5, 0.25] {
            let m = Mesh::graded_icosphere(center(), R, k, pole, ratio);
            assert_eq!(m.triangles.len(), uniform.triangles.len());
            assert_sphere(&m, center(), R);
            // one node exactly on the pole
            let on_pole = m
                .nodes
                .iter()
                .map(|p| ((p - center()) / R - dir).norm())
                .fold(f64::INFINITY, f64::min);
            assert!(on_pole < 1e-14);
            // elements at the pole are ratio × the icosphere's; the map is linear to first
            // order, the next term adds (1 − ratio)·θ/π relative to ratio
            let hp = fan_edge(&m, center(), dir);
            let expect = ratio + (1.0 - ratio) * (h / R) / PI;
            assert!(
                (hp / h - expect).abs() < 0.02 * ratio,
                "ratio {ratio}: {} vs {expect}",
                hp / h
            );
            // and (2 − ratio) × at the antipode
            let ha = fan_edge(&m, center(), -dir);
            let expect = (2.0 - ratio) - (1.0 - ratio) * (h / R) / PI;
            assert!(
                (ha / h - expect).abs() < 0.02,
                "antipode {} vs {expect}",
                ha / h
            );
            // the smallest element is at the pole
            let min_area = (0..m.triangles.len())
                .map(|e| m.triangle_area(e))
                .fold(f64::INFINITY, f64::min);
            let u_min = (0..uniform.triangles.len())
                .map(|e| uniform.triangle_area(e))
                .fold(f64::INFINITY, f64::min);
            assert!(min_area / u_min > 0.95 * ratio * ratio);
            assert!(min_area / u_min < 1.25 * ratio * ratio);
        }
        // ratio 1 along +z is the icosphere itself
        let same = Mesh::graded_icosphere(center(), R, 2, Vector3::z(), 1.0);
        let ico = Mesh::icosphere(center(), R, 2);
        for (p, q) in same.nodes.iter().zip(&ico.nodes) {
            assert!((p - q).norm() < 1e-12);
        }
        // antiparallel pole works too
        let down = Mesh::graded_icosphere(center(), R, 2, -Vector3::z(), 0.5);
        assert_sphere(&down, center(), R);
    }

    #[test]
    #[should_panic(expected = "amplitude must be in [0, 0.3]")]
    fn perturbation_amplitude_is_checked() {
        Mesh::perturbed_icosphere(Vector3::zeros(), 1.0, 1, 0.5, 0);
    }

    #[test]
    #[should_panic(expected = "ratio must be in (0, 1]")]
    fn grading_ratio_is_checked() {
        Mesh::graded_icosphere(Vector3::zeros(), 1.0, 1, Vector3::z(), 0.0);
    }
}
