//! Self-intersection of a (deformed) triangle surface: the pairs of triangles that share no
//! node and pass through each other.
//!
//! There is no contact model, so a shell whose parts fold through one another goes on being
//! solved as if nothing happened; this module only finds where that happens, so that a run can
//! warn about it.
//!
//! * **What counts.** Two triangles intersect when they share more than a touching point: in
//!   general position, when each has corners strictly on both sides of the other's plane and
//!   the segments along which they cut each other's plane overlap by more than a tolerance; in one plane, when an edge of one properly crosses an
//!   edge of the other or a vertex or the centroid of one lies strictly inside the other.
//!   Touching (at a vertex, along an edge, or within the tolerance) does not count: a shell
//!   that really passes through itself does so by a finite amount within a step or two.
//! * **Adjacency.** Triangles sharing a node (edge or vertex neighbours) touch by
//!   construction and are never tested: they cannot pass through each other without
//!   inverting an element, which the shell model's element checks see instead.
//! * **Tolerance.** 1e-9 of the longer of the two triangles' longest edges (mm), so the test
//!   does not depend on the mesh's units or size.
//! * **Degenerate triangles** (area below 1e-12 of the longest edge squared, e.g. slivers
//!   collapsed to a segment) are tested as their longest edge, the segment covering all three
//!   corners; two degenerate triangles never count (they enclose no area to pass through).
//!   Triangles with a non-finite corner or a node index out of range are skipped. Nothing here
//!   panics or produces NaN.
//! * **Broad phase.** Axis-aligned boxes on a uniform grid whose cell sides are about the mean
//!   box side along each axis (elongated cells, e.g. a swimmer arm's 0.22 × 0.067 mm ones,
//!   would crowd a cube cell of the longest side); a pair is tested only in the cell that
//!   holds the lower corner of its boxes' overlap, so each candidate pair is tested once.

use nalgebra::Vector3;

/// Relative tolerance of the narrow phase (of the triangles' longest edge).
const REL_TOL: f64 = 1e-9;
/// Area below this fraction of the longest edge squared marks a degenerate triangle (the same
/// bound as [`super::Mesh::check`]).
const DEGENERATE_AREA: f64 = 1e-12;
/// The largest grid cell index along an axis (21 bits, three of which pack into a u64).
const CELL_MAX: u64 = (1 << 21) - 1;

type Tri = [Vector3<f64>; 3];

/// The pairs `[i, j]` (i < j, sorted) of triangles of `triangles` over `nodes` (mm) that share
/// no node and intersect (see the module docs for what counts).
pub fn self_intersections(nodes: &[Vector3<f64>], triangles: &[[usize; 3]]) -> Vec<[usize; 2]> {
    let boxes: Vec<Option<Aabb>> = triangles
        .iter()
        .map(|t| corners(nodes, t).map(|c| Aabb::of(&c)))
        .collect();
    let mut pairs = Vec::new();
    for_candidate_pairs(&boxes, |i, j| {
        if share_node(&triangles[i], &triangles[j]) {
            return;
        }
        // both boxes exist, so both triangles' corners do
        if let (Some(a), Some(b)) = (corners(nodes, &triangles[i]), corners(nodes, &triangles[j])) {
            if triangles_intersect(&a, &b) {
                pairs.push([i.min(j), i.max(j)]);
            }
        }
    });
    pairs.sort_unstable();
    pairs
}

/// The corner positions of triangle `t`, `None` when a node index is out of range or a
/// coordinate is not finite.
fn corners(nodes: &[Vector3<f64>], t: &[usize; 3]) -> Option<Tri> {
    let p = |k: usize| {
        nodes
            .get(t[k])
            .copied()
            .filter(|v| v.iter().all(|c| c.is_finite()))
    };
    Some([p(0)?, p(1)?, p(2)?])
}

fn share_node(a: &[usize; 3], b: &[usize; 3]) -> bool {
    a.iter().any(|n| b.contains(n))
}

/// An axis-aligned bounding box (mm).
#[derive(Clone, Copy, Debug)]
struct Aabb {
    lo: Vector3<f64>,
    hi: Vector3<f64>,
}

impl Aabb {
    fn of(t: &Tri) -> Aabb {
        Aabb {
            lo: t[0].inf(&t[1]).inf(&t[2]),
            hi: t[0].sup(&t[1]).sup(&t[2]),
        }
    }

    fn overlaps(&self, o: &Aabb) -> bool {
        (0..3).all(|k| self.lo[k] <= o.hi[k] && o.lo[k] <= self.hi[k])
    }
}

/// The grid's origin (the boxes' lower corner) and cell sides (mm): along each axis the mean
/// box side, but at least a quarter of the largest box side along it (so that a box touches at
/// most 5 cells per axis) and of the largest along any (so that a flat mesh has one layer).
/// `None` when every box is a point or a side is not finite.
fn grid(boxes: &[Option<Aabb>]) -> Option<(Vector3<f64>, Vector3<f64>)> {
    let mut lo = Vector3::repeat(f64::INFINITY);
    let (mut sum, mut max, mut n) = (Vector3::zeros(), Vector3::zeros(), 0.0);
    for b in boxes.iter().flatten() {
        lo = lo.inf(&b.lo);
        let side = b.hi - b.lo;
        sum += side;
        max = max.sup(&side);
        n += 1.0;
    }
    let floor = max.max() / 4.0;
    if !(floor > 0.0 && floor.is_finite()) {
        return None;
    }
    let cell = (sum / n).zip_map(&max, |mean, m| mean.max(m / 4.0).max(floor));
    Some((lo, cell))
}

/// Calls `test(i, j)` once for every pair of boxes that overlap (i ≠ j; `None` boxes are
/// skipped).
fn for_candidate_pairs(boxes: &[Option<Aabb>], mut test: impl FnMut(usize, usize)) {
    let Some((lo, cell)) = grid(boxes) else {
        // every triangle is a point (or all coincide): nothing has area to pass through
        return;
    };
    let index = |p: &Vector3<f64>| -> [u64; 3] {
        // floor of a finite, non-negative ratio, clamped to 21 bits so that a cell packs into
        // one u64; clamping only merges far cells, which stays correct (a coarser bucket)
        let k = |d: usize| (((p[d] - lo[d]) / cell[d]).floor() as u64).min(CELL_MAX);
        [k(0), k(1), k(2)]
    };
    let pack = |c: [u64; 3]| (c[0] << 42) | (c[1] << 21) | c[2];
    // each box's lowest cell; floor being monotone, the cell of a pair's overlap's lower
    // corner is the larger of the two lowest cells along each axis
    let low: Vec<[u64; 3]> = boxes
        .iter()
        .map(|b| b.map_or([0; 3], |b| index(&b.lo)))
        .collect();
    let mut entries: Vec<(u64, usize)> = Vec::with_capacity(8 * boxes.len());
    for (t, b) in boxes.iter().enumerate() {
        let Some(b) = b else { continue };
        let (l, h) = (low[t], index(&b.hi));
        for x in l[0]..=h[0] {
            for y in l[1]..=h[1] {
                for z in l[2]..=h[2] {
                    entries.push((pack([x, y, z]), t));
                }
            }
        }
    }
    entries.sort_unstable();
    for group in entries.chunk_by(|a, b| a.0 == b.0) {
        let key = group[0].0;
        for (k, &(_, i)) in group.iter().enumerate() {
            for &(_, j) in &group[k + 1..] {
                let (Some(a), Some(b)) = (boxes[i], boxes[j]) else {
                    continue;
                };
                // test the pair only in the cell of its overlap's lower corner
                let corner = [0, 1, 2].map(|d| low[i][d].max(low[j][d]));
                if pack(corner) == key && a.overlaps(&b) {
                    test(i, j);
                }
            }
        }
    }
}

/// Whether two triangles (corner positions, mm) intersect in more than a touching point (see
/// the module docs). Adjacency is the caller's business: triangles sharing a corner touch.
pub fn triangles_intersect(a: &Tri, b: &Tri) -> bool {
    let tol = REL_TOL * longest_edge(a).max(longest_edge(b));
    if !(tol > 0.0 && tol.is_finite()) {
        return false;
    }
    match (degenerate_segment(a), degenerate_segment(b)) {
        (None, None) => proper_triangles_intersect(a, b, tol),
        (Some(s), None) => segment_crosses_triangle(&s, b, tol),
        (None, Some(s)) => segment_crosses_triangle(&s, a, tol),
        (Some(_), Some(_)) => false,
    }
}

fn longest_edge(t: &Tri) -> f64 {
    (0..3)
        .map(|k| (t[(k + 1) % 3] - t[k]).norm())
        .fold(0.0, f64::max)
}

/// For a degenerate triangle, the segment between its two farthest corners (which holds the
/// third); `None` for a proper one.
fn degenerate_segment(t: &Tri) -> Option<[Vector3<f64>; 2]> {
    let area2 = (t[1] - t[0]).cross(&(t[2] - t[0])).norm();
    let l = longest_edge(t);
    if area2 > 2.0 * DEGENERATE_AREA * l * l {
        return None;
    }
    (0..3)
        .map(|k| [t[k], t[(k + 1) % 3]])
        .max_by(|p, q| (p[1] - p[0]).norm().total_cmp(&(q[1] - q[0]).norm()))
}

/// Signed distances (mm) of `p`'s corners from the plane of `q`, those within `tol` set to
/// exactly 0 (the corner lies in the plane).
fn plane_distances(p: &Tri, q: &Tri, tol: f64) -> [f64; 3] {
    let n = (q[1] - q[0]).cross(&(q[2] - q[0])).normalize();
    p.map(|v| {
        let d = n.dot(&(v - q[0]));
        if d.abs() <= tol {
            0.0
        } else {
            d
        }
    })
}

/// Whether some corner lies strictly on each side of the plane: otherwise the triangle lies
/// in a closed half-space of the other's plane and can at most touch it.
fn both_sides(d: &[f64; 3]) -> bool {
    d.iter().any(|&x| x > 0.0) && d.iter().any(|&x| x < 0.0)
}

/// Möller's test for two non-degenerate triangles: each must have corners strictly on both
/// sides of the other's plane, and the two cuts (intervals on the planes' common line) must
/// overlap by more than `tol`. Triangles in one plane go to [`coplanar_overlap`].
fn proper_triangles_intersect(a: &Tri, b: &Tri, tol: f64) -> bool {
    let da = plane_distances(a, b, tol);
    let db = plane_distances(b, a, tol);
    let na = (a[1] - a[0]).cross(&(a[2] - a[0]));
    let nb = (b[1] - b[0]).cross(&(b[2] - b[0]));
    let line = na.cross(&nb);
    if da == [0.0; 3] || db == [0.0; 3] {
        return coplanar_overlap(a, b, &na, tol);
    }
    if !both_sides(&da) || !both_sides(&db) {
        return false;
    }
    if line.norm() == 0.0 {
        // parallel planes that each straddle the other: one plane within round-off
        return coplanar_overlap(a, b, &na, tol);
    }
    let dir = line.normalize();
    let (Some(ia), Some(ib)) = (cut_interval(a, &da, &dir), cut_interval(b, &db, &dir)) else {
        return false;
    };
    ia.1.min(ib.1) - ia.0.max(ib.0) > tol
}

/// The interval (positions along `dir`, mm) where triangle `t`, with corner distances `d`
/// from another plane, meets that plane.
fn cut_interval(t: &Tri, d: &[f64; 3], dir: &Vector3<f64>) -> Option<(f64, f64)> {
    let mut range: Option<(f64, f64)> = None;
    let mut add = |s: f64| {
        range = Some(range.map_or((s, s), |(lo, hi)| (lo.min(s), hi.max(s))));
    };
    for k in 0..3 {
        let (i, j) = (k, (k + 1) % 3);
        if d[i] == 0.0 {
            add(dir.dot(&t[i]));
        }
        // strictly opposite signs: d[i] − d[j] is not zero
        if d[i] * d[j] < 0.0 {
            let w = d[i] / (d[i] - d[j]);
            add(dir.dot(&(t[i] + (t[j] - t[i]) * w)));
        }
    }
    range
}

/// Projects a point onto the two coordinate axes other than the largest component of `n`,
/// the projection that keeps a plane with normal `n` least distorted.
fn project(p: &Vector3<f64>, n: &Vector3<f64>) -> [f64; 2] {
    let a = n.abs();
    if a.x >= a.y && a.x >= a.z {
        [p.y, p.z]
    } else if a.y >= a.z {
        [p.z, p.x]
    } else {
        [p.x, p.y]
    }
}

/// Two triangles in (nearly) one plane with normal `n`: whether their interiors overlap.
fn coplanar_overlap(a: &Tri, b: &Tri, n: &Vector3<f64>, tol: f64) -> bool {
    let pa = a.map(|v| project(&v, n));
    let pb = b.map(|v| project(&v, n));
    // the projection shrinks lengths by at most 1/√3 of the normal's largest component
    let tol = tol / 3f64.sqrt();
    let edges_cross = (0..3).any(|i| {
        (0..3).any(|j| segments_cross_2d([pa[i], pa[(i + 1) % 3]], [pb[j], pb[(j + 1) % 3]], tol))
    });
    edges_cross
        || [pa[0], pa[1], pa[2], centroid_2d(&pa)]
            .iter()
            .any(|p| strictly_inside_2d(p, &pb, tol))
        || [pb[0], pb[1], pb[2], centroid_2d(&pb)]
            .iter()
            .any(|p| strictly_inside_2d(p, &pa, tol))
}

fn centroid_2d(t: &[[f64; 2]; 3]) -> [f64; 2] {
    [
        (t[0][0] + t[1][0] + t[2][0]) / 3.0,
        (t[0][1] + t[1][1] + t[2][1]) / 3.0,
    ]
}

/// Twice the signed area of (a, b, c) divided by |b − a|: the signed distance of c from the
/// line a → b (positive to the left); 0 for a zero-length a → b.
fn side_2d(a: [f64; 2], b: [f64; 2], c: [f64; 2]) -> f64 {
    let (ux, uy) = (b[0] - a[0], b[1] - a[1]);
    // mesh coordinates are far from overflow, so no need for hypot's care (and cost)
    let len = (ux * ux + uy * uy).sqrt();
    if len == 0.0 {
        return 0.0;
    }
    (ux * (c[1] - a[1]) - uy * (c[0] - a[0])) / len
}

/// Whether two segments cross at a point interior to both, each segment's ends more than
/// `tol` away from the other's line on opposite sides.
fn segments_cross_2d(p: [[f64; 2]; 2], q: [[f64; 2]; 2], tol: f64) -> bool {
    let opposite = |x: f64, y: f64| (x > tol && y < -tol) || (x < -tol && y > tol);
    opposite(side_2d(p[0], p[1], q[0]), side_2d(p[0], p[1], q[1]))
        && opposite(side_2d(q[0], q[1], p[0]), side_2d(q[0], q[1], p[1]))
}

/// Whether `p` lies inside triangle `t` farther than `tol` from each of its edge lines.
fn strictly_inside_2d(p: &[f64; 2], t: &[[f64; 2]; 3], tol: f64) -> bool {
    let s = [0, 1, 2].map(|k| side_2d(t[k], t[(k + 1) % 3], *p));
    s.iter().all(|&x| x > tol) || s.iter().all(|&x| x < -tol)
}

/// Whether segment `s` passes through the interior of the proper triangle `t`: its ends
/// strictly on opposite sides of the plane and the crossing point strictly inside. A segment
/// lying in the plane is tested against the triangle's edges and interior in 2D.
fn segment_crosses_triangle(s: &[Vector3<f64>; 2], t: &Tri, tol: f64) -> bool {
    let n = (t[1] - t[0]).cross(&(t[2] - t[0]));
    let unit = n.normalize();
    let d = s.map(|p| unit.dot(&(p - t[0])));
    let (d0, d1) = (d[0], d[1]);
    if (s[1] - s[0]).norm() <= tol {
        // a triangle collapsed to a point has nothing to pass through with
        return false;
    }
    if d0.abs() <= tol && d1.abs() <= tol {
        let ps = s.map(|p| project(&p, &n));
        let pt = t.map(|p| project(&p, &n));
        let tol = tol / 3f64.sqrt();
        let mid = [(ps[0][0] + ps[1][0]) / 2.0, (ps[0][1] + ps[1][1]) / 2.0];
        return (0..3).any(|k| segments_cross_2d(ps, [pt[k], pt[(k + 1) % 3]], tol))
            || [ps[0], ps[1], mid]
                .iter()
                .any(|p| strictly_inside_2d(p, &pt, tol));
    }
    if !((d0 > tol && d1 < -tol) || (d0 < -tol && d1 > tol)) {
        return false;
    }
    let x = s[0] + (s[1] - s[0]) * (d0 / (d0 - d1));
    let px = project(&x, &n);
    let pt = t.map(|p| project(&p, &n));
    strictly_inside_2d(&px, &pt, tol / 3f64.sqrt())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::{Diagonal, Mesh};

    fn v(x: f64, y: f64, z: f64) -> Vector3<f64> {
        Vector3::new(x, y, z)
    }

    /// The unit right triangle in z = 0.
    fn base() -> Tri {
        [v(0.0, 0.0, 0.0), v(1.0, 0.0, 0.0), v(0.0, 1.0, 0.0)]
    }

    #[test]
    fn a_triangle_piercing_another_intersects() {
        // vertical triangle through the interior point (0.25, 0.25) of the base
        let b = [v(0.25, 0.25, -0.5), v(0.25, 0.25, 0.5), v(0.25, 0.9, 0.5)];
        assert!(triangles_intersect(&base(), &b));
        assert!(triangles_intersect(&b, &base()));
    }

    #[test]
    fn a_crossing_pair_with_no_corner_inside_the_other_intersects() {
        // two triangles linked like chain links: each one's edge pierces the other
        let a = [v(0.0, 0.0, 0.0), v(2.0, 0.0, 0.0), v(1.0, 2.0, 0.0)];
        let b = [v(1.0, 1.0, -1.0), v(1.0, 1.0, 1.0), v(1.0, 3.0, 0.0)];
        assert!(triangles_intersect(&a, &b));
    }

    #[test]
    fn touching_at_a_vertex_or_an_edge_does_not_count() {
        // b's corner lies on a's interior: it touches without passing through
        let b = [v(0.25, 0.25, 0.0), v(0.25, 0.25, 1.0), v(0.5, 0.9, 1.0)];
        assert!(!triangles_intersect(&base(), &b));
        // b folded up along a's hypotenuse (shares the edge's points, not its nodes)
        let c = [v(1.0, 0.0, 0.0), v(0.0, 1.0, 0.0), v(0.5, 0.5, 1.0)];
        assert!(!triangles_intersect(&base(), &c));
    }

    #[test]
    fn parallel_separated_triangles_do_not_intersect() {
        let b = base().map(|p| p + v(0.1, 0.1, 1e-3));
        assert!(!triangles_intersect(&base(), &b));
    }

    #[test]
    fn non_parallel_triangles_missing_each_other_do_not_intersect() {
        // b cuts a's plane, but outside a (beyond its hypotenuse)
        let b = [v(0.8, 0.8, -0.5), v(0.8, 0.8, 0.5), v(1.5, 1.5, 0.0)];
        assert!(!triangles_intersect(&base(), &b));
    }

    #[test]
    fn coplanar_overlapping_triangles_intersect() {
        let shifted = base().map(|p| p + v(0.2, 0.2, 0.0));
        assert!(triangles_intersect(&base(), &shifted));
        // one inside the other: no edges cross
        let small = [v(0.1, 0.1, 0.0), v(0.3, 0.1, 0.0), v(0.1, 0.3, 0.0)];
        assert!(triangles_intersect(&base(), &small));
        assert!(triangles_intersect(&small, &base()));
        // the same triangle twice (distinct nodes)
        assert!(triangles_intersect(&base(), &base()));
    }

    #[test]
    fn coplanar_separate_or_edge_touching_triangles_do_not_intersect() {
        let apart = base().map(|p| p + v(2.0, 0.0, 0.0));
        assert!(!triangles_intersect(&base(), &apart));
        // the mirror image across the hypotenuse: the two share an edge's points only
        let mirror = [v(1.0, 0.0, 0.0), v(1.0, 1.0, 0.0), v(0.0, 1.0, 0.0)];
        assert!(!triangles_intersect(&base(), &mirror));
    }

    #[test]
    fn a_degenerate_sliver_is_its_longest_edge() {
        // collinear corners along a segment piercing the base at (0.25, 0.25)
        let sliver = [v(0.25, 0.25, -1.0), v(0.25, 0.25, 1.0), v(0.25, 0.25, 0.3)];
        assert!(triangles_intersect(&base(), &sliver));
        assert!(triangles_intersect(&sliver, &base()));
        // the same sliver moved off the triangle
        let off = sliver.map(|p| p + v(1.0, 1.0, 0.0));
        assert!(!triangles_intersect(&base(), &off));
        // a sliver lying in the plane across the triangle
        let flat = [v(-0.5, 0.25, 0.0), v(1.5, 0.25, 0.0), v(0.5, 0.25, 0.0)];
        assert!(triangles_intersect(&base(), &flat));
        // two degenerate triangles, and a point-triangle: never, and no NaN or panic
        let point = [v(0.2, 0.2, 0.0); 3];
        assert!(!triangles_intersect(&sliver, &flat));
        assert!(!triangles_intersect(&base(), &point));
        assert!(!triangles_intersect(&point, &point));
    }

    #[test]
    fn non_finite_or_out_of_range_input_is_skipped() {
        let nodes = vec![v(0.0, 0.0, 0.0), v(1.0, 0.0, 0.0), v(f64::NAN, 1.0, 0.0)];
        assert!(self_intersections(&nodes, &[[0, 1, 2], [0, 1, 7]]).is_empty());
        assert!(self_intersections(&[], &[]).is_empty());
    }

    #[test]
    fn a_flat_strip_does_not_intersect_itself() {
        let m = Mesh::rectangle(0.0, 0.0, 10.0, 2.0, 40, 8, Diagonal::Alternate);
        assert!(self_intersections(&m.nodes, &m.triangles).is_empty());
    }

    /// `p` rotated by `angle` (rad) about the line through `origin` along the unit `axis`.
    fn rotate_about(
        p: &Vector3<f64>,
        origin: &Vector3<f64>,
        axis: &Vector3<f64>,
        angle: f64,
    ) -> Vector3<f64> {
        let r = nalgebra::Rotation3::from_axis_angle(&nalgebra::Unit::new_normalize(*axis), angle);
        origin + r * (p - origin)
    }

    /// A 6 × 1 strip of unit cells along x, folded about the lines x = 2 and x = 4 (the second
    /// after the first has moved it) by `angle` each, about the y axis.
    fn twice_folded_strip(angle: f64) -> (Mesh, Mesh) {
        let flat = Mesh::rectangle(0.0, 0.0, 6.0, 1.0, 6, 1, Diagonal::Right);
        let mut m = flat.clone();
        let y = Vector3::y();
        let first = v(2.0, 0.0, 0.0);
        for (p, q) in m.nodes.iter_mut().zip(&flat.nodes) {
            if q.x > 2.0 {
                *p = rotate_about(p, &first, &y, angle);
            }
        }
        let second = rotate_about(&v(4.0, 0.0, 0.0), &first, &y, angle);
        for (p, q) in m.nodes.iter_mut().zip(&flat.nodes) {
            if q.x > 4.0 {
                *p = rotate_about(p, &second, &y, angle);
            }
        }
        (m, flat)
    }

    #[test]
    fn a_strip_folded_into_a_crossing_triangle_is_detected() {
        // Three 2-long legs: two folds of 2π/3 close an equilateral triangle (the end meets
        // the start at one point). At 130° each, the second leg ends at
        // (2 + 2 cos 130°, −2 sin 130°) = (0.714, −1.532) and the third, along
        // (cos 260°, −sin 260°), crosses z = 0 at x = 0.714 − 0.174 · 1.532 / 0.985 = 0.443,
        // 1.556 along it: its flat cell x ∈ [5, 6] through the first leg's cell x ∈ [0, 1].
        let (m, flat) = twice_folded_strip(13.0 * std::f64::consts::PI / 18.0);
        let pairs = self_intersections(&m.nodes, &m.triangles);
        assert!(!pairs.is_empty());
        let cx = |e: usize| {
            flat.triangles[e]
                .iter()
                .map(|&n| flat.nodes[n].x)
                .sum::<f64>()
                / 3.0
        };
        for &[i, j] in &pairs {
            let (lo, hi) = (cx(i).min(cx(j)), cx(i).max(cx(j)));
            assert!(lo < 1.0 && hi > 5.0, "pair {i} ({lo}) {j} ({hi})");
        }
        // folded less, the legs stay apart
        let (m, _) = twice_folded_strip(std::f64::consts::PI / 2.0);
        assert!(self_intersections(&m.nodes, &m.triangles).is_empty());
    }

    #[test]
    fn a_half_folded_exactly_onto_the_other_is_detected_and_past_it_is_not() {
        // one fold about x = 2 of a 4-long strip: at π the halves lie on each other (coplanar
        // overlap of the cells away from the fold); past π the right half lies on the far
        // side of the flat left half, which it only meets along the fold
        let fold = |angle: f64| {
            let mut m = Mesh::rectangle(0.0, 0.0, 4.0, 1.0, 4, 1, Diagonal::Right);
            for p in &mut m.nodes {
                if p.x > 2.0 {
                    *p = rotate_about(p, &v(2.0, 0.0, 0.0), &Vector3::y(), angle);
                }
            }
            m
        };
        assert!(!fold(std::f64::consts::PI).self_intersections().is_empty());
        assert!(fold(1.1 * std::f64::consts::PI)
            .self_intersections()
            .is_empty());
        assert!(fold(0.9 * std::f64::consts::PI)
            .self_intersections()
            .is_empty());
    }
}
