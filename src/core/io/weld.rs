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
///
/// The work is O(n log n) however the vertices are spread. The vertices are sorted into cells of side
/// `eps/2`, whose points are all within `eps` of each other and merge without a test, grouped into blocks of
/// side `eps` (2×2×2 cells). Points within `eps` lie in the same or adjacent blocks; two cells there are
/// joined when any pair between them is within `eps`, asked once per pair of cells (and not at all when they
/// are already joined) and answered with a k-d tree over the larger cell. A coordinate too large for its
/// cell number to be an exact integer (a tiny `eps` on a large model) forms its own cell: distinct values
/// there are already farther apart than `eps`.
pub fn weld_within(positions: &[DVec3], representative: &[u32], eps: f64) -> Vec<u32> {
    let n = positions.len();
    let mut parent: Vec<u32> = representative.to_vec();
    if !(eps > 0.0 && eps.is_finite()) || n == 0 {
        return parent;
    }
    let eps2 = eps * eps;
    // The representatives, sorted by block, then cell.
    let mut reps: Vec<(CellKey, CellKey, u32)> = (0..n as u32)
        .filter(|&i| representative[i as usize] == i)
        .map(|i| {
            let cell = cell_key(positions[i as usize], eps / 2.0);
            (block_of(&cell), cell, i)
        })
        .collect();
    reps.sort_unstable();
    let mut cells: Vec<Cell> = Vec::new();
    let mut blocks: Vec<(CellKey, std::ops::Range<usize>)> = Vec::new();
    let mut at = 0;
    while at < reps.len() {
        let (block, key, _) = reps[at];
        let mut end = at;
        while end < reps.len() && reps[end].1 == key {
            end += 1;
        }
        let members: Vec<u32> = reps[at..end].iter().map(|&(_, _, i)| i).collect();
        // Every cell is one set: its points are pairwise within eps.
        let lowest = members.iter().copied().min().unwrap_or(0);
        for &i in &members {
            parent[i as usize] = lowest;
        }
        match blocks.last_mut() {
            Some((b, range)) if *b == block => range.end = cells.len() + 1,
            _ => blocks.push((block, cells.len()..cells.len() + 1)),
        }
        cells.push(Cell { members, tree: None });
        at = end;
    }
    let index: HashMap<CellKey, usize> = blocks.iter().enumerate().map(|(k, (key, _))| (*key, k)).collect();
    for a in 0..blocks.len() {
        let here = blocks[a].1.clone();
        for f in here.clone() {
            for g in f + 1..here.end {
                join_if_close(&mut cells, &mut parent, positions, f, g, eps2);
            }
        }
        for key in neighbour_blocks(&blocks[a].0) {
            let Some(&b) = index.get(&key) else { continue };
            if b <= a {
                continue;
            }
            for f in here.clone() {
                for g in blocks[b].1.clone() {
                    join_if_close(&mut cells, &mut parent, positions, f, g, eps2);
                }
            }
        }
    }
    (0..n as u32).map(|i| find(&mut parent, i)).collect()
}

/// Joins the sets of cells `f` and `g` when some pair of their points is within `sqrt(eps2)`.
fn join_if_close(cells: &mut [Cell], parent: &mut [u32], positions: &[DVec3], f: usize, g: usize, eps2: f64) {
    let (ra, rb) = (find(parent, cells[f].members[0]), find(parent, cells[g].members[0]));
    if ra == rb {
        return;
    }
    let (small, large) = if cells[f].members.len() <= cells[g].members.len() { (f, g) } else { (g, f) };
    let (s, l) = two_cells(cells, small, large);
    let close = if l.members.len() <= 8 {
        s.members.iter().any(|&i| {
            let p = positions[i as usize];
            l.members.iter().any(|&j| positions[j as usize].distance_squared(p) <= eps2)
        })
    } else {
        let tree = l.tree.get_or_insert_with(|| KdTree::new(positions, &l.members));
        s.members.iter().any(|&i| tree.any_within(positions, positions[i as usize], eps2))
    };
    if close {
        let (lo, hi) = (ra.min(rb), ra.max(rb));
        parent[hi as usize] = lo;
    }
}

/// The root of `i`'s set, halving the path on the way.
fn find(parent: &mut [u32], mut i: u32) -> u32 {
    while parent[i as usize] != i {
        let next = parent[i as usize];
        parent[i as usize] = parent[next as usize];
        i = next;
    }
    i
}

/// Mutable access to two distinct cells.
fn two_cells(cells: &mut [Cell], a: usize, b: usize) -> (&mut Cell, &mut Cell) {
    if a < b {
        let (lo, hi) = cells.split_at_mut(b);
        (&mut lo[a], &mut hi[0])
    } else {
        let (lo, hi) = cells.split_at_mut(a);
        (&mut hi[0], &mut lo[b])
    }
}

/// One coordinate of a cell: its integer cell number, or, where that is not an integer any more, the
/// coordinate's own bits (such a cell holds one value only).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
enum Coord {
    /// `floor(x / side)`, exact.
    Cell(i64),
    /// The bit pattern of `x` (with -0.0 folded into 0.0).
    Exact(u64),
}

/// A cell's three coordinates.
type CellKey = [Coord; 3];

/// Below this magnitude cell numbers are used; above it a coordinate is its own cell. Near and beyond it
/// neighbouring f64 values are 4 to 8 times `eps` apart (cells are `eps/2`), so no two points within `eps`
/// can fall on different sides of it, and the numbers fit i64 with room for the offsets.
const EXACT_CELL: f64 = (1u64 << 56) as f64;

/// The cell of `p` for cells of side `side`.
fn cell_key(p: DVec3, side: f64) -> CellKey {
    let coord = |x: f64| {
        let c = (x / side).floor();
        if c.abs() < EXACT_CELL {
            Coord::Cell(c as i64)
        } else {
            Coord::Exact((x + 0.0).to_bits())
        }
    };
    [coord(p.x), coord(p.y), coord(p.z)]
}

/// The block (2×2×2 cells) a cell lies in.
fn block_of(cell: &CellKey) -> CellKey {
    cell.map(|c| match c {
        Coord::Cell(i) => Coord::Cell(i.div_euclid(2)),
        exact => exact,
    })
}

/// The blocks next to `key` (sharing a face, an edge or a corner), `key` itself excluded.
fn neighbour_blocks(key: &CellKey) -> Vec<CellKey> {
    let range = |c: Coord| -> Vec<Coord> {
        match c {
            Coord::Cell(i) => (-1..=1).map(|d| Coord::Cell(i + d)).collect(),
            exact => vec![exact],
        }
    };
    let mut out = Vec::with_capacity(26);
    for x in range(key[0]) {
        for y in range(key[1]) {
            for z in range(key[2]) {
                let k = [x, y, z];
                if k != *key {
                    out.push(k);
                }
            }
        }
    }
    out
}

/// The representatives in one cell, with a k-d tree over them once a neighbour asks.
struct Cell {
    members: Vec<u32>,
    tree: Option<KdTree>,
}

/// A static k-d tree over some vertices, for "is any of them within this distance of p".
struct KdTree {
    /// Vertex indices, arranged so that each range's median splits it along `axis` of its depth.
    order: Vec<u32>,
}

impl KdTree {
    /// Builds the tree over `members` (positions indexed by vertex).
    fn new(positions: &[DVec3], members: &[u32]) -> Self {
        let mut order = members.to_vec();
        Self::build(positions, &mut order, 0);
        Self { order }
    }

    fn build(positions: &[DVec3], items: &mut [u32], depth: usize) {
        if items.len() <= 1 {
            return;
        }
        let axis = depth % 3;
        let mid = items.len() / 2;
        items.select_nth_unstable_by(mid, |&a, &b| positions[a as usize][axis].total_cmp(&positions[b as usize][axis]));
        let (left, right) = items.split_at_mut(mid);
        Self::build(positions, left, depth + 1);
        Self::build(positions, &mut right[1..], depth + 1);
    }

    /// Whether some vertex of the tree lies within `sqrt(r2)` of `p`.
    fn any_within(&self, positions: &[DVec3], p: DVec3, r2: f64) -> bool {
        let mut stack = vec![(0usize, self.order.len(), 0usize)];
        let r = r2.sqrt();
        while let Some((lo, hi, depth)) = stack.pop() {
            if lo >= hi {
                continue;
            }
            let mid = lo + (hi - lo) / 2;
            let q = positions[self.order[mid] as usize];
            if q.distance_squared(p) <= r2 {
                return true;
            }
            let axis = depth % 3;
            let d = p[axis] - q[axis];
            if d <= r {
                stack.push((lo, mid, depth + 1));
            }
            if d >= -r {
                stack.push((mid + 1, hi, depth + 1));
            }
        }
        false
    }
}

/// Mean length of the distinct edges of `triangles` (scaled so it neither overflows nor underflows), or
/// `None` without edges; used to warn when a weld tolerance is large against the mesh.
pub fn mean_triangle_edge(positions: &[DVec3], triangles: &[[u32; 3]]) -> Option<f64> {
    let mut sum = 0.0;
    let mut count = 0usize;
    for t in triangles {
        for k in 0..3 {
            let (a, b) = (t[k] as usize, t[(k + 1) % 3] as usize);
            if let (Some(&pa), Some(&pb)) = (positions.get(a), positions.get(b)) {
                sum += crate::core::mesh::robust_distance(pa, pb);
                count += 1;
            }
        }
    }
    (count > 0).then(|| sum / count as f64)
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

    /// Brute force: the connected components of "closer than eps", lowest index first.
    fn weld_brute(p: &[DVec3], eps: f64) -> Vec<u32> {
        let rep = weld_exact(p);
        let mut parent = rep.clone();
        for i in 0..p.len() {
            for j in 0..i {
                if rep[i] == i as u32 && rep[j] == j as u32 && p[i].distance_squared(p[j]) <= eps * eps {
                    let (a, b) = (find(&mut parent, i as u32), find(&mut parent, j as u32));
                    let (lo, hi) = (a.min(b), a.max(b));
                    parent[hi as usize] = lo;
                }
            }
        }
        (0..p.len() as u32).map(|i| find(&mut parent, i)).collect()
    }

    #[test]
    fn tolerance_weld_matches_brute_force_on_clustered_points() {
        let mut seed = 12345u64;
        let mut next = || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        for &(spread, eps) in &[(1.0, 0.05), (0.01, 0.004), (1.0, 0.3), (1e-7, 1e-6)] {
            let p: Vec<DVec3> = (0..600).map(|_| DVec3::new(next(), next(), next()) * spread).collect();
            let rep = weld_exact(&p);
            assert_eq!(weld_within(&p, &rep, eps), weld_brute(&p, eps), "spread {spread}, eps {eps}");
        }
    }

    /// `--weld 1e-300` made every cell number saturate to one i64, so all vertices shared a cell.
    #[test]
    fn a_tolerance_below_the_coordinates_precision_merges_only_equal_points() {
        let p = vec![
            DVec3::new(1.0, 2.0, 3.0),
            DVec3::new(1.0 + f64::EPSILON, 2.0, 3.0),
            DVec3::new(1e-301, 0.0, 0.0),
            DVec3::new(0.0, 0.0, 0.0),
            DVec3::new(5.0, 2.0, 3.0),
        ];
        let rep = weld_exact(&p);
        assert_eq!(weld_within(&p, &rep, 1e-300), vec![0, 1, 2, 2, 4]);
    }
}
