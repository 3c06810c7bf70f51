//! Triangle meshes: nodes, triangles, named node and edge sets, generators and selections.
//!
//! Geometry only: no physics lives here. Lengths in mm.

use nalgebra::Vector3;
use std::collections::BTreeMap;

/// How each structured quad cell is split into two triangles.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Diagonal {
    /// Every cell split along its (i, j) → (i+1, j+1) diagonal.
    Right,
    /// Every cell split along its (i+1, j) → (i, j+1) diagonal.
    Left,
    /// Alternating right/left in a checkerboard ("union jack" without the centre node).
    Alternate,
}

/// A triangle surface mesh with named node sets and edge sets.
#[derive(Clone, Debug, Default)]
pub struct Mesh {
    pub nodes: Vec<Vector3<f64>>,
    /// Counter-clockwise (seen from +normal) corner node indices.
    pub triangles: Vec<[usize; 3]>,
    pub node_sets: BTreeMap<String, Vec<usize>>,
    /// Edges as node pairs, oriented along the set's direction of travel where that matters.
    pub edge_sets: BTreeMap<String, Vec<[usize; 2]>>,
}

impl Mesh {
    /// Structured mesh of the rectangle [x0, x0+lx] × [y0, y0+ly] at z = 0 with nx × ny cells.
    ///
    /// Node (i, j) has index `j * (nx + 1) + i`. Named sets: nodes and edges `left` (x = x0),
    /// `right` (x = x0 + lx), `bottom` (y = y0), `top` (y = y0 + ly), each ordered by increasing
    /// coordinate along the edge.
    pub fn rectangle(
        x0: f64,
        y0: f64,
        lx: f64,
        ly: f64,
        nx: usize,
        ny: usize,
        diagonal: Diagonal,
    ) -> Mesh {
        assert!(
            nx > 0 && ny > 0,
            "rectangle needs at least one cell per direction"
        );
        let id = |i: usize, j: usize| j * (nx + 1) + i;
        let mut nodes = Vec::with_capacity((nx + 1) * (ny + 1));
        for j in 0..=ny {
            for i in 0..=nx {
                nodes.push(Vector3::new(
                    x0 + lx * i as f64 / nx as f64,
                    y0 + ly * j as f64 / ny as f64,
                    0.0,
                ));
            }
        }
        let mut triangles = Vec::with_capacity(2 * nx * ny);
        for j in 0..ny {
            for i in 0..nx {
                let (a, b, c, d) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
                let right = match diagonal {
                    Diagonal::Right => true,
                    Diagonal::Left => false,
                    Diagonal::Alternate => (i + j) % 2 == 0,
                };
                if right {
                    triangles.push([a, b, c]);
                    triangles.push([a, c, d]);
                } else {
                    triangles.push([a, b, d]);
                    triangles.push([b, c, d]);
                }
            }
        }
        let mut mesh = Mesh {
            nodes,
            triangles,
            ..Default::default()
        };
        let line = |f: &dyn Fn(usize) -> usize, n: usize| (0..=n).map(f).collect::<Vec<_>>();
        mesh.add_polyline_set("left", line(&|j| id(0, j), ny));
        mesh.add_polyline_set("right", line(&|j| id(nx, j), ny));
        mesh.add_polyline_set("bottom", line(&|i| id(i, 0), nx));
        mesh.add_polyline_set("top", line(&|i| id(i, ny), nx));
        mesh
    }

    /// Registers a node set and the edge set of consecutive pairs along it.
    pub fn add_polyline_set(&mut self, name: &str, nodes: Vec<usize>) {
        let edges = nodes.windows(2).map(|w| [w[0], w[1]]).collect();
        self.edge_sets.insert(name.to_string(), edges);
        self.node_sets.insert(name.to_string(), nodes);
    }

    /// Node set by name, or an error naming the missing set and the ones that exist.
    pub fn node_set(&self, name: &str) -> Result<&[usize], MeshError> {
        self.node_sets
            .get(name)
            .map(|v| v.as_slice())
            .ok_or_else(|| MeshError::NoSuchSet {
                name: name.to_string(),
                known: self.node_sets.keys().cloned().collect(),
            })
    }

    /// Edge set by name.
    pub fn edge_set(&self, name: &str) -> Result<&[[usize; 2]], MeshError> {
        self.edge_sets
            .get(name)
            .map(|v| v.as_slice())
            .ok_or_else(|| MeshError::NoSuchSet {
                name: name.to_string(),
                known: self.edge_sets.keys().cloned().collect(),
            })
    }

    /// Nodes within `tol` of the straight segment from `a` to `b`, ordered along it.
    pub fn nodes_on_segment(&self, a: Vector3<f64>, b: Vector3<f64>, tol: f64) -> Vec<usize> {
        let d = b - a;
        let len2 = d.norm_squared();
        let mut hits: Vec<(f64, usize)> = self
            .nodes
            .iter()
            .enumerate()
            .filter_map(|(k, p)| {
                let s = if len2 > 0.0 {
                    (p - a).dot(&d) / len2
                } else {
                    0.0
                };
                let off = (p - (a + d * s)).norm();
                (off <= tol
                    && s >= -tol / len2.sqrt().max(1e-300)
                    && s <= 1.0 + tol / len2.sqrt().max(1e-300))
                .then_some((s, k))
            })
            .collect();
        hits.sort_by(|x, y| x.0.total_cmp(&y.0));
        hits.into_iter().map(|(_, k)| k).collect()
    }

    /// Mesh edges (as node pairs) whose both ends lie in `nodes`, i.e. edges along a node line.
    pub fn edges_within(&self, nodes: &[usize]) -> Vec<[usize; 2]> {
        let set: std::collections::HashSet<usize> = nodes.iter().copied().collect();
        let mut seen = std::collections::HashSet::new();
        let mut out = Vec::new();
        for t in &self.triangles {
            for k in 0..3 {
                let (p, q) = (t[k], t[(k + 1) % 3]);
                if set.contains(&p) && set.contains(&q) && seen.insert((p.min(q), p.max(q))) {
                    out.push([p, q]);
                }
            }
        }
        out
    }

    /// Area of triangle `e` in the mesh's coordinates (mm²).
    pub fn triangle_area(&self, e: usize) -> f64 {
        let [a, b, c] = self.triangles[e];
        0.5 * (self.nodes[b] - self.nodes[a])
            .cross(&(self.nodes[c] - self.nodes[a]))
            .norm()
    }
}

/// Errors from mesh look-ups.
#[derive(Debug, thiserror::Error)]
pub enum MeshError {
    #[error("no node or edge set named '{name}' (the mesh has: {known:?})")]
    NoSuchSet { name: String, known: Vec<String> },
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rectangle_counts_area_and_sets() {
        for diag in [Diagonal::Right, Diagonal::Left, Diagonal::Alternate] {
            let m = Mesh::rectangle(0.0, 0.0, 10.0, 1.0, 32, 4, diag);
            assert_eq!(m.triangles.len(), 256);
            assert_eq!(m.nodes.len(), 33 * 5);
            let area: f64 = (0..m.triangles.len()).map(|e| m.triangle_area(e)).sum();
            assert!((area - 10.0).abs() < 1e-12);
            // counter-clockwise orientation: every signed area positive
            for t in &m.triangles {
                let n = (m.nodes[t[1]] - m.nodes[t[0]]).cross(&(m.nodes[t[2]] - m.nodes[t[0]]));
                assert!(n.z > 0.0);
            }
            assert_eq!(m.node_set("right").unwrap().len(), 5);
            assert_eq!(m.edge_set("left").unwrap().len(), 4);
            assert!(m.node_set("nope").is_err());
        }
    }

    #[test]
    fn segment_selection_orders_nodes() {
        let m = Mesh::rectangle(0.0, 0.0, 2.0, 1.0, 4, 2, Diagonal::Alternate);
        let line = m.nodes_on_segment(
            Vector3::new(1.0, 1.0, 0.0),
            Vector3::new(1.0, 0.0, 0.0),
            1e-9,
        );
        assert_eq!(line.len(), 3);
        assert!(m.nodes[line[0]].y > m.nodes[line[2]].y);
        assert_eq!(m.edges_within(&line).len(), 2);
    }
}
