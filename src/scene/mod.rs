//! Scenes: one problem each, with its specification, its build onto the solvers, its run and
//! the physics of its post-processing.
//!
//! - [`cantilever`]: a clamped strip under an end load, by load stepping;
//! - [`drag`]: the rigid sphere in an unbounded fluid and near a wall (resistance problems);
//! - [`magnetic_strip`]: a clamped strip with a magnetized tip in a field;
//! - [`swimmer`]: the foldable swimmer driven by a field protocol (paper §3), with its
//!   [`dimensionless`] numbers (Eq. 42), its pass-through [`self_intersection`] monitor and
//!   its post-processing [`swimmer_post`] (the shapes recorded during a run, the tractions,
//!   fluid forces and velocities of the VTK frames, the flow slice);
//! - [`velocity_error`]: the error estimate of a swimming velocity, by companion runs;
//! - [`efficiency`]: the swimmer's efficiency, towing power over the mean power spent;
//! - [`mesh_body`]: shell bodies read from Gmsh meshes;
//! - [`shell`]: a static shell on any mesh, supports and loads on its named sets;
//! - [`schema`]: the documented keys of a scene's specification.

pub mod cantilever;
pub mod dimensionless;
pub mod drag;
pub mod efficiency;
pub mod magnetic_strip;
pub mod mesh_body;
pub mod schema;
pub mod self_intersection;
pub mod shell;
pub mod swimmer;
pub mod swimmer_post;
pub mod target_error;
pub mod velocity_error;

use serde::{Deserialize, Serialize};

/// Which problem a preset describes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Scene {
    /// A clamped strip with an end load ([`crate::scene::cantilever`]).
    Cantilever,
    /// Rigid bodies and still walls in a Stokes fluid ([`crate::stokes::scene`]).
    Resistance,
    /// The foldable swimmer driven by a field protocol ([`crate::scene::swimmer`]).
    Swimmer,
    /// A static shell on any mesh, supports and loads on named sets ([`crate::scene::shell`]).
    Shell,
}

impl Scene {
    /// Every scene, in the order the docs list them.
    pub const ALL: [Scene; 4] = [
        Scene::Cantilever,
        Scene::Resistance,
        Scene::Swimmer,
        Scene::Shell,
    ];

    /// The name used in presets and summaries.
    pub fn as_str(self) -> &'static str {
        match self {
            Scene::Cantilever => "cantilever",
            Scene::Resistance => "resistance",
            Scene::Swimmer => "swimmer",
            Scene::Shell => "shell",
        }
    }
}
