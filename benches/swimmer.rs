//! Coupled swimmer benchmarks: `cargo bench --bench swimmer`.
//!
//! Table 1's swimmer on the default mesh (6 × 20 cells per arm, 303 nodes), whole and as its
//! mirror half (174 nodes solved):
//! - the H assembly of one step (the half with each element's mirror image);
//! - three coupled steps of protocol A's ramp from the flat shape (H assembly, its LU and
//!   solve with M, the Newton iterations with the condensed solves, the structure).
//!
//! `magswim study cost-model` measures the same parts from 209 to about 3000 nodes and fits
//! their exponents (docs/speed.md, "Cost model").

use magswim::campaign::cost_model::{cost_spec, CostMesh};
use magswim::mesh::mirror::MirrorHalf;
use magswim::mesh::SwimmerGeometry;
use magswim::scene::swimmer;
use magswim::stokes::assembly::{assemble_h, assemble_h_mirrored, Surface};
use magswim::stokes::quadrature::Quadrature;
use std::sync::atomic::AtomicBool;

fn main() {
    divan::main();
}

const DEFAULT_MESH: CostMesh = CostMesh {
    along: 20,
    across: 6,
    middle_width: 2,
    middle_length: 4,
};

fn bem() -> Quadrature {
    Quadrature::new(swimmer::swimmer_bem())
}

#[divan::bench(args = ["whole", "mirror half"])]
fn h_assembly_default_mesh(bencher: divan::Bencher, body: &str) {
    let mesh = SwimmerGeometry::default()
        .build()
        .expect("the default swimmer")
        .mesh;
    let quad = bem();
    match body {
        "whole" => {
            let surface = Surface::new([&mesh]);
            let n = 3 * surface.node_count();
            let mut h = vec![0.0; n * n];
            bencher.bench_local(|| {
                assemble_h(&surface, &quad, 1e-9, &mut h, n);
                divan::black_box(&h);
            });
        }
        _ => {
            let half = MirrorHalf::of(&mesh).expect("mirror symmetric");
            let surface = Surface::new([&half.mesh]);
            let n = 3 * surface.node_count();
            let mut h = vec![0.0; n * n];
            bencher.bench_local(|| {
                assemble_h_mirrored(&surface, &half.on_plane, &quad, 1e-9, &mut h, n);
                divan::black_box(&h);
            });
        }
    }
}

#[divan::bench(args = ["whole", "mirror half"], sample_count = 10)]
fn three_coupled_steps_default_mesh(body: &str) {
    let spec = cost_spec(DEFAULT_MESH, body != "whole", 3);
    let run = swimmer::run(&spec, &mut |_, _| {}, &AtomicBool::new(false)).expect("runs");
    divan::black_box(run.steps.len());
}
