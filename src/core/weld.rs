//! Vertex welding: merging file vertices that are the same point, so a surface split at seams becomes one
//! connected mesh.

use std::collections::HashMap;

use glam::DVec3;

/// Bit pattern of a coordinate with -0.0 folded into 0.0, so the two zeros weld.
fn key(p: DVec3) -> [u64; 3] {
    [(p.x + 0.0).to_bits(), (p.y + 0.0).to_bits(), (p.z + 0.0).to_bits()]
}

/// For each vertex, the first vertex with exactly the same position (itself if none came before).
pub fn weld_exact(positions: &[DVec3]) -> Vec<u32> {
    let mut first: HashMap<[u64; 3], u32> = HashMap::with_capacity(positions.len());
    positions.iter().enumerate().map(|(i, p)| *first.entry(key(*p)).or_insert(i as u32)).collect()
}

/// Refines a representative map (as produced by [`weld_exact`]) by also merging vertices closer than `eps`.
///
/// Merging is transitive (a chain of close vertices becomes one vertex), the usual behaviour of CAD "sew"
/// tools; each merged set is represented by its lowest index, whose position is kept.
pub fn weld_within(positions: &[DVec3], representative: &[u32], eps: f64) -> Vec<u32> {
    let n = positions.len();
    let mut parent: Vec<u32> = representative.to_vec();
    if eps <= 0.0 || n == 0 {
        return parent;
    }
    fn find(parent: &mut [u32], mut i: u32) -> u32 {
        while parent[i as usize] != i {
            let next = parent[i as usize];
            parent[i as usize] = parent[next as usize];
            i = next;
        }
        i
    }
    let cell = |p: DVec3| -> (i64, i64, i64) {
        let c = (p / eps).floor();
        (c.x as i64, c.y as i64, c.z as i64)
    };
    let mut grid: HashMap<(i64, i64, i64), Vec<u32>> = HashMap::new();
    let eps2 = eps * eps;
    for i in 0..n as u32 {
        if representative[i as usize] != i {
            continue;
        }
        let p = positions[i as usize];
        let (cx, cy, cz) = cell(p);
        for dx in -1i64..=1 {
            for dy in -1i64..=1 {
                for dz in -1i64..=1 {
                    let k = (cx.saturating_add(dx), cy.saturating_add(dy), cz.saturating_add(dz));
                    if let Some(others) = grid.get(&k) {
                        for &j in others {
                            if positions[j as usize].distance_squared(p) <= eps2 {
                                let (ri, rj) = (find(&mut parent, i), find(&mut parent, j));
                                if ri != rj {
                                    let (lo, hi) = (ri.min(rj), ri.max(rj));
                                    parent[hi as usize] = lo;
                                }
                            }
                        }
                    }
                }
            }
        }
        grid.entry((cx, cy, cz)).or_default().push(i);
    }
    (0..n as u32).map(|i| find(&mut parent, i)).collect()
}

/// Turns a representative map into dense mesh vertex indices, numbered in order of first appearance.
///
/// On return `map[i]` is the mesh vertex of file vertex `i`; returns the mesh positions and, for each mesh
/// vertex, its first file vertex.
pub fn compact(positions: &[DVec3], map: &mut [u32]) -> (Vec<DVec3>, Vec<u32>) {
    let mut dense = vec![u32::MAX; positions.len()];
    // Sized for the common case of no merges, so the vectors never grow by doubling.
    let mut mesh_positions = Vec::with_capacity(positions.len());
    let mut source_of_vertex = Vec::with_capacity(positions.len());
    for (i, slot) in map.iter_mut().enumerate() {
        let rep = *slot as usize;
        if dense[rep] == u32::MAX {
            dense[rep] = mesh_positions.len() as u32;
            mesh_positions.push(positions[rep]);
            source_of_vertex.push(i as u32);
        }
        *slot = dense[rep];
    }
    mesh_positions.shrink_to_fit();
    source_of_vertex.shrink_to_fit();
    (mesh_positions, source_of_vertex)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exact_weld_merges_signed_zeros_only_when_identical() {
        let p = vec![DVec3::new(0.0, 1.0, 2.0), DVec3::new(-0.0, 1.0, 2.0), DVec3::new(0.0, 1.0, 2.0 + 1e-15)];
        assert_eq!(weld_exact(&p), vec![0, 0, 2]);
    }

    #[test]
    fn tolerance_weld_is_transitive_and_compacts_in_order() {
        let p = vec![
            DVec3::new(5.0, 0.0, 0.0),
            DVec3::new(0.0, 0.0, 0.0),
            DVec3::new(0.0009, 0.0, 0.0),
            DVec3::new(0.0018, 0.0, 0.0),
        ];
        let rep = weld_exact(&p);
        let mut map = weld_within(&p, &rep, 0.001);
        assert_eq!(map, vec![0, 1, 1, 1]);
        let (pos, first) = compact(&p, &mut map);
        assert_eq!(map, vec![0, 1, 1, 1]);
        assert_eq!(pos.len(), 2);
        assert_eq!(first, vec![0, 1]);
    }
}
