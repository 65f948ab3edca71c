//! The computational core of Sheen. Nothing here knows about windows, GPUs or widgets, so the CLI, the app
//! and the tests all drive the same code. The modules, in reading order:
//!
//! - [`mesh`]: the triangle mesh, its topology, normals, areas and cotangent weights, the [`Surface`]
//!   that keeps them together, and visibility (depth buffer, picking). Everything else starts here.
//! - [`light`]: the light array, a plane of parallel, evenly spaced linear light sources (method.md §1).
//! - [`highlight`]: the highlight line model of a mesh for one array (the paper's Algorithm 1), with its
//!   grazing cut-off, and its export to JSON, OBJ and SVG.
//! - [`features`], [`curvature`] and [`health`]: what a part is made of besides its lines: design
//!   creases fairing must keep, the curvature colour map, and the counts and fixes of a messy CAD export.
//! - [`irregularity`]: the finder that scores lines by their curvature variation and proposes a region.
//! - [`fairing`]: removing a local irregularity (method.md §2–6): the region, its target lines (the
//!   paper's OGH curves, or a predicted surface, chosen by validation), the energies, and the iterations
//!   of bound-constrained QPs that [`qp`] solves, beside the bi-Laplacian baseline. [`dense`] holds the
//!   small least-squares systems it fits.
//! - [`io`] and [`session`]: mesh files in and out (OBJ, glTF/GLB, STL, PLY, OFF; seam welding) with
//!   every other byte kept, and the project files that let a review continue.
//! - [`testing`]: generated surfaces and defects, the benchmark's ground-truth cases and the fuzz entry
//!   points, shared by the tests, the CLI's benchmark and the app's demo.

pub mod mesh;

pub mod light;

pub mod highlight;

pub mod curvature;
pub mod features;
pub mod health;

pub mod irregularity;

pub mod dense;
pub mod fairing;
pub mod qp;

pub mod io;
pub mod session;

pub mod testing;

pub use light::LightArray;
pub use mesh::{Mesh, Surface, Topology};
