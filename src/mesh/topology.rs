//! Topology and validity: edges, boundary, closedness, volume, orientation, checks.

use super::{Mesh, MeshError};
use std::collections::HashMap;

/// Relative area below which a triangle counts as degenerate: area ≤ this × (longest edge)².
const DEGENERATE_AREA: f64 = 1e-12;

impl Mesh {
    /// Number of triangles using each undirected edge, keyed by `(min, max)` node index.
    fn edge_use_counts(&self) -> HashMap<(usize, usize), usize> {
        let mut count = HashMap::with_capacity(3 * self.triangles.len() / 2 + 1);
        for t in &self.triangles {
            for k in 0..3 {
                let (p, q) = (t[k], t[(k + 1) % 3]);
                *count.entry((p.min(q), p.max(q))).or_insert(0) += 1;
            }
        }
        count
    }

    /// All distinct undirected edges as `[min, max]` node pairs, sorted.
    pub fn edges(&self) -> Vec<[usize; 2]> {
        let mut e: Vec<[usize; 2]> = self
            .edge_use_counts()
            .into_keys()
            .map(|(p, q)| [p, q])
            .collect();
        e.sort_unstable();
        e
    }

    /// Edges used by exactly one triangle, oriented as in that triangle (so for a
    /// counter-clockwise flat mesh they run counter-clockwise around the outline, interior on
    /// the left). Ordered by triangle, then by corner. Empty for a closed surface.
    pub fn boundary_edges(&self) -> Vec<[usize; 2]> {
        let count = self.edge_use_counts();
        let mut out = Vec::new();
        for t in &self.triangles {
            for k in 0..3 {
                let (p, q) = (t[k], t[(k + 1) % 3]);
                if count[&(p.min(q), p.max(q))] == 1 {
                    out.push([p, q]);
                }
            }
        }
        out
    }

    /// True when the mesh is a closed, consistently oriented surface: it has triangles, and
    /// every edge is shared by exactly two triangles that traverse it in opposite directions.
    pub fn is_closed(&self) -> bool {
        if self.triangles.is_empty() {
            return false;
        }
        let mut directed: HashMap<(usize, usize), usize> =
            HashMap::with_capacity(3 * self.triangles.len());
        for t in &self.triangles {
            for k in 0..3 {
                *directed.entry((t[k], t[(k + 1) % 3])).or_insert(0) += 1;
            }
        }
        directed
            .iter()
            .all(|(&(p, q), &n)| p != q && n == 1 && directed.get(&(q, p)) == Some(&1))
    }

    /// Euler characteristic V − E + F (2 for a closed genus-0 surface, 1 for a disc). Counts
    /// only nodes used by a triangle.
    pub fn euler_characteristic(&self) -> i64 {
        let mut used = vec![false; self.nodes.len()];
        for t in &self.triangles {
            for &n in t {
                if let Some(u) = used.get_mut(n) {
                    *u = true;
                }
            }
        }
        let v = used.iter().filter(|&&u| u).count() as i64;
        v - self.edge_use_counts().len() as i64 + self.triangles.len() as i64
    }

    /// Validity check: every triangle corner and every set index in range, all coordinates
    /// finite, and no degenerate triangle (area ≤ 1e-12 × its longest edge², which includes
    /// repeated corners). The error names the offending triangle, node or set.
    pub fn check(&self) -> Result<(), MeshError> {
        for (node, p) in self.nodes.iter().enumerate() {
            if !p.iter().all(|x| x.is_finite()) {
                return Err(MeshError::NonFiniteNode {
                    node,
                    coords: [p.x, p.y, p.z],
                });
            }
        }
        let n_nodes = self.nodes.len();
        for (triangle, t) in self.triangles.iter().enumerate() {
            if let Some(&node) = t.iter().find(|&&n| n >= n_nodes) {
                return Err(MeshError::NodeIndexOutOfRange {
                    triangle,
                    node,
                    n_nodes,
                });
            }
            let area = self.triangle_area(triangle);
            let longest = (0..3)
                .map(|k| (self.nodes[t[(k + 1) % 3]] - self.nodes[t[k]]).norm())
                .fold(0.0, f64::max);
            if t[0] == t[1]
                || t[1] == t[2]
                || t[0] == t[2]
                || area <= DEGENERATE_AREA * longest * longest
            {
                return Err(MeshError::DegenerateTriangle {
                    triangle,
                    nodes: *t,
                    area,
                    longest_edge: longest,
                });
            }
        }
        let bad = |kind: &'static str, set: &String, index: usize, bound: usize| {
            MeshError::SetIndexOutOfRange {
                kind,
                set: set.clone(),
                index,
                bound,
            }
        };
        for (name, set) in &self.node_sets {
            if let Some(&n) = set.iter().find(|&&n| n >= n_nodes) {
                return Err(bad("node", name, n, n_nodes));
            }
        }
        for (name, set) in &self.edge_sets {
            if let Some(&n) = set.iter().flatten().find(|&&n| n >= n_nodes) {
                return Err(bad("edge-set node", name, n, n_nodes));
            }
        }
        for (name, set) in &self.triangle_sets {
            if let Some(&t) = set.iter().find(|&&t| t >= self.triangles.len()) {
                return Err(bad("triangle", name, t, self.triangles.len()));
            }
        }
        Ok(())
    }

    /// Volume enclosed by a closed surface (mm³) by the divergence theorem: positive when the
    /// triangles are oriented outward. Meaningless for open meshes. Computed about the node
    /// centroid to limit cancellation for meshes far from the origin.
    pub fn signed_volume(&self) -> f64 {
        if self.nodes.is_empty() {
            return 0.0;
        }
        let c = self.nodes.iter().sum::<nalgebra::Vector3<f64>>() / self.nodes.len() as f64;
        self.triangles
            .iter()
            .map(|&[a, b, d]| {
                let (pa, pb, pd) = (self.nodes[a] - c, self.nodes[b] - c, self.nodes[d] - c);
                pa.dot(&pb.cross(&pd))
            })
            .sum::<f64>()
            / 6.0
    }

    /// Flips every triangle (and nothing else) if [`Mesh::signed_volume`] is negative, so a
    /// consistently oriented closed surface ends up outward. Returns whether it flipped.
    pub fn orient_outward(&mut self) -> bool {
        let flip = self.signed_volume() < 0.0;
        if flip {
            for t in &mut self.triangles {
                t.swap(1, 2);
            }
        }
        flip
    }

    /// Longest triangle edge (mm); 0 for an empty mesh.
    pub fn max_edge_length(&self) -> f64 {
        self.edge_lengths().fold(0.0, f64::max)
    }

    /// Shortest triangle edge (mm); infinite for an empty mesh.
    pub fn min_edge_length(&self) -> f64 {
        self.edge_lengths().fold(f64::INFINITY, f64::min)
    }

    fn edge_lengths(&self) -> impl Iterator<Item = f64> + '_ {
        self.triangles.iter().flat_map(move |t| {
            (0..3).map(move |k| (self.nodes[t[(k + 1) % 3]] - self.nodes[t[k]]).norm())
        })
    }

    /// Sum of all triangle areas (mm²).
    pub fn total_area(&self) -> f64 {
        (0..self.triangles.len())
            .map(|e| self.triangle_area(e))
            .sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::Diagonal;
    use nalgebra::Vector3;

    fn tetrahedron() -> Mesh {
        Mesh {
            nodes: vec![
                Vector3::new(0.0, 0.0, 0.0),
                Vector3::new(1.0, 0.0, 0.0),
                Vector3::new(0.0, 1.0, 0.0),
                Vector3::new(0.0, 0.0, 1.0),
            ],
            triangles: vec![[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]],
            ..Default::default()
        }
    }

    #[test]
    fn tetrahedron_is_closed_outward_with_exact_volume() {
        let mut m = tetrahedron();
        assert!(m.is_closed());
        assert!(m.boundary_edges().is_empty());
        assert_eq!(m.edges().len(), 6);
        assert_eq!(m.euler_characteristic(), 2);
        assert!((m.signed_volume() - 1.0 / 6.0).abs() < 1e-15);
        assert!(!m.orient_outward());
        m.check().unwrap();
        let area = 1.5 + 3f64.sqrt() / 2.0;
        assert!((m.total_area() - area).abs() < 1e-14);
        assert!((m.max_edge_length() - 2f64.sqrt()).abs() < 1e-15);
        assert!((m.min_edge_length() - 1.0).abs() < 1e-15);
        // translation changes nothing intrinsic
        m.translate(Vector3::new(1e3, -2e3, 5e2));
        assert!((m.signed_volume() - 1.0 / 6.0).abs() < 1e-9);
        // flipped: still closed, negative volume, orient_outward repairs it
        for t in &mut m.triangles {
            t.swap(0, 1);
        }
        assert!(m.is_closed());
        assert!(m.signed_volume() < 0.0);
        assert!(m.orient_outward());
        assert!((m.signed_volume() - 1.0 / 6.0).abs() < 1e-9);
    }

    #[test]
    fn inconsistent_or_open_surfaces_are_not_closed() {
        let mut m = tetrahedron();
        m.triangles[0].swap(1, 2); // one face flipped: edges used twice in the same direction
        assert!(!m.is_closed());
        assert!(m.boundary_edges().is_empty());
        let mut open = tetrahedron();
        open.triangles.pop();
        assert!(!open.is_closed());
        assert_eq!(open.boundary_edges().len(), 3);
        assert_eq!(open.euler_characteristic(), 1);
        assert!(!Mesh::default().is_closed());
    }

    #[test]
    fn rectangle_boundary_runs_counter_clockwise() {
        let m = Mesh::rectangle(0.0, 0.0, 3.0, 2.0, 3, 2, Diagonal::Alternate);
        let b = m.boundary_edges();
        assert_eq!(b.len(), 2 * (3 + 2));
        assert_eq!(m.euler_characteristic(), 1);
        let centre = Vector3::new(1.5, 1.0, 0.0);
        for [p, q] in b {
            // interior (centre) on the left of every boundary edge
            let t = m.nodes[q] - m.nodes[p];
            let r = centre - m.nodes[p];
            assert!(t.cross(&r).z > 0.0);
        }
        m.check().unwrap();
    }

    #[test]
    fn check_names_the_culprit() {
        let mut m = tetrahedron();
        m.triangles[2] = [1, 2, 7];
        match m.check() {
            Err(MeshError::NodeIndexOutOfRange {
                triangle: 2,
                node: 7,
                n_nodes: 4,
            }) => {}
            other => panic!("{other:?}"),
        }
        let mut m = tetrahedron();
        m.nodes[3].y = f64::NAN;
        assert!(matches!(
            m.check(),
            Err(MeshError::NonFiniteNode { node: 3, .. })
        ));
        let mut m = tetrahedron();
        m.triangles[1] = [0, 1, 1];
        assert!(matches!(
            m.check(),
            Err(MeshError::DegenerateTriangle { triangle: 1, .. })
        ));
        let mut m = tetrahedron();
        m.nodes[3] = Vector3::new(0.5, 0.5, 0.0); // face 1-2-3 collapses onto a line
        let err = m.check().unwrap_err();
        assert!(
            matches!(err, MeshError::DegenerateTriangle { triangle: 2, .. }),
            "{err}"
        );
        let mut m = tetrahedron();
        m.triangle_sets.insert("r".into(), vec![0, 4]);
        assert!(matches!(
            m.check(),
            Err(MeshError::SetIndexOutOfRange {
                index: 4,
                bound: 4,
                ..
            })
        ));
    }
}
