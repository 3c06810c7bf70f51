//! Triangle meshes: nodes, triangles, named node, edge and triangle sets, generators,
//! topology checks and a Gmsh reader and writer.
//!
//! Geometry only: no physics lives here. Lengths in mm.
//!
//! # Conventions
//!
//! * Every triangle `[a, b, c]` is counter-clockwise seen from the side its normal points to:
//!   the (unnormalised) normal is `(b − a) × (c − a)`, whose length is twice the area.
//! * Closed surfaces (spheres, [`Mesh::is_closed`]) are oriented with that normal pointing
//!   **outward** from the enclosed body, so [`Mesh::signed_volume`] is positive.
//! * Flat generators ([`Mesh::rectangle`], [`Mesh::square_plate`], [`Mesh::disk`]) lie in a
//!   plane z = const with normal +z.
//!
//! Submodules add the generators and readers, most as further `impl Mesh` blocks:
//! `sphere` (icosphere, cube sphere, perturbed and graded icospheres), `plate` (graded square
//! plate), `disk` (circular disk graded towards its rim), `swimmer` (the paper's foldable
//! two-armed swimmer, [`SwimmerGeometry`]), `gmsh` (MSH 2.2 / 4.1 ASCII reader: triangles,
//! physical surfaces and lines), `gmsh_writer` (MSH 4.1 ASCII writer, its inverse) and
//! `topology` (edges, closedness, volume, validity checks).
//! `intersection` finds the triangles of a deformed surface that pass through each other.

use nalgebra::Vector3;
use std::collections::BTreeMap;

mod cylinder;
mod disk;
mod gmsh;
mod gmsh_writer;
pub mod hinge;
pub mod intersection;
pub mod mirror;
mod plate;
mod sphere;
mod swimmer;
mod topology;

pub use disk::{disk_ring_nodes, disk_ring_radii};
pub use hinge::HingeLine;
pub use swimmer::{
    MeshPattern, Swimmer, SwimmerError, SwimmerGeometry, EDGE_GRADING as SWIMMER_EDGE_GRADING,
    MAX_DIVISIONS as MAX_SWIMMER_DIVISIONS,
};

/// How each structured quad cell is split into two triangles.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Diagonal {
    /// Every cell split along its (i, j) → (i+1, j+1) diagonal.
    Right,
    /// Every cell split along its (i+1, j) → (i, j+1) diagonal.
    Left,
    /// Alternating right/left in a checkerboard ("union jack" without the centre node); the
    /// presets' default.
    #[default]
    Alternate,
}

/// A triangle surface mesh with named node, edge and triangle sets.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Mesh {
    /// Node positions (mm).
    pub nodes: Vec<Vector3<f64>>,
    /// Counter-clockwise (seen from +normal) corner node indices: the normal is
    /// `(b − a) × (c − a)`; outward for closed surfaces, +z for flat generators.
    pub triangles: Vec<[usize; 3]>,
    /// Named lists of node indices.
    pub node_sets: BTreeMap<String, Vec<usize>>,
    /// Edges as node pairs, oriented along the set's direction of travel where that matters.
    pub edge_sets: BTreeMap<String, Vec<[usize; 2]>>,
    /// Named regions: lists of triangle indices (e.g. Gmsh physical surfaces).
    pub triangle_sets: BTreeMap<String, Vec<usize>>,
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

    /// The diagonal of the nodes' bounding box (mm): the mesh's size, for tolerances.
    pub fn bounding_box_diagonal(&self) -> f64 {
        let mut lo = Vector3::repeat(f64::INFINITY);
        let mut hi = Vector3::repeat(f64::NEG_INFINITY);
        for p in &self.nodes {
            lo = lo.inf(p);
            hi = hi.sup(p);
        }
        (hi - lo).norm()
    }

    /// Area of triangle `e` in the mesh's coordinates (mm²).
    pub fn triangle_area(&self, e: usize) -> f64 {
        0.5 * self.triangle_area_vector(e).norm()
    }

    /// `(b − a) × (c − a)` of triangle `e`: along its normal, length twice its area (mm²).
    pub fn triangle_area_vector(&self, e: usize) -> Vector3<f64> {
        let [a, b, c] = self.triangles[e];
        (self.nodes[b] - self.nodes[a]).cross(&(self.nodes[c] - self.nodes[a]))
    }

    /// Unit normal of triangle `e` (outward for a closed, outward-oriented surface; +z for the
    /// flat generators). Zero for a degenerate triangle.
    /// The centroid of triangle `e` (mm).
    pub fn triangle_centroid(&self, e: usize) -> Vector3<f64> {
        let [a, b, c] = self.triangles[e];
        (self.nodes[a] + self.nodes[b] + self.nodes[c]) / 3.0
    }

    pub fn triangle_normal(&self, e: usize) -> Vector3<f64> {
        let n = self.triangle_area_vector(e);
        let len = n.norm();
        if len > 0.0 {
            n / len
        } else {
            Vector3::zeros()
        }
    }

    /// Triangle set (region) by name, or an error naming the missing set and the ones that exist.
    pub fn triangle_set(&self, name: &str) -> Result<&[usize], MeshError> {
        self.triangle_sets
            .get(name)
            .map(|v| v.as_slice())
            .ok_or_else(|| MeshError::NoSuchRegion {
                name: name.to_string(),
                known: self.triangle_sets.keys().cloned().collect(),
            })
    }

    /// The sub-mesh made of the triangles of region (triangle set) `name`.
    ///
    /// Nodes not used by those triangles are dropped and the rest renumbered compactly,
    /// keeping their relative order. Node sets keep their nodes that survive (in order), edge
    /// sets the edges with both ends surviving, other triangle sets the triangles inside the
    /// region (the region itself becomes all triangles); sets left empty are dropped.
    /// Triangle orientation is unchanged.
    pub fn region(&self, name: &str) -> Result<Mesh, MeshError> {
        let tris = self.triangle_set(name)?;
        let mut tri_map = vec![usize::MAX; self.triangles.len()];
        let mut node_map = vec![usize::MAX; self.nodes.len()];
        for &t in tris {
            let Some(corners) = self.triangles.get(t) else {
                return Err(MeshError::SetIndexOutOfRange {
                    kind: "triangle",
                    set: name.to_string(),
                    index: t,
                    bound: self.triangles.len(),
                });
            };
            tri_map[t] = 0;
            for &n in corners {
                let Some(slot) = node_map.get_mut(n) else {
                    return Err(MeshError::NodeIndexOutOfRange {
                        triangle: t,
                        node: n,
                        n_nodes: self.nodes.len(),
                    });
                };
                *slot = 0;
            }
        }
        let mut nodes = Vec::new();
        for (old, slot) in node_map.iter_mut().enumerate() {
            if *slot == 0 {
                *slot = nodes.len();
                nodes.push(self.nodes[old]);
            }
        }
        let mut triangles = Vec::new();
        for (old, slot) in tri_map.iter_mut().enumerate() {
            if *slot == 0 {
                *slot = triangles.len();
                triangles.push(self.triangles[old].map(|n| node_map[n]));
            }
        }
        let keep_node = |n: &usize| node_map.get(*n).copied().filter(|&m| m != usize::MAX);
        let node_sets = self
            .node_sets
            .iter()
            .map(|(k, v)| {
                (
                    k.clone(),
                    v.iter().filter_map(keep_node).collect::<Vec<_>>(),
                )
            })
            .filter(|(_, v)| !v.is_empty())
            .collect();
        let edge_sets = self
            .edge_sets
            .iter()
            .map(|(k, v)| {
                let kept = v
                    .iter()
                    .filter_map(|[p, q]| Some([keep_node(p)?, keep_node(q)?]))
                    .collect::<Vec<_>>();
                (k.clone(), kept)
            })
            .filter(|(_, v)| !v.is_empty())
            .collect();
        let triangle_sets = self
            .triangle_sets
            .iter()
            .map(|(k, v)| {
                let kept = v
                    .iter()
                    .filter_map(|t| tri_map.get(*t).copied().filter(|&m| m != usize::MAX))
                    .collect::<Vec<_>>();
                (k.clone(), kept)
            })
            .filter(|(_, v)| !v.is_empty())
            .collect();
        Ok(Mesh {
            nodes,
            triangles,
            node_sets,
            edge_sets,
            triangle_sets,
        })
    }

    /// The pairs of triangles that share no node and pass through each other
    /// ([`intersection::self_intersections`] on the mesh's own nodes).
    pub fn self_intersections(&self) -> Vec<[usize; 2]> {
        intersection::self_intersections(&self.nodes, &self.triangles)
    }

    /// Moves every node by `d` (mm).
    pub fn translate(&mut self, d: Vector3<f64>) {
        for p in &mut self.nodes {
            *p += d;
        }
    }
}

/// Errors from mesh look-ups, validity checks and the Gmsh reader.
///
/// Reader errors name the file (the `file` string given to the reader), the 1-based line and
/// what was expected there.
#[derive(Debug, thiserror::Error)]
pub enum MeshError {
    #[error("no node or edge set named '{name}' (the mesh has: {known:?})")]
    NoSuchSet { name: String, known: Vec<String> },
    #[error("no triangle set (region) named '{name}' (the mesh has: {known:?})")]
    NoSuchRegion { name: String, known: Vec<String> },
    #[error("triangle {triangle} refers to node {node}, but node indices must be below {n_nodes}")]
    NodeIndexOutOfRange {
        triangle: usize,
        node: usize,
        n_nodes: usize,
    },
    #[error("{kind} set '{set}' holds index {index}, but {kind} indices must be below {bound}")]
    SetIndexOutOfRange {
        kind: &'static str,
        set: String,
        index: usize,
        bound: usize,
    },
    #[error("node {node} has a non-finite coordinate {coords:?} (all must be finite, mm)")]
    NonFiniteNode { node: usize, coords: [f64; 3] },
    #[error(
        "triangle {triangle} (nodes {nodes:?}) is degenerate: area {area:e} mm² with longest \
         edge {longest_edge:e} mm (area must exceed 1e-12 × longest edge²)"
    )]
    DegenerateTriangle {
        triangle: usize,
        nodes: [usize; 3],
        area: f64,
        longest_edge: f64,
    },
    #[error("{file}: cannot read: {error}")]
    Io {
        file: String,
        #[source]
        error: std::io::Error,
    },
    #[error(
        "{file}:{line}: binary MSH files are not supported; expected file-type 0 (ASCII) in \
         $MeshFormat (re-export with Mesh.Binary = 0)"
    )]
    GmshBinary { file: String, line: usize },
    #[error("{file}:{line}: MSH version '{found}' is not supported; expected 4.1 or 2.2 (ASCII)")]
    GmshVersion {
        file: String,
        line: usize,
        found: String,
    },
    #[error("{file}:{line}: {section} ends early; expected {expected}")]
    GmshTruncated {
        file: String,
        line: usize,
        section: String,
        expected: String,
    },
    #[error("{file}:{line}: expected {expected}, found '{found}'")]
    GmshSyntax {
        file: String,
        line: usize,
        expected: String,
        found: String,
    },
    #[error(
        "{file}:{line}: element type {element_type} ({name}) cannot be used as a surface \
         element; export linear 3-node triangles (Gmsh element type 2: Mesh.ElementOrder = 1, \
         no recombination)"
    )]
    GmshElementType {
        file: String,
        line: usize,
        element_type: i64,
        name: &'static str,
    },
    #[error(
        "{file}:{line}: element {element} refers to node tag {node}, which $Nodes does not define"
    )]
    GmshMissingNode {
        file: String,
        line: usize,
        element: u64,
        node: u64,
    },
    #[error(
        "{file}:{line}: element block refers to {kind} entity {tag}, which $Entities does not list"
    )]
    GmshMissingEntity {
        file: String,
        line: usize,
        /// "surface", "curve" or "point".
        kind: &'static str,
        tag: i64,
    },
    #[error(
        "{file}:{line}: physical line '{group}' uses node tag {node}, which no triangle uses; \
         a physical line must run along the surface mesh (hinge lines, clamped edges)"
    )]
    GmshLineOffSurface {
        file: String,
        line: usize,
        group: String,
        node: u64,
    },
    #[error(
        "{file}:{line}: physical point '{group}' is node tag {node}, which no triangle uses; \
         a physical point must be a node of the surface mesh (a support or a load point)"
    )]
    GmshPointOffSurface {
        file: String,
        line: usize,
        group: String,
        node: u64,
    },
    #[error("{file}: no 3-node triangles (element type 2) found; expected a surface mesh")]
    GmshNoTriangles { file: String },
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

    #[test]
    fn region_renumbers_and_restricts_sets() {
        let mut m = Mesh::rectangle(0.0, 0.0, 2.0, 1.0, 4, 2, Diagonal::Alternate);
        let left: Vec<usize> = (0..m.triangles.len())
            .filter(|&e| m.triangles[e].iter().all(|&n| m.nodes[n].x <= 1.0))
            .collect();
        assert_eq!(left.len(), 8);
        m.triangle_sets.insert("left-half".into(), left.clone());
        m.triangle_sets
            .insert("all".into(), (0..m.triangles.len()).collect());
        let r = m.region("left-half").unwrap();
        r.check().unwrap();
        assert_eq!(r.triangles.len(), 8);
        assert_eq!(r.nodes.len(), 9);
        assert!((r.total_area() - 1.0).abs() < 1e-14);
        // same geometry triangle by triangle, same orientation
        for (k, &e) in left.iter().enumerate() {
            for c in 0..3 {
                assert_eq!(r.nodes[r.triangles[k][c]], m.nodes[m.triangles[e][c]]);
            }
        }
        assert_eq!(
            r.triangle_set("left-half").unwrap(),
            &(0..8).collect::<Vec<_>>()[..]
        );
        assert_eq!(r.triangle_set("all").unwrap().len(), 8);
        assert_eq!(r.node_set("left").unwrap().len(), 3);
        assert!(r.node_set("right").is_err(), "emptied sets are dropped");
        let bottom = r.node_set("bottom").unwrap();
        assert_eq!(bottom.len(), 3);
        assert!(bottom.windows(2).all(|w| r.nodes[w[0]].x < r.nodes[w[1]].x));
        assert_eq!(r.edge_set("bottom").unwrap().len(), 2);
        assert_eq!(r.edge_set("left").unwrap().len(), 2);
        assert!(matches!(
            m.region("nope"),
            Err(MeshError::NoSuchRegion { .. })
        ));
        m.triangle_sets.insert("broken".into(), vec![99]);
        assert!(matches!(
            m.region("broken"),
            Err(MeshError::SetIndexOutOfRange { index: 99, .. })
        ));
    }

    #[test]
    fn translate_moves_every_node() {
        let mut m = Mesh::rectangle(0.0, 0.0, 1.0, 1.0, 2, 2, Diagonal::Right);
        let before = m.nodes.clone();
        let d = Vector3::new(0.5, -2.0, 3.0);
        m.translate(d);
        for (p, q) in m.nodes.iter().zip(&before) {
            assert_eq!(*p, q + d);
        }
        assert!((m.triangle_normal(0) - Vector3::z()).norm() < 1e-15);
    }
}
