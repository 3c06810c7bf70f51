//! The cost of a coupled swimmer step against the mesh size (`magswim study cost-model`):
//! Table 1's swimmer on meshes of 169 to about 3000 nodes, a few steps of protocol A's ramp
//! each, whole and as its mirror half, with the time of each part of a step (H assembly,
//! H's LU and its solve with M, the condensed Newton solves, the structural assemblies) and
//! the process's peak memory so far. Each part's cost is fitted by a power law t = c Nᵖ in the
//! solved nodes N over the larger meshes: the dense parts grow as N³ (LU and solves) and
//! N² (assembly), the structure as N.

use crate::mesh::SwimmerGeometry;
use crate::scene::swimmer::{self, BodySource, ProtocolKind, SwimmerSpec};
use crate::solver::coupled::{TransientError, TransientStats};
use std::sync::atomic::AtomicBool;

/// One mesh of the cost model: cells along and across each arm, across and along the
/// middle piece.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
pub struct CostMesh {
    pub along: usize,
    pub across: usize,
    pub middle_width: usize,
    pub middle_length: usize,
}

/// The cost model's meshes, from the paper's (169 nodes, which has no mirror half: its
/// middle piece is one cell across) through the default (303 nodes) to about 3000 nodes.
pub const COST_MESHES: [CostMesh; 7] = [
    CostMesh {
        along: 20,
        across: 3,
        middle_width: 1,
        middle_length: 2,
    },
    CostMesh {
        along: 20,
        across: 6,
        middle_width: 2,
        middle_length: 4,
    },
    CostMesh {
        along: 40,
        across: 6,
        middle_width: 2,
        middle_length: 4,
    },
    CostMesh {
        along: 40,
        across: 12,
        middle_width: 4,
        middle_length: 8,
    },
    CostMesh {
        along: 60,
        across: 14,
        middle_width: 4,
        middle_length: 8,
    },
    CostMesh {
        along: 80,
        across: 14,
        middle_width: 4,
        middle_length: 8,
    },
    CostMesh {
        along: 80,
        across: 18,
        middle_width: 6,
        middle_length: 12,
    },
];

/// The measured cost of one mesh, solved whole or as its mirror half.
#[derive(Clone, Debug, serde::Serialize)]
pub struct CostRow {
    pub mesh: CostMesh,
    /// The whole body's nodes, the nodes solved (half of them and the plane's with the
    /// mirror) and the free DOFs.
    pub nodes: usize,
    pub solved_nodes: usize,
    pub dofs: usize,
    pub mirror_half: bool,
    pub steps: usize,
    pub newton_iterations: usize,
    /// Seconds per step: H assembly, H's LU with its solve against M (K_f), the structural
    /// assemblies, the condensed Newton solves, and the whole step.
    pub h_assembly_s: f64,
    pub h_factor_s: f64,
    pub structure_s: f64,
    pub newton_s: f64,
    pub step_s: f64,
    /// Seconds per Newton iteration of the condensed solve and of the structural assembly.
    pub newton_per_iteration_s: f64,
    pub structure_per_iteration_s: f64,
    /// A periodic step's seconds from these: H assembly + H LU and solve +
    /// [`PERIODIC_ITERATIONS`] × (Newton solve + structure) per iteration. The ramp's first
    /// steps from the flat shape, which the model measures, take many more iterations.
    pub periodic_step_s: f64,
    /// The process's peak resident memory after the run (MB; `None` where unreadable): the
    /// peak so far, so in a study of growing meshes the largest mesh's.
    pub peak_memory_mb: Option<f64>,
}

/// Newton iterations of a periodic step: Table 1 under protocol A on the default mesh, six
/// periods, 612 iterations in 255 steps with the periodic predictor (BDF3 at 32 steps per
/// period; BDF2 at 64 took 924 in 447, and 1054 before the triads turned with the nodes).
pub const PERIODIC_ITERATIONS: f64 = 2.40;

/// A periodic step's wall time (s) against the nodes solved, as measured by this study on
/// two cores (docs/speed.md, "Cost model": Table 1's swimmer from 174 to 1664 solved nodes,
/// the mirror half and the whole body together, at 2.36 iterations a step).
pub const MEASURED_STEP_S: [(f64, f64); 10] = [
    (174.0, 0.024),
    (209.0, 0.034),
    (303.0, 0.078),
    (334.0, 0.093),
    (583.0, 0.386),
    (595.0, 0.468),
    (997.0, 2.188),
    (1101.0, 2.671),
    (1317.0, 3.923),
    (1664.0, 7.397),
];

/// The fitted exponent of a periodic step's cost in the nodes solved (docs/speed.md).
pub const STEP_EXPONENT: f64 = 2.78;

/// The expected wall time of a periodic step (s) on two cores for `solved_nodes`: the
/// measured costs interpolated in log–log, and beyond them extended with the fitted
/// exponent (below the smallest, where fixed costs dominate, held at its cost).
pub fn predicted_step_s(solved_nodes: usize) -> f64 {
    let n = solved_nodes.max(1) as f64;
    let table = &MEASURED_STEP_S;
    let (first, last) = (table[0], table[table.len() - 1]);
    if n <= first.0 {
        return first.1;
    }
    if n >= last.0 {
        return last.1 * (n / last.0).powf(STEP_EXPONENT);
    }
    let k = table
        .iter()
        .position(|&(m, _)| m >= n)
        .unwrap_or(table.len() - 1);
    let ((n0, t0), (n1, t1)) = (table[k - 1], table[k]);
    let w = (n / n0).ln() / (n1 / n0).ln();
    (t0.ln() + w * (t1 / t0).ln()).exp()
}

/// A part of a step's cost, by name, as read from a row (s).
pub type CostPart = (&'static str, fn(&CostRow) -> f64);

/// The parts the cost model fits and plots: a periodic step, and what it is made of.
pub const COST_PARTS: [CostPart; 5] = [
    ("periodic step", |r| r.periodic_step_s),
    ("H assembly", |r| r.h_assembly_s),
    ("H LU + solve with M", |r| r.h_factor_s),
    ("Newton solve (per iteration)", |r| r.newton_per_iteration_s),
    ("structure (per iteration)", |r| r.structure_per_iteration_s),
];

/// Table 1 under protocol A on `mesh`, cut to its first `steps` ramp steps.
pub fn cost_spec(mesh: CostMesh, mirror: bool, steps: usize) -> SwimmerSpec {
    let mut spec = SwimmerSpec::recommended(ProtocolKind::A);
    spec.body = BodySource::Generator(SwimmerGeometry {
        arm_divisions_length: mesh.along,
        arm_divisions_width: mesh.across,
        middle_divisions_width: mesh.middle_width,
        middle_divisions_length: mesh.middle_length,
        ..SwimmerGeometry::default()
    });
    spec.time.mirror_symmetry = mirror;
    spec.truncate(steps as f64 * spec.time.ramp_dt);
    spec
}

/// The process's peak resident memory (MB), from /proc/self/status.
fn peak_memory_mb() -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb / 1024.0)
}

/// Runs `steps` steps of the cost spec on `mesh` and splits their time.
pub fn measure(mesh: CostMesh, mirror: bool, steps: usize) -> Result<CostRow, TransientError> {
    let spec = cost_spec(mesh, mirror, steps);
    let run = swimmer::run(&spec, &mut |_, _| {}, &AtomicBool::new(false))?;
    let t: TransientStats = run.totals();
    let per_step = |s: f64| s / t.steps.max(1) as f64;
    let per_iteration = |s: f64| s / t.newton_iterations.max(1) as f64;
    let solved_nodes = swimmer::mirror_half_of(&spec, &spec.shell_body()?)
        .map_or(run.nodes, |half| half.mesh.nodes.len());
    Ok(CostRow {
        mesh,
        nodes: run.nodes,
        solved_nodes,
        dofs: run.dofs,
        mirror_half: run.mirror_half,
        steps: t.steps,
        newton_iterations: t.newton_iterations,
        h_assembly_s: per_step(t.h_assembly_s),
        h_factor_s: per_step(t.h_factor_s + t.fluid_stiffness_s),
        structure_s: per_step(t.structure_assembly_s),
        newton_s: per_step(t.newton_solve_s),
        step_s: per_step(t.wall_time_s),
        newton_per_iteration_s: per_iteration(t.newton_solve_s),
        structure_per_iteration_s: per_iteration(t.structure_assembly_s),
        periodic_step_s: per_step(t.h_assembly_s + t.h_factor_s + t.fluid_stiffness_s)
            + PERIODIC_ITERATIONS * per_iteration(t.newton_solve_s + t.structure_assembly_s),
        peak_memory_mb: peak_memory_mb(),
    })
}

/// The power law t = c Nᵖ through the points (N, t) by least squares in log–log: (c, p).
/// `None` with fewer than two points of distinct N.
pub fn power_law(points: &[(f64, f64)]) -> Option<(f64, f64)> {
    let logs: Vec<(f64, f64)> = points
        .iter()
        .filter(|(n, t)| *n > 0.0 && *t > 0.0)
        .map(|(n, t)| (n.ln(), t.ln()))
        .collect();
    let k = logs.len() as f64;
    if logs.len() < 2 {
        return None;
    }
    let (mx, my) = logs
        .iter()
        .fold((0.0, 0.0), |(a, b), (x, y)| (a + x / k, b + y / k));
    let (sxy, sxx) = logs.iter().fold((0.0, 0.0), |(a, b), (x, y)| {
        (a + (x - mx) * (y - my), b + (x - mx).powi(2))
    });
    (sxx > 0.0).then(|| {
        let p = sxy / sxx;
        ((my - p * mx).exp(), p)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_predicted_step_passes_through_the_measured_ones_and_grows_with_the_fit() {
        for &(n, t) in &MEASURED_STEP_S {
            assert!((predicted_step_s(n as usize) - t).abs() < 1e-12 * t);
        }
        let (a, b) = (predicted_step_s(174), predicted_step_s(303));
        let mid = predicted_step_s(250);
        assert!(a < mid && mid < b);
        // beyond the table: doubling the nodes multiplies the cost by 2^2.78
        let ratio = predicted_step_s(6656) / predicted_step_s(3328);
        assert!((ratio - 2f64.powf(STEP_EXPONENT)).abs() < 1e-9);
    }

    #[test]
    fn the_power_law_fit_recovers_an_exponent() {
        let points: Vec<(f64, f64)> = [100.0, 300.0, 1000.0, 3000.0]
            .iter()
            .map(|&n: &f64| (n, 2e-9 * n.powf(2.7)))
            .collect();
        let (c, p) = power_law(&points).unwrap();
        assert!(
            (p - 2.7).abs() < 1e-12 && (c / 2e-9 - 1.0).abs() < 1e-9,
            "{c} {p}"
        );
        assert!(power_law(&points[..1]).is_none());
    }

    #[test]
    fn the_meshes_grow_and_the_mirrored_ones_halve() {
        let mut last = 0;
        for (i, &mesh) in COST_MESHES.iter().enumerate() {
            let spec = cost_spec(mesh, true, 1);
            let body = spec.shell_body().unwrap();
            let n = body.mesh.nodes.len();
            assert!(n > last, "{mesh:?}: {n} nodes");
            last = n;
            // the paper's mesh (one cell across the middle) has no mirror half
            let half = swimmer::mirror_half_of(&spec, &body);
            assert_eq!(half.is_some(), i > 0, "{mesh:?}");
        }
        assert!(
            (2500..=3500).contains(&last),
            "the largest mesh: {last} nodes"
        );
    }
}
