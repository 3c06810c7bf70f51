//! Shell benchmarks: `cargo bench --bench shell`.
//!
//! The element evaluation (force + consistent tangent), one assembly of the 256-triangle
//! strip, one sparse factorisation, and the two roll-up runs of the issue (100 and 10 steps).

use magswim::campaign::validate::END_MOMENT_PRESET;
use magswim::preset::CantileverPreset;
use magswim::scene::cantilever::{self, CantileverSpec};

fn main() {
    divan::main();
}

fn rollup(steps: usize) -> CantileverSpec {
    let mut spec = CantileverPreset::from_toml_str(END_MOMENT_PRESET)
        .expect("shipped preset parses")
        .to_cantilever_spec();
    spec.steps = steps;
    spec
}

/// A model in a strongly deformed state: the strip after the 100-step roll-up to λ = 0.3.
fn deformed_model() -> magswim::shell::ShellModel {
    let mut spec = rollup(30);
    spec.magnitude *= 0.3;
    let (mut model, loads, _) = cantilever::build(&spec).expect("builds");
    magswim::solver::solve_static(&mut model, &loads, spec.steps, &spec.newton, &mut |_, _| {})
        .expect("solves");
    model
}

#[divan::bench]
fn element_force_and_tangent(bencher: divan::Bencher) {
    let model = deformed_model();
    let mut e = 0;
    bencher.bench_local(|| {
        e = (e + 1) % model.element_count();
        divan::black_box(model.element_force(e, true))
    });
}

#[divan::bench]
fn element_force_only(bencher: divan::Bencher) {
    let model = deformed_model();
    let mut e = 0;
    bencher.bench_local(|| {
        e = (e + 1) % model.element_count();
        divan::black_box(model.element_force(e, false))
    });
}

#[divan::bench]
fn assemble_256_triangles(bencher: divan::Bencher) {
    let model = deformed_model();
    bencher.bench_local(|| divan::black_box(model.assemble()));
}

#[divan::bench]
fn factor_256_triangles(bencher: divan::Bencher) {
    let model = deformed_model();
    let asm = model.assemble();
    bencher.bench_local(|| divan::black_box(model.factor(&asm).expect("factors")));
}

#[divan::bench(sample_count = 5, sample_size = 1)]
fn rollup_100_steps() -> usize {
    cantilever::run(&rollup(100), &mut |_| {})
        .expect("converges")
        .stats
        .newton_iterations
}

#[divan::bench(sample_count = 5, sample_size = 1)]
fn rollup_10_steps() -> usize {
    cantilever::run(&rollup(10), &mut |_| {})
        .expect("converges")
        .stats
        .newton_iterations
}
