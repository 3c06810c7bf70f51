//! Stokes BEM benchmarks: `cargo bench --bench stokes`.
//!
//! - H assembly throughput in element–node pairs per second on 1 and 2 threads (icosphere
//!   with 1280 triangles and 642 nodes: 821,760 pairs per assembly);
//! - the dense LU of the resulting bordered system;
//! - the whole sphere-drag solve at 1280 triangles (mesh, assembly, LU, resultants).
//!
//! The near-wall case at the mesh that meets the 2% target is timed by
//! `magswim validate` (its wall time is in the table), not here: one run takes seconds.

use magswim::mesh::Mesh;
use magswim::scene::drag::{sphere_drag, SphereMesh};
use magswim::stokes::assembly::{assemble_h, Surface};
use magswim::stokes::quadrature::Quadrature;
use magswim::stokes::BemOptions;
use nalgebra::Vector3;

fn main() {
    divan::main();
}

fn sphere_surface() -> Surface {
    let mesh = Mesh::icosphere(Vector3::zeros(), 0.1, 3);
    Surface::new([&mesh])
}

#[divan::bench(args = [1, 2])]
fn assemble_h_1280_triangles(bencher: divan::Bencher, threads: usize) {
    let surface = sphere_surface();
    let quad = Quadrature::new(BemOptions::default());
    let n = 3 * surface.node_count();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("thread pool");
    let pairs = surface.node_count() * surface.elements.len();
    let mut matrix = vec![0.0; n * n];
    bencher
        .counter(divan::counter::ItemsCount::new(pairs))
        .bench_local(|| {
            pool.install(|| assemble_h(&surface, &quad, 2.0, &mut matrix, n));
            divan::black_box(&matrix);
        });
}

#[divan::bench(args = [1, 2])]
fn dense_lu_1926_unknowns(bencher: divan::Bencher, threads: usize) {
    let surface = sphere_surface();
    let quad = Quadrature::new(BemOptions::default());
    let n = 3 * surface.node_count();
    let mut matrix = vec![0.0; n * n];
    assemble_h(&surface, &quad, 2.0, &mut matrix, n);
    let rhs: Vec<f64> = (0..n).map(|i| (i % 3 == 0) as u8 as f64).collect();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("thread pool");
    bencher.bench_local(|| {
        pool.install(|| divan::black_box(magswim::stokes::scene::solve_dense(&matrix, n, &rhs)))
    });
}

#[divan::bench(sample_count = 10)]
fn sphere_drag_1280_triangles() {
    divan::black_box(sphere_drag(SphereMesh::Icosphere, 3, BemOptions::default()).expect("solves"));
}
