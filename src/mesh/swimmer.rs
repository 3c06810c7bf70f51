//! The foldable bi-directional swimmer (paper §3, Fig. 1, Table 1): a middle piece and two
//! arms joined along internal hinges, with a magnetic segment on each arm.
//!
//! Coordinates: x along the hinge axes (the arm width), y along the arms, z normal to the
//! flat swimmer (the swimming direction); the flat swimmer lies in z = 0. Lengths in mm.
//!
//! ```text
//!         y
//!         ^    arm + : x ∈ [−W/2, W/2], y ∈ [B/2, B/2 + L]
//!   B/2 + L ┌───────┐ ─┐
//!           │▒▒▒▒▒▒▒│  │ magnetic segment (default: the tip L_m), m0 = +y
//!           │       │  │
//!           │       │  │ L = L_e + L_m
//!       B/2 └─┬───┬─┘ ─┘ ← hinge + (x ∈ [−S/2, S/2]) when hinge_offset = 0
//!             │ · │      middle piece: x ∈ [−S/2, S/2], y ∈ [−B/2, B/2]; · = tracked node
//!      −B/2 ┌─┴───┴─┐    ← hinge −
//!           │  ...  │    arm − : the mirror image in y, m0 = −y
//!           └───────┘ ──> x
//! ```
//!
//! # Mesh
//!
//! * **Arm x grid.** The breakpoints −W/2, −S/2, S/2, W/2 are grid lines, so the arm root
//!   has nodes at x = ±S/2. The middle segment [−S/2, S/2] carries exactly
//!   `middle_divisions_width` cells, with the same node coordinates as the middle piece, so
//!   the junction is conforming (the middle piece and the arm share every node of the
//!   junction edge; no hanging nodes on the hinge). The two outer segments share the rest
//!   equally: `arm_divisions_width = middle_divisions_width + 2k`, k ≥ 1 cells per outer
//!   segment ([`SwimmerGeometry::validate`] insists on it; with S = W there are no outer
//!   segments and the two counts must be equal). This is the only split that is both
//!   conforming and mirror symmetric in x; the outer segments being equally long, it is also
//!   the proportional one. Table 1 (W = 2, S = 2/3, 3 and 1 divisions) gives the uniform grid
//!   x = −1, −1/3, 1/3, 1.
//! * **Arm y grid** (distance s from the arm root, 0 … L). Grid lines are forced at the hinge
//!   offset (when > 0, on both arms whether or not their hinge is present, so both arms are
//!   meshed alike) and at the two ends of the magnetic segment; breakpoints closer than the
//!   merge tolerance are one line. The `arm_divisions_length` cells are then distributed over
//!   the segments between those lines, at least one each, each further cell going to the
//!   segment whose cells are currently the longest (this minimises the longest cell; a
//!   segment that is 1/n of the arm gets about 1/n of the cells). The total is exactly
//!   `arm_divisions_length` unless that is smaller than the number of segments (at most 4),
//!   in which case every segment gets one cell. Table 1 gives 18 + 2 cells of 0.5 mm.
//! * **Edge grading** (`edge_grading` = p ≥ 1; 1, the default, is the uniform mesh above,
//!   bit for bit). The arms are plates whose fluid traction is singular, ∝ d^(−1/2) at
//!   distance d from a free edge, so uniform cells converge at first order at best; cells
//!   shrinking like (i/n)^p towards the edge turn that into order p up to about 2 (the thin
//!   disk, `Mesh::disk`, docs/validation.md). Along the arm both ends are free edges, the
//!   tip and the root (its parts beyond the junction, |x| > S/2, and the junction's
//!   re-entrant corners), so the grid is uniform in a computational coordinate t ∈ [0, 1]
//!   mapped as s/L = (2t)^p/2 on the root half and 1 − (2(1 − t))^p/2 on the tip half:
//!   the disk's rim law at each end, the cells growing towards the middle of the arm (p
//!   times the uniform size there). The forced lines are mapped to t, the cells distributed
//!   over the segments in t by the rule above, and spaced uniformly in t within each
//!   segment, the forced lines kept exactly. The law is one map of the whole arm, not one
//!   per segment, because the singularity knows only the distance to the edge: the hinge
//!   line and the magnetic segment's ends are interior lines where the traction is regular,
//!   and grading each segment towards its own end would put the smallest cells next to them
//!   and leave the tip with whatever few cells the short magnetic segment gets (Table 1 at
//!   p = 2: the tip segment [9, 10] mm is 22% of the arm in t and gets 5 of the 20 cells,
//!   0.36 … 0.04 mm, where the uniform mesh gives it 2 of 0.5 mm; the root cell is 0.054 mm).
//!   Across the arm the free edges are x = ±W/2: each outer segment [S/2, W/2] is graded
//!   towards it, x_i = W/2 − (W/2 − S/2)(1 − i/k)^p, mirrored onto x < 0; the middle segment
//!   stays the middle piece's uniform grid (the junction stays conforming), and with k = 1
//!   (Table 1's 3 cells across) there is nothing to grade. The middle piece is not graded.
//!   Node and triangle counts do not depend on p.
//! * **Middle piece.** An x × y = `middle_divisions_width` × `middle_divisions_length` grid;
//!   the y count must be even so that y = 0 is a grid line. The tracked node (x = y = 0)
//!   is then a grid node when the x count is even. When it is odd (Table 1: 1), x = 0 is not
//!   a grid line, and inserting one would change the element count, the junction and the
//!   arms. Instead the two rows of cells on either side of y = 0 form one band of "crossed"
//!   cells: each column's pair of cells becomes one cell twice as tall, split into 4
//!   triangles around a node at its centre, which lies on y = 0; the centre column's centre
//!   is the origin. The band has the same number of triangles as the two rows it replaces
//!   and one node fewer, and the junction edges keep their `middle_divisions_width` + 1
//!   nodes, so Table 1's middle piece is 4 triangles around the tracked node (5 nodes) with
//!   2-node hinges.
//! * Cells outside the crossed band are split along alternating diagonals (a checkerboard
//!   counted from the centre line y = 0 outwards), and the arm − and the lower half of the
//!   middle piece are the mirror images (y → −y) of the arm + and the upper half, so the mesh
//!   is mirror symmetric in y. With [`MeshPattern::Mirror`] (the default) the checkerboard is
//!   also counted outwards from x = 0 and mirrored onto x < 0, and when a piece has an odd
//!   number of cells across, the column straddling x = 0 is split into four triangles around
//!   a node at each cell's centre: the mesh is then mirror symmetric in x too, like the
//!   swimmer and its field, so the solution keeps the tracked point on x = 0 (a plain
//!   diagonal can only be mirrored into the other diagonal, and the one-sided pattern lets
//!   the swimmer drift sideways). Table 1's arms gain one node and two triangles per row
//!   (209 nodes and 324 triangles instead of 169 and 244). [`MeshPattern::Checker`] keeps the
//!   x-asymmetric checkerboard. Every triangle is counter-clockwise seen from +z.
//! * Arm-root nodes coinciding with middle-piece nodes (within 1e-9·L) are merged.
//!
//! # Hinges
//!
//! With `hinge_offset` = 0 (Table 1) each hinge is the junction edge y = ±B/2,
//! x ∈ [−S/2, S/2]. With an offset d > 0 the hinge moves into the arm: the line
//! y = ±(B/2 + d) cuts the whole arm width, x ∈ [−W/2, W/2], and the junction with the middle
//! piece becomes a monolithic (rigid) joint through its shared nodes. An absent hinge
//! (`hinge_plus` / `hinge_minus` false) leaves that arm monolithically joined at the junction.

use super::hinge::HingeLine;
use super::Mesh;
use crate::table1::TABLE1;
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// Largest mesh division count accepted per direction.
pub const MAX_DIVISIONS: usize = 1000;

/// Allowed `edge_grading` exponents p: 1 is the uniform mesh; at 3 the end cells of Table 1's
/// 20-cell arm are already about 1/100 of the uniform 0.5 mm (module docs, Edge grading).
pub const EDGE_GRADING: (f64, f64) = (1.0, 3.0);

/// Geometry and mesh of the foldable swimmer; the defaults are the paper's Table 1
/// ([`TABLE1`]) and a mesh resolved at the arms' free edges (6 × 20 cells per arm graded
/// towards the edges at p = 2, 2 × 4 for the middle piece: [`SwimmerGeometry::default`]); the
/// paper's own mesh (§3: 3 × 20 per arm, 1 × 2 middle, uniform) is
/// [`SwimmerGeometry::paper_mesh`]. Lengths in mm; the preset schema
/// (`preset::swimmer::SWIMMER_FIELDS`) lists each field's range and default.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SwimmerGeometry {
    /// Elastic (non-magnetic) length of each arm L_e (mm, ≥ 0; 0 makes the whole arm
    /// magnetic, L* = 1).
    pub arm_elastic_length: f64,
    /// Magnetic length of each arm L_m (mm, > 0). The arm length is L = L_e + L_m.
    pub arm_magnetic_length: f64,
    /// Arm width W, the arm's extent along x (mm, > 0).
    pub arm_width: f64,
    /// Middle-piece length B, its extent along y and the arm spacing (mm, > 0).
    pub middle_length: f64,
    /// Middle-piece width S, its extent along x and the hinge length (mm, > 0, ≤ W).
    pub middle_width: f64,
    /// Shell thickness t0 (mm, > 0, < W).
    pub thickness: f64,
    /// Cells across each arm's width (x): `middle_divisions_width` + 2k, k ≥ 1 (equal to
    /// `middle_divisions_width` when S = W); 1..=1000; default 6 (the paper's: 3).
    pub arm_divisions_width: usize,
    /// Cells along each arm's length (y), 1..=1000; default 20. Grid lines are added at the
    /// hinge offset and the magnetic-segment ends, keeping this total (see the module docs).
    pub arm_divisions_length: usize,
    /// Cells across the middle piece (x), 1..=1000; default 2 (the paper's: 1).
    pub middle_divisions_width: usize,
    /// Cells along the middle piece (y), even, 2..=1000; default 4 (the paper's: 2).
    pub middle_divisions_length: usize,
    /// Whether the + arm (y > 0) is hinged; false joins it rigidly. Default true.
    pub hinge_plus: bool,
    /// Whether the − arm (y < 0) is hinged; false joins it rigidly. Default true.
    pub hinge_minus: bool,
    /// Distance of the hinge lines from the middle-piece junction into the arms (mm): the
    /// hinges lie at y = ±(B/2 + offset). In [0, L), outside the magnetic segment; default 0
    /// (at the junction).
    pub hinge_offset: f64,
    /// Start of the magnetic segment, measured from the arm root (mm): the segment is
    /// [start, start + L_m], within the arm, so start ∈ [0, L_e]. Default (absent): L_e,
    /// the tip, which follows L_e when that changes.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub magnetic_start: Option<f64>,
    /// How the grid cells are split into triangles (module docs, Mesh); default
    /// [`MeshPattern::Mirror`].
    pub mesh_pattern: MeshPattern,
    /// Grading exponent p of the arm cells towards the arm's free edges (the tip, the root
    /// and the long sides; module docs, Edge grading), in [`EDGE_GRADING`]; 1 is the uniform
    /// mesh (the paper's), 2 the default: with 6 cells across the swimmer's V then converges
    /// monotonically at an observed order of about 2 along the arm (docs/validation.md,
    /// "Graded arm meshes").
    pub edge_grading: f64,
    /// Grading exponent across the arm only (towards its long free sides x = ±W/2), in
    /// [`EDGE_GRADING`]; absent (the default): `edge_grading`. The sides carry the longest
    /// free edges, so this grades them without stretching the cells along the arm.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub side_grading: Option<f64>,
}

/// How the swimmer's grid cells are split into triangles.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum MeshPattern {
    /// Mirror symmetric in x as well as in y: diagonals mirrored about x = 0, and the column
    /// of cells that straddles x = 0 (an odd cell count across) split into four triangles
    /// around a node at each cell's centre. The swimmer and its field are mirror symmetric
    /// in x, so the solution is too, to round-off (default).
    #[default]
    Mirror,
    /// A checkerboard of diagonals, mirror symmetric in y only (the meshes before the
    /// mirror pattern; the solution drifts in x by about 0.2 mm over protocol A).
    Checker,
}

impl Default for SwimmerGeometry {
    /// Table 1's swimmer on the resolved mesh: 6 cells across each arm (2 over the middle
    /// strip, 2 in each outer segment), 20 along, a 2 × 4 middle piece, graded towards every
    /// free edge at p = 2 (303 nodes, 496 triangles). On Table 1 it is about 0.5% from the
    /// mesh-converged V where the paper's mesh is 5% off across and 2.5% along, errors that
    /// partly cancel (docs/validation.md, "Across the arm" and "Graded arm meshes").
    fn default() -> Self {
        SwimmerGeometry {
            arm_divisions_width: 6,
            middle_divisions_width: 2,
            middle_divisions_length: 4,
            edge_grading: 2.0,
            ..SwimmerGeometry::paper_mesh()
        }
    }
}

impl SwimmerGeometry {
    /// Table 1's swimmer on the paper's mesh (§3: 3 × 20 uniform cells per arm, 120 triangles
    /// each in the paper's pattern, a 1 × 2 middle piece; 209 nodes and 324 triangles in the
    /// mirror pattern): the cheapest mesh of the paper's swimmer, 2.4× cheaper a run than
    /// the default and about 5% off across the arm.
    pub fn paper_mesh() -> Self {
        let t = &TABLE1;
        SwimmerGeometry {
            arm_elastic_length: t.arm_elastic_length,
            arm_magnetic_length: t.arm_magnetic_length,
            arm_width: t.arm_width,
            middle_length: t.middle_length,
            middle_width: t.middle_width,
            thickness: t.thickness,
            arm_divisions_width: 3,
            arm_divisions_length: 20,
            middle_divisions_width: 1,
            middle_divisions_length: 2,
            hinge_plus: true,
            hinge_minus: true,
            hinge_offset: 0.0,
            magnetic_start: None,
            mesh_pattern: MeshPattern::Mirror,
            edge_grading: 1.0,
            side_grading: None,
        }
    }
}

/// The meshed swimmer.
#[derive(Clone, Debug)]
pub struct Swimmer {
    /// Flat mesh in z = 0, normal +z. Triangle sets `middle`, `arm-plus`, `arm-minus`,
    /// `magnetic-plus`, `magnetic-minus`; node (and edge) sets `hinge-plus`, `hinge-minus`
    /// (present hinges only) and `junction-plus`, `junction-minus` (the nodes shared by the
    /// middle piece and each arm along y = ±B/2), all ordered along +x.
    pub mesh: Mesh,
    /// The present hinges, named `hinge-plus` / `hinge-minus`, each from its −x to its +x end.
    pub hinges: Vec<HingeLine>,
    /// Triangles of the + arm's magnetic segment.
    pub magnetic_plus: Vec<usize>,
    /// Triangles of the − arm's magnetic segment.
    pub magnetic_minus: Vec<usize>,
    /// Initial magnetization direction of the + arm's magnetic segment: +y (outward).
    pub m0_plus: Vector3<f64>,
    /// Initial magnetization direction of the − arm's magnetic segment: −y (outward).
    pub m0_minus: Vector3<f64>,
    /// The node at the middle piece's centre x = y = 0, whose z is the swimmer's position.
    pub tracked_node: usize,
    /// Length of the flat swimmer along y, B + 2L (mm).
    pub body_length: f64,
}

/// An invalid [`SwimmerGeometry`] field.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SwimmerError {
    #[error("'{field}' must be {allowed}, got {got}")]
    Invalid {
        field: &'static str,
        allowed: String,
        got: String,
    },
}

fn invalid(field: &'static str, allowed: impl Into<String>, got: impl ToString) -> SwimmerError {
    SwimmerError::Invalid {
        field,
        allowed: allowed.into(),
        got: got.to_string(),
    }
}

impl SwimmerGeometry {
    /// Arm length L = L_e + L_m (mm).
    pub fn arm_length(&self) -> f64 {
        self.arm_elastic_length + self.arm_magnetic_length
    }

    /// The magnetic segment [start, end] along the arm, from its root (mm).
    pub fn magnetic_interval(&self) -> (f64, f64) {
        let start = self.magnetic_start.unwrap_or(self.arm_elastic_length);
        (start, start + self.arm_magnetic_length)
    }

    /// Node-merging tolerance, 1e-9·L (mm).
    fn tolerance(&self) -> f64 {
        1e-9 * self.arm_length()
    }

    /// Checks every field; the error names the first bad one and its allowed range.
    pub fn validate(&self) -> Result<(), SwimmerError> {
        let positive = [
            ("arm_magnetic_length", self.arm_magnetic_length),
            ("arm_width", self.arm_width),
            ("middle_length", self.middle_length),
            ("middle_width", self.middle_width),
            ("thickness", self.thickness),
        ];
        for (field, value) in positive {
            if !(value.is_finite() && value > 0.0) {
                return Err(invalid(field, "finite and > 0 (mm)", value));
            }
        }
        let l_e = self.arm_elastic_length;
        if !(l_e.is_finite() && l_e >= 0.0) {
            return Err(invalid(
                "arm_elastic_length",
                "finite and ≥ 0 (mm; 0 makes the whole arm magnetic)",
                l_e,
            ));
        }
        let divisions = [
            ("arm_divisions_width", self.arm_divisions_width),
            ("arm_divisions_length", self.arm_divisions_length),
            ("middle_divisions_width", self.middle_divisions_width),
            ("middle_divisions_length", self.middle_divisions_length),
        ];
        for (field, n) in divisions {
            if !(1..=MAX_DIVISIONS).contains(&n) {
                return Err(invalid(
                    field,
                    format!("an integer in 1..={MAX_DIVISIONS}"),
                    n,
                ));
            }
        }
        if !self.middle_divisions_length.is_multiple_of(2) {
            return Err(invalid(
                "middle_divisions_length",
                format!(
                    "even, in 2..={MAX_DIVISIONS} (y = 0, the tracked centre, must be a grid line)"
                ),
                self.middle_divisions_length,
            ));
        }
        let (s, w) = (self.middle_width, self.arm_width);
        if s > w {
            return Err(invalid("middle_width", format!("≤ arm_width = {w} mm"), s));
        }
        let (n_arm, n_mid) = (self.arm_divisions_width, self.middle_divisions_width);
        if s < w {
            if n_arm < n_mid + 2 || !(n_arm - n_mid).is_multiple_of(2) {
                return Err(invalid(
                    "arm_divisions_width",
                    format!(
                        "middle_divisions_width + 2k with k ≥ 1 (k cells on each side of the \
                         middle piece's junction), i.e. one of {}, {}, {}, …",
                        n_mid + 2,
                        n_mid + 4,
                        n_mid + 6
                    ),
                    n_arm,
                ));
            }
        } else if n_arm != n_mid {
            return Err(invalid(
                "arm_divisions_width",
                format!("equal to middle_divisions_width = {n_mid} when middle_width = arm_width"),
                n_arm,
            ));
        }
        if self.thickness >= w {
            return Err(invalid(
                "thickness",
                format!("finite, > 0 and < arm_width = {w} mm"),
                self.thickness,
            ));
        }
        if let Some(start) = self.magnetic_start {
            if !(start.is_finite() && (0.0..=l_e).contains(&start)) {
                return Err(invalid(
                    "magnetic_start",
                    format!(
                        "in [0, arm_elastic_length] = [0, {l_e}] mm, so that the magnetic \
                         segment [start, start + {}] lies within the arm",
                        self.arm_magnetic_length
                    ),
                    start,
                ));
            }
        }
        let gradings = [
            ("edge_grading", Some(self.edge_grading)),
            ("side_grading", self.side_grading),
        ];
        for (name, p) in gradings {
            let Some(p) = p else { continue };
            if !(p.is_finite() && (EDGE_GRADING.0..=EDGE_GRADING.1).contains(&p)) {
                return Err(invalid(
                    name,
                    format!(
                        "in [{}, {}] (1: uniform cells; larger packs the arm's cells towards \
                         its free edges)",
                        EDGE_GRADING.0, EDGE_GRADING.1
                    ),
                    p,
                ));
            }
        }
        let (m0, m1) = self.magnetic_interval();
        let (d, l) = (self.hinge_offset, self.arm_length());
        if !(d.is_finite() && d >= 0.0 && d < l) || (d > m0 && d < m1) {
            return Err(invalid(
                "hinge_offset",
                format!("in [0, L) = [0, {l}) mm and outside the magnetic segment ({m0}, {m1}) mm"),
                d,
            ));
        }
        Ok(())
    }

    /// The arm's x grid, increasing from −W/2 to W/2 (see the module docs).
    fn arm_x_grid(&self) -> Vec<f64> {
        let middle = self.middle_x_grid();
        if self.middle_width >= self.arm_width {
            return middle;
        }
        let k = (self.arm_divisions_width - self.middle_divisions_width) / 2;
        let (lo, hi) = (0.5 * self.middle_width, 0.5 * self.arm_width);
        let p = self.side_grading.unwrap_or(self.edge_grading);
        let outer = if p == 1.0 {
            segment(lo, hi, k)
        } else {
            // towards the free edge x = W/2: x_i = hi − (hi − lo)(1 − i/k)^p
            (0..=k)
                .map(|i| match i {
                    0 => lo,
                    _ if i == k => hi,
                    _ => hi - (hi - lo) * (1.0 - i as f64 / k as f64).powf(p),
                })
                .collect()
        };
        let mut xs: Vec<f64> = outer.iter().rev().map(|x| -x).collect();
        xs.pop(); // −S/2 is the middle grid's first value
        xs.extend_from_slice(&middle);
        xs.extend_from_slice(&outer[1..]);
        xs
    }

    /// The middle piece's x grid: `middle_divisions_width` cells over [−S/2, S/2], exactly
    /// mirror symmetric (x_{n−i} = −x_i, and x = 0 when n is even).
    fn middle_x_grid(&self) -> Vec<f64> {
        symmetric_lattice(0.5 * self.middle_width, self.middle_divisions_width)
    }

    /// The middle piece's y grid over [−B/2, B/2], exactly mirror symmetric with y = 0.
    fn middle_y_grid(&self) -> Vec<f64> {
        symmetric_lattice(0.5 * self.middle_length, self.middle_divisions_length)
    }

    /// The arm's grid along its length: distances from the root, 0 … L (module docs).
    fn arm_s_grid(&self) -> Vec<f64> {
        let l = self.arm_length();
        let tol = self.tolerance();
        let (m0, m1) = self.magnetic_interval();
        let mut breaks = vec![0.0, self.hinge_offset, m0, m1.min(l), l];
        breaks.sort_by(f64::total_cmp);
        let mut lines: Vec<f64> = Vec::with_capacity(breaks.len());
        for b in breaks {
            match lines.last() {
                Some(&last) if b - last <= tol => {}
                _ => lines.push(b),
            }
        }
        // the arm end is exactly L even if a breakpoint within tol of it came first
        if let Some(last) = lines.last_mut() {
            *last = l;
        }
        // the segments' lengths in the computational coordinate t = along⁻¹(s/L), in which
        // the cells are equal (p = 1: t = s/L, and the lengths are taken in s as they were
        // before the grading, so that the uniform mesh is bit for bit the same)
        let p = self.edge_grading;
        let graded = p != 1.0;
        let ts: Vec<f64> = if graded {
            let last = lines.len() - 1;
            lines
                .iter()
                .enumerate()
                .map(|(k, &s)| match k {
                    0 => 0.0,
                    _ if k == last => 1.0,
                    _ => along_inverse(s / l, p),
                })
                .collect()
        } else {
            lines.clone()
        };
        let lengths: Vec<f64> = ts.windows(2).map(|w| w[1] - w[0]).collect();
        let mut cells = vec![1usize; lengths.len()];
        while cells.iter().sum::<usize>() < self.arm_divisions_length {
            let longest = (0..cells.len())
                .max_by(|&a, &b| {
                    (lengths[a] / cells[a] as f64)
                        .total_cmp(&(lengths[b] / cells[b] as f64))
                        .then(b.cmp(&a)) // ties: the segment nearer the root
                })
                .expect("an arm has at least one segment");
            cells[longest] += 1;
        }
        let mut s = vec![0.0];
        for (k, &n) in cells.iter().enumerate() {
            if graded {
                let (t0, t1) = (ts[k], ts[k + 1]);
                for i in 1..n {
                    s.push(l * along(t0 + (t1 - t0) * i as f64 / n as f64, p));
                }
                s.push(lines[k + 1]);
            } else {
                let grid = segment(lines[k], lines[k + 1], n);
                s.extend_from_slice(&grid[1..]);
            }
        }
        s
    }

    /// `mesh`, a mesh of this swimmer, with each arm's nodes (y beyond the junction) rotated
    /// about the hinge line y = ±B/2 (along x) by `angle` (rad) towards −z: both arms fold
    /// down, and past π/2 they lean towards each other. A posed shape for geometric checks
    /// (self-intersection), not a solved one; the hinges are taken at the junction.
    pub fn fold_arms(&self, mesh: &mut super::Mesh, angle: f64) {
        let half = self.middle_length / 2.0;
        for p in &mut mesh.nodes {
            let side = p.y.signum();
            if p.y.abs() > half + 1e-9 {
                // +y arm: rotating about −x takes +y towards −z; the −y arm mirrors it
                let axis = nalgebra::Unit::new_normalize(Vector3::new(-side, 0.0, 0.0));
                let hinge = Vector3::new(0.0, side * half, 0.0);
                *p = hinge + nalgebra::Rotation3::from_axis_angle(&axis, angle) * (*p - hinge);
            }
        }
    }

    /// Validates the geometry and meshes the swimmer (see the module docs).
    pub fn build(&self) -> Result<Swimmer, SwimmerError> {
        self.validate()?;
        let mut b = Builder::default();
        let middle = self.mesh_middle(&mut b);
        let plus = self.mesh_arm(&mut b, 1.0, &middle.junction_plus);
        let minus = self.mesh_arm(&mut b, -1.0, &middle.junction_minus);

        let mut mesh = Mesh {
            nodes: b.nodes,
            triangles: b.triangles,
            ..Default::default()
        };
        let mut hinges = Vec::new();
        for (name, present, arm) in [
            ("hinge-plus", self.hinge_plus, &plus),
            ("hinge-minus", self.hinge_minus, &minus),
        ] {
            if present {
                let nodes = arm.hinge_nodes.clone();
                let (a, b) = (mesh.nodes[nodes[0]], mesh.nodes[nodes[nodes.len() - 1]]);
                let name = name.to_string();
                mesh.add_polyline_set(&name, nodes);
                hinges.push(HingeLine { name, a, b });
            }
        }
        mesh.add_polyline_set("junction-plus", middle.junction_plus);
        mesh.add_polyline_set("junction-minus", middle.junction_minus);
        for (name, set) in [
            ("middle", &middle.triangles),
            ("arm-plus", &plus.triangles),
            ("arm-minus", &minus.triangles),
            ("magnetic-plus", &plus.magnetic),
            ("magnetic-minus", &minus.magnetic),
        ] {
            mesh.triangle_sets.insert(name.to_string(), set.clone());
        }
        Ok(Swimmer {
            mesh,
            hinges,
            magnetic_plus: plus.magnetic,
            magnetic_minus: minus.magnetic,
            m0_plus: Vector3::y(),
            m0_minus: -Vector3::y(),
            tracked_node: middle.tracked_node,
            body_length: self.middle_length + 2.0 * self.arm_length(),
        })
    }

    /// Meshes the middle piece (module docs: plain grid, or a crossed band about y = 0 when
    /// the x count is odd).
    fn mesh_middle(&self, b: &mut Builder) -> MiddlePiece {
        let xs = self.middle_x_grid();
        let ys = self.middle_y_grid();
        let (nx, ny) = (xs.len() - 1, ys.len() - 1);
        let crossed = !nx.is_multiple_of(2);
        let centre_row = ny / 2;
        // node ids per grid point (the y = 0 row is absent when crossed)
        let mut grid = vec![vec![usize::MAX; nx + 1]; ny + 1];
        for (j, &y) in ys.iter().enumerate() {
            if !(crossed && j == centre_row) {
                for (i, &x) in xs.iter().enumerate() {
                    grid[j][i] = b.node(x, y);
                }
            }
        }
        let first = b.triangles.len();
        let mut tracked = None;
        for j in 0..ny {
            if crossed && j + 1 == centre_row {
                // the band of rows j and j + 1: one crossed cell per column
                for i in 0..nx {
                    let centre = b.node(0.5 * (xs[i] + xs[i + 1]), 0.0);
                    if 2 * i + 1 == nx {
                        tracked = Some(centre);
                    }
                    let (bl, br) = (grid[j][i], grid[j][i + 1]);
                    let (tl, tr) = (grid[j + 2][i], grid[j + 2][i + 1]);
                    for [p, q] in [[bl, br], [br, tr], [tr, tl], [tl, bl]] {
                        b.triangles.push([p, q, centre]);
                    }
                }
                continue;
            }
            if crossed && j == centre_row {
                continue; // made with the row below
            }
            // rows counted outwards from y = 0; the lower half mirrors the upper
            let upper = j >= centre_row;
            let r = if upper {
                j - centre_row
            } else {
                centre_row - 1 - j
            };
            for i in 0..nx {
                let corners = [
                    grid[j][i],
                    grid[j][i + 1],
                    grid[j + 1][i + 1],
                    grid[j + 1][i],
                ];
                let split = split(self.mesh_pattern, i, nx, r);
                b.cell(corners, if upper { split } else { split.mirrored() });
            }
        }
        MiddlePiece {
            triangles: (first..b.triangles.len()).collect(),
            tracked_node: tracked.unwrap_or(grid[centre_row][nx / 2]),
            junction_plus: grid[ny].clone(),
            junction_minus: grid[0].clone(),
        }
    }

    /// Meshes the arm on the `sign` side (+1: y > 0, −1: y < 0), reusing the middle piece's
    /// `junction` nodes on its root row.
    fn mesh_arm(&self, b: &mut Builder, sign: f64, junction: &[usize]) -> Arm {
        let tol = self.tolerance();
        let half_b = 0.5 * self.middle_length;
        let xs = self.arm_x_grid();
        let s_grid = self.arm_s_grid();
        let (m0, m1) = self.magnetic_interval();
        let mut rows: Vec<Vec<usize>> = Vec::with_capacity(s_grid.len());
        for (r, &s) in s_grid.iter().enumerate() {
            let y = sign * (half_b + s);
            let row = xs
                .iter()
                .map(|&x| {
                    let shared = if r == 0 {
                        junction.iter().copied().find(|&n| {
                            let p = b.nodes[n];
                            (p.x - x).abs() <= tol && (p.y - y).abs() <= tol
                        })
                    } else {
                        None
                    };
                    shared.unwrap_or_else(|| b.node(x, y))
                })
                .collect();
            rows.push(row);
        }
        let first = b.triangles.len();
        let mut magnetic = Vec::new();
        for r in 0..s_grid.len() - 1 {
            let in_magnet = s_grid[r] >= m0 - tol && s_grid[r + 1] <= m1 + tol;
            let (inner, outer) = (&rows[r], &rows[r + 1]);
            for i in 0..xs.len() - 1 {
                // corners counter-clockwise from the cell's (−x, −y) corner; the − arm is
                // the mirror image of the + arm, so its diagonals flip
                let split = split(self.mesh_pattern, i, xs.len() - 1, r);
                let (corners, split) = if sign > 0.0 {
                    let c = [inner[i], inner[i + 1], outer[i + 1], outer[i]];
                    (c, split)
                } else {
                    let c = [outer[i], outer[i + 1], inner[i + 1], inner[i]];
                    (c, split.mirrored())
                };
                let before = b.triangles.len();
                b.cell(corners, split);
                if in_magnet {
                    magnetic.extend(before..b.triangles.len());
                }
            }
        }
        // at the junction the hinge is the shared edge only, inside the arm the whole row
        let hinge_row = s_grid
            .iter()
            .position(|&s| (s - self.hinge_offset).abs() <= tol)
            .expect("the hinge offset is an arm grid line");
        let hinge_nodes = if hinge_row == 0 {
            rows[0]
                .iter()
                .copied()
                .filter(|&n| b.nodes[n].x.abs() <= 0.5 * self.middle_width + tol)
                .collect()
        } else {
            rows.swap_remove(hinge_row)
        };
        Arm {
            triangles: (first..b.triangles.len()).collect(),
            magnetic,
            hinge_nodes,
        }
    }
}

/// The middle piece's part of the mesh.
struct MiddlePiece {
    triangles: Vec<usize>,
    tracked_node: usize,
    /// Nodes along y = +B/2, ordered along +x.
    junction_plus: Vec<usize>,
    /// Nodes along y = −B/2, ordered along +x.
    junction_minus: Vec<usize>,
}

/// One arm's part of the mesh.
struct Arm {
    triangles: Vec<usize>,
    magnetic: Vec<usize>,
    /// Nodes of the arm's hinge line (whether or not the hinge is present), along +x.
    hinge_nodes: Vec<usize>,
}

/// Diagonal of cell (i, r) in a checkerboard: true = along the (−x, −y) → (+x, +y) diagonal
/// (in the local frame of the piece, r counted away from y = 0).
fn checker(i: usize, r: usize) -> bool {
    (i + r).is_multiple_of(2)
}

/// How a grid cell becomes triangles.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Split {
    /// Two triangles; true: along the (−x, −y) → (+x, +y) diagonal.
    Diagonal(bool),
    /// Four triangles around a node at the cell's centre (mirror symmetric in x and y).
    Crossed,
}

impl Split {
    /// The split of the cell's mirror image in y (or in x).
    fn mirrored(self) -> Split {
        match self {
            Split::Diagonal(right) => Split::Diagonal(!right),
            Split::Crossed => Split::Crossed,
        }
    }
}

/// The split of cell column `i` of `nx` in row `r` (counted away from y = 0) of the upper
/// half of a piece. [`MeshPattern::Mirror`]: a checkerboard counted outwards from x = 0 on
/// the right half, its mirror image on the left, and crossed cells in the column that
/// straddles x = 0 when `nx` is odd.
fn split(pattern: MeshPattern, i: usize, nx: usize, r: usize) -> Split {
    match pattern {
        MeshPattern::Checker => Split::Diagonal(checker(i, r)),
        MeshPattern::Mirror if !nx.is_multiple_of(2) && 2 * i + 1 == nx => Split::Crossed,
        MeshPattern::Mirror => {
            let right_half = 2 * i >= nx;
            let outwards = if right_half {
                i - nx.div_ceil(2)
            } else {
                nx / 2 - 1 - i
            };
            Split::Diagonal(checker(outwards, r) == right_half)
        }
    }
}

/// The arm's grading law along its length (module docs, Edge grading): the fraction s/L of
/// the arm at the computational coordinate t ∈ [0, 1], graded with exponent `p` towards both
/// ends, s/L = (2t)^p / 2 on the root half and 1 − (2(1 − t))^p / 2 on the tip half.
fn along(t: f64, p: f64) -> f64 {
    if t <= 0.5 {
        0.5 * (2.0 * t).powf(p)
    } else {
        1.0 - 0.5 * (2.0 * (1.0 - t)).powf(p)
    }
}

/// The inverse of [`along`]: t at the arm fraction `u` = s/L.
fn along_inverse(u: f64, p: f64) -> f64 {
    if u <= 0.5 {
        0.5 * (2.0 * u).powf(1.0 / p)
    } else {
        1.0 - 0.5 * (2.0 * (1.0 - u)).powf(1.0 / p)
    }
}

/// `n + 1` points from `lo` to `hi` (both exact), equally spaced.
fn segment(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    (0..=n)
        .map(|i| match i {
            0 => lo,
            _ if i == n => hi,
            _ => lo + (hi - lo) * i as f64 / n as f64,
        })
        .collect()
}

/// `n + 1` equally spaced points over [−h, h], exactly mirror symmetric: x_i = h(2i − n)/n.
fn symmetric_lattice(h: f64, n: usize) -> Vec<f64> {
    (0..=n)
        .map(|i| h * (2.0 * i as f64 - n as f64) / n as f64)
        .collect()
}

/// Nodes and triangles under construction.
#[derive(Default)]
struct Builder {
    nodes: Vec<Vector3<f64>>,
    triangles: Vec<[usize; 3]>,
}

impl Builder {
    fn node(&mut self, x: f64, y: f64) -> usize {
        self.nodes.push(Vector3::new(x, y, 0.0));
        self.nodes.len() - 1
    }

    /// The triangles of the cell with corners counter-clockwise from its (−x, −y) corner.
    fn cell(&mut self, corners: [usize; 4], split: Split) {
        match split {
            Split::Diagonal(right) => self.quad(corners, right),
            Split::Crossed => {
                let [bl, br, tr, tl] = corners;
                let (lo, hi) = (self.nodes[bl], self.nodes[tr]);
                let centre = self.node(0.5 * (lo.x + hi.x), 0.5 * (lo.y + hi.y));
                for [p, q] in [[bl, br], [br, tr], [tr, tl], [tl, bl]] {
                    self.triangles.push([p, q, centre]);
                }
            }
        }
    }

    /// Two triangles of the cell with corners counter-clockwise from its (−x, −y) corner;
    /// `right` splits it along the (−x, −y) → (+x, +y) diagonal.
    fn quad(&mut self, [bl, br, tr, tl]: [usize; 4], right: bool) {
        if right {
            self.triangles.push([bl, br, tr]);
            self.triangles.push([bl, tr, tl]);
        } else {
            self.triangles.push([bl, br, tl]);
            self.triangles.push([br, tr, tl]);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::hinge::Hinge;

    fn table1() -> Swimmer {
        SwimmerGeometry::paper_mesh()
            .build()
            .expect("Table 1 is valid")
    }

    fn set_area(mesh: &Mesh, name: &str) -> f64 {
        mesh.triangle_set(name)
            .expect("set exists")
            .iter()
            .map(|&e| mesh.triangle_area(e))
            .sum()
    }

    fn close(a: f64, b: f64, rel: f64) -> bool {
        (a - b).abs() <= rel * a.abs().max(b.abs())
    }

    /// No two nodes closer than the merge tolerance (brute force).
    fn assert_no_duplicate_nodes(mesh: &Mesh, tol: f64) {
        for i in 0..mesh.nodes.len() {
            for j in i + 1..mesh.nodes.len() {
                assert!(
                    (mesh.nodes[i] - mesh.nodes[j]).norm() > tol,
                    "nodes {i} and {j} coincide"
                );
            }
        }
    }

    /// Every triangle counter-clockwise seen from +z with positive area, every edge used by
    /// at most two triangles, every node used, and the whole a disc.
    fn assert_valid_flat_mesh(mesh: &Mesh) {
        let mut used = vec![false; mesh.nodes.len()];
        let mut edges = std::collections::HashMap::new();
        for (e, t) in mesh.triangles.iter().enumerate() {
            assert!(mesh.triangle_area_vector(e).z > 0.0, "triangle {e} not CCW");
            for k in 0..3 {
                used[t[k]] = true;
                let (p, q) = (t[k], t[(k + 1) % 3]);
                *edges.entry((p.min(q), p.max(q))).or_insert(0) += 1;
            }
        }
        assert!(used.iter().all(|&u| u), "unused node");
        assert!(edges.values().all(|&c| c <= 2), "non-manifold edge");
        mesh.check().expect("valid mesh");
        assert_eq!(mesh.euler_characteristic(), 1, "not a disc");
    }

    fn outline_length(g: &SwimmerGeometry) -> f64 {
        let (l, w, s, b) = (g.arm_length(), g.arm_width, g.middle_width, g.middle_length);
        // two arms (perimeter minus the shared junction), two middle sides of length B
        2.0 * (2.0 * l + 2.0 * w - s) + 2.0 * b
    }

    fn boundary_length(mesh: &Mesh) -> f64 {
        let mut edges = std::collections::HashMap::new();
        for t in &mesh.triangles {
            for k in 0..3 {
                let (p, q) = (t[k], t[(k + 1) % 3]);
                *edges.entry((p.min(q), p.max(q))).or_insert(0) += 1;
            }
        }
        edges
            .iter()
            .filter(|(_, &c)| c == 1)
            .map(|(&(p, q), _)| (mesh.nodes[p] - mesh.nodes[q]).norm())
            .sum()
    }

    #[test]
    fn the_default_mesh_is_resolved_across_and_graded() {
        let g = SwimmerGeometry::default();
        let sw = g.build().expect("the default is valid");
        let m = &sw.mesh;
        // an even count across (6, middle 2): x = 0 is a grid line and every cell is split
        // in two; middle 2 × 4 = 8 cells, each arm 6 × 20 = 120
        assert_eq!(m.triangle_set("middle").unwrap().len(), 16);
        assert_eq!(m.triangle_set("arm-plus").unwrap().len(), 240);
        assert_eq!(m.triangles.len(), 496);
        // middle 3 × 5 grid nodes; each arm 7 × 21, the 3 junction nodes over the middle
        // strip shared
        assert_eq!(m.nodes.len(), 3 * 5 + 2 * (7 * 21 - 3));
        // the sides graded: the outer segment [S/2, W/2] = [1/3, 1] in cells of 1/2 and 1/6
        // of its length, the smaller at the free side x = W/2 (x₁ = 1 − (2/3)(1/2)²)
        let xs = g.arm_x_grid();
        assert!((xs[5] - (1.0 - 2.0 / 3.0 / 4.0)).abs() < 1e-12, "{xs:?}");
        // along, the end cells are the smallest (root and tip), the middle ones the largest
        let s = g.arm_s_grid();
        let cell = |i: usize| s[i + 1] - s[i];
        assert!(cell(0) < cell(5) && cell(19) < cell(15), "{s:?}");
        // the paper's mesh differs only in the counts and the grading
        let paper = SwimmerGeometry::paper_mesh();
        assert_eq!(
            SwimmerGeometry {
                arm_divisions_width: 3,
                middle_divisions_width: 1,
                middle_divisions_length: 2,
                edge_grading: 1.0,
                ..g
            },
            paper
        );
    }

    #[test]
    fn table1_counts() {
        let sw = table1();
        let m = &sw.mesh;
        assert_eq!(m.triangle_set("middle").unwrap().len(), 4);
        // per arm row: two diagonal cells (2 triangles each) and a crossed centre cell (4)
        assert_eq!(m.triangle_set("arm-plus").unwrap().len(), 160);
        assert_eq!(m.triangle_set("arm-minus").unwrap().len(), 160);
        assert_eq!(m.triangles.len(), 324);
        // middle: 2 + 2 grid nodes at y = ±B/2 and the crossed centre node = 5;
        // each arm: 4 × 21 grid nodes, 2 of them (x = ±S/2 at the root) shared, and 20
        // crossed-cell centres: 102 new
        assert_eq!(m.nodes.len(), 5 + 2 * (4 * 21 - 2 + 20));
        assert_eq!(m.nodes.len(), 209);
        // magnetic tip: 2 of 20 rows × 8 triangles
        assert_eq!(sw.magnetic_plus.len(), 16);
        assert_eq!(sw.magnetic_minus.len(), 16);
        assert_eq!(sw.body_length, 22.0);
        assert_valid_flat_mesh(m);
        assert_no_duplicate_nodes(m, 1e-6);
        assert!(close(
            boundary_length(m),
            outline_length(&SwimmerGeometry::paper_mesh()),
            1e-12
        ));
    }

    #[test]
    fn the_checker_pattern_keeps_the_papers_counts() {
        let g = SwimmerGeometry {
            mesh_pattern: MeshPattern::Checker,
            ..SwimmerGeometry::paper_mesh()
        };
        let sw = g.build().unwrap();
        // §3: 3 × 20 cells per arm, 2 triangles each, and the 4-triangle middle piece
        assert_eq!(sw.mesh.triangles.len(), 244);
        assert_eq!(sw.mesh.nodes.len(), 169);
        assert_eq!(sw.magnetic_plus.len(), 12);
        assert_valid_flat_mesh(&sw.mesh);
    }

    /// Every triangle's mirror image under `mirror` (x → −x or y → −y) is a triangle of the
    /// mesh.
    fn assert_mirror_symmetric(m: &Mesh, flip: fn(&Vector3<f64>) -> Vector3<f64>) {
        let key = |p: &Vector3<f64>| ((p.x * 1e9).round() as i64, (p.y * 1e9).round() as i64);
        let index: std::collections::HashMap<_, _> = m
            .nodes
            .iter()
            .enumerate()
            .map(|(i, p)| (key(p), i))
            .collect();
        let mirror = |n: usize| index[&key(&flip(&m.nodes[n]))];
        let mut tris: std::collections::HashSet<[usize; 3]> = Default::default();
        for t in &m.triangles {
            let mut s = *t;
            s.sort();
            tris.insert(s);
        }
        for t in &m.triangles {
            let mut s = t.map(mirror);
            s.sort();
            assert!(tris.contains(&s), "mirror of {t:?} missing");
        }
        // exactly mirrored coordinates, not just within the key's 1e-9 mm
        for p in &m.nodes {
            let q = m.nodes[index[&key(&flip(p))]];
            assert_eq!(q, flip(p));
        }
    }

    #[test]
    fn mesh_is_mirror_symmetric_in_x() {
        for (mx, my, ax) in [(1, 2, 3), (3, 6, 5), (2, 4, 4), (1, 4, 5)] {
            let g = SwimmerGeometry {
                middle_divisions_width: mx,
                middle_divisions_length: my,
                arm_divisions_width: ax,
                hinge_offset: if mx == 3 { 2.0 } else { 0.0 },
                ..SwimmerGeometry::paper_mesh()
            };
            let sw = g.build().unwrap();
            assert_mirror_symmetric(&sw.mesh, |p| Vector3::new(-p.x, p.y, p.z));
            assert_valid_flat_mesh(&sw.mesh);
            assert_eq!(sw.mesh.nodes[sw.tracked_node].x, 0.0);
        }
        // the checkerboard is not
        let checker = SwimmerGeometry {
            mesh_pattern: MeshPattern::Checker,
            ..SwimmerGeometry::paper_mesh()
        };
        let m = checker.build().unwrap().mesh;
        let result = std::panic::catch_unwind(|| {
            assert_mirror_symmetric(&m, |p| Vector3::new(-p.x, p.y, p.z))
        });
        assert!(
            result.is_err(),
            "the checker pattern came out mirror symmetric in x"
        );
    }

    #[test]
    fn table1_arm_grid_is_uniform() {
        let g = SwimmerGeometry::paper_mesh();
        let s = g.arm_s_grid();
        assert_eq!(s.len(), 21);
        for (j, &v) in s.iter().enumerate() {
            assert_eq!(v, 0.5 * j as f64);
        }
        let x = g.arm_x_grid();
        let expected = [-1.0, -1.0 / 3.0, 1.0 / 3.0, 1.0];
        for (a, b) in x.iter().zip(expected) {
            assert!((a - b).abs() < 1e-15);
        }
        assert_eq!(x.len(), 4);
    }

    #[test]
    fn junctions_share_nodes() {
        let sw = table1();
        let m = &sw.mesh;
        let s = 1.0 / 3.0;
        for (name, arm, y) in [
            ("junction-plus", "arm-plus", 1.0),
            ("junction-minus", "arm-minus", -1.0),
        ] {
            let nodes = m.node_set(name).unwrap();
            assert_eq!(nodes.len(), 2);
            assert!((m.nodes[nodes[0]] - Vector3::new(-s, y, 0.0)).norm() < 1e-15);
            assert!((m.nodes[nodes[1]] - Vector3::new(s, y, 0.0)).norm() < 1e-15);
            for &n in nodes {
                for region in ["middle", arm] {
                    let touches = m
                        .triangle_set(region)
                        .unwrap()
                        .iter()
                        .any(|&e| m.triangles[e].contains(&n));
                    assert!(touches, "junction node {n} not in {region}");
                }
            }
            // the shared edge belongs to one middle and one arm triangle
            assert_eq!(m.edges_within(nodes).len(), 1);
        }
    }

    #[test]
    fn tracked_node_at_origin() {
        let sw = table1();
        assert_eq!(sw.mesh.nodes[sw.tracked_node], Vector3::zeros());
        let middle = sw.mesh.triangle_set("middle").unwrap();
        // the 4 middle triangles fan around it
        assert!(middle
            .iter()
            .all(|&e| sw.mesh.triangles[e].contains(&sw.tracked_node)));
        for (nx, ny, n_arm) in [(2, 2, 4), (2, 4, 6), (3, 2, 5), (3, 6, 7), (1, 4, 3)] {
            let g = SwimmerGeometry {
                middle_divisions_width: nx,
                middle_divisions_length: ny,
                arm_divisions_width: n_arm,
                ..SwimmerGeometry::paper_mesh()
            };
            let sw = g.build().unwrap();
            assert_eq!(
                sw.mesh.nodes[sw.tracked_node],
                Vector3::zeros(),
                "{nx}×{ny}"
            );
        }
    }

    #[test]
    fn areas_are_exact() {
        let g = SwimmerGeometry::paper_mesh();
        let sw = g.build().unwrap();
        let m = &sw.mesh;
        let total: f64 = (0..m.triangles.len()).map(|e| m.triangle_area(e)).sum();
        let (s, b, w, l, lm) = (2.0 / 3.0, 2.0, 2.0, 10.0, 1.0);
        assert!(close(total, s * b + 2.0 * w * l, 1e-13));
        assert!(close(set_area(m, "middle"), s * b, 1e-13));
        assert!(close(set_area(m, "arm-plus"), w * l, 1e-13));
        assert!(close(set_area(m, "arm-minus"), w * l, 1e-13));
        let magnetic = set_area(m, "magnetic-plus") + set_area(m, "magnetic-minus");
        assert!(close(magnetic, 2.0 * w * lm, 1e-13));
        // the magnetic triangles are the tips
        for (name, sign) in [("magnetic-plus", 1.0), ("magnetic-minus", -1.0)] {
            for &e in m.triangle_set(name).unwrap() {
                for n in m.triangles[e] {
                    assert!(sign * m.nodes[n].y >= 1.0 + 9.0 - 1e-12);
                }
            }
        }
        assert_eq!(sw.m0_plus, Vector3::y());
        assert_eq!(sw.m0_minus, -Vector3::y());
    }

    #[test]
    fn mesh_is_mirror_symmetric_in_y() {
        for pattern in [MeshPattern::Mirror, MeshPattern::Checker] {
            for g in [
                SwimmerGeometry::paper_mesh(),
                SwimmerGeometry {
                    middle_divisions_width: 3,
                    middle_divisions_length: 6,
                    arm_divisions_width: 5,
                    hinge_offset: 2.0,
                    ..SwimmerGeometry::paper_mesh()
                },
            ] {
                let g = SwimmerGeometry {
                    mesh_pattern: pattern,
                    ..g
                };
                let m = g.build().unwrap().mesh;
                assert_mirror_symmetric(&m, |p| Vector3::new(p.x, -p.y, p.z));
            }
        }
    }

    #[test]
    fn hinges_at_the_junction() {
        let sw = table1();
        let m = &sw.mesh;
        assert_eq!(sw.hinges.len(), 2);
        let s = 1.0 / 3.0;
        for (line, y) in sw.hinges.iter().zip([1.0, -1.0]) {
            let nodes = m.node_set(&line.name).unwrap();
            assert_eq!(nodes.len(), 2);
            assert!((line.a - Vector3::new(-s, y, 0.0)).norm() < 1e-15);
            assert!((line.b - Vector3::new(s, y, 0.0)).norm() < 1e-15);
            assert_eq!(m.nodes_on_segment(line.a, line.b, 1e-9), nodes);
            assert_eq!(m.edge_set(&line.name).unwrap().len(), 1);
            let hinge = Hinge::resolve(m, line, 1e-9).expect("hinge resolves");
            assert_eq!(hinge.nodes, nodes);
        }
        assert_eq!(sw.hinges[0].name, "hinge-plus");
        assert_eq!(sw.hinges[1].name, "hinge-minus");
    }

    #[test]
    fn hinge_offset_cuts_the_arm() {
        let g = SwimmerGeometry {
            hinge_offset: 3.0,
            ..SwimmerGeometry::paper_mesh()
        };
        let sw = g.build().unwrap();
        let m = &sw.mesh;
        assert_eq!(m.triangles.len(), 324);
        // 3 : 6 : 1 mm segments get 6 + 12 + 2 cells: still uniform
        let s = g.arm_s_grid();
        assert_eq!(s.len(), 21);
        assert!(s.contains(&3.0) && s.contains(&9.0));
        for (line, y) in sw.hinges.iter().zip([4.0, -4.0]) {
            let nodes = m.node_set(&line.name).unwrap();
            assert_eq!(nodes.len(), 4);
            assert_eq!(line.a, Vector3::new(-1.0, y, 0.0));
            assert_eq!(line.b, Vector3::new(1.0, y, 0.0));
            let xs: Vec<f64> = nodes.iter().map(|&n| m.nodes[n].x).collect();
            assert!(xs.windows(2).all(|w| w[0] < w[1]));
            let hinge = Hinge::resolve(m, line, 1e-9).expect("hinge resolves");
            assert_eq!(hinge.nodes, nodes);
        }
        // the junction stays shared (monolithic joint)
        assert_eq!(m.node_set("junction-plus").unwrap().len(), 2);
        assert_eq!(m.nodes.len(), 209);

        // an offset that does not fall on the uniform grid gets its own line
        let g = SwimmerGeometry {
            hinge_offset: 1.25,
            ..SwimmerGeometry::paper_mesh()
        };
        let s = g.arm_s_grid();
        assert_eq!(s.len(), 21);
        assert!(s.contains(&1.25) && s.contains(&9.0) && s.contains(&10.0));
        let sw = g.build().unwrap();
        assert_eq!(sw.mesh.node_set("hinge-minus").unwrap().len(), 4);
        assert!(close(set_area(&sw.mesh, "arm-plus"), 20.0, 1e-13));
    }

    #[test]
    fn absent_hinges_leave_monolithic_joints() {
        let g = SwimmerGeometry {
            hinge_plus: false,
            ..SwimmerGeometry::paper_mesh()
        };
        let sw = g.build().unwrap();
        assert_eq!(sw.hinges.len(), 1);
        assert_eq!(sw.hinges[0].name, "hinge-minus");
        assert!(sw.mesh.node_set("hinge-plus").is_err());
        assert_eq!(sw.mesh.node_set("junction-plus").unwrap().len(), 2);
        assert_eq!(sw.mesh.nodes.len(), 209);
        let none = SwimmerGeometry {
            hinge_plus: false,
            hinge_minus: false,
            ..SwimmerGeometry::paper_mesh()
        };
        assert!(none.build().unwrap().hinges.is_empty());
    }

    #[test]
    fn magnetic_segment_can_move_along_the_arm() {
        let g = SwimmerGeometry {
            magnetic_start: Some(4.0),
            ..SwimmerGeometry::paper_mesh()
        };
        let sw = g.build().unwrap();
        let m = &sw.mesh;
        assert_eq!(m.triangles.len(), 324);
        assert!(close(set_area(m, "magnetic-plus"), 2.0, 1e-13));
        assert!(close(set_area(m, "magnetic-minus"), 2.0, 1e-13));
        for (name, sign) in [("magnetic-plus", 1.0), ("magnetic-minus", -1.0)] {
            for &e in m.triangle_set(name).unwrap() {
                for n in m.triangles[e] {
                    let y = sign * m.nodes[n].y;
                    assert!((5.0 - 1e-12..=6.0 + 1e-12).contains(&y), "y = {y}");
                }
            }
        }
        // at the root, and a short segment off the uniform grid
        for (start, l_m) in [(0.0, 1.0), (2.2, 0.3)] {
            let g = SwimmerGeometry {
                arm_elastic_length: 10.0 - l_m,
                arm_magnetic_length: l_m,
                magnetic_start: Some(start),
                ..SwimmerGeometry::paper_mesh()
            };
            let s = g.arm_s_grid();
            assert_eq!(s.len(), 21);
            assert!(s.contains(&start));
            assert!(s.iter().any(|&v| (v - (start + l_m)).abs() < 1e-12));
            let sw = g.build().unwrap();
            assert!(close(set_area(&sw.mesh, "magnetic-plus"), 2.0 * l_m, 1e-12));
            assert_valid_flat_mesh(&sw.mesh);
        }
    }

    #[test]
    fn short_tip_keeps_the_division_count() {
        // L* = 0.05: 9.5 + 0.5, still on the uniform 0.5 grid; L* = 0.03: 9.7 + 0.3
        for (l_e, l_m, tip_cells) in [(9.5, 0.5, 1), (9.7, 0.3, 1), (0.0, 10.0, 20)] {
            let g = SwimmerGeometry {
                arm_elastic_length: l_e,
                arm_magnetic_length: l_m,
                ..SwimmerGeometry::paper_mesh()
            };
            let sw = g.build().unwrap();
            assert_eq!(sw.mesh.triangles.len(), 324);
            assert_eq!(sw.magnetic_plus.len(), 8 * tip_cells);
            assert!(close(
                set_area(&sw.mesh, "magnetic-minus"),
                2.0 * l_m,
                1e-12
            ));
        }
    }

    #[test]
    fn other_meshes_count_as_predicted() {
        // (middle x, middle y, arm x, arm y): nodes per the module docs
        for (nx, ny, ax, ay) in [(2, 4, 4, 10), (3, 2, 5, 7), (1, 6, 5, 30), (3, 4, 3, 5)] {
            let s = if ax == nx { 2.0 } else { 2.0 / 3.0 };
            let g = SwimmerGeometry {
                middle_width: s,
                middle_divisions_width: nx,
                middle_divisions_length: ny,
                arm_divisions_width: ax,
                arm_divisions_length: ay,
                ..SwimmerGeometry::paper_mesh()
            };
            let sw = g.build().unwrap();
            let m = &sw.mesh;
            // odd counts across: a centre node in every crossed cell of the middle column
            // (the middle piece's band about y = 0 has one already) and of the arms'
            let odd = |n: usize| usize::from(!n.is_multiple_of(2));
            let (middle_crossed, arm_crossed) = (odd(nx) * (ny - 2), odd(ax) * ay);
            let middle_nodes = (nx + 1) * (ny + 1) - odd(nx) + middle_crossed;
            let arm_nodes = (ax + 1) * (ay + 1) - (nx + 1) + arm_crossed;
            assert_eq!(
                m.nodes.len(),
                middle_nodes + 2 * arm_nodes,
                "{nx} {ny} {ax} {ay}"
            );
            assert_eq!(
                m.triangles.len(),
                2 * nx * ny + 4 * ax * ay + 2 * middle_crossed + 4 * arm_crossed
            );
            assert_eq!(m.node_set("hinge-plus").unwrap().len(), nx + 1);
            assert_valid_flat_mesh(m);
            assert_no_duplicate_nodes(m, 1e-6);
            assert!(close(boundary_length(m), outline_length(&g), 1e-12));
            let total: f64 = (0..m.triangles.len()).map(|e| m.triangle_area(e)).sum();
            assert!(close(total, s * 2.0 + 2.0 * 2.0 * 10.0, 1e-13));
            for line in &sw.hinges {
                Hinge::resolve(m, line, 1e-9).expect("hinge resolves");
            }
        }
    }

    #[test]
    fn fig11_widths_mesh() {
        // Fig. 11: S from 1/6 to 4/3 (B = 2) and B from 0.5 to 4 (S = 2/3)
        for s in [1.0 / 6.0, 1.0 / 3.0, 2.0 / 3.0, 4.0 / 3.0] {
            let g = SwimmerGeometry {
                middle_width: s,
                ..SwimmerGeometry::paper_mesh()
            };
            let sw = g.build().unwrap();
            assert_eq!(sw.mesh.triangles.len(), 324);
            assert!(close(set_area(&sw.mesh, "middle"), 2.0 * s, 1e-13));
        }
        for b in [0.5, 1.0, 2.0, 4.0] {
            let g = SwimmerGeometry {
                middle_length: b,
                ..SwimmerGeometry::paper_mesh()
            };
            let sw = g.build().unwrap();
            assert_eq!(sw.body_length, b + 20.0);
            assert!(close(set_area(&sw.mesh, "middle"), b * 2.0 / 3.0, 1e-13));
        }
    }

    /// Cell sizes of a grid.
    fn sizes(grid: &[f64]) -> Vec<f64> {
        grid.windows(2).map(|w| w[1] - w[0]).collect()
    }

    #[test]
    fn side_grading_grades_across_only() {
        let uniform = SwimmerGeometry {
            arm_divisions_width: 9,
            ..SwimmerGeometry::paper_mesh()
        };
        let sided = SwimmerGeometry {
            side_grading: Some(2.0),
            ..uniform.clone()
        };
        // along the arm nothing moves
        assert_eq!(sided.arm_s_grid(), uniform.arm_s_grid());
        let x = sided.arm_x_grid();
        assert_eq!(x.len(), 10);
        let h = sizes(&x);
        // mirror symmetric, the middle strip unchanged, the outer cells shrinking towards the
        // sides as (1 − i/k)² does: the last cell is 1/k² of the outer segment (k = 4)
        for i in 0..x.len() {
            assert_eq!(x[i], -x[x.len() - 1 - i]);
        }
        assert_eq!(&x[4..6], &uniform.arm_x_grid()[4..6]);
        let outer = 0.5 * (sided.arm_width - sided.middle_width);
        assert!((h[8] - outer / 16.0).abs() < 1e-12, "{h:?}");
        assert!(h[5..].windows(2).all(|w| w[1] < w[0]));
        let bad = SwimmerGeometry {
            side_grading: Some(0.5),
            ..uniform
        };
        let e = bad.validate().unwrap_err().to_string();
        assert!(e.contains("side_grading") && e.contains("[1, 3]"), "{e}");
    }

    #[test]
    fn edge_grading_one_is_the_uniform_mesh() {
        // p = 1 takes the pre-grading code path: the same grid values, bit for bit
        for (d, start) in [
            (0.0, None),
            (1.25, None),
            (0.0, Some(4.0)),
            (3.0, Some(0.0)),
        ] {
            let g = SwimmerGeometry {
                hinge_offset: d,
                magnetic_start: start,
                arm_divisions_width: 5,
                ..SwimmerGeometry::paper_mesh()
            };
            let graded = SwimmerGeometry {
                edge_grading: 1.0 + 1e-15,
                ..g.clone()
            };
            assert_eq!(g.edge_grading, 1.0);
            let s = g.arm_s_grid();
            // piecewise uniform between the forced lines, exactly as `segment` spaces them
            let forced = [
                0.0,
                d,
                g.magnetic_interval().0,
                g.magnetic_interval().1,
                10.0,
            ];
            for w in s.windows(2) {
                let inside = forced.iter().all(|&f| !(f > w[0] && f < w[1]));
                assert!(inside, "a forced line inside a cell");
            }
            // the outer segments equally spaced by `segment`, as before the grading
            let x = g.arm_x_grid();
            let outer = segment(0.5 * g.middle_width, 1.0, 2);
            let mut expected: Vec<f64> = outer.iter().rev().map(|x| -x).collect();
            expected.extend_from_slice(&outer);
            assert_eq!(x, expected);
            // a grading a hair above 1 moves the nodes by round-off only
            for (a, b) in s.iter().zip(graded.arm_s_grid()) {
                assert!((a - b).abs() < 1e-12, "{a} {b}");
            }
        }
        let s = SwimmerGeometry::paper_mesh().arm_s_grid();
        assert_eq!(s, (0..=20).map(|j| 0.5 * j as f64).collect::<Vec<_>>());
        let sw = table1();
        assert_eq!(sw.mesh.nodes.len(), 209);
        for p in &sw.mesh.nodes {
            // every arm node on the uniform 0.5 mm rows (grid rows or crossed centres)
            if p.y.abs() > 1.0 {
                let rows = 4.0 * (p.y.abs() - 1.0);
                assert_eq!(rows, rows.round());
            }
        }
    }

    #[test]
    fn graded_arm_keeps_forced_lines_and_grades_towards_the_edges() {
        for p in [1.5, 2.0, 3.0] {
            for n in [5, 10, 20, 40, 80] {
                for (d, start, l_e) in [
                    (0.0, None, 9.0),
                    (1.25, None, 9.0),
                    (3.0, Some(4.0), 9.0),
                    (0.0, Some(0.0), 9.0),
                    (0.0, None, 0.0),
                    (0.0, None, 9.7),
                ] {
                    let g = SwimmerGeometry {
                        hinge_offset: d,
                        magnetic_start: start,
                        arm_elastic_length: l_e,
                        arm_magnetic_length: 10.0 - l_e,
                        arm_divisions_length: n,
                        edge_grading: p,
                        ..SwimmerGeometry::paper_mesh()
                    };
                    let s = g.arm_s_grid();
                    let (m0, m1) = g.magnetic_interval();
                    assert_eq!(s.len(), n + 1, "{p} {n} {d}");
                    for f in [0.0, d, m0, m1, 10.0] {
                        assert!(s.contains(&f), "{p} {n}: line {f} lost");
                    }
                    let h = sizes(&s);
                    assert!(h.iter().all(|&c| c > 0.0));
                    // the end cells are the smallest of their halves, and a single segment
                    // (no interior forced line) grows monotonically towards the middle
                    let half = h.len() / 2;
                    let min = |c: &[f64]| c.iter().copied().fold(f64::INFINITY, f64::min);
                    if n >= 10 {
                        assert_eq!(h[0], min(&h[..half.max(1)]), "{p} {n} {d} {start:?}");
                        assert_eq!(h[n - 1], min(&h[half..]), "{p} {n} {d} {start:?}");
                    }
                    if l_e == 0.0 {
                        let peak = h.iter().copied().fold(0.0, f64::max);
                        let top = h.iter().position(|&c| c == peak).unwrap();
                        assert!(h[..=top].windows(2).all(|w| w[0] <= w[1] * (1.0 + 1e-12)));
                        assert!(h[top..].windows(2).all(|w| w[0] >= w[1] * (1.0 - 1e-12)));
                    }
                }
            }
        }
    }

    #[test]
    fn graded_table1_arm_follows_the_law() {
        // Table 1 at p = 2: the tip segment [9, 10] mm is 0.224 of the arm in t, so it gets
        // 5 of 20 cells (the elastic segment 15), and the cell sizes rise from both ends
        // towards the middle of the arm monotonically, across the line s = 9 mm too
        for n in [10, 20, 40, 80] {
            let g = SwimmerGeometry {
                arm_divisions_length: n,
                edge_grading: 2.0,
                ..SwimmerGeometry::paper_mesh()
            };
            let s = g.arm_s_grid();
            let h = sizes(&s);
            let top = h
                .iter()
                .position(|&c| c == h.iter().copied().fold(0.0, f64::max))
                .unwrap();
            assert!(h[..=top].windows(2).all(|w| w[0] <= w[1]), "{n}: {h:?}");
            assert!(h[top..].windows(2).all(|w| w[0] >= w[1]), "{n}: {h:?}");
            // the root cell: 15 cells over t ∈ [0, 0.776] (n = 20), s = L (2t)²/2
            if n == 20 {
                let tip_cells = s.iter().filter(|&&v| v > 9.0).count();
                assert_eq!(tip_cells, 5);
                let t1 = along_inverse(0.9, 2.0) / 15.0;
                assert!((s[1] - 10.0 * 0.5 * (2.0 * t1).powi(2)).abs() < 1e-14);
                // about a tenth of the uniform 0.5 mm at both ends
                assert!(h[0] < 0.06 && h[19] < 0.05, "{h:?}");
            }
        }
    }

    #[test]
    fn graded_width_packs_the_outer_segments_towards_the_sides() {
        for (mx, ax) in [(1, 5), (1, 7), (3, 9), (2, 6)] {
            let g = SwimmerGeometry {
                middle_divisions_width: mx,
                arm_divisions_width: ax,
                edge_grading: 2.0,
                ..SwimmerGeometry::paper_mesh()
            };
            let x = g.arm_x_grid();
            assert_eq!(x.len(), ax + 1);
            let k = (ax - mx) / 2;
            assert_eq!(x[0], -1.0);
            assert_eq!(x[ax], 1.0);
            assert_eq!(x[k], -1.0 / 3.0);
            assert_eq!(x[ax - k], 1.0 / 3.0);
            // the middle segment is the middle piece's grid, unchanged
            assert_eq!(x[k..=ax - k].to_vec(), g.middle_x_grid());
            for i in 0..=ax {
                assert_eq!(x[i], -x[ax - i], "not mirror symmetric");
            }
            // the outer cells shrink towards x = ±W/2, the side cell (W − S)/2/k² wide
            let h = sizes(&x[ax - k..]);
            assert!(h.windows(2).all(|w| w[0] > w[1]), "{h:?}");
            let side = (1.0 - 1.0 / 3.0) / (k * k) as f64;
            assert!((h[k - 1] - side).abs() < 1e-15);
        }
        // one cell per outer segment has nothing to grade
        let g = SwimmerGeometry {
            edge_grading: 2.0,
            ..SwimmerGeometry::paper_mesh()
        };
        assert_eq!(g.arm_x_grid(), SwimmerGeometry::paper_mesh().arm_x_grid());
    }

    #[test]
    fn graded_meshes_are_symmetric_valid_and_exact_in_area() {
        for (p, ax, ay, d) in [(1.5, 3, 20, 0.0), (2.0, 5, 40, 0.0), (3.0, 7, 10, 2.0)] {
            let g = SwimmerGeometry {
                edge_grading: p,
                arm_divisions_width: ax,
                arm_divisions_length: ay,
                hinge_offset: d,
                ..SwimmerGeometry::paper_mesh()
            };
            let sw = g.build().unwrap();
            let m = &sw.mesh;
            assert_mirror_symmetric(m, |p| Vector3::new(-p.x, p.y, p.z));
            assert_mirror_symmetric(m, |p| Vector3::new(p.x, -p.y, p.z));
            assert_valid_flat_mesh(m);
            assert_no_duplicate_nodes(m, 1e-6);
            assert_eq!(m.nodes[sw.tracked_node], Vector3::zeros());
            // the same counts as the uniform mesh
            let uniform = SwimmerGeometry {
                edge_grading: 1.0,
                ..g.clone()
            };
            let u = uniform.build().unwrap();
            assert_eq!(m.nodes.len(), u.mesh.nodes.len());
            assert_eq!(m.triangles.len(), u.mesh.triangles.len());
            let total: f64 = (0..m.triangles.len()).map(|e| m.triangle_area(e)).sum();
            assert!(close(total, 2.0 / 3.0 * 2.0 + 2.0 * 2.0 * 10.0, 1e-13));
            assert!(close(set_area(m, "arm-plus"), 20.0, 1e-13));
            assert!(close(set_area(m, "arm-minus"), 20.0, 1e-13));
            assert!(close(set_area(m, "magnetic-plus"), 2.0, 1e-13));
            assert!(close(set_area(m, "magnetic-minus"), 2.0, 1e-13));
            assert!(close(boundary_length(m), outline_length(&g), 1e-12));
            for line in &sw.hinges {
                Hinge::resolve(m, line, 1e-9).expect("hinge resolves");
            }
        }
    }

    fn error_of(g: SwimmerGeometry) -> String {
        g.validate().expect_err("invalid geometry").to_string()
    }

    #[test]
    fn validation_names_the_field() {
        let d = SwimmerGeometry::paper_mesh;
        assert_eq!(
            error_of(SwimmerGeometry {
                arm_width: 0.0,
                ..d()
            }),
            "'arm_width' must be finite and > 0 (mm), got 0"
        );
        assert_eq!(
            error_of(SwimmerGeometry {
                thickness: f64::NAN,
                ..d()
            }),
            "'thickness' must be finite and > 0 (mm), got NaN"
        );
        assert!(error_of(SwimmerGeometry {
            arm_elastic_length: -1.0,
            ..d()
        })
        .starts_with("'arm_elastic_length' must be finite and ≥ 0"));
        assert_eq!(
            error_of(SwimmerGeometry {
                arm_divisions_length: 0,
                ..d()
            }),
            "'arm_divisions_length' must be an integer in 1..=1000, got 0"
        );
        assert_eq!(
            error_of(SwimmerGeometry {
                middle_divisions_width: 1001,
                ..d()
            }),
            "'middle_divisions_width' must be an integer in 1..=1000, got 1001"
        );
        assert!(error_of(SwimmerGeometry {
            middle_divisions_length: 3,
            ..d()
        })
        .starts_with("'middle_divisions_length' must be even"));
        assert_eq!(
            error_of(SwimmerGeometry {
                middle_width: 3.0,
                ..d()
            }),
            "'middle_width' must be ≤ arm_width = 2 mm, got 3"
        );
        for n in [1, 2, 4] {
            let e = error_of(SwimmerGeometry {
                arm_divisions_width: n,
                ..d()
            });
            assert!(e.starts_with("'arm_divisions_width' must be middle_divisions_width + 2k"));
            assert!(e.ends_with(&format!("one of 3, 5, 7, …, got {n}")), "{e}");
        }
        assert_eq!(
            error_of(SwimmerGeometry {
                middle_width: 2.0,
                ..d()
            }),
            "'arm_divisions_width' must be equal to middle_divisions_width = 1 when \
             middle_width = arm_width, got 3"
        );
        assert_eq!(
            error_of(SwimmerGeometry {
                thickness: 2.0,
                ..d()
            }),
            "'thickness' must be finite, > 0 and < arm_width = 2 mm, got 2"
        );
        assert!(error_of(SwimmerGeometry {
            magnetic_start: Some(9.5),
            ..d()
        })
        .starts_with("'magnetic_start' must be in [0, arm_elastic_length] = [0, 9] mm"));
        assert!(error_of(SwimmerGeometry {
            magnetic_start: Some(-0.1),
            ..d()
        })
        .ends_with("got -0.1"));
        for bad in [-1.0, 9.5, 10.0, f64::INFINITY] {
            assert_eq!(
                error_of(SwimmerGeometry {
                    hinge_offset: bad,
                    ..d()
                }),
                format!(
                    "'hinge_offset' must be in [0, L) = [0, 10) mm and outside the magnetic \
                     segment (9, 10) mm, got {bad}"
                )
            );
        }
        for bad in [0.5, 3.5, f64::NAN] {
            assert_eq!(
                error_of(SwimmerGeometry {
                    edge_grading: bad,
                    ..d()
                }),
                format!(
                    "'edge_grading' must be in [1, 3] (1: uniform cells; larger packs the \
                     arm's cells towards its free edges), got {bad}"
                )
            );
        }
        assert!(SwimmerGeometry {
            hinge_offset: 9.0,
            ..d()
        }
        .validate()
        .is_ok());
        assert!(SwimmerGeometry {
            middle_width: 2.0,
            arm_divisions_width: 1,
            ..d()
        }
        .build()
        .is_ok());
        // build refuses what validate refuses
        assert!(SwimmerGeometry {
            arm_width: -2.0,
            ..d()
        }
        .build()
        .is_err());
    }

    #[test]
    fn serde_round_trip_and_defaults() {
        let g = SwimmerGeometry {
            hinge_offset: 2.0,
            magnetic_start: Some(3.0),
            ..SwimmerGeometry::paper_mesh()
        };
        let text = toml::to_string(&g).unwrap();
        let back: SwimmerGeometry = toml::from_str(&text).unwrap();
        assert_eq!(back, g);
        let text = toml::to_string(&SwimmerGeometry::paper_mesh()).unwrap();
        assert!(!text.contains("magnetic_start"));
        let partial: SwimmerGeometry = toml::from_str("arm_elastic_length = 5.0").unwrap();
        assert_eq!(partial.magnetic_interval(), (5.0, 6.0));
        assert_eq!(partial.arm_divisions_length, 20);
        let err = toml::from_str::<SwimmerGeometry>("arm_lenght = 5.0").unwrap_err();
        assert!(err.to_string().contains("arm_lenght"));
    }
}
