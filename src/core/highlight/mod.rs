//! The highlight line model of a mesh (method.md §1, the paper's Algorithm 1): highlight distances at the
//! vertices, highlight nodes on the edges, segments inside the triangles, and polylines per light source.
//!
//! Extraction takes the topology and the vertex normals as inputs instead of computing them, so sweeping the
//! light array re-runs only the per-light work.

pub mod export;
mod field;
mod model;
mod node;
mod polyline;

pub use field::{HighlightField, LINES_PER_EDGE_SAMPLE};
pub use model::{
    check_index_range, extract, extract_field, extract_into, node_budget, HighlightError, HighlightModel, Segment,
    MAX_NODES, MAX_SOURCE_INDEX,
};
pub use node::{Node, NodeSite};
pub use polyline::Polyline;
