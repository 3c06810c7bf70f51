//! # magswim
//!
//! Magnetically driven, flexible shell-type micro-swimmers at Stokes flow (Özdemir 2019).
//! Units are mm, N, s throughout (E in N/mm², μ in N·s/mm², b in N/(mm·A), m_r in A/mm).
//!
//! The layers, in dependency order: each module imports only from the modules listed above
//! it (`tests/layers.rs` reads the sources and fails on an upward or cyclic import).
//!
//! 1. [`table1`]: Table 1 of Özdemir 2019, the swimmer's parameters (numbers only, the one
//!    place they are written);
//! 2. [`mesh`]: triangle meshes, generators (strip, spheres, plate, swimmer), hinge lines,
//!    Gmsh import and export, selections, self-intersection (geometry only);
//! 3. [`numerics`]: quadrature rules, the sparse and dense factorizations, heap settings;
//! 4. [`reference`]: analytic and published solutions (elastica, roll-up, Stokes' law,
//!    Goldman–Cox–Brenner, the magnetized strip, …);
//! 5. [`shell`]: the geometrically nonlinear MITC3+ shell: material, element, triads,
//!    supports and loads, element loads, and the assembled shell model;
//! 6. [`stokes`]: the boundary element fluid: Stokeslet kernel, regular / singular /
//!    near-singular quadrature, H assembly, resistance scenes, flow field;
//! 7. [`magnet`]: field protocols and the magnetic body couples with their tangent;
//! 8. [`solver`]: Newton–Raphson load stepping over faer's sparse factorizations, and the
//!    monolithic fluid–structure time stepping;
//! 9. [`scene`]: one problem each, its specification, build, run and post-processing
//!    (cantilever, sphere drag and near-wall, magnetized strip, swimmer, Gmsh shell bodies),
//!    and the keys of a scene's specification (`schema`);
//! 10. [`preset`]: TOML presets ↔ scene specifications, with validation and `--set`;
//! 11. [`campaign`]: anything that runs many scenes: sweeps, the paper's studies,
//!     convergence studies, the validation suite;
//! 12. [`output`]: CSV, JSON, VTK (`.vtu`, `.pvd`) and PNG writers (atomic), and the files
//!     of each scene's run and campaign (formats only, no solves);
//! 13. [`tui`]: the interactive design explorer (ratatui + crossterm), a client of the
//!     library;
//! 14. [`cli`]: the command-line front end (`magswim run`, `validate`, `study`, `sweep`,
//!     `convergence`, `tui`).

pub mod campaign;
pub mod cli;
pub mod magnet;
pub mod mesh;
pub mod numerics;
pub mod output;
pub mod preset;
pub mod reference;
pub mod scene;
pub mod shell;
pub mod solver;
pub mod stokes;
pub mod table1;
pub mod tui;
