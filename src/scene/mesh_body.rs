//! Shell bodies from Gmsh meshes: a scene names the mesh's physical groups, and the same
//! coupled solver runs the result ([`ShellBody`], [`crate::scene::swimmer::run`]).
//!
//! The mesh file's physical surfaces name the magnetized regions, its physical lines the hinge
//! lines and the clamped edges (see the reader in `crate::mesh` for how groups are read).
//! The tracked point is given by coordinates: the nearest mesh node is traced.
//!
//! Intended preset form, as the `[body]` table of the `swimmer` scene (units mm):
//!
//! ```toml
//! [body]
//! kind = "gmsh"
//! file = "meshes/paper-swimmer.msh"       # relative to the preset's directory
//! thickness = 0.1                          # t0, mm, > 0
//! hinges = ["hinge-plus", "hinge-minus"]   # straight physical lines (default none)
//! clamped = []                             # physical lines, all six DOFs fixed (default none)
//! tracked_point = [0.0, 0.0, 0.0]          # mm; the nearest node is traced
//! body_length = 22.0                       # mm, > 0; default the bounding-box diagonal
//!
//! [[body.magnetic]]                        # default none
//! group = "magnetic-plus"                  # a physical surface
//! m0 = [0.0, 1.0, 0.0]                     # initial magnetization direction (normalised),
//!                                          # tangent to every triangle of the group
//! ```
//!
//! [`MESH_BODY_FIELDS`] is the schema of every key. Every error names the dotted key (`body.file`,
//! `body.magnetic.<i>.group`, `body.hinges.<i>`, …) and the allowed values.

use super::schema::DefaultValue::Text;
use super::schema::{field, field_doc, fmt_f64, Check, Field, Value};
use crate::mesh::HingeLine;
use crate::mesh::{Mesh, MeshError};
use crate::scene::swimmer::{MagneticRegion, ShellBody};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// A shell body read from a Gmsh mesh (see the module docs for the TOML form).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MeshBodySpec {
    /// Gmsh MSH 4.1 or 2.2 ASCII file of linear triangles; relative paths resolve against the
    /// preset's directory.
    pub file: PathBuf,
    /// Shell thickness t0 (mm, > 0).
    pub thickness: f64,
    /// Magnetized regions: physical surfaces with their initial magnetization.
    #[serde(default)]
    pub magnetic: Vec<MagnetSpec>,
    /// Hinge lines: straight physical lines.
    #[serde(default)]
    pub hinges: Vec<String>,
    /// Clamped edges: physical lines whose nodes have all six DOFs fixed.
    #[serde(default)]
    pub clamped: Vec<String>,
    /// The traced point (mm): the nearest mesh node.
    pub tracked_point: [f64; 3],
    /// Characteristic length (mm, > 0) for velocities in body lengths; default the mesh's
    /// bounding-box diagonal.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub body_length: Option<f64>,
}

/// One magnetized region of a [`MeshBodySpec`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MagnetSpec {
    /// A physical surface of the mesh.
    pub group: String,
    /// Initial magnetization direction m0 (any nonzero length; normalised), tangent to the
    /// shell.
    pub m0: [f64; 3],
}

/// The group of a Gmsh body's keys.
const BODY: &str = "Gmsh body";

/// The keys of a Gmsh body, as the `swimmer` scene's `[body]` table holds them.
pub const MESH_BODY_FIELDS: &[Field] = &[
    field(BODY, "body.kind", "", Check::OneOf(&["gmsh"]))
        .or(Text("no [body]: the generator's swimmer"))
        .help(
            "a shell body from a Gmsh mesh instead of the generator's swimmer ([geometry] is \
             then not used); see presets/gmsh-swimmer.toml",
        ),
    field(BODY, "body.file", "", Check::Code(FILE_ALLOWED))
        .help("physical surfaces and lines name the regions below"),
    field(BODY, "body.thickness", "mm", Check::Above(0.0)).help("shell thickness t0"),
    field(
        BODY,
        "body.magnetic.<i>.group",
        "",
        Check::Code("a physical surface of the mesh"),
    )
    .or(Text("none"))
    .help("a magnetized region (remanence material.remanence)"),
    field(BODY, "body.magnetic.<i>.m0", "", Check::Code(M0_ALLOWED))
        .help("initial magnetization direction (normalised)"),
    field(BODY, "body.hinges.<i>", "", Check::Code(HINGE_ALLOWED))
        .or(Text("none"))
        .help("a hinge line"),
    field(
        BODY,
        "body.clamped.<i>",
        "",
        Check::Code("a physical line of the mesh, listed once"),
    )
    .or(Text("none"))
    .help("a clamped edge: all six DOFs of its nodes fixed"),
    field(BODY, "body.tracked_point", "mm", Check::Vector)
        .help("the nearest mesh node is traced (z(t), velocity)"),
    field(BODY, "body.body_length", "mm", Check::Above(0.0))
        .or(Text("the mesh's bounding-box diagonal"))
        .help("length for body lengths per period"),
];

pub const FILE_ALLOWED: &str = "a Gmsh MSH 4.1 or 2.2 ASCII file of linear triangles, relative to \
                            the preset's directory";
const M0_ALLOWED: &str = "a nonzero direction [x, y, z] tangent to every triangle of the \
                          group (|m0·n| ≤ 1e-6 |m0|)";
const HINGE_ALLOWED: &str = "a straight physical line of the mesh holding every node along \
                             it, listed once";

/// Relative tolerance of the tangency check on m0: |m0·n| ≤ `M0_TANGENT_TOL` |m0|.
pub const M0_TANGENT_TOL: f64 = 1e-6;

/// Straightness tolerance of a hinge line, relative to the mesh size (its bounding-box
/// diagonal); the same tolerance places nodes on hinges in the shell model.
pub const HINGE_STRAIGHT_TOL: f64 = 1e-9;

/// Why a [`MeshBodySpec`] does not make a body.
#[derive(Debug, thiserror::Error)]
pub enum MeshBodyError {
    /// A value outside its allowed range.
    #[error("'{key}' must be {allowed}, got {got}")]
    Invalid {
        key: String,
        allowed: String,
        got: String,
    },
    /// The mesh could not be read or is not a valid surface mesh.
    #[error("'body.file': cannot use mesh '{path}' (allowed: {FILE_ALLOWED}): {source}")]
    Mesh {
        path: PathBuf,
        #[source]
        source: MeshError,
    },
    /// A group name the mesh does not have.
    #[error("'{key}': the mesh has no {kind} named '{name}' (allowed: one of {known:?})")]
    UnknownGroup {
        key: String,
        name: String,
        /// "physical surface" or "physical line".
        kind: &'static str,
        known: Vec<String>,
    },
    /// A hinge group that is not straight.
    #[error(
        "'{key}': hinge line '{group}' is not straight: node {node} lies {distance:e} mm from \
         the segment between its end nodes (allowed: {HINGE_ALLOWED}, within {tolerance:e} mm)"
    )]
    CurvedHinge {
        key: String,
        group: String,
        node: usize,
        distance: f64,
        tolerance: f64,
    },
    /// A hinge group that skips a node lying on its segment (the shell model would hinge it).
    #[error(
        "'{key}': hinge line '{group}' leaves out node {node}, which lies on its segment \
         (allowed: {HINGE_ALLOWED})"
    )]
    HingeGap {
        key: String,
        group: String,
        node: usize,
    },
    /// An m0 that leaves the shell's tangent plane.
    #[error(
        "'{key}': m0 {m0} is {angle_deg:.4}° out of the tangent plane of triangle {element} \
         of '{group}' (allowed: {M0_ALLOWED})"
    )]
    M0OutOfPlane {
        key: String,
        group: String,
        m0: String,
        element: usize,
        angle_deg: f64,
    },
}

type Res<T> = Result<T, MeshBodyError>;

fn invalid(
    key: impl Into<String>,
    allowed: impl Into<String>,
    got: impl Into<String>,
) -> MeshBodyError {
    MeshBodyError::Invalid {
        key: key.into(),
        allowed: allowed.into(),
        got: got.into(),
    }
}

fn fmt3(v: &[f64; 3]) -> String {
    format!("[{}, {}, {}]", fmt_f64(v[0]), fmt_f64(v[1]), fmt_f64(v[2]))
}

impl MeshBodySpec {
    /// Checks the values that do not need the mesh (for preset validation before a run).
    pub fn validate(&self) -> Res<()> {
        verify("body.thickness", Value::Float(self.thickness))?;
        if let Some(l) = self.body_length {
            verify("body.body_length", Value::Float(l))?;
        }
        verify("body.tracked_point", Value::Vector(&self.tracked_point))?;
        for (i, m) in self.magnetic.iter().enumerate() {
            let v = Vector3::from(m.m0);
            if !(v.iter().all(|x| x.is_finite()) && v.norm() > 0.0) {
                return Err(invalid(
                    format!("body.magnetic.{i}.m0"),
                    M0_ALLOWED,
                    fmt3(&m.m0),
                ));
            }
        }
        unique("body.hinges", &self.hinges)?;
        unique("body.clamped", &self.clamped)
    }

    /// The mesh file's path: `file` itself when absolute, else relative to `base_dir` (the
    /// preset's directory).
    pub fn mesh_path(&self, base_dir: &Path) -> PathBuf {
        if self.file.is_absolute() {
            self.file.clone()
        } else {
            base_dir.join(&self.file)
        }
    }

    /// Reads the mesh and builds the body; relative `file` paths resolve against `base_dir`.
    pub fn build(&self, base_dir: &Path) -> Res<ShellBody> {
        self.validate()?;
        let path = self.mesh_path(base_dir);
        let mesh = Mesh::read_gmsh(&path)
            .and_then(|m| m.check().map(|_| m))
            .map_err(|source| MeshBodyError::Mesh {
                path: path.clone(),
                source,
            })?;
        let magnetic = self
            .magnetic
            .iter()
            .enumerate()
            .map(|(i, m)| magnetic_region(&mesh, i, m))
            .collect::<Res<Vec<_>>>()?;
        let hinges = self
            .hinges
            .iter()
            .enumerate()
            .map(|(i, name)| hinge_line(&mesh, i, name))
            .collect::<Res<Vec<_>>>()?;
        let clamped_nodes = self.clamped_nodes(&mesh)?;
        let tracked_node = nearest_node(&mesh, Vector3::from(self.tracked_point));
        let body_length = self
            .body_length
            .unwrap_or_else(|| mesh.bounding_box_diagonal());
        Ok(ShellBody {
            mesh,
            hinges,
            magnetic,
            clamped_nodes,
            tracked_node,
            thickness: self.thickness,
            body_length,
        })
    }

    /// The nodes of the clamped groups, sorted, each once.
    fn clamped_nodes(&self, mesh: &Mesh) -> Res<Vec<usize>> {
        let mut nodes = Vec::new();
        for (i, name) in self.clamped.iter().enumerate() {
            nodes.extend_from_slice(line_nodes(mesh, &format!("body.clamped.{i}"), name)?);
        }
        nodes.sort_unstable();
        nodes.dedup();
        Ok(nodes)
    }
}

/// The check of [`MESH_BODY_FIELDS`]' `key` on `value`.
fn verify(key: &str, value: Value) -> Res<()> {
    match field_doc(MESH_BODY_FIELDS, key) {
        Some(f) => f.verify(value).map_err(|v| invalid(key, v.allowed, v.got)),
        None => Ok(()),
    }
}

/// A list of group names may not name a group twice (a doubled hinge would cross itself).
fn unique(key: &str, names: &[String]) -> Res<()> {
    for (i, name) in names.iter().enumerate() {
        if names[..i].contains(name) {
            return Err(invalid(
                format!("{key}.{i}"),
                "a group not listed before",
                format!("'{name}'"),
            ));
        }
    }
    Ok(())
}

/// The nodes of physical line `name`, or an error listing the mesh's physical lines.
fn line_nodes<'m>(mesh: &'m Mesh, key: &str, name: &str) -> Res<&'m [usize]> {
    // the reader makes a node set for every physical line, and nothing else
    mesh.node_sets
        .get(name)
        .map(Vec::as_slice)
        .ok_or_else(|| MeshBodyError::UnknownGroup {
            key: key.to_string(),
            name: name.to_string(),
            kind: "physical line",
            known: mesh.edge_sets.keys().cloned().collect(),
        })
}

/// The magnetized region `m` (entry `i`): its triangles and its m0, normalised once it is
/// checked to be tangent to each of them.
fn magnetic_region(mesh: &Mesh, i: usize, m: &MagnetSpec) -> Res<MagneticRegion> {
    let elements = mesh
        .triangle_sets
        .get(&m.group)
        .ok_or_else(|| MeshBodyError::UnknownGroup {
            key: format!("body.magnetic.{i}.group"),
            name: m.group.clone(),
            kind: "physical surface",
            known: mesh.triangle_sets.keys().cloned().collect(),
        })?;
    let m0 = Vector3::from(m.m0).normalize();
    // the worst triangle, for the message
    let (element, off) = elements
        .iter()
        .map(|&e| (e, m0.dot(&mesh.triangle_normal(e)).abs()))
        .fold((0, 0.0), |worst, c| if c.1 > worst.1 { c } else { worst });
    if off > M0_TANGENT_TOL {
        return Err(MeshBodyError::M0OutOfPlane {
            key: format!("body.magnetic.{i}.m0"),
            group: m.group.clone(),
            m0: fmt3(&m.m0),
            element,
            angle_deg: off.min(1.0).asin().to_degrees(),
        });
    }
    Ok(MagneticRegion {
        name: m.group.clone(),
        elements: elements.clone(),
        m0,
    })
}

/// Hinge line `name` (entry `i`): straight, from one end node to the other, and holding every
/// mesh node on that segment (the shell model hinges all of them).
fn hinge_line(mesh: &Mesh, i: usize, name: &str) -> Res<HingeLine> {
    hinge_line_at(mesh, &format!("body.hinges.{i}"), name)
}

/// The straight hinge along physical line `name`, errors on the preset key `key`.
pub(crate) fn hinge_line_at(mesh: &Mesh, key: &str, name: &str) -> Res<HingeLine> {
    let key = key.to_string();
    let nodes = line_nodes(mesh, &key, name)?;
    let (a, b) = end_nodes(mesh, nodes);
    let (pa, pb) = (mesh.nodes[a], mesh.nodes[b]);
    let tolerance = HINGE_STRAIGHT_TOL * mesh.bounding_box_diagonal();
    if (pb - pa).norm() <= tolerance {
        return Err(invalid(
            key,
            HINGE_ALLOWED,
            format!("'{name}' of zero length"),
        ));
    }
    let (node, distance) = nodes
        .iter()
        .map(|&n| (n, segment_distance(mesh.nodes[n], pa, pb)))
        .fold((a, 0.0), |worst, c| if c.1 > worst.1 { c } else { worst });
    if distance > tolerance {
        return Err(MeshBodyError::CurvedHinge {
            key,
            group: name.to_string(),
            node,
            distance,
            tolerance,
        });
    }
    if let Some(node) = mesh
        .nodes_on_segment(pa, pb, tolerance)
        .into_iter()
        .find(|n| !nodes.contains(n))
    {
        return Err(MeshBodyError::HingeGap {
            key,
            group: name.to_string(),
            node,
        });
    }
    Ok(HingeLine {
        name: name.to_string(),
        a: pa,
        b: pb,
    })
}

/// The two nodes of `nodes` farthest apart, the one listed first first (a hinge group is a
/// few dozen nodes, so the quadratic search is cheap).
fn end_nodes(mesh: &Mesh, nodes: &[usize]) -> (usize, usize) {
    let mut best = (nodes[0], nodes[0], 0.0);
    for (k, &p) in nodes.iter().enumerate() {
        for &q in &nodes[k + 1..] {
            let d = (mesh.nodes[q] - mesh.nodes[p]).norm();
            if d > best.2 {
                best = (p, q, d);
            }
        }
    }
    (best.0, best.1)
}

/// Distance (mm) from `p` to the segment from `a` to `b` (a ≠ b).
fn segment_distance(p: Vector3<f64>, a: Vector3<f64>, b: Vector3<f64>) -> f64 {
    let d = b - a;
    let s = ((p - a).dot(&d) / d.norm_squared()).clamp(0.0, 1.0);
    (p - (a + d * s)).norm()
}

/// The node nearest to `p` (the first of equals).
fn nearest_node(mesh: &Mesh, p: Vector3<f64>) -> usize {
    let dist = |n: usize| (mesh.nodes[n] - p).norm_squared();
    (0..mesh.nodes.len()).fold(0, |best, n| if dist(n) < dist(best) { n } else { best })
}

#[cfg(test)]
mod tests {
    use super::*;

    const TOML: &str = r#"
        file = "meshes/paper-swimmer.msh"
        thickness = 0.1
        hinges = ["hinge-plus", "hinge-minus"]
        tracked_point = [0.0, 0.0, 0.0]
        body_length = 22.0

        [[magnetic]]
        group = "magnetic-plus"
        m0 = [0.0, 2.0, 0.0]
    "#;

    #[test]
    fn spec_reads_from_toml_with_defaults() {
        let spec: MeshBodySpec = toml::from_str(TOML).unwrap();
        assert_eq!(spec.file, PathBuf::from("meshes/paper-swimmer.msh"));
        assert_eq!(spec.magnetic[0].m0, [0.0, 2.0, 0.0]);
        assert!(spec.clamped.is_empty());
        spec.validate().unwrap();
        assert_eq!(
            spec.mesh_path(Path::new("/presets")),
            PathBuf::from("/presets/meshes/paper-swimmer.msh")
        );
        let e = toml::from_str::<MeshBodySpec>(&format!("{TOML}\nhinge = 1")).unwrap_err();
        assert!(e.to_string().contains("hinge"), "{e}");
    }

    /// The swimmer scene will hold the body as `[body] kind = "gmsh"`: an internally tagged
    /// enum must accept the struct's fields next to the tag.
    #[test]
    fn spec_fits_under_a_kind_tag() {
        #[derive(Deserialize)]
        #[serde(tag = "kind", rename_all = "kebab-case")]
        enum Body {
            Gmsh(MeshBodySpec),
        }
        let text = format!("kind = \"gmsh\"\n{TOML}");
        let Body::Gmsh(spec) = toml::from_str(&text).unwrap();
        assert_eq!(spec.hinges.len(), 2);
    }

    #[test]
    fn values_are_checked_with_the_key_named() {
        let spec: MeshBodySpec = toml::from_str(TOML).unwrap();
        let cases: Vec<(MeshBodySpec, &str)> = vec![
            (
                MeshBodySpec {
                    thickness: -0.1,
                    ..spec.clone()
                },
                "body.thickness",
            ),
            (
                MeshBodySpec {
                    body_length: Some(0.0),
                    ..spec.clone()
                },
                "body.body_length",
            ),
            (
                MeshBodySpec {
                    tracked_point: [f64::NAN, 0.0, 0.0],
                    ..spec.clone()
                },
                "body.tracked_point",
            ),
            (
                MeshBodySpec {
                    magnetic: vec![MagnetSpec {
                        group: "g".into(),
                        m0: [0.0; 3],
                    }],
                    ..spec.clone()
                },
                "body.magnetic.0.m0",
            ),
            (
                MeshBodySpec {
                    hinges: vec!["h".into(), "h".into()],
                    ..spec.clone()
                },
                "body.hinges.1",
            ),
        ];
        for (bad, key) in cases {
            let e = bad.validate().unwrap_err();
            let msg = e.to_string();
            assert!(msg.starts_with(&format!("'{key}'")), "{msg}");
            assert!(
                field_doc(MESH_BODY_FIELDS, key).is_some(),
                "{key} is documented"
            );
        }
    }
}
