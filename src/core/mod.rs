//! The computational core of Sheen: meshes, topology, differential quantities, light arrays and highlight
//! lines, and mesh file I/O. Nothing here knows about windows, GPUs or widgets, so the CLI, the app and the
//! tests all drive the same code.

pub mod areas;
pub mod curvature;
pub mod dense;
pub mod export;
pub mod fairing;
pub mod features;
pub mod health;
pub mod highlight;
pub mod io;
pub mod irregularity;
pub mod light;
pub mod mesh;
pub mod normals;
pub mod ogh;
pub mod qp;
pub mod session;
pub mod surface;
pub mod testing;
pub mod topology;
pub mod visibility;
pub mod weld;

pub use light::LightArray;
pub use mesh::Mesh;
pub use surface::Surface;
pub use topology::Topology;
