//! Mesh benchmarks: `cargo bench --bench mesh`.
//!
//! The self-intersection test a swimmer run makes after every step, on Table 1's mesh
//! (3 × 20 cells per arm) and on a 3000-node swimmer (9 × 150 cells per arm), flat (no pair
//! intersects) and with both arms folded through each other (many candidate and real pairs).

use magswim::mesh::{Mesh, SwimmerGeometry};

fn main() {
    divan::main();
}

/// Table 1's swimmer on the paper's mesh, or the fine one with about 3000 nodes.
fn swimmer(fine: bool) -> (SwimmerGeometry, Mesh) {
    let mut g = SwimmerGeometry::paper_mesh();
    if fine {
        g.middle_divisions_width = 3;
        g.middle_divisions_length = 10;
        g.arm_divisions_width = 9;
        g.arm_divisions_length = 150;
    }
    let mesh = g.build().expect("valid geometry").mesh;
    (g, mesh)
}

/// Both arms rotated about their hinge lines by 116° towards −z, so that they cross 2.25 mm
/// from their roots.
fn folded(fine: bool) -> Mesh {
    let (g, mut mesh) = swimmer(fine);
    g.fold_arms(&mut mesh, (-4.0_f64 / 9.0).acos());
    mesh
}

#[divan::bench(args = [false, true])]
fn flat_swimmer(bencher: divan::Bencher, fine: bool) {
    let (_, mesh) = swimmer(fine);
    eprintln!(
        "flat, {} nodes, {} triangles",
        mesh.nodes.len(),
        mesh.triangles.len()
    );
    bencher.bench_local(|| divan::black_box(mesh.self_intersections()));
}

#[divan::bench(args = [false, true])]
fn folded_swimmer(bencher: divan::Bencher, fine: bool) {
    let mesh = folded(fine);
    eprintln!(
        "folded, {} nodes: {} intersecting pairs",
        mesh.nodes.len(),
        mesh.self_intersections().len()
    );
    bencher.bench_local(|| divan::black_box(mesh.self_intersections()));
}
