//! Supports and loads of a shell: clamped edges, nodal forces and moments, and consistent
//! distributed edge forces and edge couples.
//!
//! Edge loads are per unit *reference* length and lumped consistently with the linear edge
//! interpolation: an edge of length ℓ sends ℓ/2 of its load to each end node (exact for a
//! uniform load; the bubble function vanishes on edges, so it takes none). An edge couple m
//! (N·mm/mm) becomes nodal moments whose work-conjugates are the rotation DOFs:
//! `f_α = M·V1`, `f_β = M·V2` of the node's director slot in the loaded element (Eqs. 7, 16),
//! recomputed from the current triads at every director update (a moment fixed in space).

use super::model::ShellModel;
use crate::mesh::MeshError;
use nalgebra::Vector3;

/// A force (N) and a moment (N·mm) at a node, the moment acting on director slot `slot`.
#[derive(Clone, Copy, Debug)]
pub struct NodalLoad {
    pub node: usize,
    pub slot: usize,
    pub force: Vector3<f64>,
    pub moment: Vector3<f64>,
}

/// Loads proportional to the load factor λ, and prescribed DOF values reached at λ = 1.
#[derive(Clone, Debug, Default)]
pub struct LoadCase {
    pub nodal: Vec<NodalLoad>,
    /// `(full DOF, value at λ = 1)`; the DOF must be fixed. Translations in mm; rotations are
    /// increments (rad) about the current triad, meaningful for small rotations only.
    pub prescribed: Vec<(usize, f64)>,
    /// Uniform external magnetic field b at λ = 1 (N/(mm·A)), scaled with the load factor;
    /// it acts on the model's magnetic regions (`magnet::couple::magnetize`).
    pub field: Vector3<f64>,
}

#[derive(Debug, thiserror::Error)]
pub enum LoadError {
    #[error(transparent)]
    Mesh(#[from] MeshError),
    #[error("edge {0:?} is not an edge of any element")]
    NotAnEdge([usize; 2]),
}

impl LoadCase {
    /// A uniform force per unit reference length (N/mm) along the edges.
    pub fn add_edge_force(
        &mut self,
        model: &ShellModel,
        edges: &[[usize; 2]],
        per_length: Vector3<f64>,
    ) -> Result<(), LoadError> {
        self.add_edge_load(model, edges, per_length, Vector3::zeros())
    }

    /// A uniform couple per unit reference length (N·mm/mm) along the edges.
    pub fn add_edge_moment(
        &mut self,
        model: &ShellModel,
        edges: &[[usize; 2]],
        per_length: Vector3<f64>,
    ) -> Result<(), LoadError> {
        self.add_edge_load(model, edges, Vector3::zeros(), per_length)
    }

    fn add_edge_load(
        &mut self,
        model: &ShellModel,
        edges: &[[usize; 2]],
        f: Vector3<f64>,
        m: Vector3<f64>,
    ) -> Result<(), LoadError> {
        for &[p, q] in edges {
            let e = model
                .mesh
                .triangles
                .iter()
                .position(|t| t.contains(&p) && t.contains(&q))
                .ok_or(LoadError::NotAnEdge([p, q]))?;
            let half = 0.5 * (model.reference[q] - model.reference[p]).norm();
            for n in [p, q] {
                let slot = model
                    .slot_in_element(e, n)
                    .expect("edge node belongs to its element");
                self.nodal.push(NodalLoad {
                    node: n,
                    slot,
                    force: f * half,
                    moment: m * half,
                });
            }
        }
        Ok(())
    }

    /// External generalized forces at load factor λ (full numbering), with moments resolved
    /// on the model's current triads.
    pub fn external(&self, model: &ShellModel, lambda: f64) -> Vec<f64> {
        let mut out = vec![0.0; model.full_dofs()];
        for l in &self.nodal {
            for i in 0..3 {
                out[model.dof_u(l.node, i)] += lambda * l.force[i];
            }
            let t = &model.slots[l.slot].triad;
            out[model.dof_alpha(l.node)] += lambda * l.moment.dot(&t.v1);
            out[model.dof_beta(l.slot)] += lambda * l.moment.dot(&t.v2);
        }
        out
    }
}

/// Full DOFs that clamp the given nodes: translations, α and every β of the node.
pub fn clamp_dofs(model: &ShellModel, nodes: &[usize]) -> Vec<usize> {
    nodes.iter().flat_map(|&n| model.node_dofs(n)).collect()
}
