//! The half of a mesh that is mirror symmetric about the plane x = 0.
//!
//! A body and a load symmetric about x = 0 (the paper's swimmer under protocols A and B:
//! hinges along x, arms along y, the field in the yz plane) move symmetrically, so the
//! x ≥ 0 half carries the whole solution: the shell with symmetry conditions on the plane
//! (`scene::swimmer`), the fluid with the mirror image of every element
//! (`stokes::assembly::assemble_h_mirrored`). Every dense factorization then has half the
//! unknowns and costs an eighth.

use super::Mesh;
use nalgebra::Vector3;
use std::collections::HashMap;

/// The x ≥ 0 half of a mirror-symmetric mesh and how the whole is made of it.
#[derive(Clone, Debug, PartialEq)]
pub struct MirrorHalf {
    /// The half: the nodes with x ≥ 0 (those on the plane have x = 0 exactly) and the
    /// triangles among them, in the whole mesh's order and orientation.
    pub mesh: Mesh,
    /// Per half node: whether it lies on the plane x = 0.
    pub on_plane: Vec<bool>,
    /// Per node of the whole mesh: its half node, and whether it is that node's mirror image.
    pub node_of_whole: Vec<(usize, bool)>,
    /// Per node of the half: its node in the whole mesh.
    pub whole_of_node: Vec<usize>,
    /// Per triangle of the half: its triangle in the whole mesh.
    pub whole_of_triangle: Vec<usize>,
}

/// The reflection x → −x.
pub fn reflect(p: &Vector3<f64>) -> Vector3<f64> {
    Vector3::new(-p.x, p.y, p.z)
}

/// A position as an exact key (−0 and +0 alike).
fn key(p: &Vector3<f64>) -> [u64; 3] {
    [p.x, p.y, p.z].map(|c| (c + 0.0).to_bits())
}

impl MirrorHalf {
    /// The half of `mesh`, or `None` when the mesh is not exactly mirror symmetric about x = 0
    /// (a node or a triangle without its mirror image, coordinates mirrored only to
    /// round-off) or a triangle crosses the plane.
    pub fn of(mesh: &Mesh) -> Option<MirrorHalf> {
        let index: HashMap<[u64; 3], usize> = mesh
            .nodes
            .iter()
            .enumerate()
            .map(|(k, p)| (key(p), k))
            .collect();
        if index.len() != mesh.nodes.len() {
            return None;
        }
        let mirror: Vec<usize> = mesh
            .nodes
            .iter()
            .map(|p| index.get(&key(&reflect(p))).copied())
            .collect::<Option<_>>()?;
        let sorted = |t: &[usize; 3]| {
            let mut s = *t;
            s.sort_unstable();
            s
        };
        let triangles: std::collections::HashSet<[usize; 3]> =
            mesh.triangles.iter().map(sorted).collect();
        let side = |t: &[usize; 3]| {
            let xs = t.map(|k| mesh.nodes[k].x);
            if xs.iter().all(|&x| x >= 0.0) {
                Some(true)
            } else if xs.iter().all(|&x| x <= 0.0) {
                Some(false)
            } else {
                None
            }
        };
        for t in &mesh.triangles {
            side(t)?;
            if !triangles.contains(&sorted(&t.map(|k| mirror[k]))) {
                return None;
            }
        }
        let mut half_of_node = vec![usize::MAX; mesh.nodes.len()];
        let mut nodes = Vec::new();
        let mut on_plane = Vec::new();
        let mut whole_of_node = Vec::new();
        for (k, p) in mesh.nodes.iter().enumerate() {
            if p.x >= 0.0 {
                half_of_node[k] = nodes.len();
                nodes.push(Vector3::new(p.x + 0.0, p.y, p.z));
                on_plane.push(p.x == 0.0);
                whole_of_node.push(k);
            }
        }
        let node_of_whole = (0..mesh.nodes.len())
            .map(|k| match half_of_node[k] {
                usize::MAX => (half_of_node[mirror[k]], true),
                h => (h, false),
            })
            .collect();
        let mut half = Mesh {
            nodes,
            ..Default::default()
        };
        let mut whole_of_triangle = Vec::new();
        for (e, t) in mesh.triangles.iter().enumerate() {
            // a triangle with all corners on the plane would have no area: `side` says true
            // for the x ≥ 0 side, which holds every triangle touching the plane from there
            if side(t) == Some(true) && t.iter().any(|&k| mesh.nodes[k].x > 0.0) {
                half.triangles.push(t.map(|k| half_of_node[k]));
                whole_of_triangle.push(e);
            }
        }
        if 2 * half.triangles.len() != mesh.triangles.len() {
            return None;
        }
        Some(MirrorHalf {
            mesh: half,
            on_plane,
            node_of_whole,
            whole_of_node,
            whole_of_triangle,
        })
    }

    /// The whole body's positions from the half's (mm): each node of the x < 0 side is the
    /// mirror image of its half node.
    pub fn unfold(&self, half: &[Vector3<f64>]) -> Vec<Vector3<f64>> {
        self.node_of_whole
            .iter()
            .map(
                |&(h, mirrored)| {
                    if mirrored {
                        reflect(&half[h])
                    } else {
                        half[h]
                    }
                },
            )
            .collect()
    }

    /// The half nodes of the whole mesh's `nodes`, each once, in ascending order (a node and
    /// its mirror image have the same one).
    pub fn half_nodes(&self, nodes: &[usize]) -> Vec<usize> {
        let mut half: Vec<usize> = nodes.iter().map(|&n| self.node_of_whole[n].0).collect();
        half.sort_unstable();
        half.dedup();
        half
    }

    /// The half's index of each of `triangles` of the whole mesh that lies in the half.
    pub fn half_triangles(&self, triangles: &[usize]) -> Vec<usize> {
        let mut half_of = HashMap::new();
        for (h, &e) in self.whole_of_triangle.iter().enumerate() {
            half_of.insert(e, h);
        }
        triangles
            .iter()
            .filter_map(|e| half_of.get(e).copied())
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn two_mirrored_triangles_halve_and_a_crossing_one_does_not() {
        let p = |x: f64, y: f64| Vector3::new(x, y, 0.0);
        let pair = Mesh {
            nodes: vec![p(-1.0, 0.0), p(0.0, 0.0), p(0.0, 1.0), p(1.0, 0.0)],
            triangles: vec![[0, 1, 2], [1, 3, 2]],
            ..Default::default()
        };
        let half = MirrorHalf::of(&pair).unwrap();
        assert_eq!(half.mesh.triangles, vec![[0, 2, 1]]);
        assert_eq!(half.on_plane, vec![true, true, false]);
        assert_eq!(half.whole_of_triangle, vec![1]);
        assert_eq!(half.node_of_whole[0], (2, true));
        assert_eq!(half.unfold(&half.mesh.nodes), pair.nodes);
        // one triangle across the plane is its own mirror image, but cannot be halved
        let across = Mesh {
            nodes: vec![p(-1.0, 0.0), p(1.0, 0.0), p(0.0, 1.0)],
            triangles: vec![[0, 1, 2]],
            ..Default::default()
        };
        assert!(MirrorHalf::of(&across).is_none());
    }

    #[test]
    fn the_swimmer_halves_and_unfolds_to_itself() {
        let sw = crate::mesh::SwimmerGeometry::default().build().unwrap();
        let half = MirrorHalf::of(&sw.mesh).expect("the default swimmer is mirror symmetric");
        assert_eq!(2 * half.mesh.triangles.len(), sw.mesh.triangles.len());
        let plane = half.on_plane.iter().filter(|&&p| p).count();
        // the whole has each plane node once and every other half node twice
        assert_eq!(2 * half.mesh.nodes.len() - plane, sw.mesh.nodes.len());
        assert_eq!(half.unfold(&half.mesh.nodes), sw.mesh.nodes);
        // the same triangles, same orientation (the normal +z)
        for (h, &e) in half.whole_of_triangle.iter().enumerate() {
            let t = half.mesh.triangles[h].map(|k| half.whole_of_node[k]);
            assert_eq!(t, sw.mesh.triangles[e]);
            assert!(half.mesh.triangle_normal(h).z > 0.0);
        }
        // the tracked centre is on the plane
        let (c, mirrored) = half.node_of_whole[sw.tracked_node];
        assert!(!mirrored && half.on_plane[c]);
    }

    #[test]
    fn an_asymmetric_mesh_has_no_half() {
        let checker = crate::mesh::SwimmerGeometry {
            mesh_pattern: crate::mesh::MeshPattern::Checker,
            ..crate::mesh::SwimmerGeometry::paper_mesh()
        };
        assert!(MirrorHalf::of(&checker.build().unwrap().mesh).is_none());
        let mut moved = crate::mesh::SwimmerGeometry::default()
            .build()
            .unwrap()
            .mesh;
        moved.nodes[0].x += 1e-12;
        assert!(MirrorHalf::of(&moved).is_none());
    }
}
