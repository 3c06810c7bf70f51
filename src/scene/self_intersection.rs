//! Watching a run for self-intersection: the shell has no contact model, so when its parts
//! pass through each other (the arms folding onto each other, an arm through the middle
//! piece) the solve goes on unaware and its results stop being physical from then on. A
//! [`Monitor`] tests every converged step's deformed mid-surface
//! ([`crate::mesh::intersection`]) and keeps a [`SelfIntersection`] record for the run's
//! summary; it never stops the run.

use crate::mesh::intersection::self_intersections;
use crate::mesh::Mesh;
use nalgebra::Vector3;
use std::time::Instant;

/// When and where a run's mid-surface passed through itself (times in s).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct SelfIntersection {
    /// The first step end (s) at which two parts of the mid-surface intersect.
    pub first_time_s: f64,
    /// The last step end (s) at which they did.
    pub last_time_s: f64,
    /// How many step ends self-intersect.
    pub steps: usize,
    /// Intersecting triangle pairs at the first time, and the most at any step.
    pub first_pairs: usize,
    pub max_pairs: usize,
    /// One intersecting pair at the first time: triangle indices of the body mesh (as in the
    /// VTK frames), and the mesh region (part) holding each, e.g. `arm-plus` and `middle`.
    /// A pair from two different parts is preferred.
    pub example_triangles: [usize; 2],
    pub example_parts: [String; 2],
}

impl SelfIntersection {
    /// The one-line warning of the CLI and the explorer.
    pub fn warning(&self) -> String {
        format!(
            "parts of the swimmer pass through each other from t = {:.4} s to t = {:.4} s \
             ({} steps; first: triangles {} ({}) and {} ({})); there is no contact model, \
             results after t = {:.4} s are not physical",
            self.first_time_s,
            self.last_time_s,
            self.steps,
            self.example_triangles[0],
            self.example_parts[0],
            self.example_triangles[1],
            self.example_parts[1],
            self.first_time_s,
        )
    }
}

/// Tests each step's shape and keeps the record.
#[derive(Clone, Debug)]
pub struct Monitor {
    triangles: Vec<[usize; 3]>,
    /// The part name of each triangle.
    parts: Vec<String>,
    record: Option<SelfIntersection>,
    /// Wall time spent in the tests (s).
    cost_s: f64,
}

impl Monitor {
    /// A monitor of `mesh`'s triangles; its triangle sets name the parts.
    pub fn new(mesh: &Mesh) -> Monitor {
        Monitor {
            triangles: mesh.triangles.clone(),
            parts: part_names(mesh),
            record: None,
            cost_s: 0.0,
        }
    }

    /// Continues from a record of earlier steps (a run resumed from a checkpoint).
    pub fn resume(&mut self, record: Option<SelfIntersection>, cost_s: f64) {
        self.record = record;
        self.cost_s = cost_s;
    }

    /// Tests the shape `nodes` (mm) at the end of the step ending at `time` (s); returns the
    /// number of intersecting triangle pairs.
    pub fn observe(&mut self, time: f64, nodes: &[Vector3<f64>]) -> usize {
        let start = Instant::now();
        let pairs = self_intersections(nodes, &self.triangles);
        self.cost_s += start.elapsed().as_secs_f64();
        if pairs.is_empty() {
            return 0;
        }
        match &mut self.record {
            Some(r) => {
                r.last_time_s = time;
                r.steps += 1;
                r.max_pairs = r.max_pairs.max(pairs.len());
            }
            None => self.record = Some(self.first_record(time, &pairs)),
        }
        pairs.len()
    }

    fn first_record(&self, time: f64, pairs: &[[usize; 2]]) -> SelfIntersection {
        let part = |e: usize| self.parts.get(e).cloned().unwrap_or_default();
        let example = pairs
            .iter()
            .find(|[i, j]| part(*i) != part(*j))
            .unwrap_or(&pairs[0]);
        SelfIntersection {
            first_time_s: time,
            last_time_s: time,
            steps: 1,
            first_pairs: pairs.len(),
            max_pairs: pairs.len(),
            example_triangles: *example,
            example_parts: example.map(part),
        }
    }

    /// The record so far (`None`: no step has self-intersected).
    pub fn record(&self) -> Option<&SelfIntersection> {
        self.record.as_ref()
    }

    /// Wall time spent testing (s).
    pub fn cost_s(&self) -> f64 {
        self.cost_s
    }
}

/// Each triangle's part: the largest triangle set holding it that is not the whole mesh
/// (`arm-plus` rather than `magnetic-plus`), `"body"` when no set does.
fn part_names(mesh: &Mesh) -> Vec<String> {
    let n = mesh.triangles.len();
    let mut best: Vec<Option<(usize, &str)>> = vec![None; n];
    for (name, set) in &mesh.triangle_sets {
        if set.len() >= n {
            continue;
        }
        for &e in set {
            if let Some(slot) = best.get_mut(e) {
                if slot.is_none_or(|(len, _)| set.len() > len) {
                    *slot = Some((set.len(), name));
                }
            }
        }
    }
    best.into_iter()
        .map(|b| b.map_or_else(|| "body".to_string(), |(_, name)| name.to_string()))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::SwimmerGeometry;

    /// Table 1's swimmer with each arm's nodes (y beyond the hinge) rotated about its hinge
    /// line (y = ±B/2, along x) by `angle` towards −z: both arms fold down, and past π/2
    /// they lean towards each other.
    fn folded_swimmer(angle: f64) -> Mesh {
        let geometry = SwimmerGeometry::default();
        let mut mesh = geometry.build().unwrap().mesh;
        geometry.fold_arms(&mut mesh, angle);
        mesh
    }

    #[test]
    fn the_flat_and_the_folded_swimmer_do_not_self_intersect() {
        assert!(folded_swimmer(0.0).self_intersections().is_empty());
        // folded to π/2 the arms hang parallel, B = 2 mm apart
        assert!(folded_swimmer(std::f64::consts::FRAC_PI_2)
            .self_intersections()
            .is_empty());
    }

    #[test]
    fn arms_folded_through_each_other_are_detected_with_their_parts() {
        // folded by θ with cos θ = −4/9 (116°) each arm leans inward; the roots are B = 2 mm
        // apart, so the arms cross on y = 0 at s = (B/2) / (−cos θ) = 2.25 mm along each,
        // within L = 10 (and off the 0.5 mm grid lines, where the crossing would be an exact
        // edge-on-edge touch)
        let mesh = folded_swimmer((-4.0_f64 / 9.0).acos());
        let mut monitor = Monitor::new(&mesh);
        let flat = folded_swimmer(0.0);
        assert_eq!(monitor.observe(0.1, &flat.nodes), 0);
        assert!(monitor.record().is_none());
        let n = monitor.observe(0.2, &mesh.nodes);
        assert!(n > 0);
        monitor.observe(0.3, &flat.nodes);
        monitor.observe(0.4, &mesh.nodes);
        let r = monitor.record().unwrap();
        assert_eq!((r.first_time_s, r.last_time_s, r.steps), (0.2, 0.4, 2));
        assert_eq!((r.first_pairs, r.max_pairs), (n, n));
        let mut parts = r.example_parts.clone();
        parts.sort();
        assert_eq!(parts, ["arm-minus", "arm-plus"]);
        // every pair is one triangle from each arm, where the arms cross: 2.25 mm along each
        // arm, at the flat |y| = B/2 + 2.25 = 3.25
        let pairs = mesh.self_intersections();
        assert_eq!(pairs.len(), n);
        for [i, j] in pairs {
            assert!(
                flat.triangle_set("arm-plus").unwrap().contains(&i.min(j))
                    != flat.triangle_set("arm-plus").unwrap().contains(&i.max(j))
            );
            for e in [i, j] {
                let y: Vec<f64> = flat.triangles[e]
                    .iter()
                    .map(|&k| flat.nodes[k].y.abs())
                    .collect();
                let (lo, hi) = (
                    y.iter().cloned().fold(f64::MAX, f64::min),
                    y.iter().cloned().fold(0.0, f64::max),
                );
                assert!(lo < 3.25 && hi > 3.25, "triangle {e}: |y| in [{lo}, {hi}]");
            }
        }
        assert!(r.warning().contains("from t = 0.2000 s"));
    }

    #[test]
    fn parts_are_the_largest_proper_region() {
        let mesh = SwimmerGeometry::default().build().unwrap().mesh;
        let parts = part_names(&mesh);
        for e in mesh.triangle_set("magnetic-plus").unwrap() {
            assert_eq!(parts[*e], "arm-plus");
        }
        for e in mesh.triangle_set("middle").unwrap() {
            assert_eq!(parts[*e], "middle");
        }
    }
}
