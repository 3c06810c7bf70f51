//! # magswim
//!
//! Magnetically driven, flexible shell-type micro-swimmers at Stokes flow (Özdemir 2019).
//! Units are mm, N, s throughout (E in N/mm², μ in N·s/mm², b in N/(mm·A), m_r in A/mm).
//!
//! The pipeline, in dependency order:
//! - [`mesh`]: triangle meshes, generators (strip, spheres, plate, swimmer), Gmsh import and
//!   export, selections (geometry only);
//! - [`shell`]: the geometrically nonlinear MITC3+ shell: material, element, triads, hinges,
//!   supports and loads, and the assembled shell model;
//! - [`stokes`]: the boundary element fluid: Stokeslet kernel, regular / singular /
//!   near-singular quadrature, H assembly, resistance scenes, flow field;
//! - [`magnet`]: field protocols and the magnetic body couples with their tangent;
//! - [`solver`]: Newton–Raphson load stepping over faer's sparse factorizations, and the
//!   monolithic fluid–structure time stepping;
//! - [`study`]: runnable problems (cantilevers, sphere drag and near-wall, magnetized strip,
//!   swimmer, its frequency sweep, shell bodies from Gmsh meshes), reference solutions and
//!   the validation suite;
//! - [`preset`]: TOML presets ↔ problem specifications (cantilever, resistance, swimmer),
//!   with validation;
//! - [`output`]: CSV, JSON, VTK (`.vtu`, `.pvd`) and PNG writers (atomic), and the files of
//!   each scene's run;
//! - [`cli`]: the command-line front end (`magswim run`, `magswim validate`,
//!   `magswim study`, `magswim tui`);
//! - [`tui`]: the interactive design explorer (ratatui + crossterm), a thin client of the
//!   library like the CLI.

pub mod cli;
pub mod magnet;
pub mod mesh;
pub mod numerics;
pub mod output;
pub mod preset;
pub mod shell;
pub mod solver;
pub mod stokes;
pub mod study;
pub mod tui;
