//! The `shell` scene: a static MITC3+ shell problem on any triangle mesh, with supports and
//! loads on the mesh's named sets (Gmsh physical groups or a generator's sets).
//!
//! Supports fix DOFs of a set's nodes: all of them (`clamped`), the translations (`pinned`),
//! any of `ux, uy, uz` (global translations), `rx, ry, rz` (rotations about the global axes,
//! where the node's triad has an axis along it) and `alpha, beta` (the triad's own rotations,
//! Eq. 8), a symmetry plane normal to a coordinate axis, or prescribed translations reached
//! at load factor 1. Loads, all proportional to the load factor λ: point forces and moments
//! at every node of a set, forces and couples per unit length on an edge set (consistently
//! lumped, `shell::loads`), pressure on a region (dead, or following the deformed surface,
//! `shell::pressure`), body forces per unit volume, and a uniform field on magnetized regions
//! (the couples of paper §2.3, `magnet::couple`). Regions may carry their own material and
//! thickness; hinges run along named straight lines (paper §2.2).
//!
//! Linear analysis is one Newton step from the unloaded state with the full tangent;
//! nonlinear analysis steps λ from 0 to 1 with Newton–Raphson and step cutting
//! (`solver::static_`). Before solving, the supports are checked to hold the six rigid-body
//! motions, and every load to act on some free DOF.

use crate::magnet::couple::magnetize;
use crate::mesh::{HingeLine, Mesh};
use crate::scene::mesh_body::hinge_line_at;
use crate::shell::element::ThicknessStrain;
use crate::shell::loads::{clamp_dofs, LoadCase};
use crate::shell::model::ElementProperties;
use crate::shell::pressure::FollowerPressure;
use crate::shell::{Material, ShellModel};
use crate::solver::control::{solve_displacement_control, DisplacementControl};
use crate::solver::static_::{solve_linear, RunStats};
use crate::solver::{solve_static, NewtonOptions, SolveError, StepReport};
use nalgebra::{DMatrix, Vector3};
use serde::{Deserialize, Serialize};
use std::borrow::Cow;
use std::sync::Arc;

/// Linear (one step, small displacements) or nonlinear (load stepping).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Analysis {
    Linear,
    Nonlinear,
}

/// A coordinate axis.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Axis {
    X,
    Y,
    Z,
}

impl Axis {
    pub fn index(self) -> usize {
        self as usize
    }
}

/// A DOF a `fixed` support may hold.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Dof {
    Ux,
    Uy,
    Uz,
    Rx,
    Ry,
    Rz,
    Alpha,
    Beta,
}

/// What a support holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SupportKind {
    Clamped,
    Pinned,
    Fixed,
    Symmetry,
    Displacement,
}

/// One support: `kind` on the nodes of `set`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SupportSpec {
    /// A node, edge or surface set of the mesh.
    pub set: String,
    pub kind: SupportKind,
    /// `fixed`: the DOFs held.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub dofs: Vec<Dof>,
    /// `symmetry`: the axis normal to the plane.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub normal: Option<Axis>,
    /// `displacement`: the translation reached at load factor 1 (mm).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub value: Option<[f64; 3]>,
}

/// What a load is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum LoadKind {
    Point,
    Edge,
    Pressure,
    Body,
    Magnetic,
}

/// One load at load factor 1.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LoadSpec {
    pub kind: LoadKind,
    /// A node set (`point`), an edge set (`edge`) or a surface set (the others; left out:
    /// the whole mesh).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub set: Option<String>,
    /// `point`: N at each node; `edge`: N/mm.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub force: Option<[f64; 3]>,
    /// `point`: N·mm at each node; `edge`: N·mm/mm.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub moment: Option<[f64; 3]>,
    /// `pressure`: N/mm², positive against the triangles' normal.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pressure: Option<f64>,
    /// `pressure`: normal to the deformed surface (true) or fixed in space (false).
    #[serde(default)]
    pub follower: bool,
    /// `body`: N/mm³.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub per_volume: Option<[f64; 3]>,
    /// `magnetic`: the uniform field b (N/(mm·A)).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub field: Option<[f64; 3]>,
    /// `magnetic`: remanent magnetization m_r (A/mm).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub remanence: Option<f64>,
    /// `magnetic`: the initial magnetization direction m0 (tangent to the region).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub magnetization: Option<[f64; 3]>,
}

/// A region's own material and thickness (each left out: the model's).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RegionSpec {
    /// A surface set of the mesh.
    pub set: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub youngs_modulus: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub poisson_ratio: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub thickness: Option<f64>,
}

/// A surface set named by a box: the triangles whose centroids lie in it (so a generator's
/// mesh can carry a magnetized or stiffer region, and keep it as the mesh is refined).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoxSetSpec {
    pub name: String,
    /// The box's lower and upper corners (mm).
    pub min: [f64; 3],
    pub max: [f64; 3],
}

/// A named output point: the mean over a node set.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PointSpec {
    pub name: String,
    pub set: String,
}

/// Displacement control: the steps raise the named point's displacement along `axis` to
/// `displacement` (mm), and the load factor is solved for at each
/// ([`crate::solver::control`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControlSpec {
    pub point: String,
    pub axis: Axis,
    pub displacement: f64,
}

/// Everything a shell run needs, the mesh built.
#[derive(Clone, Debug)]
pub struct ShellSpec {
    pub mesh: Mesh,
    pub material: Material,
    /// mm
    pub thickness: f64,
    pub thickness_strain: ThicknessStrain,
    pub regions: Vec<RegionSpec>,
    /// Surface sets added to the mesh's before any set is looked up.
    pub box_sets: Vec<BoxSetSpec>,
    /// Names of straight node sets along which the shell is hinged.
    pub hinges: Vec<String>,
    pub supports: Vec<SupportSpec>,
    pub loads: Vec<LoadSpec>,
    pub points: Vec<PointSpec>,
    pub analysis: Analysis,
    /// Equal load steps (nonlinear), or displacement steps under `control`.
    pub steps: usize,
    /// Displacement control instead of load control (nonlinear).
    pub control: Option<ControlSpec>,
    pub newton: NewtonOptions,
}

/// A problem with the scene, on the preset key it comes from.
#[derive(Debug, thiserror::Error)]
#[error("{text}")]
pub struct ShellSceneError {
    pub key: String,
    /// The whole message, the key quoted first.
    text: String,
}

/// Why a shell run failed.
#[derive(Debug, thiserror::Error)]
pub enum ShellRunError {
    #[error(transparent)]
    Scene(#[from] ShellSceneError),
    #[error(transparent)]
    Solve(#[from] SolveError),
}

fn scene_error(key: impl Into<String>, message: impl Into<String>) -> ShellSceneError {
    let key = key.into();
    ShellSceneError {
        text: format!("'{key}': {}", message.into()),
        key,
    }
}

/// An error whose text already names `key` (the mesh-body checks').
fn keyed(key: String, text: String) -> ShellSceneError {
    ShellSceneError { key, text }
}

/// The state of the shell at one load level, for the VTK series.
#[derive(Clone, Debug)]
pub struct ShellFrame {
    pub load_factor: f64,
    /// Current node positions (mm).
    pub positions: Vec<Vector3<f64>>,
    pub displacement: Vec<Vector3<f64>>,
    /// The rotation vector turning each node's reference director into its current one
    /// (rad; the mean over a hinge node's sides).
    pub rotation: Vec<Vector3<f64>>,
    /// Per triangle: membrane forces N11, N22, N12 (N/mm) and moments M11, M22, M12
    /// (N·mm/mm) in its local frame ([`crate::shell::resultants`]).
    pub resultants: Vec<[f64; 6]>,
}

/// The result of a shell run, one entry per converged load level.
#[derive(Clone, Debug, Default)]
pub struct ShellRun {
    /// The fraction of the path each level reached: its load factor under load control, its
    /// share of the controlled displacement under displacement control.
    pub levels: Vec<f64>,
    /// The load factor λ of each level (solved for under displacement control).
    pub load_factors: Vec<f64>,
    /// Per named point, per level: the mean displacement (mm) and the angles (rad) its mean
    /// director has turned about x, y and z.
    pub points: Vec<PointTrace>,
    /// Per support, per level: the total reaction force (N) on its fixed translations (a
    /// translation two supports hold counts in the first).
    pub reactions: Vec<Vec<[f64; 3]>>,
    pub newton_iterations: Vec<usize>,
    pub residual_history: Vec<Vec<f64>>,
    pub frames: Vec<ShellFrame>,
    /// The mesh's triangles, for the frames.
    pub triangles: Vec<[usize; 3]>,
    pub elements: usize,
    pub nodes: usize,
    pub dofs: usize,
    pub stats: RunStats,
}

/// One named point's trace.
#[derive(Clone, Debug, Default, Serialize)]
pub struct PointTrace {
    pub name: String,
    pub displacement: Vec<[f64; 3]>,
    pub rotation: Vec<[f64; 3]>,
}

/// The model, its loads, and what the outputs read.
pub struct BuiltShell {
    pub model: ShellModel,
    pub loads: LoadCase,
    /// Per named point: its nodes.
    pub point_nodes: Vec<Vec<usize>>,
    /// Per support: its fixed translation DOFs.
    pub support_dofs: Vec<Vec<usize>>,
}

/// `mesh` with each box set added as a surface set (`sets.<i>`), refused where its name is
/// taken or it holds no triangle.
fn with_box_sets<'m>(
    mesh: &'m Mesh,
    boxes: &[BoxSetSpec],
) -> Result<Cow<'m, Mesh>, ShellSceneError> {
    if boxes.is_empty() {
        return Ok(Cow::Borrowed(mesh));
    }
    let mut mesh = mesh.clone();
    for (i, b) in boxes.iter().enumerate() {
        let taken = mesh.node_sets.contains_key(&b.name)
            || mesh.edge_sets.contains_key(&b.name)
            || mesh.triangle_sets.contains_key(&b.name);
        if taken {
            return Err(scene_error(
                format!("sets.{i}.name"),
                format!("the mesh already has a set '{}'", b.name),
            ));
        }
        let inside = |p: Vector3<f64>| (0..3).all(|k| b.min[k] <= p[k] && p[k] <= b.max[k]);
        let triangles: Vec<usize> = (0..mesh.triangles.len())
            .filter(|&e| inside(mesh.triangle_centroid(e)))
            .collect();
        if triangles.is_empty() {
            return Err(scene_error(
                format!("sets.{i}"),
                format!(
                    "the box {:?}..{:?} mm holds no triangle's centroid",
                    b.min, b.max
                ),
            ));
        }
        mesh.triangle_sets.insert(b.name.clone(), triangles);
    }
    Ok(Cow::Owned(mesh))
}

/// The nodes of set `name`: a node set, else the nodes of a surface set.
fn set_nodes(mesh: &Mesh, key: &str, name: &str) -> Result<Vec<usize>, ShellSceneError> {
    let nodes = if let Some(nodes) = mesh.node_sets.get(name) {
        nodes.clone()
    } else if let Some(tris) = mesh.triangle_sets.get(name) {
        let mut nodes: Vec<usize> = tris.iter().flat_map(|&t| mesh.triangles[t]).collect();
        nodes.sort_unstable();
        nodes.dedup();
        nodes
    } else {
        return Err(missing(mesh, key, name, "node, edge or surface set"));
    };
    if nodes.is_empty() {
        return Err(scene_error(key, format!("set '{name}' has no nodes")));
    }
    Ok(nodes)
}

/// The error of a set the mesh does not have, listing the sets it has.
fn missing(mesh: &Mesh, key: &str, name: &str, what: &str) -> ShellSceneError {
    let list = |names: Vec<&String>| {
        if names.is_empty() {
            "none".to_string()
        } else {
            names
                .iter()
                .map(|n| format!("'{n}'"))
                .collect::<Vec<_>>()
                .join(", ")
        }
    };
    let nodes: Vec<&String> = mesh.node_sets.keys().collect();
    let surfaces: Vec<&String> = mesh.triangle_sets.keys().collect();
    scene_error(
        key,
        format!(
            "the mesh has no {what} '{name}' (its node and line sets: {}; its surface sets: {})",
            list(nodes),
            list(surfaces)
        ),
    )
}

/// The triangles of surface set `name`, or every triangle when there is none.
fn set_elements(mesh: &Mesh, key: &str, name: Option<&str>) -> Result<Vec<usize>, ShellSceneError> {
    let Some(name) = name else {
        return Ok((0..mesh.triangles.len()).collect());
    };
    let tris = mesh
        .triangle_sets
        .get(name)
        .ok_or_else(|| missing(mesh, key, name, "surface set"))?;
    if tris.is_empty() {
        return Err(scene_error(key, format!("set '{name}' has no triangles")));
    }
    Ok(tris.clone())
}

/// Builds the model, its supports and loads, with every check of the module notes.
pub fn build(spec: &ShellSpec) -> Result<BuiltShell, ShellSceneError> {
    let with_boxes = with_box_sets(&spec.mesh, &spec.box_sets)?;
    let mesh: &Mesh = &with_boxes;
    let hinges: Vec<HingeLine> = spec
        .hinges
        .iter()
        .enumerate()
        .map(|(i, name)| {
            hinge_line_at(mesh, &format!("hinges.{i}"), name)
                .map_err(|e| keyed(format!("hinges.{i}"), e.to_string()))
        })
        .collect::<Result<_, _>>()?;
    let mut model = ShellModel::new(mesh.clone(), spec.material, spec.thickness, &hinges)
        .map_err(|e| scene_error("mesh", e.to_string()))?;
    model.set_thickness_strain(spec.thickness_strain);
    for (i, r) in spec.regions.iter().enumerate() {
        let key = format!("regions.{i}.set");
        let elements = set_elements(mesh, &key, Some(&r.set))?;
        let properties = ElementProperties {
            material: Material::new(
                r.youngs_modulus.unwrap_or(spec.material.youngs_modulus),
                r.poisson_ratio.unwrap_or(spec.material.poisson_ratio),
            ),
            thickness: r.thickness.unwrap_or(spec.thickness),
        };
        model
            .set_region_properties(&elements, properties)
            .map_err(|e| scene_error(format!("regions.{i}"), e.to_string()))?;
    }
    // symmetry planes turn their directors into the plane before anything reads the triads
    for (i, s) in spec.supports.iter().enumerate() {
        if let (SupportKind::Symmetry, Some(axis)) = (s.kind, s.normal) {
            let nodes = set_nodes(mesh, &format!("supports.{i}.set"), &s.set)?;
            model.align_directors_to_plane(&nodes, axis.index());
        }
    }
    let mut loads = LoadCase::default();
    let mut fixed = Vec::new();
    let mut held = vec![false; model.full_dofs()];
    let mut support_dofs = Vec::new();
    for (i, s) in spec.supports.iter().enumerate() {
        let dofs = support_dofs_of(&model, i, s, &mut loads)?;
        // a DOF two supports hold reacts in the first only, so the reactions add up
        let mut own = Vec::new();
        for &d in &dofs {
            if !held[d] && !model.is_rotation(d) {
                own.push(d);
            }
            held[d] = true;
        }
        support_dofs.push(own);
        fixed.extend(dofs);
    }
    fixed.sort_unstable();
    fixed.dedup();
    check_rigid_motions(&model, &fixed)?;
    model
        .set_fixed(&fixed)
        .map_err(|e| scene_error("supports", e.to_string()))?;
    for (i, l) in spec.loads.iter().enumerate() {
        add_load(&mut model, &mut loads, i, l)?;
    }
    let point_nodes = spec
        .points
        .iter()
        .enumerate()
        .map(|(i, p)| set_nodes(mesh, &format!("points.{i}.set"), &p.set))
        .collect::<Result<_, _>>()?;
    Ok(BuiltShell {
        model,
        loads,
        point_nodes,
        support_dofs,
    })
}

/// The full DOFs support `s` (entry `i`) fixes; prescribed translations go into `loads`.
fn support_dofs_of(
    model: &ShellModel,
    i: usize,
    s: &SupportSpec,
    loads: &mut LoadCase,
) -> Result<Vec<usize>, ShellSceneError> {
    let key = format!("supports.{i}");
    let nodes = set_nodes(&model.mesh, &format!("{key}.set"), &s.set)?;
    let at_node = |e: crate::shell::model::ModelError| scene_error(key.clone(), e.to_string());
    let mut dofs = Vec::new();
    for &n in &nodes {
        match s.kind {
            SupportKind::Clamped => dofs.extend(clamp_dofs(model, &[n])),
            SupportKind::Pinned => dofs.extend((0..3).map(|c| model.dof_u(n, c))),
            SupportKind::Fixed => {
                for dof in &s.dofs {
                    match dof {
                        Dof::Ux => dofs.push(model.dof_u(n, 0)),
                        Dof::Uy => dofs.push(model.dof_u(n, 1)),
                        Dof::Uz => dofs.push(model.dof_u(n, 2)),
                        Dof::Rx => dofs.extend(model.rotation_dofs_about(n, 0).map_err(at_node)?),
                        Dof::Ry => dofs.extend(model.rotation_dofs_about(n, 1).map_err(at_node)?),
                        Dof::Rz => dofs.extend(model.rotation_dofs_about(n, 2).map_err(at_node)?),
                        Dof::Alpha => dofs.push(model.dof_alpha(n)),
                        Dof::Beta => {
                            dofs.extend(model.node_slots[n].iter().map(|&s| model.dof_beta(s)))
                        }
                    }
                }
            }
            SupportKind::Symmetry => {
                let axis = s.normal.ok_or_else(|| {
                    scene_error(
                        format!("{key}.normal"),
                        "a symmetry plane needs its normal: \"x\", \"y\" or \"z\"",
                    )
                })?;
                dofs.extend(model.symmetry_dofs(n, axis.index()).map_err(at_node)?);
            }
            SupportKind::Displacement => {
                let value = s.value.ok_or_else(|| {
                    scene_error(
                        format!("{key}.value"),
                        "a displacement support needs its translation [ux, uy, uz] (mm)",
                    )
                })?;
                for (c, v) in value.iter().enumerate() {
                    dofs.push(model.dof_u(n, c));
                    if *v != 0.0 {
                        loads.prescribed.push((model.dof_u(n, c), *v));
                    }
                }
            }
        }
    }
    Ok(dofs)
}

/// Refuses supports that leave a rigid-body motion free: the six motions (translations, and
/// rotations about the centroid scaled by the model size) evaluated on the fixed DOFs must
/// have full rank; the freest one is named.
fn check_rigid_motions(model: &ShellModel, fixed: &[usize]) -> Result<(), ShellSceneError> {
    let n = model.node_count();
    let centroid = model.reference.iter().sum::<Vector3<f64>>() / n as f64;
    let length = model.length_scale();
    let mut c = DMatrix::<f64>::zeros(fixed.len().max(1), 6);
    for (row, &d) in fixed.iter().enumerate() {
        for mode in 0..6 {
            let mut w = Vector3::zeros();
            w[mode % 3] = 1.0;
            let value = if d < 4 * n {
                let node = d / 4;
                let comp = d % 4;
                match (mode < 3, comp) {
                    (true, 3) => 0.0,
                    (true, c) => w[c],
                    (false, 3) => w.dot(&model.slots[model.node_slots[node][0]].triad.v1) * length,
                    (false, c) => w.cross(&(model.reference[node] - centroid))[c],
                }
            } else {
                let slot = d - 4 * n;
                if mode < 3 {
                    0.0
                } else {
                    w.dot(&model.slots[slot].triad.v2) * length
                }
            };
            c[(row, mode)] = value;
        }
    }
    let svd = c.svd(false, true);
    let v_t = svd.v_t.expect("requested");
    let (k, smallest) =
        svd.singular_values
            .iter()
            .enumerate()
            .fold(
                (0, f64::INFINITY),
                |b, (k, &s)| if s < b.1 { (k, s) } else { b },
            );
    let largest = svd.singular_values.max();
    let rank_deficient = svd.singular_values.len() < 6 || smallest <= 1e-9 * largest.max(1e-300);
    if fixed.is_empty() || rank_deficient {
        let k = if svd.singular_values.len() < 6 { 5 } else { k };
        let mode = v_t.row(k.min(v_t.nrows() - 1));
        let names = [
            "translation along x",
            "translation along y",
            "translation along z",
            "rotation about x",
            "rotation about y",
            "rotation about z",
        ];
        let biggest = (0..6)
            .max_by(|&a, &b| mode[a].abs().total_cmp(&mode[b].abs()))
            .unwrap_or(0);
        let free = if fixed.is_empty() {
            "every rigid motion"
        } else {
            names[biggest]
        };
        return Err(scene_error(
            "supports",
            format!(
                "the model is not held: the supports leave a rigid-body motion free ({free}); \
                 add supports that stop it"
            ),
        ));
    }
    Ok(())
}

/// Adds load `l` (entry `i`) to the model's element loads or the load case.
fn add_load(
    model: &mut ShellModel,
    loads: &mut LoadCase,
    i: usize,
    l: &LoadSpec,
) -> Result<(), ShellSceneError> {
    let key = format!("loads.{i}");
    let need = |what: &str, v: bool, help: &str| {
        if v {
            Ok(())
        } else {
            Err(scene_error(
                format!("{key}.{what}"),
                format!("a {:?} load needs {help}", l.kind).to_lowercase(),
            ))
        }
    };
    let v3 = |v: Option<[f64; 3]>| v.map(Vector3::from).unwrap_or_else(Vector3::zeros);
    let first = loads.nodal.len();
    match l.kind {
        LoadKind::Point => {
            need(
                "force",
                l.force.is_some() || l.moment.is_some(),
                "a force (N) or a moment (N·mm)",
            )?;
            let set = l.set.as_deref().ok_or_else(|| {
                scene_error(format!("{key}.set"), "a point load needs its node set")
            })?;
            let nodes = set_nodes(&model.mesh, &format!("{key}.set"), set)?;
            for n in nodes {
                loads.add_nodal(model, n, v3(l.force), v3(l.moment));
            }
            point_load_on_free_dofs(model, loads, first, &key)?;
        }
        LoadKind::Edge => {
            need(
                "force",
                l.force.is_some() || l.moment.is_some(),
                "a force (N/mm) or a couple (N·mm/mm)",
            )?;
            let set = l.set.as_deref().ok_or_else(|| {
                scene_error(format!("{key}.set"), "an edge load needs its line set")
            })?;
            let edges = model
                .mesh
                .edge_sets
                .get(set)
                .cloned()
                .ok_or_else(|| missing(&model.mesh, &format!("{key}.set"), set, "line set"))?;
            if edges.is_empty() {
                return Err(scene_error(
                    format!("{key}.set"),
                    format!("set '{set}' has no edges"),
                ));
            }
            let (f, m) = (v3(l.force), v3(l.moment));
            let model_ref: &ShellModel = model;
            loads
                .add_edge_force(model_ref, &edges, f)
                .and_then(|_| loads.add_edge_moment(model_ref, &edges, m))
                .map_err(|e| scene_error(format!("{key}.set"), e.to_string()))?;
        }
        LoadKind::Pressure => {
            let p = l.pressure.ok_or_else(|| {
                scene_error(
                    format!("{key}.pressure"),
                    "a pressure load needs its pressure (N/mm²)",
                )
            })?;
            let elements = set_elements(&model.mesh, &format!("{key}.set"), l.set.as_deref())?;
            if l.follower {
                for &e in &elements {
                    model
                        .set_element_load(e, Arc::new(FollowerPressure { pressure: p }))
                        .map_err(|err| scene_error(key.clone(), err.to_string()))?;
                }
                return Ok(());
            }
            loads.add_dead_pressure(model, &elements, p);
        }
        LoadKind::Body => {
            let g = l.per_volume.ok_or_else(|| {
                scene_error(
                    format!("{key}.per_volume"),
                    "a body load needs its force per volume (N/mm³)",
                )
            })?;
            let elements = set_elements(&model.mesh, &format!("{key}.set"), l.set.as_deref())?;
            loads.add_body_force(model, &elements, Vector3::from(g));
        }
        LoadKind::Magnetic => {
            let field = l.field.ok_or_else(|| {
                scene_error(
                    format!("{key}.field"),
                    "a magnetic load needs its field b (N/(mm·A))",
                )
            })?;
            let remanence = l.remanence.ok_or_else(|| {
                scene_error(
                    format!("{key}.remanence"),
                    "a magnetic load needs its remanence m_r (A/mm)",
                )
            })?;
            let m0 = l.magnetization.ok_or_else(|| {
                scene_error(
                    format!("{key}.magnetization"),
                    "a magnetic load needs its magnetization direction m0",
                )
            })?;
            let b = Vector3::from(field);
            if loads.field != Vector3::zeros() && loads.field != b {
                return Err(scene_error(
                    format!("{key}.field"),
                    "every magnetic load must share one uniform field",
                ));
            }
            loads.field = b;
            let elements = set_elements(&model.mesh, &format!("{key}.set"), l.set.as_deref())?;
            magnetize(model, &elements, Vector3::from(m0), remanence)
                .map_err(|e| scene_error(key.clone(), e.to_string()))?;
            return Ok(());
        }
    }
    distributed_load_on_free_dofs(model, loads, first, &key)
}

/// The nonzero components of nodal load `l`: (full DOF, value) at load factor 1.
fn nodal_components(model: &ShellModel, l: &crate::shell::loads::NodalLoad) -> Vec<(usize, f64)> {
    let t = &model.slots[l.slot].triad;
    let mut out: Vec<(usize, f64)> = (0..3)
        .map(|c| (model.dof_u(l.node, c), l.force[c]))
        .collect();
    out.push((model.dof_alpha(l.node), l.moment.dot(&t.v1)));
    out.push((model.dof_beta(l.slot), l.moment.dot(&t.v2)));
    out.retain(|(_, v)| v.abs() > 0.0);
    out
}

/// A point load may not act on a fixed DOF: it would go straight into the reaction.
fn point_load_on_free_dofs(
    model: &ShellModel,
    loads: &LoadCase,
    first: usize,
    key: &str,
) -> Result<(), ShellSceneError> {
    for l in &loads.nodal[first..] {
        for (d, _) in nodal_components(model, l) {
            if model.free_index(d).is_none() {
                let names = ["u_x", "u_y", "u_z", "α (about V1)"];
                let what = if d < 4 * model.node_count() {
                    names[d % 4]
                } else {
                    "β (about V2)"
                };
                return Err(scene_error(
                    key,
                    format!(
                        "the load acts on node {} along {what}, which a support holds: it would \
                         go straight into the reaction (move the load or free that DOF)",
                        l.node
                    ),
                ));
            }
        }
    }
    Ok(())
}

/// A distributed load must reach at least one free DOF.
fn distributed_load_on_free_dofs(
    model: &ShellModel,
    loads: &LoadCase,
    first: usize,
    key: &str,
) -> Result<(), ShellSceneError> {
    let entries = &loads.nodal[first..];
    let comps: Vec<(usize, f64)> = entries
        .iter()
        .flat_map(|l| nodal_components(model, l))
        .collect();
    if !comps.is_empty() && comps.iter().all(|(d, _)| model.free_index(*d).is_none()) {
        return Err(scene_error(
            key,
            "the load acts only on DOFs the supports hold: it would go straight into the reactions",
        ));
    }
    Ok(())
}

/// Runs the scene: the linear step or the load steps, with the points, reactions and frames
/// of every converged level.
pub fn run(
    spec: &ShellSpec,
    progress: &mut dyn FnMut(&StepReport),
) -> Result<ShellRun, ShellRunError> {
    let BuiltShell {
        mut model,
        loads,
        point_nodes,
        support_dofs,
    } = build(spec)?;
    let mut out = ShellRun {
        points: spec
            .points
            .iter()
            .map(|p| PointTrace {
                name: p.name.clone(),
                ..Default::default()
            })
            .collect(),
        reactions: vec![Vec::new(); spec.supports.len()],
        ..Default::default()
    };
    let reference_directors = mean_directors(&model);
    let mut record = |report: &StepReport, m: &ShellModel| {
        out.levels.push(report.step as f64 / report.steps as f64);
        out.load_factors.push(report.load_factor);
        let directors = mean_directors(m);
        for (trace, nodes) in out.points.iter_mut().zip(&point_nodes) {
            let u = m.mean_displacement(nodes);
            trace.displacement.push([u.x, u.y, u.z]);
            let d0: Vector3<f64> = nodes.iter().map(|&n| reference_directors[n]).sum();
            let d: Vector3<f64> = nodes.iter().map(|&n| directors[n]).sum();
            trace
                .rotation
                .push(std::array::from_fn(|a| turned_about(&d0, &d, a)));
        }
        let residual = reactions(m, &loads, report.load_factor);
        for (r, dofs) in out.reactions.iter_mut().zip(&support_dofs) {
            let mut total = [0.0; 3];
            for &d in dofs {
                total[d % 4] += residual[d];
            }
            r.push(total);
        }
        out.frames.push(frame(
            m,
            report.load_factor,
            &reference_directors,
            &directors,
        ));
        progress(report);
    };
    let control = match &spec.control {
        Some(c) => Some(displacement_control(spec, c, &point_nodes)?),
        None => None,
    };
    let solved = match (spec.analysis, control) {
        (Analysis::Linear, _) => solve_linear(&mut model, &loads, &mut record)?,
        (Analysis::Nonlinear, None) => {
            solve_static(&mut model, &loads, spec.steps, &spec.newton, &mut record)?
        }
        (Analysis::Nonlinear, Some(control)) => solve_displacement_control(
            &mut model,
            &loads,
            &control,
            spec.steps,
            &spec.newton,
            &mut record,
        )?,
    };
    out.newton_iterations = solved.reports.iter().map(|r| r.iterations).collect();
    out.residual_history = solved.residual_history;
    out.triangles = model.mesh.triangles.clone();
    out.elements = model.element_count();
    out.nodes = model.node_count();
    out.dofs = model.free_dofs();
    out.stats = solved.stats;
    Ok(out)
}

/// The solver's control of `c`: the nodes of its point.
fn displacement_control(
    spec: &ShellSpec,
    c: &ControlSpec,
    point_nodes: &[Vec<usize>],
) -> Result<DisplacementControl, ShellSceneError> {
    let Some(i) = spec.points.iter().position(|p| p.name == c.point) else {
        return Err(scene_error(
            "control.point",
            format!("no [[points]] entry is named '{}'", c.point),
        ));
    };
    Ok(DisplacementControl {
        nodes: point_nodes[i].clone(),
        axis: c.axis.index(),
        target: c.displacement,
    })
}

/// Internal minus external force (full numbering) at load factor `lambda`: on the fixed DOFs,
/// the reactions.
fn reactions(model: &ShellModel, loads: &LoadCase, lambda: f64) -> Vec<f64> {
    let internal = model.assemble_force().internal;
    let external = loads.external(model, lambda);
    internal.iter().zip(&external).map(|(i, e)| i - e).collect()
}

/// Per node: the mean of its slots' current directors (unit).
fn mean_directors(model: &ShellModel) -> Vec<Vector3<f64>> {
    (0..model.node_count())
        .map(|n| {
            model.node_slots[n]
                .iter()
                .map(|&s| model.slots[s].triad.vn)
                .sum::<Vector3<f64>>()
                .normalize()
        })
        .collect()
}

/// The signed angle (rad) by which `d0` turned into `d` about coordinate axis `axis`, both
/// projected onto the plane normal to it (0 where either projection vanishes).
pub fn turned_about(d0: &Vector3<f64>, d: &Vector3<f64>, axis: usize) -> f64 {
    let mut e = Vector3::zeros();
    e[axis] = 1.0;
    let p0 = d0 - e * d0.dot(&e);
    let p = d - e * d.dot(&e);
    if p0.norm() < 1e-12 || p.norm() < 1e-12 {
        return 0.0;
    }
    p0.cross(&p).dot(&e).atan2(p0.dot(&p))
}

fn frame(
    model: &ShellModel,
    lambda: f64,
    reference: &[Vector3<f64>],
    current: &[Vector3<f64>],
) -> ShellFrame {
    let n = model.node_count();
    ShellFrame {
        load_factor: lambda,
        positions: (0..n)
            .map(|k| model.reference[k] + model.displacement(k))
            .collect(),
        displacement: (0..n).map(|k| model.displacement(k)).collect(),
        rotation: reference
            .iter()
            .zip(current)
            .map(|(d0, d)| {
                let axis = d0.cross(d);
                let angle = axis.norm().atan2(d0.dot(d));
                if axis.norm() < 1e-300 {
                    Vector3::zeros()
                } else {
                    axis.normalize() * angle
                }
            })
            .collect(),
        resultants: crate::shell::resultants::resultants(model),
    }
}
