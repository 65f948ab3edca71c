//! The neighbourhood of a region, cut out as its own small mesh so each fairing iteration costs in
//! proportion to the region, not to the whole model.

use glam::DVec3;

#[cfg(doc)]
use super::region::movable_vertices;
use super::region::{rings_from, Region, RegionError};
use crate::core::mesh::surface::Surface;
use crate::core::mesh::topology::Topology;
use crate::core::mesh::Mesh;

/// Rings of vertices kept around the region for the iterations: every node a fairing iteration uses lies
/// within two rings of the region, and the normals there need complete stars.
pub const PATCH_RINGS: u32 = 5;

/// Fewest rings kept around the region to build the targets (once): the end tangents are fitted to the
/// highlight lines over a length comparable to the region, so they need much more of the lines outside it.
pub const TARGET_RINGS: u32 = 40;

/// Most rings kept for the targets, whatever the region's size.
pub const MAX_TARGET_RINGS: u32 = 160;

/// Rings needed around `region` for the targets: enough to hold one region diameter of line outside it
/// (the tangent window), at least [`TARGET_RINGS`].
pub fn target_rings(mesh: &Mesh, topology: &Topology, region: &Region) -> u32 {
    let p = mesh.positions();
    let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
    for v in region.vertices() {
        lo = lo.min(p[v as usize]);
        hi = hi.max(p[v as usize]);
    }
    let (mut sum, mut count) = (0.0, 0usize);
    for &[a, b] in topology.edges() {
        if region.contains_edge(a, b) {
            sum += p[a as usize].distance(p[b as usize]);
            count += 1;
        }
    }
    if count == 0 || !lo.is_finite() {
        return TARGET_RINGS;
    }
    let rings = 1.2 * (hi - lo).length() / (sum / count as f64);
    (rings.ceil() as u32).clamp(TARGET_RINGS, MAX_TARGET_RINGS)
}

/// The region's neighbourhood as a mesh of its own, with the maps to and from the full mesh.
#[derive(Debug, Clone)]
pub struct Patch {
    /// The patch mesh, its topology and normals.
    pub surface: Surface,
    /// For each patch vertex, its vertex in the full mesh.
    pub global_of_local: Vec<u32>,
    /// The region, in patch vertices.
    pub region: Region,
    /// Rings from the region for each patch vertex: 0 inside the region.
    pub rings_out: Vec<u32>,
    /// The movable vertices, in patch vertices, ascending.
    pub movable: Vec<u32>,
    /// For each patch vertex, its index among the movable ones (the QP variable), or `u32::MAX`.
    pub variable: Vec<u32>,
    /// Rings kept around the region.
    pub rings: u32,
    /// Patch vertex of each full-mesh vertex in the patch.
    local_of_global: std::collections::HashMap<u32, u32>,
}

impl Patch {
    /// Cuts out the region of `mesh` with `rings` rings around it; `movable_global` are the movable
    /// vertices decided on the full mesh ([`movable_vertices`]).
    pub fn new(
        mesh: &Mesh,
        topology: &Topology,
        region: &Region,
        movable_global: &[u32],
        rings: u32,
    ) -> Result<Self, RegionError> {
        let n = mesh.vertex_count();
        let ring_of = rings_from(topology, region.vertices(), rings);
        let mut local_of_global = vec![u32::MAX; n];
        let mut global_of_local = Vec::new();
        let mut triangles = Vec::new();
        for tri in mesh.triangles() {
            // Keep every triangle touching a vertex within `rings − 1` rings: then all vertices within that
            // distance have their complete star.
            if !tri.iter().any(|&v| ring_of[v as usize] < rings) {
                continue;
            }
            let mut local = [0u32; 3];
            for (k, &v) in tri.iter().enumerate() {
                if local_of_global[v as usize] == u32::MAX {
                    local_of_global[v as usize] = global_of_local.len() as u32;
                    global_of_local.push(v);
                }
                local[k] = local_of_global[v as usize];
            }
            triangles.push(local);
        }
        let positions: Vec<DVec3> = global_of_local.iter().map(|&g| mesh.positions()[g as usize]).collect();
        let patch_mesh = Mesh::new(positions, triangles).map_err(|e| RegionError::Invalid(e.to_string()))?;
        let flags: Vec<bool> = global_of_local.iter().map(|&g| region.contains(g)).collect();
        let local_region = Region::from_vertices(
            flags.len(),
            &flags.iter().enumerate().filter(|(_, &f)| f).map(|(i, _)| i as u32).collect::<Vec<_>>(),
        )?;
        let rings_out: Vec<u32> = global_of_local.iter().map(|&g| ring_of[g as usize]).collect();
        let mut movable = Vec::with_capacity(movable_global.len());
        for &g in movable_global {
            match local_of_global.get(g as usize) {
                Some(&l) if l != u32::MAX => movable.push(l),
                _ => return Err(RegionError::Invalid(format!("movable vertex {g} has no triangle around it"))),
            }
        }
        movable.sort_unstable();
        let mut variable = vec![u32::MAX; global_of_local.len()];
        for (k, &v) in movable.iter().enumerate() {
            variable[v as usize] = k as u32;
        }
        let local_of_global = global_of_local.iter().enumerate().map(|(l, &g)| (g, l as u32)).collect();
        Ok(Self {
            surface: Surface::new(patch_mesh),
            global_of_local,
            region: local_region,
            rings_out,
            movable,
            variable,
            rings,
            local_of_global,
        })
    }

    /// The patch vertex of full-mesh vertex `g`, if it is in the patch.
    pub fn local(&self, g: u32) -> Option<u32> {
        self.local_of_global.get(&g).copied()
    }

    /// Whether nodes on edges touching vertex `v` are exact (its star lies completely in the patch, with a
    /// ring to spare).
    pub fn trusted(&self, v: u32) -> bool {
        self.rings_out[v as usize] + 2 <= self.rings
    }

    /// Whether patch vertex `v` has its whole star in the patch, so that its normal, and the lines next to
    /// it, are the full mesh's.
    pub fn has_star(&self, v: u32) -> bool {
        self.rings_out.get(v as usize).is_some_and(|&r| r < self.rings)
    }

    /// Whether patch vertex `v` moves.
    #[inline]
    pub fn is_movable(&self, v: u32) -> bool {
        self.variable[v as usize] != u32::MAX
    }

    /// The patch's triangles with a movable corner: those a fairing can turn, whose orientation it keeps.
    pub fn moving_triangles(&self) -> Vec<usize> {
        let triangles = self.surface.mesh().triangles();
        (0..triangles.len()).filter(|&t| triangles[t].iter().any(|&v| self.is_movable(v))).collect()
    }

    /// Writes the patch's current positions of the movable vertices into full-mesh positions; nothing else
    /// is touched, so every vertex outside the movable set stays bit-identical.
    pub fn write_back(&self, full_positions: &mut [DVec3]) {
        let local = self.surface.mesh().positions();
        for &v in &self.movable {
            full_positions[self.global_of_local[v as usize] as usize] = local[v as usize];
        }
    }
}
