//! A mesh together with the derived data every view of it needs.

use glam::DVec3;

use super::normals::vertex_normals;
use super::topology::Topology;
use super::{robust_distance, Mesh, MeshError};
use crate::core::highlight::{self, HighlightError, HighlightModel};
use crate::core::light::LightArray;

/// A mesh with its topology (built once) and vertex normals (rebuilt only when vertices move).
///
/// Sweeping the light array calls [`Surface::highlight_lines`] repeatedly and reuses both; fairing calls
/// [`Surface::set_positions`] and keeps the topology.
#[derive(Debug, Clone)]
pub struct Surface {
    mesh: Mesh,
    topology: Topology,
    normals: Vec<DVec3>,
    /// The sharp edges ([`crate::core::features::SHARP_ANGLE_DEGREES`]), found on first use: every fill of
    /// a fairing asks for the part's creases, and they change only when the vertices move.
    sharp_edges: std::sync::OnceLock<Vec<bool>>,
}

impl Surface {
    /// Builds topology and normals for `mesh`.
    pub fn new(mesh: Mesh) -> Self {
        let topology = Topology::new(&mesh);
        let normals = vertex_normals(&mesh);
        Self { mesh, topology, normals, sharp_edges: std::sync::OnceLock::new() }
    }

    /// The mesh, dropping the derived data (to free its memory when only the mesh is needed any more).
    pub fn into_mesh(self) -> Mesh {
        self.mesh
    }

    /// The topology alone, dropping the mesh and normals (for exports that only need the connectivity).
    pub fn into_topology(self) -> Topology {
        self.topology
    }

    /// The mesh.
    pub fn mesh(&self) -> &Mesh {
        &self.mesh
    }

    /// Its connectivity.
    pub fn topology(&self) -> &Topology {
        &self.topology
    }

    /// Area-weighted unit vertex normals (zero where undefined).
    pub fn normals(&self) -> &[DVec3] {
        &self.normals
    }

    /// Moves the vertices (same topology) and refreshes the normals.
    pub fn set_positions(&mut self, positions: Vec<DVec3>) -> Result<(), MeshError> {
        self.mesh.set_positions(positions)?;
        self.normals = vertex_normals(&self.mesh);
        self.sharp_edges = std::sync::OnceLock::new();
        Ok(())
    }

    /// For each edge of the topology, whether it is a sharp edge of the part
    /// ([`crate::core::features::sharp_edges`] at [`crate::core::features::SHARP_ANGLE_DEGREES`]).
    pub fn sharp_edges(&self) -> &[bool] {
        self.sharp_edges.get_or_init(|| {
            crate::core::features::sharp_edges(&self.mesh, &self.topology, crate::core::features::SHARP_ANGLE_DEGREES)
        })
    }

    /// The highlight line model for `light`; reuses topology and normals.
    pub fn highlight_lines(&self, light: &LightArray) -> Result<HighlightModel, HighlightError> {
        highlight::extract(self.mesh.positions(), self.mesh.triangles(), &self.topology, &self.normals, light)
    }

    /// [`Surface::highlight_lines`], or, where the lines exceed the node budget (the light grazes the part
    /// somewhere), the lines with the least grazing cut-off of `fallback_degrees` (ascending, those above
    /// the light's own) that fits; returns them with the array they were drawn with. Where none fits, the
    /// budget's error.
    pub fn highlight_lines_within_budget(
        &self,
        light: &LightArray,
        fallback_degrees: &[f64],
    ) -> Result<(HighlightModel, LightArray), HighlightError> {
        light.within_node_budget(fallback_degrees, |l| self.highlight_lines(l))
    }

    /// [`Surface::highlight_lines`] into `model`'s buffers ([`highlight::extract_into`]): what a light sweep
    /// calls, so that it allocates nothing per frame.
    pub fn highlight_lines_into(&self, light: &LightArray, model: &mut HighlightModel) -> Result<(), HighlightError> {
        highlight::extract_into(
            model,
            self.mesh.positions(),
            self.mesh.triangles(),
            &self.topology,
            &self.normals,
            light,
        )
    }

    /// Mean length of the unique edges (computed without overflow or underflow at any representable scale).
    pub fn mean_edge_length(&self) -> f64 {
        let edges = self.topology.edges();
        if edges.is_empty() {
            return 0.0;
        }
        let p = self.mesh.positions();
        let n = edges.len() as f64;
        let length = |&[a, b]: &[u32; 2]| robust_distance(p[a as usize], p[b as usize]);
        let sum: f64 = edges.iter().map(length).sum();
        if sum.is_finite() {
            sum / n
        } else {
            edges.iter().map(|e| length(e) / n).sum()
        }
    }
}
