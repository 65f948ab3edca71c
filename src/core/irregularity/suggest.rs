//! "Suggest region": a fairing region around a spot, grown until fairing can move all of it.

use glam::DVec3;

#[cfg(doc)]
use super::spot::touching;
use super::spot::Spot;
use crate::core::fairing::region::{movable_vertices, rings_from, Region, RegionError};
use crate::core::mesh::topology::Topology;

/// How far the region reaches past the spot's nodes, in line spacings: the surface is disturbed a little
/// beyond where the lines visibly are.
pub const REACH_SPACINGS: f64 = 2.5;

/// Most rings the region is grown by to bring the spot into the movable set.
pub const MAX_GROWTH_RINGS: u32 = 64;

/// A proposed region.
#[derive(Debug, Clone)]
pub struct Suggestion {
    /// The region.
    pub region: Region,
    /// How many of its vertices fairing may move.
    pub movable: usize,
    /// Vertices under the spot that stay fixed even so (on the mesh boundary, or the region could not grow
    /// enough): 0 when the movable set covers the spot.
    pub uncovered: usize,
}

/// Why no region could be proposed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SuggestError {
    /// The spot has no vertices on this mesh.
    #[error("the spot does not belong to this mesh")]
    Mismatch,
    /// The region around it leaves nothing movable (a spot on a tiny or boundary-only piece of mesh).
    #[error("no region around this spot can be faired: {0}")]
    Region(#[from] RegionError),
}

/// A region around `spots` (one spot and those touching it, see [`touching`]): every vertex within a spot's
/// radius plus [`REACH_SPACINGS`] line spacings of its centre, and three rings around the spots' vertices
/// (fairing moves only vertices three rings from the outside), grown ring by ring until the movable set
/// holds every vertex under the spots that is not on the mesh boundary.
pub fn suggest_region(positions: &[DVec3], topology: &Topology, spots: &[Spot]) -> Result<Suggestion, SuggestError> {
    let n = topology.vertex_count();
    let mut needed: Vec<u32> = spots.iter().flat_map(|s| s.vertices.iter().copied()).collect();
    if positions.len() != n || needed.is_empty() || needed.iter().any(|&v| v as usize >= n) {
        return Err(SuggestError::Mismatch);
    }
    needed.sort_unstable();
    needed.dedup();
    let near = rings_from(topology, needed.clone(), 3);
    let inside: Vec<u32> = (0..n as u32)
        .filter(|&v| {
            near[v as usize] != u32::MAX
                || spots
                    .iter()
                    .any(|s| positions[v as usize].distance(s.center_world) < s.radius + REACH_SPACINGS * s.spacing)
        })
        .collect();
    let mut region = Region::from_vertices(n, &inside)?;
    needed.retain(|&v| !topology.is_boundary_vertex(v as usize));
    let uncovered_in = |region: &Region| -> Result<Option<(usize, usize)>, RegionError> {
        match movable_vertices(region, topology) {
            Ok(movable) => {
                Ok(Some((movable.len(), needed.iter().filter(|v| movable.binary_search(v).is_err()).count())))
            }
            Err(RegionError::NoMovable { .. }) => Ok(None),
            Err(e) => Err(e),
        }
    };
    for _ in 0..MAX_GROWTH_RINGS {
        if let Some((movable, 0)) = uncovered_in(&region)? {
            return Ok(Suggestion { region, movable, uncovered: 0 });
        }
        let before = region.len();
        region.grow(topology);
        if region.len() == before {
            break;
        }
    }
    match uncovered_in(&region)? {
        Some((movable, uncovered)) => Ok(Suggestion { region, movable, uncovered }),
        None => Err(movable_vertices(&region, topology).err().unwrap_or(RegionError::Empty).into()),
    }
}
