//! Assembly of the collocation matrix H (Eq. 29) and the traction-to-force matrix M (Eq. 33).

use super::kernel;
use super::quadrature::{Quadrature, Triangle};
use crate::mesh::Mesh;
use nalgebra::Vector3;
use rayon::prelude::*;

/// The boundary of the fluid: all surfaces' triangles with one global node numbering
/// (body b's node k is global node `offsets[b] + k`).
#[derive(Clone, Debug)]
pub struct Surface {
    pub nodes: Vec<Vector3<f64>>,
    pub elements: Vec<[usize; 3]>,
    pub geometry: Vec<Triangle>,
    /// First global node of each body, plus the total at the end.
    pub offsets: Vec<usize>,
    /// First element of each body, plus the total at the end.
    pub element_offsets: Vec<usize>,
}

impl Surface {
    /// Joins the meshes of several bodies (nodes are not merged between bodies).
    pub fn new<'a>(meshes: impl IntoIterator<Item = &'a Mesh>) -> Surface {
        let mut s = Surface {
            nodes: Vec::new(),
            elements: Vec::new(),
            geometry: Vec::new(),
            offsets: vec![0],
            element_offsets: vec![0],
        };
        for m in meshes {
            let base = s.nodes.len();
            s.nodes.extend_from_slice(&m.nodes);
            for t in &m.triangles {
                let e = t.map(|k| k + base);
                s.geometry.push(Triangle::new(e.map(|k| s.nodes[k])));
                s.elements.push(e);
            }
            s.offsets.push(s.nodes.len());
            s.element_offsets.push(s.elements.len());
        }
        s
    }

    pub fn node_count(&self) -> usize {
        self.nodes.len()
    }
}

/// Accumulated `∫ S N_k dA` for the three corners k of one element: six distinct entries of
/// each symmetric 3 × 3 block.
type ElementBlocks = [[f64; 6]; 3];

/// `∫_e S(x − y) N_k(y) dA_y` for the three corners of element `e`, integrated by the rule
/// that the pair (x, e) needs (see [`super::quadrature`]).
#[inline]
pub fn element_blocks(
    quad: &Quadrature,
    x: &Vector3<f64>,
    t: &Triangle,
    singular_vertex: Option<usize>,
) -> ElementBlocks {
    let mut acc = [[0.0; 6]; 3];
    quad.integrate(x, t, singular_vertex, &mut |y, w, b| {
        let s = kernel::stokeslet(&(x - y));
        for k in 0..3 {
            let wk = w * b[k];
            for c in 0..6 {
                acc[k][c] += wk * s[c];
            }
        }
    });
    acc
}

/// Index into the six distinct entries `[xx, yy, zz, xy, xz, yz]` of a symmetric 3 × 3 block.
const SYM: [[usize; 3]; 3] = [[0, 3, 4], [3, 1, 5], [4, 5, 2]];

/// Fills the three rows of H (Eq. 29) that belong to collocation node `i`:
/// `rows[r · stride + 3j + c] = −(1/8πμ) Σ_e ∫_e S_rc(x_i − y) N_j(y) dA` over all elements.
/// `rows` holds three rows of length `stride` ≥ 3N; the first 3N entries of each are
/// overwritten.
pub fn fill_rows(
    surface: &Surface,
    quad: &Quadrature,
    viscosity: f64,
    i: usize,
    rows: &mut [f64],
    stride: usize,
) {
    let n3 = 3 * surface.node_count();
    for r in 0..3 {
        rows[r * stride..r * stride + n3].fill(0.0);
    }
    let x = surface.nodes[i];
    let scale = -kernel::scale(viscosity);
    for (e, t) in surface.elements.iter().zip(&surface.geometry) {
        let vertex = e.iter().position(|&k| k == i);
        let blocks = element_blocks(quad, &x, t, vertex);
        add_element(rows, stride, e, &blocks, scale, false);
    }
}

/// Adds `scale` times element `e`'s blocks to its columns of the three `rows`; `flip_x`
/// negates the x columns (R on the right: the image of an element of a mirror half).
fn add_element(
    rows: &mut [f64],
    stride: usize,
    e: &[usize; 3],
    blocks: &ElementBlocks,
    scale: f64,
    flip_x: bool,
) {
    let first = if flip_x { -scale } else { scale };
    for (k, &j) in e.iter().enumerate() {
        for r in 0..3 {
            let row = &mut rows[r * stride + 3 * j..r * stride + 3 * j + 3];
            row[0] += first * blocks[k][SYM[r][0]];
            row[1] += scale * blocks[k][SYM[r][1]];
            row[2] += scale * blocks[k][SYM[r][2]];
        }
    }
}

/// Assembles H (3N × 3N, Eq. 29) into the leading block of the row-major `matrix` whose row
/// length is `stride`, parallel over collocation nodes. Every row is computed by one thread
/// in a fixed order, so H does not depend on the thread count.
pub fn assemble_h(
    surface: &Surface,
    quad: &Quadrature,
    viscosity: f64,
    matrix: &mut [f64],
    stride: usize,
) {
    let n = surface.node_count();
    matrix[..3 * n * stride]
        .par_chunks_mut(3 * stride)
        .enumerate()
        .for_each(|(i, rows)| fill_rows(surface, quad, viscosity, i, rows, stride));
}

/// Fills the three rows of H that belong to collocation node `i` of the x ≥ 0 half of a
/// surface mirror symmetric about x = 0 (`crate::mesh::mirror`), on which the tractions are
/// symmetric, t(R y) = R t(y) with R the reflection x → −x. The image of each element then
/// adds `∫_e S(x_i − R y) R N_j(y) dA` to its columns: the kernel on the reflected triangle,
/// its x columns negated. `mirrored` holds the reflected triangles. On the plane the x
/// components vanish (u_x and t_x are odd in x): their rows and columns are those of the
/// identity scaled like H's diagonal, so that H stays regular and the component decoupled.
#[allow(clippy::too_many_arguments)]
pub fn fill_rows_mirrored(
    surface: &Surface,
    mirrored: &[Triangle],
    on_plane: &[bool],
    quad: &Quadrature,
    viscosity: f64,
    i: usize,
    rows: &mut [f64],
    stride: usize,
) {
    let n3 = 3 * surface.node_count();
    fill_rows(surface, quad, viscosity, i, rows, stride);
    let x = surface.nodes[i];
    let scale = -kernel::scale(viscosity);
    for (e, t) in surface.elements.iter().zip(mirrored) {
        // R x_i = x_i on the plane: the image of element e then has node i as a corner
        let vertex = on_plane[i]
            .then(|| e.iter().position(|&k| k == i))
            .flatten();
        let blocks = element_blocks(quad, &x, t, vertex);
        add_element(rows, stride, e, &blocks, scale, true);
    }
    for (p, _) in on_plane.iter().enumerate().filter(|(_, &on)| on) {
        for r in 0..3 {
            rows[r * stride + 3 * p] = 0.0;
        }
    }
    if on_plane[i] {
        let diagonal = rows[stride + 3 * i + 1];
        rows[..n3].fill(0.0);
        rows[3 * i] = diagonal;
    }
}

/// [`assemble_h`] for the x ≥ 0 half of a surface mirror symmetric about x = 0, its nodes
/// on the plane marked in `on_plane` ([`fill_rows_mirrored`]).
pub fn assemble_h_mirrored(
    surface: &Surface,
    on_plane: &[bool],
    quad: &Quadrature,
    viscosity: f64,
    matrix: &mut [f64],
    stride: usize,
) {
    let n = surface.node_count();
    let mirrored: Vec<Triangle> = surface
        .geometry
        .iter()
        .map(|t| Triangle::new(t.corners.map(|c| crate::mesh::mirror::reflect(&c))))
        .collect();
    matrix[..3 * n * stride]
        .par_chunks_mut(3 * stride)
        .enumerate()
        .for_each(|(i, rows)| {
            fill_rows_mirrored(
                surface, &mirrored, on_plane, quad, viscosity, i, rows, stride,
            )
        });
}

/// `∫_e N_k n dA = A_e n_e / 3` summed per node: the weights of the closed-surface
/// constraint ∫ t·n dA = 0 (mm²), for the nodes of the elements in `elements`.
pub fn normal_weights(
    surface: &Surface,
    elements: std::ops::Range<usize>,
) -> Vec<(usize, Vector3<f64>)> {
    let mut w = std::collections::BTreeMap::<usize, Vector3<f64>>::new();
    for e in elements {
        let t = &surface.geometry[e];
        for &k in &surface.elements[e] {
            *w.entry(k).or_insert_with(Vector3::zeros) += t.normal * (t.area / 3.0);
        }
    }
    w.into_iter().collect()
}

/// Nodal forces `F = M t` of Eq. 33 on one mesh (N): `F_k = Σ_e Σ_l M^e_kl t_l` with the
/// consistent linear-triangle matrix `M^e_kl = A_e (1 + δ_kl) / 12` (times the 3 × 3 identity).
pub fn nodal_forces(mesh: &Mesh, tractions: &[Vector3<f64>]) -> Vec<Vector3<f64>> {
    let mut f = vec![Vector3::zeros(); mesh.nodes.len()];
    for (e, tri) in mesh.triangles.iter().enumerate() {
        let a = mesh.triangle_area(e);
        let sum = tractions[tri[0]] + tractions[tri[1]] + tractions[tri[2]];
        for &k in tri {
            // A/12 (t_k + Σ_l t_l)
            f[k] += (tractions[k] + sum) * (a / 12.0);
        }
    }
    f
}

/// Net force `∫ t dA` (N) and torque `∫ (x − x₀) × t dA` (N·mm) of linear nodal tractions on
/// one mesh, exact for flat triangles (x and t both linear: `Σ_kl M^e_kl (x_k − x₀) × t_l`).
pub fn resultants(
    mesh: &Mesh,
    tractions: &[Vector3<f64>],
    x0: &Vector3<f64>,
) -> (Vector3<f64>, Vector3<f64>) {
    let mut force = Vector3::zeros();
    let mut torque = Vector3::zeros();
    for (e, tri) in mesh.triangles.iter().enumerate() {
        let a = mesh.triangle_area(e);
        for &k in tri {
            for &l in tri {
                let m = a * if k == l { 2.0 } else { 1.0 } / 12.0;
                torque += (mesh.nodes[k] - x0).cross(&tractions[l]) * m;
            }
            force += tractions[k] * (a / 3.0);
        }
    }
    (force, torque)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::mirror::{reflect, MirrorHalf};

    /// The single layer of a mirror-symmetric traction field over the whole surface, at the
    /// half's nodes, is the mirrored half's H applied to the half's tractions (Eq. 29 with
    /// t(Ry) = R t(y)); on the plane u_x = 0 and H's x row is the identity's.
    #[test]
    fn the_mirrored_half_gives_the_whole_surfaces_velocities() {
        let whole = crate::mesh::SwimmerGeometry::default()
            .build()
            .unwrap()
            .mesh;
        let half = MirrorHalf::of(&whole).unwrap();
        let quad = Quadrature::new(crate::stokes::BemOptions::default());
        let mu = 1e-9;
        // a smooth symmetric traction: t(R y) = R t(y), so t_x is odd in x (0 on the plane)
        let traction = |p: &Vector3<f64>| {
            Vector3::new(p.x * (1.0 + p.y), 0.3 + p.x * p.x - 0.1 * p.y, p.y.sin())
        };
        for p in &whole.nodes {
            let (a, b) = (traction(&reflect(p)), reflect(&traction(p)));
            assert!((a - b).norm() < 1e-12);
        }
        let surface = Surface::new([&whole]);
        let n = 3 * surface.node_count();
        let mut h = vec![0.0; n * n];
        assemble_h(&surface, &quad, mu, &mut h, n);
        let t: Vec<f64> = whole
            .nodes
            .iter()
            .flat_map(|p| traction(p).data.0[0])
            .collect();
        let u: Vec<f64> = (0..n)
            .map(|r| {
                h[r * n..(r + 1) * n]
                    .iter()
                    .zip(&t)
                    .map(|(a, b)| a * b)
                    .sum()
            })
            .collect();
        let surface_half = Surface::new([&half.mesh]);
        let m = 3 * surface_half.node_count();
        let mut hh = vec![0.0; m * m];
        assemble_h_mirrored(&surface_half, &half.on_plane, &quad, mu, &mut hh, m);
        let th: Vec<f64> = half
            .mesh
            .nodes
            .iter()
            .flat_map(|p| traction(p).data.0[0])
            .collect();
        let scale = u.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        for (k, &w) in half.whole_of_node.iter().enumerate() {
            for c in 0..3 {
                let uh: f64 = hh[(3 * k + c) * m..(3 * k + c + 1) * m]
                    .iter()
                    .zip(&th)
                    .map(|(a, b)| a * b)
                    .sum();
                let expected = u[3 * w + c];
                if half.on_plane[k] && c == 0 {
                    // the whole's u_x vanishes there; the half's row is the identity's
                    assert!(
                        expected.abs() <= 1e-9 * scale,
                        "u_x = {expected} on the plane"
                    );
                    assert_eq!(uh, hh[(3 * k) * m + 3 * k] * th[3 * k]);
                    continue;
                }
                assert!(
                    (uh - expected).abs() <= 1e-9 * scale,
                    "node {w}, component {c}: {uh} vs {expected}"
                );
            }
        }
    }
}
