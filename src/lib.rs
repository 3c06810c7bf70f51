//! # magswim
//!
//! Magnetically driven, flexible shell-type micro-swimmers at Stokes flow (Özdemir 2019).
//! Units are mm, N, s throughout (E in N/mm², μ in N·s/mm²).
//!
//! The pipeline, in dependency order:
//! - [`mesh`]: triangle meshes, generators and selections (geometry only);
//! - [`shell`]: the geometrically nonlinear MITC3+ shell: material, element, triads, hinges,
//!   supports and loads, and the assembled shell model;
//! - [`solver`]: Newton–Raphson load stepping over faer's sparse LU;
//! - [`study`]: runnable problems (cantilever benchmarks), reference solutions and the
//!   validation suite;
//! - [`preset`]: TOML presets ↔ problem specifications, with validation;
//! - [`output`]: CSV, JSON and PNG writers (atomic);
//! - [`cli`]: the command-line front end (`magswim run`, `magswim validate`).

pub mod cli;
pub mod magnet;
pub mod mesh;
pub mod output;
pub mod preset;
pub mod shell;
pub mod solver;
pub mod stokes;
pub mod study;
