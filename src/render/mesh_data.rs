//! The vertex and index data of the drawn mesh, converted to f32 in model space.

use bytemuck::{Pod, Zeroable};
use glam::DVec3;
use rayon::prelude::*;

/// One vertex of `shaders/mesh.wgsl`.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
pub struct MeshVertex {
    /// Position relative to the model origin.
    pub position_model: [f32; 3],
    /// Unit normal (zero where undefined).
    pub normal_model: [f32; 3],
    /// A [`RegionMark`] as a number, for the tint.
    pub region: f32,
    /// Distance moved by the last fairing, for the colour map.
    pub displacement: f32,
}

/// How a vertex relates to the current region, for the viewport tint.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum RegionMark {
    /// Not in the region.
    #[default]
    Outside,
    /// In the region but fixed (its support).
    Region,
    /// Moves when the region is faired.
    Movable,
}

impl RegionMark {
    fn value(self) -> f32 {
        match self {
            RegionMark::Outside => 0.0,
            RegionMark::Region => 1.0,
            RegionMark::Movable => 2.0,
        }
    }
}

/// A mesh ready for upload, with generation numbers: vertices are uploaded again when `generation` changes,
/// indices when `topology_generation` does.
#[derive(Debug, Clone, Default)]
pub struct MeshData {
    /// Changes whenever `vertices` does.
    pub generation: u64,
    /// Changes whenever `indices` does (a new file).
    pub topology_generation: u64,
    /// The world point that model space is centred on.
    pub origin_world: DVec3,
    /// The vertices.
    pub vertices: Vec<MeshVertex>,
    /// Three indices per triangle.
    pub indices: Vec<u32>,
}

impl MeshData {
    /// Converts a mesh. `marks` and `displacement` may be empty (all outside, no displacement).
    pub fn vertices_of(
        positions_world: &[DVec3],
        normals: &[DVec3],
        marks: &[RegionMark],
        displacement: &[f64],
        origin_world: DVec3,
    ) -> Vec<MeshVertex> {
        positions_world
            .par_iter()
            .enumerate()
            .map(|(v, p)| {
                let n = normals.get(v).copied().unwrap_or(DVec3::ZERO);
                MeshVertex {
                    position_model: (*p - origin_world).as_vec3().to_array(),
                    normal_model: n.as_vec3().to_array(),
                    region: marks.get(v).copied().unwrap_or_default().value(),
                    displacement: displacement.get(v).copied().unwrap_or(0.0) as f32,
                }
            })
            .collect()
    }

    /// Flattens triangles into an index list.
    pub fn indices_of(triangles: &[[u32; 3]]) -> Vec<u32> {
        triangles.iter().flatten().copied().collect()
    }
}
