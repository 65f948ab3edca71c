//! Mesh health: what a real CAD export or scan carries that a generated mesh does not (open seams,
//! duplicated and inconsistently oriented faces, non-manifold edges, degenerate triangles), counted so that
//! `sheen info` and the app's Mesh panel can say it, and the fixes the panel offers.
//!
//! Highlight lines break at every seam and every flipped face, and look like defects there; a designer must
//! be told that it is the file, not the surface.

use std::collections::HashMap;

use glam::DVec3;
use serde::Serialize;

use super::io::weld::weld_within;
use super::mesh::topology::Topology;
use super::mesh::{Mesh, MeshError};

/// A triangle counts as degenerate where its area is below this fraction of its longest edge squared (a
/// needle or a sliver of no width: its normal is noise).
pub const DEGENERATE_AREA_RATIO: f64 = 1e-10;

/// The proposed weld tolerance is this fraction of the short edges' length (their 5th percentile): far
/// below any edge of the mesh, so that no two distinct vertices of a triangle merge, and far above the
/// cracks a CAD tessellator leaves between patches (round-off of the patch boundaries).
pub const WELD_FRACTION: f64 = 0.01;

/// The counts of [`mesh_health`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MeshHealth {
    /// Edges with one triangle.
    pub boundary_edges: usize,
    /// Edges with more than two triangles.
    pub non_manifold_edges: usize,
    /// Triangles whose vertex set repeats an earlier triangle's.
    pub duplicate_faces: usize,
    /// Interior edges (two triangles) whose two triangles run the edge in the same direction.
    pub misoriented_edges: usize,
    /// Patches of consistent orientation: triangles joined across interior edges they run in opposite
    /// directions. One per connected piece on a consistently oriented mesh.
    pub orientation_patches: usize,
    /// Connected pieces (triangles joined across interior edges).
    pub components: usize,
    /// Vertices within [`MeshHealth::proposed_weld_tolerance`] of another vertex: what welding would
    /// merge away (the open seams of a CAD export).
    pub seam_vertices: usize,
    /// The weld tolerance proposed for this mesh ([`WELD_FRACTION`] of its short edges).
    pub proposed_weld_tolerance: f64,
    /// Triangles of (almost) no area ([`DEGENERATE_AREA_RATIO`]).
    pub degenerate_triangles: usize,
}

impl MeshHealth {
    /// Whether nothing was found that breaks highlight lines (boundary edges are allowed: many parts are
    /// open).
    pub fn is_clean(&self) -> bool {
        self.non_manifold_edges == 0
            && self.duplicate_faces == 0
            && self.misoriented_edges == 0
            && self.orientation_patches == self.components
            && self.seam_vertices == 0
            && self.degenerate_triangles == 0
    }
}

/// Counts what is wrong with `mesh` (with its `topology`).
pub fn mesh_health(mesh: &Mesh, topology: &Topology) -> MeshHealth {
    let positions = mesh.positions();
    let triangles = mesh.triangles();
    let (mut misoriented_edges, mut consistent, mut connected) =
        (0, UnionFind::new(triangles.len()), UnionFind::new(triangles.len()));
    for (e, &[a, b]) in topology.edges().iter().enumerate() {
        let [t, u] = match topology.edge_triangles(e) {
            &[t, u] => [t as usize, u as usize],
            _ => continue,
        };
        connected.union(t, u);
        if runs_forward(&triangles[t], a, b) == runs_forward(&triangles[u], a, b) {
            misoriented_edges += 1;
        } else {
            consistent.union(t, u);
        }
    }
    let proposed_weld_tolerance = proposed_weld_tolerance(positions, topology);
    let identity: Vec<u32> = (0..positions.len() as u32).collect();
    let seam_vertices = if proposed_weld_tolerance > 0.0 {
        let merged = weld_within(positions, &identity, proposed_weld_tolerance);
        merged.iter().enumerate().filter(|&(i, &r)| root(&merged, r) != i as u32).count()
    } else {
        0
    };
    MeshHealth {
        boundary_edges: topology.boundary_edge_count(),
        non_manifold_edges: topology.non_manifold_edges().len(),
        duplicate_faces: (0..triangles.len()).filter(|&t| topology.repeats_earlier_face(t)).count(),
        misoriented_edges,
        orientation_patches: consistent.count(),
        components: connected.count(),
        seam_vertices,
        proposed_weld_tolerance,
        degenerate_triangles: triangles.iter().filter(|t| is_degenerate(positions, t)).count(),
    }
}

/// The representative of `i` in a weld map (a forest whose roots map to themselves).
fn root(map: &[u32], mut i: u32) -> u32 {
    while map[i as usize] != i {
        i = map[i as usize];
    }
    i
}

/// Whether `tri` runs its edge between `a` and `b` from `a` to `b`.
fn runs_forward(tri: &[u32; 3], a: u32, b: u32) -> bool {
    (0..3).any(|k| tri[k] == a && tri[(k + 1) % 3] == b)
}

/// For each triangle, whether its vertex set repeats an earlier triangle's: what
/// [`Topology::repeats_earlier_face`] says, for a mesh whose topology is not built.
pub fn duplicate_faces(triangles: &[[u32; 3]]) -> Vec<bool> {
    let mut seen: HashMap<[u32; 3], ()> = HashMap::with_capacity(triangles.len());
    triangles
        .iter()
        .map(|t| {
            let mut key = *t;
            key.sort_unstable();
            seen.insert(key, ()).is_some()
        })
        .collect()
}

/// Whether triangle `t` has (almost) no area against its longest edge.
fn is_degenerate(positions: &[DVec3], t: &[u32; 3]) -> bool {
    let p = t.map(|i| positions[i as usize]);
    let longest = (0..3).map(|k| (p[(k + 1) % 3] - p[k]).length_squared()).fold(0.0, f64::max);
    let twice_area = (p[1] - p[0]).cross(p[2] - p[0]).length();
    !(twice_area > 2.0 * DEGENERATE_AREA_RATIO * longest)
}

/// [`WELD_FRACTION`] of the 5th percentile of the edge lengths (0 for a mesh without edges of length).
pub fn proposed_weld_tolerance(positions: &[DVec3], topology: &Topology) -> f64 {
    let mut lengths: Vec<f64> = topology
        .edges()
        .iter()
        .map(|&[a, b]| positions[a as usize].distance(positions[b as usize]))
        .filter(|l| *l > 0.0 && l.is_finite())
        .collect();
    if lengths.is_empty() {
        return 0.0;
    }
    let k = lengths.len() / 20;
    let (_, short, _) = lengths.select_nth_unstable_by(k, f64::total_cmp);
    WELD_FRACTION * *short
}

/// `mesh` without the triangles whose vertex set repeats an earlier triangle's (the first is kept).
/// Returns the mesh and how many were dropped.
pub fn drop_duplicate_faces(mesh: &Mesh) -> Result<(Mesh, usize), MeshError> {
    let duplicate = duplicate_faces(mesh.triangles());
    let kept: Vec<[u32; 3]> = mesh.triangles().iter().zip(&duplicate).filter(|(_, &d)| !d).map(|(t, _)| *t).collect();
    let dropped = mesh.triangle_count() - kept.len();
    Ok((Mesh::new(mesh.positions().to_vec(), kept)?, dropped))
}

/// `mesh` with its triangles flipped so that, within each connected piece, every interior edge is run in
/// opposite directions by its two triangles where that is possible. Each piece keeps the orientation of
/// the larger part of its area, so a mesh with a few flipped faces gets those turned back. Returns the mesh
/// and how many triangles were flipped.
///
/// Pieces that cannot be oriented (a Möbius band, non-manifold junctions) are oriented as far as a
/// breadth-first walk from their largest patch reaches without contradiction.
pub fn orient_consistently(mesh: &Mesh, topology: &Topology) -> Result<(Mesh, usize), MeshError> {
    let triangles = mesh.triangles();
    let positions = mesh.positions();
    let n = triangles.len();
    let area = |t: usize| {
        let p = triangles[t].map(|i| positions[i as usize]);
        (p[1] - p[0]).cross(p[2] - p[0]).length()
    };
    // Neighbours across interior edges, with whether the pair agrees as stored.
    let mut neighbours: Vec<Vec<(u32, bool)>> = vec![Vec::new(); n];
    for (e, &[a, b]) in topology.edges().iter().enumerate() {
        if let &[t, u] = topology.edge_triangles(e) {
            let agree = runs_forward(&triangles[t as usize], a, b) != runs_forward(&triangles[u as usize], a, b);
            neighbours[t as usize].push((u, agree));
            neighbours[u as usize].push((t, agree));
        }
    }
    // Walk each piece, labelling every triangle flipped or not relative to the first.
    let mut flip: Vec<Option<bool>> = vec![None; n];
    let mut flipped = vec![false; n];
    for start in 0..n {
        if flip[start].is_some() {
            continue;
        }
        flip[start] = Some(false);
        let mut piece = vec![start];
        let mut queue = std::collections::VecDeque::from([start]);
        while let Some(t) = queue.pop_front() {
            let ft = flip[t].unwrap_or(false);
            for &(u, agree) in &neighbours[t] {
                let u = u as usize;
                if flip[u].is_none() {
                    flip[u] = Some(if agree { ft } else { !ft });
                    piece.push(u);
                    queue.push_back(u);
                }
            }
        }
        // Keep the orientation of the larger area.
        let (same, other) =
            piece.iter().fold(
                (0.0, 0.0),
                |(s, o), &t| {
                    if flip[t] == Some(true) {
                        (s, o + area(t))
                    } else {
                        (s + area(t), o)
                    }
                },
            );
        let turn = other > same;
        for &t in &piece {
            flipped[t] = flip[t] == Some(!turn);
        }
    }
    let count = flipped.iter().filter(|&&f| f).count();
    let oriented: Vec<[u32; 3]> =
        triangles.iter().zip(&flipped).map(|(t, &f)| if f { [t[0], t[2], t[1]] } else { *t }).collect();
    Ok((Mesh::new(positions.to_vec(), oriented)?, count))
}

/// Disjoint sets over `0..n` with a count of sets.
struct UnionFind {
    parent: Vec<u32>,
    sets: usize,
}

impl UnionFind {
    fn new(n: usize) -> Self {
        Self { parent: (0..n as u32).collect(), sets: n }
    }

    fn find(&mut self, mut i: usize) -> usize {
        while self.parent[i] as usize != i {
            let grand = self.parent[self.parent[i] as usize];
            self.parent[i] = grand;
            i = grand as usize;
        }
        i
    }

    fn union(&mut self, a: usize, b: usize) {
        let (ra, rb) = (self.find(a), self.find(b));
        if ra != rb {
            self.parent[ra.max(rb)] = ra.min(rb) as u32;
            self.sets -= 1;
        }
    }

    fn count(&self) -> usize {
        self.sets
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::testing::shapes;

    fn grid() -> Mesh {
        shapes::height_field(5, 5, (0.0, 1.0), (0.0, 1.0), 0.0, 0, |_, _| 0.0).expect("mesh")
    }

    #[test]
    fn a_clean_grid_is_clean() {
        let mesh = grid();
        let h = mesh_health(&mesh, &Topology::new(&mesh));
        assert!(h.is_clean(), "{h:?}");
        assert_eq!(h.boundary_edges, 16);
        assert_eq!((h.orientation_patches, h.components), (1, 1));
        assert!(h.proposed_weld_tolerance > 0.0 && h.proposed_weld_tolerance <= 0.01 * 0.25);
    }

    #[test]
    fn flipped_duplicated_and_degenerate_faces_and_open_seams_are_counted() {
        let mesh = grid();
        let mut triangles = mesh.triangles().to_vec();
        // Flip one interior triangle: its three edges are all interior and now run the same way as the
        // neighbours'.
        let t = 10;
        triangles[t] = [triangles[t][0], triangles[t][2], triangles[t][1]];
        // Duplicate one face (reversed, same vertex set).
        let d = triangles[3];
        triangles.push([d[2], d[1], d[0]]);
        // A seam: a copy of the first row of vertices, a hair away, carrying a strip of its own.
        let mut positions = mesh.positions().to_vec();
        let base = positions.len() as u32;
        for i in 0..5 {
            positions.push(positions[i] + DVec3::new(0.0, 0.0, 1e-9));
        }
        positions.push(DVec3::new(0.5, -0.3, 0.0));
        triangles.push([base, base + 1, base + 5]);
        // A sliver.
        positions.push(DVec3::new(2.0, 0.0, 0.0));
        positions.push(DVec3::new(3.0, 0.0, 0.0));
        positions.push(DVec3::new(4.0, 0.0, 0.0));
        let s = positions.len() as u32;
        triangles.push([s - 3, s - 2, s - 1]);
        let mesh = Mesh::new(positions, triangles).expect("mesh");
        let topology = Topology::new(&mesh);
        let h = mesh_health(&mesh, &topology);
        assert!(!h.is_clean());
        assert_eq!(h.duplicate_faces, 1);
        assert_eq!(h.degenerate_triangles, 1);
        assert_eq!(h.seam_vertices, 5, "{h:?}");
        assert!(h.misoriented_edges >= 2, "{h:?}");
        assert!(h.orientation_patches > h.components, "{h:?}");
        // The fixes: orientation back to one patch per piece, the duplicate gone.
        let (deduplicated, dropped) = drop_duplicate_faces(&mesh).expect("mesh");
        assert_eq!(dropped, 1);
        let topology = Topology::new(&deduplicated);
        let (oriented, flipped) = orient_consistently(&deduplicated, &topology).expect("mesh");
        assert_eq!(flipped, 1, "the one flipped face is turned back, not the rest");
        let h = mesh_health(&oriented, &Topology::new(&oriented));
        assert_eq!((h.misoriented_edges, h.duplicate_faces), (0, 0), "{h:?}");
        assert_eq!(h.orientation_patches, h.components);
    }
}
