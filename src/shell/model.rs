//! The assembled shell: DOF numbering (hinges included), state, parallel assembly with the
//! bubble rotations condensed per element, corrections and director updates.
//!
//! DOFs in the *full* numbering: node `n` owns `4n..4n+3` (u_x, u_y, u_z, α) and director slot
//! `s` owns `4·nodes + s` (β). A free node has one slot; a hinge node has one per side of the
//! hinge, so β (and Vn, V1) are duplicated while the translations and α are shared (Fig. 3).

// Index loops mirror the equations (nodes k, components i, tying points t) across several
// arrays at once; iterator chains would hide that correspondence.
#![allow(clippy::needless_range_loop)]

use super::element::{self, EMat, EVec, ElementKin, ElementRef, RotationChart, ThicknessStrain};
use super::material::Material;
use super::triad::Triad;
use crate::mesh::hinge::{Hinge, HingeError, HingeLine};
use crate::mesh::mirror::MirrorHalf;
use crate::mesh::Mesh;
use crate::numerics::linalg::{LinalgError, SparseFactor, SparsePattern};
use nalgebra::{Matrix2, Matrix3, SMatrix, SVector, Vector2, Vector3};
use rayon::prelude::*;
use std::sync::{Arc, OnceLock};

/// The coordinate axes' names, for messages.
const AXES: [char; 3] = ['x', 'y', 'z'];

/// Sentinel for a fixed DOF in the free numbering.
const FIXED: usize = usize::MAX;

/// Largest triangle aspect ratio a shell model accepts: the longest edge over the triangle's
/// height on it, ℓ²/(2A) (1.15 for an equilateral triangle, 10.7 for the cells of the
/// 128 × 1 cantilever strip). A sliver's stiffness across its height grows with the ratio,
/// and Newton's first corrections then flip the sliver across its long edge and back: on the
/// end-shear strip with one sliver (`tests/hard_cases.rs`) ratios up to 3.5e3 converge to
/// the elastica within 7e-4 at each of three positions, 3.5e4 and 1.2e5 at one of two, and
/// from 3.5e5 on the first load increment fails. Beyond this limit the model is refused,
/// naming the triangle, instead of failing in Newton without a clue.
pub const MAX_ASPECT_RATIO: f64 = 1e4;

/// A load carried by one element besides its stresses, summed into the element force the
/// way a Kratos condition is: the model knows its force and tangent, not its physics (the
/// magnetic body couple of `magnet::couple`, paper §2.3, is one).
pub trait ElementLoad: Send + Sync {
    /// The generalized force on the 17 element DOFs at the load level `level` (the external
    /// field and the load factor) and, when `want_tangent`, its derivative ∂f/∂q.
    fn force(
        &self,
        kin: &ElementKin,
        q: &EVec,
        level: &LoadLevel,
        want_tangent: bool,
    ) -> (EVec, EMat);
    /// Whether it acts at all at `level` (a magnetic couple needs a field, a pressure a load
    /// factor); an idle load is skipped in assembly.
    fn acts_at(&self, level: &LoadLevel) -> bool;
    /// Whether its tangent is symmetric (a follower couple's is not).
    fn symmetric_tangent(&self) -> bool;
    /// The load itself, for the module that made it to read its own data back.
    fn as_any(&self) -> &dyn std::any::Any;
}

/// What the element loads scale with: the external magnetic field b (N/(mm·A)), which the
/// magnetic couples see, and the load factor λ of a static solve, which scales follower
/// pressures.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LoadLevel {
    pub field: Vector3<f64>,
    pub factor: f64,
}

/// The material and thickness of one triangle: the model's own unless a region overrides them
/// ([`ShellModel::set_region_properties`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ElementProperties {
    pub material: Material,
    /// mm
    pub thickness: f64,
}

type CVec = SVector<f64, 15>;
type CMat = SMatrix<f64, 15, 15>;

/// A director slot: the triad of one node on one side of a hinge (or of a free node).
#[derive(Clone, Copy, Debug)]
pub struct Slot {
    pub node: usize,
    pub triad: Triad,
    /// `(hinge index, position of the node along the hinge)` for hinge slots.
    pub hinge: Option<(usize, usize)>,
}

/// When the directors are updated by the exact rotation (Eq. 6), with their triads (Eqs. 8,
/// 9 build the reference ones; Eq. 18 rebuilds a hinge node's).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum DirectorUpdate {
    /// After every Newton iteration: each linearisation starts from unit directors, so the
    /// second-order director of Eq. 7 costs no accuracy at any step size (default).
    #[default]
    Iteration,
    /// Only at the end of a converged increment, as in the paper: the converged state carries
    /// the O(θ⁴) director-length error of Eq. 7, θ the increment's rotation.
    Increment,
}

/// Bubble condensation data of one element, kept to recover the bubble correction.
#[derive(Clone, Copy, Debug)]
struct Condensation {
    kbb_inv: Matrix2<f64>,
    kbc: SMatrix<f64, 2, 15>,
    rb: Vector2<f64>,
}

/// The result of one assembly.
pub struct Assembled {
    /// Internal force in the full numbering (condensed; includes the reactions on fixed DOFs).
    pub internal: Vec<f64>,
    /// Tangent values in the order of the model's sparse pattern (free × free).
    pub tangent: Vec<f64>,
    /// Largest bubble residual |∂W/∂(α4, β4)| (N·mm) before condensation.
    pub bubble_residual: f64,
    /// Largest translational diagonal entry of an element tangent (N/mm); 0 without tangent.
    pub stiffness: f64,
    cond: Vec<Condensation>,
}

#[derive(Debug, thiserror::Error)]
pub enum ModelError {
    #[error(transparent)]
    Hinge(#[from] HingeError),
    #[error("thickness must be > 0 mm, got {0}")]
    Thickness(f64),
    #[error("element {0} is degenerate (zero area)")]
    Degenerate(usize),
    #[error(
        "triangle {element} (nodes {nodes:?}) is a sliver: its longest edge is {aspect:.3e} times \
         its height, more than the {limit:e} a shell can be solved on; remesh or move its nodes"
    )]
    Sliver {
        element: usize,
        nodes: [usize; 3],
        aspect: f64,
        limit: f64,
    },
    #[error(
        "node {node} on the mirror plane x = 0 has no rotation axis along x (its director is \
         not in the plane): the body cannot be halved there"
    )]
    MirrorTriad { node: usize },
    #[error(
        "node {node}: neither rotation axis of its triad is along {axis} (its director is not \
         normal to {axis}), so the rotation about {axis} alone cannot be fixed there{hint}"
    )]
    RotationAxis {
        node: usize,
        axis: char,
        hint: &'static str,
    },
    #[error("no free degree of freedom left")]
    NoFreeDofs,
    #[error("element load on triangle {0}, which does not exist")]
    NoSuchElement(usize),
    #[error(transparent)]
    Linalg(#[from] LinalgError),
}

/// An assembled MITC3+ shell with its current state.
pub struct ShellModel {
    pub mesh: Mesh,
    /// The material and thickness (mm) of every triangle without a region of its own.
    pub material: Material,
    pub thickness: f64,
    /// Per triangle: its material and thickness.
    properties: Vec<ElementProperties>,
    /// The through-thickness strain model the element data were built with.
    strain: ThicknessStrain,
    /// Undeformed node positions X (mm).
    pub reference: Vec<Vector3<f64>>,
    /// Positions at the last director update (mm).
    pub x: Vec<Vector3<f64>>,
    pub slots: Vec<Slot>,
    pub node_slots: Vec<Vec<usize>>,
    pub elem_slots: Vec<[usize; 3]>,
    /// Bubble-node triads, one per element.
    pub bubbles: Vec<Triad>,
    /// How the incremental rotations move the directors inside the elements.
    pub chart: RotationChart,
    /// Slot and bubble triads of the undeformed configuration.
    reference_triads: Vec<Triad>,
    reference_bubbles: Vec<Triad>,
    pub hinges: Vec<Hinge>,
    /// Each element's reference data, built on first use: a model built only to be counted
    /// (the explorer's plan of a run) never needs them, and every change to the reference
    /// (thickness strain, regions, directors turned into a symmetry plane) only drops them.
    erefs: OnceLock<Vec<ElementRef>>,
    elem_dofs: Vec<[usize; 15]>,
    /// Full → free numbering (`FIXED` for fixed DOFs).
    free: Vec<usize>,
    nfree: usize,
    pattern: Option<SparsePattern>,
    /// Per element: the local indices of its free DOFs (the pattern stores their pairs).
    elem_free_local: Vec<Vec<u8>>,
    /// Incremental DOFs since the last director update (full numbering) and bubble increments.
    pub q: Vec<f64>,
    pub qb: Vec<[f64; 2]>,
    /// The load each element carries besides its stresses (the magnetic body couple of a
    /// magnetized triangle, paper §2.3), `None` on most.
    element_loads: Vec<Option<Arc<dyn ElementLoad>>>,
    /// The field b (N/(mm·A)) and load factor the element loads see.
    level: LoadLevel,
    /// Whether this is the x ≥ 0 half of a body mirror symmetric about x = 0
    /// ([`ShellModel::mirror_half`]).
    mirror: bool,
}

/// How the whole of a mirror-symmetric body takes its state from the model of its x ≥ 0
/// half ([`ShellModel::mirror_view`], [`ShellModel::show_mirrored`]): per whole node, slot
/// and element, its counterpart in the half and whether it is that one's mirror image.
#[derive(Clone, Debug)]
pub struct MirrorView {
    nodes: Vec<(usize, bool)>,
    slots: Vec<(usize, bool)>,
    elements: Vec<(usize, bool)>,
}

/// A copy of the state, to roll back a failed increment.
#[derive(Clone)]
pub struct Snapshot {
    x: Vec<Vector3<f64>>,
    slots: Vec<Slot>,
    bubbles: Vec<Triad>,
    q: Vec<f64>,
    qb: Vec<[f64; 2]>,
}

impl Snapshot {
    /// Node positions (mm).
    pub fn positions(&self) -> &[Vector3<f64>] {
        &self.x
    }
}

impl ShellModel {
    /// Builds the model of a flat or curved triangle mesh with uniform thickness (mm) and
    /// internal hinges; all DOFs start free. Directors start normal to the elements (averaged
    /// at shared nodes, per side at hinge nodes).
    pub fn new(
        mesh: Mesh,
        material: Material,
        thickness: f64,
        hinge_lines: &[HingeLine],
    ) -> Result<Self, ModelError> {
        if !(thickness > 0.0 && thickness.is_finite()) {
            return Err(ModelError::Thickness(thickness));
        }
        let nn = mesh.nodes.len();
        let scale = mesh.bounding_box_diagonal();
        let hinges = hinge_lines
            .iter()
            .map(|l| Hinge::resolve(&mesh, l, 1e-9 * scale.max(1e-300)))
            .collect::<Result<Vec<_>, _>>()?;
        // hinge membership per node
        let mut on_hinge: Vec<Option<(usize, usize)>> = vec![None; nn];
        for (h, hinge) in hinges.iter().enumerate() {
            for (i, &n) in hinge.nodes.iter().enumerate() {
                if let Some((other, _)) = on_hinge[n] {
                    return Err(HingeError::Crossing {
                        name: hinge.name.clone(),
                        node: n,
                        other: hinges[other].name.clone(),
                    }
                    .into());
                }
                on_hinge[n] = Some((h, i));
            }
        }
        let normals: Vec<Vector3<f64>> = mesh
            .triangles
            .iter()
            .map(|t| {
                (mesh.nodes[t[1]] - mesh.nodes[t[0]]).cross(&(mesh.nodes[t[2]] - mesh.nodes[t[0]]))
            })
            .collect();
        if let Some(e) = normals
            .iter()
            .position(|n| n.norm() <= 1e-14 * scale * scale)
        {
            return Err(ModelError::Degenerate(e));
        }
        for (e, (t, n)) in mesh.triangles.iter().zip(&normals).enumerate() {
            let longest = (0..3)
                .map(|k| (mesh.nodes[t[(k + 1) % 3]] - mesh.nodes[t[k]]).norm_squared())
                .fold(0.0, f64::max);
            // ℓ² / (2A) with |n| = 2A
            let aspect = longest / n.norm();
            if aspect > MAX_ASPECT_RATIO {
                return Err(ModelError::Sliver {
                    element: e,
                    nodes: *t,
                    aspect,
                    limit: MAX_ASPECT_RATIO,
                });
            }
        }
        // slots: one per node, two per hinge node (side 0, side 1), created on demand
        let mut slots: Vec<Slot> = Vec::new();
        let mut node_slots: Vec<Vec<usize>> = vec![Vec::new(); nn];
        let mut side_slot: Vec<[usize; 2]> = vec![[FIXED; 2]; nn];
        let mut elem_slots = Vec::with_capacity(mesh.triangles.len());
        let mut normal_sum: Vec<Vector3<f64>> = Vec::new();
        for (e, t) in mesh.triangles.iter().enumerate() {
            let centroid = mesh.triangle_centroid(e);
            let mut es = [0; 3];
            for k in 0..3 {
                let n = t[k];
                let side = on_hinge[n].map_or(0, |(h, _)| hinges[h].side_of(&centroid));
                if side_slot[n][side] == FIXED {
                    side_slot[n][side] = slots.len();
                    node_slots[n].push(slots.len());
                    slots.push(Slot {
                        node: n,
                        triad: Triad::from_director(Vector3::z()),
                        hinge: on_hinge[n],
                    });
                    normal_sum.push(Vector3::zeros());
                }
                es[k] = side_slot[n][side];
                normal_sum[es[k]] += normals[e].normalize();
            }
            elem_slots.push(es);
        }
        let x = mesh.nodes.clone();
        for (s, slot) in slots.iter_mut().enumerate() {
            slot.triad = match slot.hinge {
                Some((h, i)) => Triad::from_hinge_axis(normal_sum[s], hinges[h].axis_at(i, &x)),
                None => Triad::from_director(normal_sum[s]),
            };
        }
        let bubbles: Vec<Triad> = elem_slots
            .iter()
            .map(|es| {
                Triad::from_director(es.iter().map(|&s| slots[s].triad.vn).sum::<Vector3<f64>>())
            })
            .collect();
        let ns = slots.len();
        let elem_dofs: Vec<[usize; 15]> = mesh
            .triangles
            .iter()
            .zip(&elem_slots)
            .map(|(t, es)| {
                let mut d = [0; 15];
                for k in 0..3 {
                    for i in 0..4 {
                        d[5 * k + i] = 4 * t[k] + i;
                    }
                    d[5 * k + 4] = 4 * nn + es[k];
                }
                d
            })
            .collect();
        let nfull = 4 * nn + ns;
        Ok(ShellModel {
            material,
            thickness,
            reference: mesh.nodes.clone(),
            x,
            reference_triads: slots.iter().map(|s| s.triad).collect(),
            reference_bubbles: bubbles.clone(),
            chart: RotationChart::default(),
            slots,
            node_slots,
            elem_slots,
            bubbles,
            hinges,
            erefs: OnceLock::new(),
            elem_dofs,
            free: Vec::new(),
            nfree: 0,
            pattern: None,
            elem_free_local: Vec::new(),
            q: vec![0.0; nfull],
            qb: vec![[0.0; 2]; mesh.triangles.len()],
            element_loads: vec![None; mesh.triangles.len()],
            level: LoadLevel::default(),
            properties: vec![
                ElementProperties {
                    material,
                    thickness
                };
                mesh.triangles.len()
            ],
            strain: ThicknessStrain::default(),
            mirror: false,
            mesh,
        })
    }

    /// Switches the through-thickness strain model (the element reference data are rebuilt
    /// when next used).
    pub fn set_thickness_strain(&mut self, strain: ThicknessStrain) {
        self.strain = strain;
        self.erefs = OnceLock::new();
    }

    /// The element reference data, built now if a change dropped them.
    fn erefs(&self) -> &[ElementRef] {
        self.erefs.get_or_init(|| {
            (0..self.element_count())
                .map(|e| {
                    let material = &self.properties[e].material;
                    ElementRef::new(&self.reference_kin(e), material, self.strain)
                })
                .collect()
        })
    }

    /// Gives the triangles `elements` their own material and thickness (mm); the rest keep
    /// theirs (the reference data are rebuilt when next used).
    pub fn set_region_properties(
        &mut self,
        elements: &[usize],
        properties: ElementProperties,
    ) -> Result<(), ModelError> {
        let t = properties.thickness;
        if !(t > 0.0 && t.is_finite()) {
            return Err(ModelError::Thickness(t));
        }
        for &e in elements {
            if e >= self.element_count() {
                return Err(ModelError::NoSuchElement(e));
            }
            self.properties[e] = properties;
        }
        self.erefs = OnceLock::new();
        Ok(())
    }

    /// The material and thickness of triangle `e`.
    pub fn element_properties(&self, e: usize) -> ElementProperties {
        self.properties[e]
    }

    /// The element in the undeformed configuration.
    fn reference_kin(&self, e: usize) -> ElementKin {
        let t = self.mesh.triangles[e];
        let es = self.elem_slots[e];
        let tr = &self.reference_triads;
        ElementKin {
            x: [
                self.reference[t[0]],
                self.reference[t[1]],
                self.reference[t[2]],
            ],
            triads: [tr[es[0]], tr[es[1]], tr[es[2]], self.reference_bubbles[e]],
            thickness: self.properties[e].thickness,
            chart: self.chart,
        }
    }

    pub fn node_count(&self) -> usize {
        self.mesh.nodes.len()
    }

    pub fn element_count(&self) -> usize {
        self.mesh.triangles.len()
    }

    /// Number of DOFs in the full numbering.
    pub fn full_dofs(&self) -> usize {
        4 * self.node_count() + self.slots.len()
    }

    /// Number of free (unknown) DOFs.
    pub fn free_dofs(&self) -> usize {
        self.nfree
    }

    /// The free indices of element `e`'s (condensed) DOFs: the pairs among them are the
    /// nonzeros its tangent contributes.
    pub fn element_free_dofs(&self, e: usize) -> Vec<usize> {
        self.elem_free_local[e]
            .iter()
            .map(|&a| self.free[self.elem_dofs[e][a as usize]])
            .collect()
    }

    /// Full index of translation `i` (0..3) of node `n`.
    pub fn dof_u(&self, n: usize, i: usize) -> usize {
        4 * n + i
    }

    /// Full index of α of node `n`.
    pub fn dof_alpha(&self, n: usize) -> usize {
        4 * n + 3
    }

    /// Full index of β of slot `s`.
    pub fn dof_beta(&self, s: usize) -> usize {
        4 * self.node_count() + s
    }

    /// True for rotation DOFs (α, β), false for translations.
    pub fn is_rotation(&self, full: usize) -> bool {
        full >= 4 * self.node_count() || full % 4 == 3
    }

    /// All full DOFs of node `n`: translations, α and the β of each of its slots.
    pub fn node_dofs(&self, n: usize) -> Vec<usize> {
        let mut d: Vec<usize> = (0..4).map(|i| 4 * n + i).collect();
        d.extend(self.node_slots[n].iter().map(|&s| self.dof_beta(s)));
        d
    }

    /// Fixes the given full DOFs (all others free), renumbers and analyses the sparse pattern.
    pub fn set_fixed(&mut self, fixed: &[usize]) -> Result<(), ModelError> {
        let nfull = self.full_dofs();
        let mut is_fixed = vec![false; nfull];
        for &d in fixed {
            is_fixed[d] = true;
        }
        self.free = vec![FIXED; nfull];
        self.nfree = 0;
        for d in 0..nfull {
            if !is_fixed[d] {
                self.free[d] = self.nfree;
                self.nfree += 1;
            }
        }
        if self.nfree == 0 {
            return Err(ModelError::NoFreeDofs);
        }
        let mut entries = Vec::new();
        self.elem_free_local = self
            .elem_dofs
            .iter()
            .map(|dofs| {
                let local: Vec<u8> = (0..15u8)
                    .filter(|&a| self.free[dofs[a as usize]] != FIXED)
                    .collect();
                for &a in &local {
                    for &b in &local {
                        entries.push((self.free[dofs[a as usize]], self.free[dofs[b as usize]]));
                    }
                }
                local
            })
            .collect();
        self.pattern = Some(SparsePattern::new(self.nfree, &entries)?);
        Ok(())
    }

    /// Makes the model the x ≥ 0 half of a body mirror symmetric about the plane x = 0 (its
    /// nodes on the plane at x = 0 exactly, `crate::mesh::mirror`), and returns the DOFs the
    /// symmetry fixes, for [`Self::set_fixed`]: a symmetric motion keeps the plane's nodes on
    /// it (u_x = 0) and turns their directors only about x. At such a node one rotation axis
    /// of each triad is along x — V1 = e_y × Vn (Eq. 8) for a director in the yz plane, kept
    /// exactly as the triad turns about it ([`Triad::rotated`]), the hinge axis V2 on a hinge across the plane (Eq. 18) — and the rotation about the other
    /// is fixed: β of the slot for a free node, the shared α on a hinge. Hinge ends on the
    /// plane take their axis from the mirror image ([`Hinge::axis_at`]). The half's forces
    /// at plane nodes are half the whole's, so its equilibrium is the whole's.
    pub fn mirror_half(&mut self) -> Result<Vec<usize>, ModelError> {
        let mut fixed = Vec::new();
        for n in 0..self.node_count() {
            if self.reference[n].x != 0.0 {
                continue;
            }
            fixed.extend(
                self.symmetry_dofs(n, 0)
                    .map_err(|_| ModelError::MirrorTriad { node: n })?,
            );
        }
        for h in &mut self.hinges {
            let end = |k: usize| self.reference[h.nodes[k]].x == 0.0;
            h.mirror_ends = [end(0), end(h.nodes.len() - 1)];
        }
        self.mirror = true;
        Ok(fixed)
    }

    /// Turns the directors of `nodes` into the plane normal to coordinate axis `axis` (before
    /// any solve): a node on a symmetry plane of the whole body has its director in the
    /// plane, but the average of the normals on one side of it tilts it by half a cell's
    /// angle on a curved shell. The triads are rebuilt (Eq. 8, Eq. 18 on a hinge) and with
    /// them the bubble triads; the element reference data when next used.
    pub fn align_directors_to_plane(&mut self, nodes: &[usize], axis: usize) {
        let mut e_axis = Vector3::zeros();
        e_axis[axis] = 1.0;
        for &n in nodes {
            for &s in &self.node_slots[n] {
                let t = self.slots[s].triad;
                let vn = t.vn - e_axis * t.vn.dot(&e_axis);
                if vn.norm() < 1e-9 {
                    continue;
                }
                let triad = match self.slots[s].hinge {
                    Some(_) => Triad::from_hinge_axis(vn, t.v2),
                    None => Triad::from_director(vn),
                };
                self.slots[s].triad = triad;
                self.reference_triads[s] = triad;
            }
        }
        for (e, es) in self.elem_slots.iter().enumerate() {
            let bubble = Triad::from_director(
                es.iter()
                    .map(|&s| self.slots[s].triad.vn)
                    .sum::<Vector3<f64>>(),
            );
            self.bubbles[e] = bubble;
            self.reference_bubbles[e] = bubble;
        }
        self.erefs = OnceLock::new();
    }

    /// The DOFs a symmetry plane with normal along axis `axis` (0, 1, 2 for x, y, z) fixes at
    /// node `n`: the translation along the normal, and the rotation about the in-plane axis
    /// of the triad (a symmetric motion turns the director only about the normal). The
    /// director must lie in the plane, and then Eq. 8's triads put V1 or V2 along the normal
    /// (`mirror_half`'s argument, for any coordinate plane).
    pub fn symmetry_dofs(&self, n: usize, axis: usize) -> Result<Vec<usize>, ModelError> {
        let along = |v: &Vector3<f64>| v[axis].abs() > 1.0 - 1e-12;
        let slots = &self.node_slots[n];
        let mut fixed = vec![self.dof_u(n, axis)];
        if slots.iter().all(|&s| along(&self.slots[s].triad.v2)) {
            fixed.push(self.dof_alpha(n));
        } else if slots.iter().all(|&s| along(&self.slots[s].triad.v1)) {
            fixed.extend(slots.iter().map(|&s| self.dof_beta(s)));
        } else {
            return Err(ModelError::RotationAxis {
                node: n,
                axis: AXES[axis],
                hint: ": a symmetry plane must cut the shell at right angles",
            });
        }
        Ok(fixed)
    }

    /// The DOF that holds node `n`'s rotation about the coordinate axis `axis` (0, 1, 2):
    /// α where V1 is along it, β of every slot where V2 is; none where the director is
    /// along it (a drilling rotation is no DOF of the shell, nothing to hold).
    pub fn rotation_dofs_about(&self, n: usize, axis: usize) -> Result<Vec<usize>, ModelError> {
        let along = |v: &Vector3<f64>| v[axis].abs() > 1.0 - 1e-9;
        let slots = &self.node_slots[n];
        let triads = || slots.iter().map(|&s| &self.slots[s].triad);
        if triads().all(|t| along(&t.vn)) {
            Ok(Vec::new())
        } else if triads().all(|t| along(&t.v1)) {
            Ok(vec![self.dof_alpha(n)])
        } else if triads().all(|t| along(&t.v2)) {
            Ok(slots.iter().map(|&s| self.dof_beta(s)).collect())
        } else {
            Err(ModelError::RotationAxis {
                node: n,
                axis: AXES[axis],
                hint: "; hold all rotations (clamped) or the triad's own α, β instead",
            })
        }
    }

    /// How this whole model takes its state from `half`, the model of its x ≥ 0 half `m`
    /// (built from `m.mesh` with [`Self::mirror_half`]).
    pub fn mirror_view(&self, half: &ShellModel, m: &MirrorHalf) -> MirrorView {
        let sorted = |mut t: [usize; 3]| {
            t.sort_unstable();
            t
        };
        let half_element: std::collections::HashMap<[usize; 3], usize> = half
            .mesh
            .triangles
            .iter()
            .enumerate()
            .map(|(h, t)| (sorted(*t), h))
            .collect();
        let elements: Vec<(usize, bool)> = self
            .mesh
            .triangles
            .iter()
            .map(|t| {
                let h = half_element[&sorted(t.map(|n| m.node_of_whole[n].0))];
                let mirrored = t.iter().any(|&n| m.node_of_whole[n].1);
                (h, mirrored)
            })
            .collect();
        // a slot on the plane belongs to elements of both sides: the direct one is taken
        let mut slots = vec![(usize::MAX, true); self.slots.len()];
        for (e, t) in self.mesh.triangles.iter().enumerate() {
            let (h, mirrored) = elements[e];
            for (k, &n) in t.iter().enumerate() {
                let corner = half.mesh.triangles[h]
                    .iter()
                    .position(|&c| c == m.node_of_whole[n].0)
                    .expect("the half element has the node's counterpart");
                let s = self.elem_slots[e][k];
                if slots[s].0 == usize::MAX || !mirrored {
                    slots[s] = (half.elem_slots[h][corner], mirrored);
                }
            }
        }
        MirrorView {
            nodes: m.node_of_whole.clone(),
            slots,
            elements,
        }
    }

    /// Sets this whole model's state to the mirror-symmetric one of `half` (at a director
    /// update, no pending increments): positions reflected on the x < 0 side, each triad
    /// `R T T₀ᵀ R T₀'` for the half's triad T (reference T₀) and this one's reference T₀',
    /// R the reflection (the half's rotation since its reference, mirrored, applied to the
    /// reference here), and the field.
    pub fn show_mirrored(&mut self, half: &ShellModel, view: &MirrorView) {
        let r = Matrix3::from_diagonal(&Vector3::new(-1.0, 1.0, 1.0));
        let columns = |t: &Triad| Matrix3::from_columns(&[t.v1, t.v2, t.vn]);
        let mirror = |t: &Triad, t0: &Triad, own0: &Triad| {
            let m = r * columns(t) * columns(t0).transpose() * r * columns(own0);
            Triad {
                v1: m.column(0).into_owned(),
                v2: m.column(1).into_owned(),
                vn: m.column(2).into_owned(),
            }
        };
        for (x, &(h, mirrored)) in self.x.iter_mut().zip(&view.nodes) {
            *x = if mirrored { r * half.x[h] } else { half.x[h] };
        }
        for (s, &(h, mirrored)) in view.slots.iter().enumerate() {
            self.slots[s].triad = if mirrored {
                mirror(
                    &half.slots[h].triad,
                    &half.reference_triads[h],
                    &self.reference_triads[s],
                )
            } else {
                half.slots[h].triad
            };
        }
        for (e, &(h, mirrored)) in view.elements.iter().enumerate() {
            self.bubbles[e] = if mirrored {
                mirror(
                    &half.bubbles[h],
                    &half.reference_bubbles[h],
                    &self.reference_bubbles[e],
                )
            } else {
                half.bubbles[h]
            };
        }
        self.q.fill(0.0);
        self.qb.fill([0.0; 2]);
        self.level = half.level;
    }

    /// Whether the model is the half of a mirror-symmetric body ([`Self::mirror_half`]).
    pub fn is_mirror_half(&self) -> bool {
        self.mirror
    }

    /// Free index of a full DOF, `None` when fixed.
    pub fn free_index(&self, full: usize) -> Option<usize> {
        self.free.get(full).copied().filter(|&f| f != FIXED)
    }

    /// The element's state at the last director update.
    pub fn element_kin(&self, e: usize) -> ElementKin {
        let t = self.mesh.triangles[e];
        let es = self.elem_slots[e];
        ElementKin {
            x: [self.x[t[0]], self.x[t[1]], self.x[t[2]]],
            triads: [
                self.slots[es[0]].triad,
                self.slots[es[1]].triad,
                self.slots[es[2]].triad,
                self.bubbles[e],
            ],
            thickness: self.properties[e].thickness,
            chart: self.chart,
        }
    }

    /// The element's incremental DOF vector (17 entries, bubble last).
    pub fn element_q(&self, e: usize) -> EVec {
        let d = &self.elem_dofs[e];
        let mut q = EVec::zeros();
        for a in 0..15 {
            q[a] = self.q[d[a]];
        }
        q[15] = self.qb[e][0];
        q[16] = self.qb[e][1];
        q
    }

    /// Full internal force and, optionally, the element tangent of element `e` (17 DOFs),
    /// net of the element's load (the magnetic couple on a magnetized element):
    /// `f_int − f_m`, `K_s − K_m` (Eq. 45).
    pub fn element_force(&self, e: usize, want_tangent: bool) -> (EVec, EMat) {
        let kin = self.element_kin(e);
        let q = self.element_q(e);
        let (mut f, mut k) = element::internal_force(&self.erefs()[e], &kin, &q, want_tangent);
        if let Some(load) = &self.element_loads[e] {
            if load.acts_at(&self.level) {
                let (fm, km) = load.force(&kin, &q, &self.level, want_tangent);
                f -= fm;
                if want_tangent {
                    k -= km;
                }
            }
        }
        (f, k)
    }

    /// Puts `load` on triangle `e` (replacing any load it had).
    pub fn set_element_load(
        &mut self,
        e: usize,
        load: Arc<dyn ElementLoad>,
    ) -> Result<(), ModelError> {
        let slot = self
            .element_loads
            .get_mut(e)
            .ok_or(ModelError::NoSuchElement(e))?;
        *slot = Some(load);
        Ok(())
    }

    /// The load on each element, `None` where there is none.
    pub fn element_loads(&self) -> &[Option<Arc<dyn ElementLoad>>] {
        &self.element_loads
    }

    /// The assembled element loads f_m alone (full numbering, N·mm on the rotations), the
    /// load that residuals are measured against when it is the only one.
    pub fn element_load_vector(&self) -> Vec<f64> {
        let mut out = vec![0.0; self.full_dofs()];
        for (e, load) in self.element_loads.iter().enumerate() {
            let Some(load) = load.as_ref().filter(|l| l.acts_at(&self.level)) else {
                continue;
            };
            let (fm, _) = load.force(&self.element_kin(e), &self.element_q(e), &self.level, false);
            let d = &self.elem_dofs[e];
            for a in 0..15 {
                out[d[a]] += fm[a];
            }
        }
        out
    }

    /// Sets the external field b (N/(mm·A)).
    pub fn set_field(&mut self, field: Vector3<f64>) {
        self.level.field = field;
    }

    /// The external field b (N/(mm·A)).
    pub fn field(&self) -> Vector3<f64> {
        self.level.field
    }

    /// Sets the load factor λ the element loads that follow it (pressures) see.
    pub fn set_load_factor(&mut self, factor: f64) {
        self.level.factor = factor;
    }

    /// Whether element loads with a nonsymmetric tangent act (the magnetic couples' and the
    /// follower pressures' do).
    pub fn has_nonsymmetric_load(&self) -> bool {
        self.element_loads
            .iter()
            .flatten()
            .any(|load| load.acts_at(&self.level) && !load.symmetric_tangent())
    }

    /// Assembles the condensed internal force (full numbering) and the condensed tangent
    /// (pattern order), in parallel over elements; the scatter is serial, so the result does
    /// not depend on the number of threads.
    pub fn assemble(&self) -> Assembled {
        let per_elem: Vec<(CVec, CMat, Condensation)> = (0..self.element_count())
            .into_par_iter()
            .map(|e| condense(&self.element_force(e, true)))
            .collect();
        self.scatter(per_elem)
    }

    /// The assembled condensed tangent as a dense matrix over the free DOFs (row-major,
    /// `free_dofs()²`), for solvers that add a dense block (the fluid stiffness of the
    /// coupled problem, Eq. 45).
    pub fn dense_tangent(&self, asm: &Assembled) -> Vec<f64> {
        let n = self.nfree;
        let mut dense = vec![0.0; n * n];
        let mut values = asm.tangent.iter();
        for (e, local) in self.elem_free_local.iter().enumerate() {
            let d = &self.elem_dofs[e];
            for &a in local {
                let row = self.free[d[a as usize]] * n;
                for &b in local {
                    dense[row + self.free[d[b as usize]]] +=
                        values.next().expect("a tangent value per pattern entry");
                }
            }
        }
        dense
    }

    /// The internal force alone (about a third of the cost of [`Self::assemble`]), not
    /// condensed: it equals the condensed one when the bubble residual vanishes, which the
    /// returned `bubble_residual` measures. For convergence checks; has no tangent.
    pub fn assemble_force(&self) -> Assembled {
        let per_elem: Vec<(EVec, f64)> = (0..self.element_count())
            .into_par_iter()
            .map(|e| {
                let (f, _) = self.element_force(e, false);
                (f, f[15].abs().max(f[16].abs()))
            })
            .collect();
        let mut internal = vec![0.0; self.full_dofs()];
        let mut bubble_residual = 0.0f64;
        for (e, (f, rb)) in per_elem.into_iter().enumerate() {
            for (a, &d) in self.elem_dofs[e].iter().enumerate() {
                internal[d] += f[a];
            }
            bubble_residual = bubble_residual.max(rb);
        }
        Assembled {
            internal,
            tangent: Vec::new(),
            bubble_residual,
            stiffness: 0.0,
            cond: Vec::new(),
        }
    }

    fn scatter(&self, per_elem: Vec<(CVec, CMat, Condensation)>) -> Assembled {
        let mut internal = vec![0.0; self.full_dofs()];
        let mut tangent = Vec::with_capacity(self.pattern.as_ref().map_or(0, |p| p.entries()));
        let mut bubble_residual = 0.0f64;
        let mut stiffness = 0.0f64;
        let mut cond = Vec::with_capacity(per_elem.len());
        for (e, (fc, kc, c)) in per_elem.into_iter().enumerate() {
            let d = &self.elem_dofs[e];
            for a in 0..15 {
                internal[d[a]] += fc[a];
            }
            let local = &self.elem_free_local[e];
            for &a in local {
                for &b in local {
                    tangent.push(kc[(a as usize, b as usize)]);
                }
            }
            bubble_residual = bubble_residual.max(c.rb.amax());
            for k in 0..3 {
                for i in 0..3 {
                    stiffness = stiffness.max(kc[(5 * k + i, 5 * k + i)]);
                }
            }
            cond.push(c);
        }
        Assembled {
            internal,
            tangent,
            bubble_residual,
            stiffness,
            cond,
        }
    }

    /// Uncondensed internal force and dense tangent over the full numbering, with the bubble
    /// rotations held at their current values (for tests and diagnostics; O(n²) memory).
    pub fn assemble_dense_uncondensed(&self) -> (Vec<f64>, nalgebra::DMatrix<f64>) {
        let n = self.full_dofs();
        let mut f = vec![0.0; n];
        let mut k = nalgebra::DMatrix::zeros(n, n);
        for e in 0..self.element_count() {
            let (fe, ke) = self.element_force(e, true);
            let d = &self.elem_dofs[e];
            for a in 0..15 {
                f[d[a]] += fe[a];
                for b in 0..15 {
                    k[(d[a], d[b])] += ke[(a, b)];
                }
            }
        }
        (f, k)
    }

    /// Factorises an assembled tangent.
    pub fn factor(&self, asm: &Assembled) -> Result<SparseFactor, ModelError> {
        let pattern = self.pattern.as_ref().ok_or(ModelError::NoFreeDofs)?;
        // the shell tangent is the Hessian of the strain energy: symmetric (Cholesky first);
        // the magnetic load's K_m is not (m follows the translations, the couple acts on the
        // rotations), and then LU is used
        Ok(pattern.factor(&asm.tangent, !self.has_nonsymmetric_load())?)
    }

    /// Scatters a free-DOF vector into the full numbering (fixed DOFs get 0).
    pub fn expand(&self, free: &[f64]) -> Vec<f64> {
        self.free
            .iter()
            .map(|&f| if f == FIXED { 0.0 } else { free[f] })
            .collect()
    }

    /// Adds a Newton correction (full numbering) to the incremental DOFs and recovers each
    /// element's bubble correction from its condensation: `Δb = −K_bb⁻¹ (r_b + K_bc Δc)`.
    pub fn apply_correction(&mut self, dq_full: &[f64], asm: &Assembled) {
        for (q, d) in self.q.iter_mut().zip(dq_full) {
            *q += d;
        }
        for e in 0..self.element_count() {
            let dofs = &self.elem_dofs[e];
            let dc = CVec::from_fn(|a, _| dq_full[dofs[a]]);
            let c = &asm.cond[e];
            let db = -(c.kbb_inv * (c.rb + c.kbc * dc));
            self.qb[e][0] += db[0];
            self.qb[e][1] += db[1];
        }
    }

    /// Largest nodal rotation |(α, β)| accumulated since the last director update (rad).
    pub fn max_rotation_increment(&self) -> f64 {
        let nn = self.node_count();
        let slots = self
            .slots
            .iter()
            .enumerate()
            .map(|(s, sl)| self.q[4 * sl.node + 3].hypot(self.q[4 * nn + s]));
        let bubbles = self.qb.iter().map(|b| b[0].hypot(b[1]));
        slots.chain(bubbles).fold(0.0, f64::max)
    }

    /// Director update by the exact rotation (Eq. 6), which turns a free node's whole triad
    /// (Eqs. 8–9 build only the reference triads), and the hinge triads rebuilt on the moved
    /// hinge axis (Eq. 18); positions advanced by the translations; the increments are reset
    /// to zero.
    pub fn update_directors(&mut self) {
        let nn = self.node_count();
        for n in 0..nn {
            self.x[n] += Vector3::new(self.q[4 * n], self.q[4 * n + 1], self.q[4 * n + 2]);
        }
        let rotated: Vec<Triad> = self
            .slots
            .iter()
            .enumerate()
            .map(|(s, sl)| {
                sl.triad
                    .rotated(self.q[4 * sl.node + 3], self.q[4 * nn + s])
            })
            .collect();
        for (s, turned) in rotated.into_iter().enumerate() {
            let slot = &mut self.slots[s];
            // a free node's axes turn with it (Triad::rotated); a hinge node's V2 is the
            // hinge axis of the moved line (Eq. 18)
            slot.triad = match slot.hinge {
                Some((h, i)) => {
                    Triad::from_hinge_axis(turned.vn, self.hinges[h].axis_at(i, &self.x))
                }
                None => turned,
            };
        }
        for (b, qb) in self.bubbles.iter_mut().zip(&self.qb) {
            *b = b.rotated(qb[0], qb[1]);
        }
        self.q.iter_mut().for_each(|v| *v = 0.0);
        self.qb.iter_mut().for_each(|v| *v = [0.0; 2]);
    }

    pub fn snapshot(&self) -> Snapshot {
        Snapshot {
            x: self.x.clone(),
            slots: self.slots.clone(),
            bubbles: self.bubbles.clone(),
            q: self.q.clone(),
            qb: self.qb.clone(),
        }
    }

    /// Moves the state (at a director update, no pending increment) as the state moved from
    /// `a` to `b`: each position by `b.x − a.x`, each slot and bubble triad by the rotation
    /// that took `a`'s triad to `b`'s; a hinge slot's triad is then rebuilt from its turned
    /// director on the moved hinge axis (Eq. 18). Nearly exact when the motion from `a` to
    /// `b` repeats (a periodic state, possibly drifting rigidly): the periodic predictor of
    /// the coupled solver.
    pub fn advance_like(&mut self, a: &Snapshot, b: &Snapshot) {
        fn turn(t: &Triad, from: &Triad, to: &Triad) -> Triad {
            let f = Matrix3::from_columns(&[from.v1, from.v2, from.vn]);
            let g = Matrix3::from_columns(&[to.v1, to.v2, to.vn]);
            let r = g * f.transpose();
            Triad {
                v1: r * t.v1,
                v2: r * t.v2,
                vn: r * t.vn,
            }
        }
        for (k, x) in self.x.iter_mut().enumerate() {
            *x += b.x[k] - a.x[k];
        }
        for (s, slot) in self.slots.iter_mut().enumerate() {
            let turned = turn(&slot.triad, &a.slots[s].triad, &b.slots[s].triad);
            slot.triad = match slot.hinge {
                // each side of a hinge folds about the hinge axis, which the positions carry
                Some((h, i)) => {
                    Triad::from_hinge_axis(turned.vn, self.hinges[h].axis_at(i, &self.x))
                }
                None => turned,
            };
        }
        for (e, t) in self.bubbles.iter_mut().enumerate() {
            *t = turn(t, &a.bubbles[e], &b.bubbles[e]);
        }
    }

    pub fn restore(&mut self, s: &Snapshot) {
        self.x.clone_from(&s.x);
        self.slots.clone_from(&s.slots);
        self.bubbles.clone_from(&s.bubbles);
        self.q.clone_from(&s.q);
        self.qb.clone_from(&s.qb);
    }

    /// Current displacement of node `n` (mm) including the pending increment.
    pub fn displacement(&self, n: usize) -> Vector3<f64> {
        self.x[n] + Vector3::new(self.q[4 * n], self.q[4 * n + 1], self.q[4 * n + 2])
            - self.reference[n]
    }

    /// Mean displacement over a set of nodes (mm).
    pub fn mean_displacement(&self, nodes: &[usize]) -> Vector3<f64> {
        nodes
            .iter()
            .map(|&n| self.displacement(n))
            .sum::<Vector3<f64>>()
            / nodes.len().max(1) as f64
    }

    /// The director of slot `s` in the undeformed configuration.
    pub fn reference_director(&self, s: usize) -> Vector3<f64> {
        self.reference_triads[s].vn
    }

    /// The slot that node `n` uses in element `e`.
    pub fn slot_in_element(&self, e: usize, n: usize) -> Option<usize> {
        let t = self.mesh.triangles[e];
        (0..3).find(|&k| t[k] == n).map(|k| self.elem_slots[e][k])
    }

    /// Size of the model: the diagonal of its reference bounding box (mm).
    pub fn length_scale(&self) -> f64 {
        self.mesh.bounding_box_diagonal()
    }
}

/// Static condensation of the bubble rotations (DOFs 15, 16) of an element:
/// `K* = K_cc − K_cb K_bb⁻¹ K_bc`, `f* = f_c − K_cb K_bb⁻¹ f_b`.
fn condense((f, k): &(EVec, EMat)) -> (CVec, CMat, Condensation) {
    let kcc: CMat = k.fixed_view::<15, 15>(0, 0).into_owned();
    let kcb: SMatrix<f64, 15, 2> = k.fixed_view::<15, 2>(0, 15).into_owned();
    let kbc: SMatrix<f64, 2, 15> = k.fixed_view::<2, 15>(15, 0).into_owned();
    let kbb: Matrix2<f64> = k.fixed_view::<2, 2>(15, 15).into_owned();
    let kbb_inv = kbb.try_inverse().unwrap_or_else(Matrix2::zeros);
    let fc: CVec = f.fixed_rows::<15>(0).into_owned();
    let rb = Vector2::new(f[15], f[16]);
    let t = kcb * kbb_inv;
    (
        fc - t * rb,
        kcc - t * kbc,
        Condensation { kbb_inv, kbc, rb },
    )
}
