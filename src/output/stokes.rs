//! The output files of a resistance run: `preset.toml` (resolved), `summary.json` (forces,
//! torques, sizes, timings, the Stokes-law or thin-disk reference when it applies), `surface.vtu` (every
//! body's surface with tractions and velocities, for ParaView), `field.csv` and `field.png`
//! (the flow speed on the field slice).

use super::csv::write_csv;
use super::heatmap::{write_heatmap_png, Heatmap};
use super::json::write_json;
use super::vtk::{write_vtu, DataArray, UnstructuredGrid};
use super::OutputError;
use crate::preset::{FieldPlane, FieldSlice, ResistancePreset, Scene};
use crate::reference::{StokesReference, ThinDiskReference};
use crate::stokes::field::FieldValues;
use crate::stokes::resistance_matrix::ResistanceMatrix;
use crate::stokes::{BodyResult, ResistanceScene, ResistanceSolution};
use std::path::{Path, PathBuf};

/// Header of `field.csv`.
pub const FIELD_HEADER: [&str; 6] = ["x", "y", "z", "ux", "uy", "uz"];

/// Wall times of the stages (s).
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct Timings {
    /// Building (or reading) and checking the meshes.
    pub mesh_s: f64,
    /// Assembling the dense BEM matrix.
    pub assembly_s: f64,
    /// Factorizing and solving it.
    pub solve_s: f64,
    /// Evaluating the flow field on the slice.
    pub field_s: f64,
}

/// What `summary.json` holds about the field.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct FieldSummary {
    #[serde(flatten)]
    pub slice: FieldSlice,
    /// Points evaluated (outside every closed body).
    pub evaluated: usize,
    /// Points inside a closed body, written as NaN.
    pub masked: usize,
    /// Largest |u| on the slice (mm/s).
    pub max_speed: f64,
}

/// What `summary.json` holds. Forces in N, torques in N·mm, lengths in mm, times in s.
#[derive(Clone, Debug, serde::Serialize)]
pub struct ResistanceSummary {
    /// The preset's name.
    pub preset: String,
    pub description: String,
    pub scene: Scene,
    /// Wall time of the whole run, meshes to field (s).
    pub wall_time_s: f64,
    /// Dynamic viscosity μ (N·s/mm²).
    pub viscosity: f64,
    /// Triangles over all bodies.
    pub elements: usize,
    /// Nodes over all bodies.
    pub nodes: usize,
    /// Unknowns of the dense system (3 per node + 1 per closed surface).
    pub unknowns: usize,
    pub timings: Timings,
    /// Per body: force and torque of the fluid on it, its torque point and mesh size.
    pub bodies: Vec<BodyResult>,
    /// Stokes' law, for a single rigidly translating sphere mesh; `null` otherwise.
    pub reference: Option<StokesReference>,
    /// The thin disk's closed-form force and torque, for a single rigid disk moving about its
    /// centre; absent otherwise.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub disk_reference: Option<ThinDiskReference>,
    /// The moving bodies' 6N × 6N resistance matrix, (F, T) = −R (U, Ω), from the same
    /// factorisation, with its symmetry and positive-definiteness checks; `null` when every
    /// body is a still wall.
    pub resistance_matrix: Option<ResistanceMatrix>,
    pub field: FieldSummary,
}

/// Paths of the files [`write_run`] produced.
#[derive(Clone, Debug)]
pub struct RunFiles {
    pub dir: PathBuf,
    pub preset: PathBuf,
    pub summary: PathBuf,
    pub surface: PathBuf,
    pub field_csv: PathBuf,
    pub field_png: PathBuf,
}

/// The summary of a solved scene.
pub fn summary(
    preset: &ResistancePreset,
    scene: &ResistanceScene,
    solution: &ResistanceSolution,
    field: &FieldValues,
    timings: Timings,
    wall_time_s: f64,
) -> ResistanceSummary {
    let elements = scene.bodies.iter().map(|b| b.mesh.triangles.len()).sum();
    let nodes = scene.bodies.iter().map(|b| b.mesh.nodes.len()).sum();
    let (reference, disk_reference) = match solution.bodies.as_slice() {
        [only] => (
            preset.stokes_reference(only.force),
            preset.disk_reference((only.force, only.torque)),
        ),
        _ => (None, None),
    };
    let masked = field.masked();
    ResistanceSummary {
        preset: preset.name.clone(),
        description: preset.description.clone(),
        scene: Scene::Resistance,
        wall_time_s,
        viscosity: scene.viscosity,
        elements,
        nodes,
        unknowns: solution.unknowns,
        timings,
        bodies: solution.bodies.clone(),
        reference,
        disk_reference,
        resistance_matrix: solution.resistance.clone(),
        field: FieldSummary {
            slice: field.slice.clone(),
            evaluated: field.points.len() - masked,
            masked,
            max_speed: field.max_speed(),
        },
    }
}

/// Writes `preset.toml`, `summary.json`, `surface.vtu`, `field.csv` and `field.png` into `dir`
/// (created).
pub fn write_run(
    dir: &Path,
    preset: &ResistancePreset,
    scene: &ResistanceScene,
    solution: &ResistanceSolution,
    field: &FieldValues,
    summary: &ResistanceSummary,
) -> Result<RunFiles, OutputError> {
    let files = RunFiles {
        dir: dir.to_path_buf(),
        preset: dir.join("preset.toml"),
        summary: dir.join("summary.json"),
        surface: dir.join("surface.vtu"),
        field_csv: dir.join("field.csv"),
        field_png: dir.join("field.png"),
    };
    super::write_preset_toml(&files.preset, preset.to_toml_string())?;
    write_json(&files.summary, summary)?;
    let surface = surface_grid(scene, solution).map_err(|message| OutputError::Data {
        path: files.surface.clone(),
        message,
    })?;
    write_vtu(&files.surface, &surface)?;
    write_csv(&files.field_csv, &FIELD_HEADER, &field_rows(field))?;
    write_heatmap_png(&field_map(preset, scene, field), &files.field_png)?;
    Ok(files)
}

/// Every body's surface in one grid: point data `traction` (N/mm²), `traction_magnitude`
/// and `velocity` (the prescribed surface velocity, mm/s); cell data `body` (the index).
pub fn surface_grid(
    scene: &ResistanceScene,
    solution: &ResistanceSolution,
) -> Result<UnstructuredGrid, String> {
    if solution.tractions.len() != scene.bodies.len() {
        return Err(format!(
            "{} traction lists for {} bodies",
            solution.tractions.len(),
            scene.bodies.len()
        ));
    }
    let mut grid = UnstructuredGrid::default();
    let (mut traction, mut magnitude, mut velocity, mut body_index) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for (b, (body, tractions)) in scene.bodies.iter().zip(&solution.tractions).enumerate() {
        if tractions.len() != body.mesh.nodes.len() {
            return Err(format!(
                "body '{}': {} tractions for {} nodes",
                body.name,
                tractions.len(),
                body.mesh.nodes.len()
            ));
        }
        let offset = grid.points.len();
        for (x, t) in body.mesh.nodes.iter().zip(tractions) {
            grid.points.push([x.x, x.y, x.z]);
            traction.push([t.x, t.y, t.z]);
            magnitude.push(t.norm());
            let u = body.motion.velocity_at(x);
            velocity.push([u.x, u.y, u.z]);
        }
        for t in &body.mesh.triangles {
            grid.triangles.push(t.map(|i| i + offset));
            body_index.push(b as i32);
        }
    }
    grid.point_data = vec![
        DataArray::vectors("traction", &traction),
        DataArray::scalars("traction_magnitude", magnitude),
        DataArray::vectors("velocity", &velocity),
    ];
    grid.cell_data = vec![DataArray::integers("body", body_index)];
    Ok(grid)
}

/// One `[x, y, z, ux, uy, uz]` row per field point (NaN velocities inside bodies).
pub fn field_rows(field: &FieldValues) -> Vec<Vec<f64>> {
    field
        .points
        .iter()
        .zip(&field.velocity)
        .map(|(p, u)| vec![p.x, p.y, p.z, u.x, u.y, u.z])
        .collect()
}

/// The heat map of |u| on the slice, with the bodies' cross-sections drawn over it.
pub fn field_map(
    preset: &ResistancePreset,
    scene: &ResistanceScene,
    field: &FieldValues,
) -> Heatmap {
    let slice = &field.slice;
    let [a, b] = slice.plane.axes();
    let axis = ["x", "y", "z"];
    let normal = slice.plane.normal_axis();
    let title = format!(
        "{}: flow speed on the {} plane {} = {} mm (grey: inside a body)",
        preset.name,
        slice.plane.as_str(),
        axis[normal],
        trim(slice.center[normal]),
    );
    let speed: Vec<f64> = field.velocity.iter().map(|u| u.norm()).collect();
    let mut map = Heatmap::new(
        title,
        format!("{} (mm)", axis[a]),
        format!("{} (mm)", axis[b]),
        "|u| (mm/s)",
        slice.range(0),
        slice.range(1),
        (slice.points, slice.points),
        speed,
    );
    map.value_range = Some((0.0, field.max_speed()));
    map.lines = scene
        .bodies
        .iter()
        .flat_map(|body| cross_section(&body.mesh, slice.plane, slice.center[normal]))
        .collect();
    map
}

fn trim(x: f64) -> String {
    let s = format!("{x:.4}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" {
        "0".into()
    } else {
        s.to_string()
    }
}

/// Where a cut through a mesh passes: a node on the plane, or the crossing of an edge (its
/// node indices in increasing order, so both triangles sharing it compute the same point).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
enum Cut {
    Node(usize),
    Edge(usize, usize),
}

/// The polylines where `mesh` cuts the coordinate plane `plane` at `level`, in the plane's
/// axes (a closed loop repeats its first point at the end); triangles lying in the plane give
/// their edges.
pub fn cross_section(
    mesh: &crate::mesh::Mesh,
    plane: FieldPlane,
    level: f64,
) -> Vec<Vec<(f64, f64)>> {
    let [a, b] = plane.axes();
    let n = plane.normal_axis();
    let nodes = &mesh.nodes;
    let d = |i: usize| nodes[i][n] - level;
    let mut segments: Vec<[Cut; 2]> = Vec::new();
    for t in &mesh.triangles {
        if t.iter().all(|&i| d(i) == 0.0) {
            for k in 0..3 {
                segments.push([Cut::Node(t[k]), Cut::Node(t[(k + 1) % 3])]);
            }
            continue;
        }
        let mut cuts = Vec::with_capacity(2);
        for k in 0..3 {
            let (i, j) = (t[k], t[(k + 1) % 3]);
            if d(i) == 0.0 {
                cuts.push(Cut::Node(i));
            } else if d(i) * d(j) < 0.0 {
                cuts.push(Cut::Edge(i.min(j), i.max(j)));
            }
        }
        if let [p, q] = cuts[..] {
            segments.push([p, q]);
        }
    }
    // An edge lying in the plane comes from both of its triangles: keep one.
    for s in &mut segments {
        s.sort();
    }
    segments.sort();
    segments.dedup();
    let point = |cut: Cut| {
        let x = match cut {
            Cut::Node(i) => nodes[i],
            Cut::Edge(i, j) => {
                let s = d(i) / (d(i) - d(j));
                nodes[i] + (nodes[j] - nodes[i]) * s
            }
        };
        (x[a], x[b])
    };
    chain(&segments)
        .into_iter()
        .map(|line| line.into_iter().map(point).collect())
        .collect()
}

/// Joins segments that share end points into polylines.
fn chain(segments: &[[Cut; 2]]) -> Vec<Vec<Cut>> {
    let mut at: std::collections::HashMap<Cut, Vec<usize>> = std::collections::HashMap::new();
    for (k, s) in segments.iter().enumerate() {
        for &c in s {
            at.entry(c).or_default().push(k);
        }
    }
    let mut used = vec![false; segments.len()];
    let mut lines = Vec::new();
    for start in 0..segments.len() {
        if used[start] {
            continue;
        }
        used[start] = true;
        let mut line = std::collections::VecDeque::from(segments[start].to_vec());
        for forward in [true, false] {
            loop {
                let end = if forward { line.back() } else { line.front() };
                let Some(&end) = end else { break };
                let next = at[&end].iter().copied().find(|&k| !used[k]);
                let Some(k) = next else { break };
                used[k] = true;
                let [p, q] = segments[k];
                let other = if p == end { q } else { p };
                if forward {
                    line.push_back(other);
                } else {
                    line.push_front(other);
                }
            }
        }
        lines.push(line.into_iter().collect());
    }
    lines
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::Mesh;
    use nalgebra::Vector3;

    #[test]
    fn cross_sections_of_a_sphere_and_a_plate() {
        let sphere = Mesh::icosphere(Vector3::zeros(), 1.0, 2);
        let loops = cross_section(&sphere, FieldPlane::Xz, 0.0);
        assert_eq!(loops.len(), 1, "one closed curve: {loops:?}");
        let circle = &loops[0];
        assert!(
            circle.len() > 16 && circle.first() == circle.last(),
            "{circle:?}"
        );
        for (x, z) in circle {
            let r = (x * x + z * z).sqrt();
            assert!(r <= 1.0 + 1e-12 && r > 0.9, "{r}");
        }
        let off_centre = cross_section(&sphere, FieldPlane::Xy, 0.37);
        assert_eq!(off_centre.len(), 1);
        let plate = Mesh::square_plate(Vector3::zeros(), 2.0, 4, 1.0);
        // The plate z = 0 cut by the plane y = 0 (through a row of nodes): the line z = 0.
        let lines = cross_section(&plate, FieldPlane::Xz, 0.0);
        assert_eq!(lines.len(), 1, "{lines:?}");
        assert!(lines[0].iter().all(|&(_, z)| z == 0.0));
        let xs: Vec<f64> = lines[0].iter().map(|p| p.0).collect();
        assert_eq!(xs.len(), 5);
        assert_eq!((xs[0].min(xs[4]), xs[0].max(xs[4])), (-1.0, 1.0));
        // In its own plane the plate gives each of its 3·4² + 2·4 edges once.
        let edges: usize = cross_section(&plate, FieldPlane::Xy, 0.0)
            .iter()
            .map(|l| l.len() - 1)
            .sum();
        assert_eq!(edges, 56);
    }
}
