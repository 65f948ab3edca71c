//! The triangle mesh and what is computed from it alone: its topology (edges, neighbours, boundary),
//! vertex normals, the mixed Voronoi areas and cotangent weights of the discrete operators, the
//! [`Surface`] that keeps them together with the mesh, and visibility (depth buffer, picking) for the
//! tools that work on what the user sees. Everything above it (highlight lines, fairing, file I/O) takes a
//! mesh or a surface from here.

pub mod areas;
pub mod normals;
pub mod surface;
pub mod topology;
mod triangle_mesh;
pub mod visibility;

pub use self::surface::Surface;
pub use self::topology::Topology;
pub use self::triangle_mesh::{robust_distance, Mesh, MeshError};
