//! Design features: the sharp edges (creases) of a part, which fairing must keep and never round off.
//!
//! CAD parts are made of smooth faces meeting at creases. A highlight line turns at a crease by design, and a
//! fill that reaches across one rounds the part off: on CAD parts every fill that grew past a crease predicted
//! the surface worse than one that stopped there. So vertices on a sharp edge are never moved, fills do
//! not grow through them, and their one-sided Laplacians are no curvature to minimize.

use crate::core::mesh::normals::triangle_cross;
use crate::core::mesh::surface::Surface;
use crate::core::mesh::topology::Topology;
use crate::core::mesh::Mesh;

/// Dihedral angle (between the two triangles' normals) above which an edge is a design crease. A defect
/// seldom folds a surface this much (the deepest dents of the benchmarks bend their triangles by 30° or
/// less), while CAD creases are 60–90° and the edge of a thin blade nearly 180°.
pub const SHARP_ANGLE_DEGREES: f64 = 60.0;

/// Smallest `|cross| / longest edge²` of a triangle whose normal decides a crease (0.87 for an equilateral
/// triangle; 0.02 is a cap with an angle of about 175°, or a needle of about 1°).
const MIN_SHAPE: f64 = 0.02;

/// For each edge of `topology`, whether it is sharp: two triangles whose normals differ by more than
/// `degrees`. Boundary and non-manifold edges are not (they have no single dihedral angle).
pub fn sharp_edges(mesh: &Mesh, topology: &Topology, degrees: f64) -> Vec<bool> {
    let cos_limit = degrees.to_radians().cos();
    // A nearly degenerate triangle (a cap, with an angle near 180°) has no reliable normal: a jittered
    // tessellation folds such slivers over, which is no design crease.
    let normal = |t: u32| {
        let [a, b, c] = mesh.corners(t as usize);
        let cross = triangle_cross(a, b, c);
        let longest = (b - a).length_squared().max((c - b).length_squared()).max((a - c).length_squared());
        if cross.length() < MIN_SHAPE * longest {
            glam::DVec3::ZERO
        } else {
            cross.normalize_or_zero()
        }
    };
    // Each triangle's normal once, not once per edge.
    let normals: Vec<glam::DVec3> = (0..mesh.triangles().len() as u32).map(normal).collect();
    (0..topology.edges().len())
        .map(|e| {
            let tris = topology.edge_triangles(e);
            if tris.len() != 2 {
                return false;
            }
            let (n0, n1) = (normals[tris[0] as usize], normals[tris[1] as usize]);
            n0 != glam::DVec3::ZERO && n1 != glam::DVec3::ZERO && n0.dot(n1) < cos_limit
        })
        .collect()
}

/// For each vertex, whether it lies on a design crease near `region`: a chain of sharp edges
/// ([`sharp_vertices`]) that reaches a vertex outside the region. The surface outside the region is the
/// design; a chain of sharp edges wholly inside it is the defect's own (a deep dent on a coarse mesh folds
/// its triangles too), which fairing must be free to remove.
pub fn design_creases(mesh: &Mesh, topology: &Topology, region: &crate::core::fairing::Region) -> Vec<bool> {
    creases_reaching_out(&sharp_edges(mesh, topology, SHARP_ANGLE_DEGREES), topology, region)
}

/// [`design_creases`] of a surface, from its sharp edges found once ([`Surface::sharp_edges`]).
pub fn design_creases_of(surface: &Surface, region: &crate::core::fairing::Region) -> Vec<bool> {
    creases_reaching_out(surface.sharp_edges(), surface.topology(), region)
}

/// The vertices on chains of the sharp edges `sharp_edge` that reach a vertex outside `region`.
fn creases_reaching_out(sharp_edge: &[bool], topology: &Topology, region: &crate::core::fairing::Region) -> Vec<bool> {
    let n = topology.vertex_count();
    let mut on_sharp = vec![false; n];
    for (e, &s) in sharp_edge.iter().enumerate() {
        if s {
            let [a, b] = topology.edges()[e];
            on_sharp[a as usize] = true;
            on_sharp[b as usize] = true;
        }
    }
    let mut component = vec![u32::MAX; n];
    let mut keep = vec![false; n];
    let mut members = Vec::new();
    for start in 0..n {
        if !on_sharp[start] || component[start] != u32::MAX {
            continue;
        }
        // The chain of sharp edges through `start`.
        members.clear();
        component[start] = start as u32;
        members.push(start as u32);
        let mut at = 0;
        let mut outside = false;
        while at < members.len() {
            let v = members[at] as usize;
            at += 1;
            outside |= !region.contains(v as u32);
            for (&w, &e) in topology.neighbors(v).iter().zip(topology.neighbor_edges(v)) {
                if sharp_edge[e as usize] && component[w as usize] == u32::MAX {
                    component[w as usize] = start as u32;
                    members.push(w);
                }
            }
        }
        if outside {
            for &v in &members {
                keep[v as usize] = true;
            }
        }
    }
    keep
}

/// For each vertex, whether it lies on a sharp edge ([`SHARP_ANGLE_DEGREES`]).
pub fn sharp_vertices(mesh: &Mesh, topology: &Topology) -> Vec<bool> {
    let mut sharp = vec![false; mesh.vertex_count()];
    for (e, s) in sharp_edges(mesh, topology, SHARP_ANGLE_DEGREES).into_iter().enumerate() {
        if s {
            let [a, b] = topology.edges()[e];
            sharp[a as usize] = true;
            sharp[b as usize] = true;
        }
    }
    sharp
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec3;

    #[test]
    fn a_folded_sheet_has_its_fold_sharp_and_a_gentle_bend_not() {
        // Two triangles sharing edge 0–1, at 90° and at 10°.
        for (angle, expected) in [(90f64, true), (10.0, false)] {
            let a = angle.to_radians();
            let p = vec![DVec3::ZERO, DVec3::X, DVec3::new(0.5, 1.0, 0.0), DVec3::new(0.5, -a.cos(), a.sin())];
            let mesh = Mesh::new(p, vec![[0, 1, 2], [1, 0, 3]]).expect("mesh");
            let topology = Topology::new(&mesh);
            let sharp = sharp_vertices(&mesh, &topology);
            assert_eq!(sharp, vec![expected, expected, false, false], "{angle}°");
            // A fold wholly inside a region is the defect's; one that leaves it is the design's.
            let all = crate::core::fairing::Region::from_vertices(4, &[0, 1, 2, 3]).expect("region");
            assert_eq!(design_creases(&mesh, &topology, &all), vec![false; 4]);
            let part = crate::core::fairing::Region::from_vertices(4, &[0, 2, 3]).expect("region");
            assert_eq!(design_creases(&mesh, &topology, &part), sharp);
        }
    }
}
