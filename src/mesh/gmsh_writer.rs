//! Writer for Gmsh MSH 4.1 ASCII files, the inverse of the reader in `gmsh`.
//!
//! What is written:
//! * every node, tagged `index + 1`, in one block (coordinates in mm, shortest round-trip
//!   form, so they read back bit for bit);
//! * every triangle, tagged `index + 1`, in mesh order. Triangles with the same set
//!   memberships share one surface entity whose physical tags are those sets; consecutive
//!   triangles of one entity form one element block, so the file order is the mesh order;
//! * every triangle set as a named physical surface, every edge set as a named physical line
//!   on a curve entity of its own (its edges in set order and orientation; an edge in two
//!   sets is written once per set).
//!
//! * every node set without an edge set of the same name (a single loaded or supported
//!   point, say) as a named physical point: one point entity and one point element per node,
//!   in set order.
//!
//! Other node sets are not written: the reader rebuilds the node set of each physical line.
//! `Mesh::from_gmsh_str(&mesh.write_gmsh_str(), …)` therefore gives back the same mesh
//! exactly when every node is used by a triangle, every triangle set is sorted, duplicate-free
//! and non-empty, every edge set is non-empty, every node set is the first-appearance order
//! of the edge set of the same name (as [`Mesh::add_polyline_set`] makes them), and no set
//! name holds a `"` or a line break.

use super::{Mesh, MeshError};
use nalgebra::Vector3;
use std::collections::HashMap;
use std::fmt::Write;
use std::path::Path;

impl Mesh {
    /// The mesh as MSH 4.1 ASCII text (see the module notes for what round-trips).
    pub fn write_gmsh_str(&self) -> String {
        let mut out = String::new();
        // fmt::Write for String never fails
        self.write_gmsh_to(&mut out)
            .expect("writing into a String cannot fail");
        out
    }

    /// Writes the mesh to `path` as MSH 4.1 ASCII.
    pub fn write_gmsh(&self, path: &Path) -> Result<(), MeshError> {
        std::fs::write(path, self.write_gmsh_str()).map_err(|error| MeshError::Io {
            file: path.display().to_string(),
            error,
        })
    }

    fn write_gmsh_to(&self, out: &mut String) -> std::fmt::Result {
        let surfaces = SurfaceEntities::of(self);
        writeln!(out, "$MeshFormat\n4.1 0 8\n$EndMeshFormat")?;
        self.write_physical_names(out)?;
        self.write_entities(out, &surfaces)?;
        self.write_nodes(out)?;
        self.write_elements(out, &surfaces)
    }

    /// The node sets written as physical points: those without an edge set of their name.
    fn point_sets(&self) -> Vec<(&String, &Vec<usize>)> {
        self.node_sets
            .iter()
            .filter(|(name, _)| !self.edge_sets.contains_key(*name))
            .collect()
    }

    /// Physical surfaces are tagged 1, 2, … in name order, physical lines and points likewise.
    fn write_physical_names(&self, out: &mut String) -> std::fmt::Result {
        let points = self.point_sets();
        let count = self.triangle_sets.len() + self.edge_sets.len() + points.len();
        writeln!(out, "$PhysicalNames\n{count}")?;
        for (tag, (name, _)) in points.iter().enumerate() {
            writeln!(out, "0 {} \"{name}\"", tag + 1)?;
        }
        for (tag, name) in self.triangle_sets.keys().enumerate() {
            writeln!(out, "2 {} \"{name}\"", tag + 1)?;
        }
        for (tag, name) in self.edge_sets.keys().enumerate() {
            writeln!(out, "1 {} \"{name}\"", tag + 1)?;
        }
        writeln!(out, "$EndPhysicalNames")
    }

    fn write_entities(&self, out: &mut String, surfaces: &SurfaceEntities) -> std::fmt::Result {
        let (nc, ns) = (self.edge_sets.len(), surfaces.physical.len());
        let points = self.point_sets();
        let np: usize = points.iter().map(|(_, nodes)| nodes.len()).sum();
        writeln!(out, "$Entities\n{np} {nc} {ns} 0")?;
        let mut entity = 0;
        for (tag, (_, nodes)) in points.iter().enumerate() {
            for &n in nodes.iter() {
                entity += 1;
                let p = self.nodes.get(n).copied().unwrap_or_else(Vector3::zeros);
                writeln!(out, "{entity} {:?} {:?} {:?} 1 {}", p.x, p.y, p.z, tag + 1)?;
            }
        }
        for (tag, edges) in self.edge_sets.values().enumerate() {
            let bbox = self.bounding_box(edges.iter().flatten().copied());
            writeln!(out, "{} {bbox} 1 {} 0", tag + 1, tag + 1)?;
        }
        for (k, physical) in surfaces.physical.iter().enumerate() {
            let nodes = surfaces.triangles_of(k).flat_map(|e| self.triangles[e]);
            let bbox = self.bounding_box(nodes);
            let tags: String = physical.iter().map(|p| format!(" {p}")).collect();
            writeln!(out, "{} {bbox} {}{tags} 0", k + 1, physical.len())?;
        }
        writeln!(out, "$EndEntities")
    }

    /// All nodes in one block on surface entity 1 (Gmsh wants an entity for every node
    /// block; the reader does not use it).
    fn write_nodes(&self, out: &mut String) -> std::fmt::Result {
        let n = self.nodes.len();
        writeln!(out, "$Nodes\n1 {n} 1 {n}\n2 1 0 {n}")?;
        for tag in 1..=n {
            writeln!(out, "{tag}")?;
        }
        for p in &self.nodes {
            writeln!(out, "{:?} {:?} {:?}", p.x, p.y, p.z)?;
        }
        writeln!(out, "$EndNodes")
    }

    fn write_elements(&self, out: &mut String, surfaces: &SurfaceEntities) -> std::fmt::Result {
        let runs = surfaces.runs();
        let lines: usize = self.edge_sets.values().map(Vec::len).sum();
        let points = self.point_sets();
        let np: usize = points.iter().map(|(_, nodes)| nodes.len()).sum();
        let total = self.triangles.len() + lines + np;
        let blocks = runs.len() + self.edge_sets.len() + np;
        writeln!(out, "$Elements\n{blocks} {total} 1 {total}")?;
        for (entity, range) in runs {
            writeln!(out, "2 {} 2 {}", entity + 1, range.len())?;
            for e in range {
                let [a, b, c] = self.triangles[e];
                writeln!(out, "{} {} {} {}", e + 1, a + 1, b + 1, c + 1)?;
            }
        }
        let mut tag = self.triangles.len();
        for (curve, edges) in self.edge_sets.values().enumerate() {
            writeln!(out, "1 {} 1 {}", curve + 1, edges.len())?;
            for [a, b] in edges {
                tag += 1;
                writeln!(out, "{tag} {} {}", a + 1, b + 1)?;
            }
        }
        let mut entity = 0;
        for (_, nodes) in &points {
            for &n in nodes.iter() {
                entity += 1;
                tag += 1;
                writeln!(out, "0 {entity} 15 1\n{tag} {}", n + 1)?;
            }
        }
        writeln!(out, "$EndElements")
    }

    /// `minX minY minZ maxX maxY maxZ` of the given nodes (zeros when there are none).
    fn bounding_box(&self, nodes: impl Iterator<Item = usize>) -> String {
        let mut lo = Vector3::repeat(f64::INFINITY);
        let mut hi = Vector3::repeat(f64::NEG_INFINITY);
        for n in nodes {
            lo = lo.inf(&self.nodes[n]);
            hi = hi.sup(&self.nodes[n]);
        }
        if lo.x > hi.x {
            (lo, hi) = (Vector3::zeros(), Vector3::zeros());
        }
        format!(
            "{:?} {:?} {:?} {:?} {:?} {:?}",
            lo.x, lo.y, lo.z, hi.x, hi.y, hi.z
        )
    }
}

/// The surface entities of a mesh: one per distinct list of triangle-set memberships.
struct SurfaceEntities {
    /// Physical tags of each entity (sorted), in order of first use.
    physical: Vec<Vec<usize>>,
    /// Entity index of each triangle.
    entity: Vec<usize>,
}

impl SurfaceEntities {
    fn of(mesh: &Mesh) -> Self {
        let mut member: Vec<Vec<usize>> = vec![Vec::new(); mesh.triangles.len()];
        for (tag, set) in mesh.triangle_sets.values().enumerate() {
            for &e in set {
                // an out-of-range index cannot be written; Mesh::check reports it
                if let Some(m) = member.get_mut(e) {
                    if m.last() != Some(&(tag + 1)) {
                        m.push(tag + 1);
                    }
                }
            }
        }
        let mut physical = Vec::new();
        let mut index: HashMap<Vec<usize>, usize> = HashMap::new();
        let entity = member
            .into_iter()
            .map(|tags| {
                *index.entry(tags).or_insert_with_key(|tags| {
                    physical.push(tags.clone());
                    physical.len() - 1
                })
            })
            .collect();
        SurfaceEntities { physical, entity }
    }

    fn triangles_of(&self, k: usize) -> impl Iterator<Item = usize> + '_ {
        (0..self.entity.len()).filter(move |&e| self.entity[e] == k)
    }

    /// Maximal runs of consecutive triangles on one entity: (entity, triangle range).
    fn runs(&self) -> Vec<(usize, std::ops::Range<usize>)> {
        let mut runs: Vec<(usize, std::ops::Range<usize>)> = Vec::new();
        for (e, &k) in self.entity.iter().enumerate() {
            match runs.last_mut() {
                Some((last, range)) if *last == k => range.end = e + 1,
                _ => runs.push((k, e..e + 1)),
            }
        }
        runs
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::{Diagonal, SwimmerGeometry};

    fn round_trip(m: &Mesh) -> Mesh {
        Mesh::from_gmsh_str(&m.write_gmsh_str(), "written.msh").unwrap()
    }

    fn assert_same(a: &Mesh, b: &Mesh) {
        // bit-for-bit coordinates: the writer uses the shortest round-trip form
        assert_eq!(a.nodes, b.nodes);
        assert_eq!(a.triangles, b.triangles);
        assert_eq!(a.triangle_sets, b.triangle_sets);
        assert_eq!(a.edge_sets, b.edge_sets);
        assert_eq!(a.node_sets, b.node_sets);
    }

    #[test]
    fn rectangle_with_overlapping_sets_round_trips() {
        let mut m = Mesh::rectangle(-1.0, 0.5, 3.0, 1.0 / 3.0, 4, 3, Diagonal::Alternate);
        let n = m.triangles.len();
        m.triangle_sets.insert("all".into(), (0..n).collect());
        m.triangle_sets
            .insert("odd".into(), (0..n).filter(|e| e % 2 == 1).collect());
        m.triangle_sets.insert("first".into(), vec![0, 1, 2]);
        // a polyline against the grain, sharing edges with "left"
        let down: Vec<usize> = m.node_set("left").unwrap().iter().rev().copied().collect();
        m.add_polyline_set("left-down", down);
        let back = round_trip(&m);
        back.check().unwrap();
        assert_same(&m, &back);
    }

    /// Single-node sets go out as physical points and come back as the same node sets.
    #[test]
    fn point_sets_round_trip() {
        let mut m = Mesh::cylinder_patch(2.0, 1.0, 3.0, 4, 3, Diagonal::Right);
        m.node_sets.insert("two-points".into(), vec![5, 2]);
        assert_eq!(m.node_sets["corner-end"].len(), 1);
        let back = round_trip(&m);
        back.check().unwrap();
        assert_same(&m, &back);
    }

    #[test]
    fn paper_swimmer_round_trips() {
        let m = SwimmerGeometry::paper_mesh().build().unwrap().mesh;
        assert!(m.edge_sets.contains_key("hinge-plus"));
        assert_same(&m, &round_trip(&m));
    }

    #[test]
    fn awkward_coordinates_and_no_sets_round_trip() {
        let mut m = Mesh::rectangle(0.0, 0.0, 1.0, 1.0, 1, 1, Diagonal::Right);
        m.node_sets.clear();
        m.edge_sets.clear();
        m.nodes[0] = Vector3::new(1e-300, -0.0, 1.0 / 3.0);
        m.nodes[3].z = 1e17 + 2.0;
        let back = round_trip(&m);
        assert_same(&m, &back);
        assert!(back.nodes[0].y.is_sign_negative());
    }
}
