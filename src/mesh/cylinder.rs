//! A patch of a circular cylinder, the mesh of the classic cylinder benchmarks (the pinched
//! cylinder's octant, MacNeal & Harder 1985).

use super::{Diagonal, Mesh};
use nalgebra::Vector3;

impl Mesh {
    /// The patch `x = R cos θ, y = R sin θ, z` for θ ∈ [0, `angle`] (rad) and z ∈ [0, `length`]
    /// (mm), `n_around × n_along` cells from [`Mesh::rectangle`] mapped onto it (the
    /// rectangle's x becomes the arc length R θ, its y the axial z), normal pointing outward.
    ///
    /// Sets, as the rectangle's and named after where they lie: `start` (θ = 0), `end`
    /// (θ = angle), `bottom` (z = 0), `top` (z = length), and the single-node sets
    /// `corner-start` (θ = 0, z = 0), `corner-end` (θ = angle, z = 0), `corner-start-top`
    /// (θ = 0, z = length) and `corner-end-top` (θ = angle, z = length).
    pub fn cylinder_patch(
        radius: f64,
        angle: f64,
        length: f64,
        n_around: usize,
        n_along: usize,
        diagonal: Diagonal,
    ) -> Mesh {
        let arc = radius * angle;
        let mut mesh = Mesh::rectangle(0.0, 0.0, arc, length, n_around, n_along, diagonal);
        for p in &mut mesh.nodes {
            let theta = p.x / radius;
            *p = Vector3::new(radius * theta.cos(), radius * theta.sin(), p.y);
        }
        // the rectangle's normal x̂ × ŷ maps to θ̂ × ẑ = r̂: the corners' order, kept, points
        // every normal outward
        let rename = |mesh: &mut Mesh, from: &str, to: &str| {
            let nodes = mesh.node_sets.remove(from).unwrap_or_default();
            mesh.edge_sets.remove(from);
            mesh.add_polyline_set(to, nodes);
        };
        rename(&mut mesh, "left", "start");
        rename(&mut mesh, "right", "end");
        // the polylines run from z = 0 to z = length
        for side in ["start", "end"] {
            let line = &mesh.node_sets[side];
            let (first, last) = (line[0], line[line.len() - 1]);
            mesh.node_sets.insert(format!("corner-{side}"), vec![first]);
            mesh.node_sets
                .insert(format!("corner-{side}-top"), vec![last]);
        }
        mesh
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_patch_lies_on_the_cylinder_with_outward_normals() {
        let m = Mesh::cylinder_patch(3.0, std::f64::consts::FRAC_PI_2, 5.0, 6, 4, Diagonal::Right);
        assert_eq!(m.triangles.len(), 48);
        for p in &m.nodes {
            assert!(((p.x * p.x + p.y * p.y).sqrt() - 3.0).abs() < 1e-12);
        }
        for e in 0..m.triangles.len() {
            let c: Vector3<f64> = m.triangles[e]
                .iter()
                .map(|&k| m.nodes[k])
                .sum::<Vector3<f64>>()
                / 3.0;
            let radial = Vector3::new(c.x, c.y, 0.0);
            assert!(m.triangle_normal(e).dot(&radial) > 0.0);
        }
        assert_eq!(
            m.nodes[m.node_sets["corner-end"][0]],
            Vector3::new(3.0 * (std::f64::consts::FRAC_PI_2).cos(), 3.0, 0.0)
        );
        assert_eq!(
            m.nodes[m.node_sets["corner-start-top"][0]],
            Vector3::new(3.0, 0.0, 5.0)
        );
        let end_top = m.nodes[m.node_sets["corner-end-top"][0]];
        assert!((end_top - Vector3::new(0.0, 3.0, 5.0)).norm() < 1e-12);
        assert!(m.edge_sets.contains_key("start") && m.edge_sets.contains_key("top"));
    }
}
