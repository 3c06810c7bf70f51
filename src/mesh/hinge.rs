//! Internal hinge lines and their nodes on a mesh (paper §2.1, Fig. 3, Eq. 18): the geometry
//! of a hinge; the shell model (`shell::model`) gives its nodes their duplicated DOFs.
//!
//! On a hinge node the translations and α (rotation about V1) are shared by the two sides,
//! while the director Vn, V1 and β (rotation about V2, the hinge axis) are duplicated: each side
//! of the line gets its own director slot. V2 follows the hinge axis, recomputed from the
//! updated positions of the hinge-line nodes.

use super::Mesh;
use nalgebra::Vector3;

/// A straight hinge line from `a` to `b` (reference coordinates, mm). Every mesh node within
/// the tolerance of the segment is a hinge node; mesh edges must run along the line.
#[derive(Clone, Debug, PartialEq)]
pub struct HingeLine {
    pub name: String,
    pub a: Vector3<f64>,
    pub b: Vector3<f64>,
}

/// A hinge resolved on a mesh: its nodes ordered from `a` to `b`.
#[derive(Clone, Debug)]
pub struct Hinge {
    pub name: String,
    pub nodes: Vec<usize>,
    /// Unit in-plane vector normal to the line in the reference configuration, used to tell
    /// the two sides apart: side 0 where `(c − a)·side_normal < 0`, side 1 otherwise.
    pub side_normal: Vector3<f64>,
    pub a: Vector3<f64>,
    /// Which ends of the line lie on a mirror plane x = 0 (first node, last node): the
    /// half of a line mirror symmetric about it, whose axis there is along x
    /// ([`Hinge::axis_at`]).
    pub mirror_ends: [bool; 2],
}

#[derive(Debug, thiserror::Error)]
pub enum HingeError {
    #[error("hinge '{name}': fewer than two mesh nodes lie on the line (found {found}); put mesh nodes along the hinge line")]
    TooFewNodes { name: String, found: usize },
    #[error("hinge '{name}': node {node} already belongs to hinge '{other}' (crossing hinges are not supported)")]
    Crossing {
        name: String,
        node: usize,
        other: String,
    },
    #[error("hinge '{name}': element {element} has an edge crossing the hinge line; mesh edges must run along it")]
    Crossed { name: String, element: usize },
}

impl Hinge {
    /// Resolves a hinge line on the mesh (nodes within `tol` mm of the segment).
    pub fn resolve(mesh: &Mesh, line: &HingeLine, tol: f64) -> Result<Hinge, HingeError> {
        let nodes = mesh.nodes_on_segment(line.a, line.b, tol);
        if nodes.len() < 2 {
            return Err(HingeError::TooFewNodes {
                name: line.name.clone(),
                found: nodes.len(),
            });
        }
        let axis = (line.b - line.a).normalize();
        // the plane of the shell at the hinge: normal of an element touching the first node
        let normal = mesh
            .triangles
            .iter()
            .find(|t| t.contains(&nodes[0]))
            .map(|t| {
                (mesh.nodes[t[1]] - mesh.nodes[t[0]])
                    .cross(&(mesh.nodes[t[2]] - mesh.nodes[t[0]]))
                    .normalize()
            })
            .unwrap_or_else(Vector3::z);
        let side_normal = normal.cross(&axis).normalize();
        let hinge = Hinge {
            name: line.name.clone(),
            nodes,
            side_normal,
            a: line.a,
            mirror_ends: [false; 2],
        };
        hinge.check_no_crossing_edges(mesh, tol)?;
        Ok(hinge)
    }

    /// Side (0 or 1) of the element with corner positions `p` relative to the line.
    pub fn side_of(&self, centroid: &Vector3<f64>) -> usize {
        usize::from((centroid - self.a).dot(&self.side_normal) >= 0.0)
    }

    fn check_no_crossing_edges(&self, mesh: &Mesh, tol: f64) -> Result<(), HingeError> {
        for (e, t) in mesh.triangles.iter().enumerate() {
            if !t.iter().any(|n| self.nodes.contains(n)) {
                continue;
            }
            // corners off the line must all lie on one side
            let sides: Vec<f64> = t
                .iter()
                .filter(|n| !self.nodes.contains(n))
                .map(|&n| (mesh.nodes[n] - self.a).dot(&self.side_normal))
                .collect();
            if sides.iter().any(|s| *s > tol) && sides.iter().any(|s| *s < -tol) {
                return Err(HingeError::Crossed {
                    name: self.name.clone(),
                    element: e,
                });
            }
        }
        Ok(())
    }

    /// Unit hinge axis at the `i`-th hinge node from the current node positions `x`
    /// (central difference along the line, one-sided at its ends; at an end on a mirror
    /// plane the central difference with the mirror image of its neighbour, which is along
    /// x as on the whole line).
    pub fn axis_at(&self, i: usize, x: &[Vector3<f64>]) -> Vector3<f64> {
        let m = self.nodes.len();
        let mirror_end = match i {
            0 => self.mirror_ends[0].then_some(1),
            _ if i + 1 == m => self.mirror_ends[1].then(|| m - 2),
            _ => None,
        };
        if let Some(k) = mirror_end {
            let q = x[self.nodes[k]];
            let towards = if k > i { 1.0 } else { -1.0 };
            return Vector3::x() * (towards * q.x.signum());
        }
        let (p, q) = if i == 0 {
            (0, 1)
        } else if i + 1 == m {
            (m - 2, m - 1)
        } else {
            (i - 1, i + 1)
        };
        (x[self.nodes[q]] - x[self.nodes[p]]).normalize()
    }
}
