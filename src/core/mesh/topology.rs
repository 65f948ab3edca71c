//! Mesh connectivity, built once per mesh and shared by normals, highlight lines and fairing.

use rayon::prelude::*;

use super::Mesh;

/// Connectivity of a triangle mesh: unique edges, triangle→edge and edge→triangle incidence, vertex one-rings
/// and vertex→triangle incidence (all in compressed sparse row form), and the boundary and non-manifold
/// edges.
///
/// It depends only on the triangles, never on positions, so moving vertices (fairing) or the light array
/// (sweeping) never rebuilds it.
#[derive(Debug, Clone)]
pub struct Topology {
    vertex_count: usize,
    edges: Vec<[u32; 2]>,
    tri_edges: Vec<[u32; 3]>,
    edge_tri_offsets: Vec<u32>,
    edge_tris: Vec<u32>,
    ring_offsets: Vec<u32>,
    ring_neighbors: Vec<u32>,
    ring_edges: Vec<u32>,
    vertex_tri_offsets: Vec<u32>,
    vertex_tris: Vec<u32>,
    boundary_vertex: Vec<bool>,
    boundary_edge_count: usize,
    non_manifold_edges: Vec<u32>,
    /// Per triangle, whether its vertex set repeats an earlier triangle's; empty when none does.
    repeated_faces: Vec<bool>,
}

impl Topology {
    /// Builds the connectivity of `mesh` in time linear in its size.
    pub fn new(mesh: &Mesh) -> Self {
        let n = mesh.vertex_count();
        let tris = mesh.triangles();
        // Bucket every half-edge by its lower vertex, then sort each (small) bucket by the higher vertex:
        // linear overall and gives edges in (a, b) order, which makes every one-ring come out sorted.
        let mut bucket_offsets = vec![0u32; n + 1];
        for t in tris {
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                bucket_offsets[a.min(b) as usize + 1] += 1;
            }
        }
        for i in 0..n {
            bucket_offsets[i + 1] += bucket_offsets[i];
        }
        let mut fill = bucket_offsets.clone();
        // (higher vertex, half-edge id = 3 t + k)
        let mut buckets = vec![(0u32, 0u32); tris.len() * 3];
        for (ti, t) in tris.iter().enumerate() {
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                let slot = &mut fill[a.min(b) as usize];
                buckets[*slot as usize] = (a.max(b), (ti * 3 + k) as u32);
                *slot += 1;
            }
        }
        drop(fill);
        // Sort the buckets and count the edges first, so the edge arrays are allocated once at their size
        // (growing them by doubling cost a third more memory than the topology itself at its peak).
        let mut edge_count = 0usize;
        for a in 0..n {
            let bucket = &mut buckets[bucket_offsets[a] as usize..bucket_offsets[a + 1] as usize];
            bucket.sort_unstable();
            let mut prev = u32::MAX;
            for &(b, _) in bucket.iter() {
                if b != prev {
                    edge_count += 1;
                    prev = b;
                }
            }
        }
        let mut edges = Vec::with_capacity(edge_count);
        let mut tri_edges = vec![[0u32; 3]; tris.len()];
        let mut edge_tri_counts: Vec<u32> = Vec::with_capacity(edge_count);
        for a in 0..n {
            let range = bucket_offsets[a] as usize..bucket_offsets[a + 1] as usize;
            let bucket = &buckets[range];
            let mut prev = u32::MAX;
            for &(b, he) in bucket.iter() {
                if b != prev {
                    edges.push([a as u32, b]);
                    edge_tri_counts.push(0);
                    prev = b;
                }
                let e = edges.len() - 1;
                edge_tri_counts[e] += 1;
                tri_edges[he as usize / 3][he as usize % 3] = e as u32;
            }
        }
        drop(buckets);
        drop(bucket_offsets);
        let edge_tri_offsets = prefix_sums(&edge_tri_counts);
        let mut fill = edge_tri_offsets.clone();
        let mut edge_tris = vec![0u32; tris.len() * 3];
        for (ti, te) in tri_edges.iter().enumerate() {
            for &e in te {
                let slot = &mut fill[e as usize];
                edge_tris[*slot as usize] = ti as u32;
                *slot += 1;
            }
        }
        drop(fill);
        let mut degree = vec![0u32; n];
        for &[a, b] in &edges {
            degree[a as usize] += 1;
            degree[b as usize] += 1;
        }
        let ring_offsets = prefix_sums(&degree);
        drop(degree);
        let mut fill = ring_offsets.clone();
        let mut ring_neighbors = vec![0u32; edges.len() * 2];
        let mut ring_edges = vec![0u32; edges.len() * 2];
        for (e, &[a, b]) in edges.iter().enumerate() {
            for (v, w) in [(a, b), (b, a)] {
                let slot = &mut fill[v as usize];
                ring_neighbors[*slot as usize] = w;
                ring_edges[*slot as usize] = e as u32;
                *slot += 1;
            }
        }
        drop(fill);
        let mut vdeg = vec![0u32; n];
        for t in tris {
            for &v in t {
                vdeg[v as usize] += 1;
            }
        }
        let vertex_tri_offsets = prefix_sums(&vdeg);
        drop(vdeg);
        let mut fill = vertex_tri_offsets.clone();
        let mut vertex_tris = vec![0u32; tris.len() * 3];
        for (ti, t) in tris.iter().enumerate() {
            for &v in t {
                let slot = &mut fill[v as usize];
                vertex_tris[*slot as usize] = ti as u32;
                *slot += 1;
            }
        }
        drop(fill);
        let mut boundary_vertex = vec![false; n];
        let mut boundary_edge_count = 0;
        let mut non_manifold_edges = Vec::new();
        for (e, &[a, b]) in edges.iter().enumerate() {
            match edge_tri_counts[e] {
                1 => {
                    boundary_edge_count += 1;
                    boundary_vertex[a as usize] = true;
                    boundary_vertex[b as usize] = true;
                }
                2 => {}
                _ => non_manifold_edges.push(e as u32),
            }
        }
        // A repeated face shares all three edges with the face it repeats, so the triangles of its first
        // edge (corners 0 and 1) are the only candidates, and one of them is a repeat where it also holds
        // corner 2.
        let mut repeated_faces: Vec<bool> = (0..tris.len())
            .into_par_iter()
            .map(|t| {
                let e = tri_edges[t][0] as usize;
                let around = &edge_tris[edge_tri_offsets[e] as usize..edge_tri_offsets[e + 1] as usize];
                let third = tris[t][2];
                around.len() > 1 && around.iter().any(|&o| (o as usize) < t && tris[o as usize].contains(&third))
            })
            .collect();
        if !repeated_faces.contains(&true) {
            repeated_faces = Vec::new();
        }
        Self {
            vertex_count: n,
            edges,
            tri_edges,
            edge_tri_offsets,
            edge_tris,
            ring_offsets,
            ring_neighbors,
            ring_edges,
            vertex_tri_offsets,
            vertex_tris,
            boundary_vertex,
            boundary_edge_count,
            non_manifold_edges,
            repeated_faces,
        }
    }

    /// Whether triangle `t` has the same three vertices as an earlier triangle (a duplicated face, in
    /// either orientation): what `sheen info` counts as `duplicate_faces`. The highlight line model gives
    /// such a face no segments of its own, so that a duplicated patch draws the lines of its original,
    /// unbroken, instead of ending every line at its edges.
    #[inline]
    pub fn repeats_earlier_face(&self, t: usize) -> bool {
        self.repeated_faces.get(t).copied().unwrap_or(false)
    }

    /// Number of vertices the topology was built for.
    pub fn vertex_count(&self) -> usize {
        self.vertex_count
    }

    /// Unique edges as `[a, b]` with `a < b`, sorted.
    pub fn edges(&self) -> &[[u32; 2]] {
        &self.edges
    }

    /// For triangle `t` with corners `[c0, c1, c2]`, the edges `(c0,c1)`, `(c1,c2)`, `(c2,c0)`.
    pub fn triangle_edges(&self, t: usize) -> [u32; 3] {
        self.tri_edges[t]
    }

    /// Triangles containing edge `e`: one on the boundary, two inside, more at a non-manifold edge.
    pub fn edge_triangles(&self, e: usize) -> &[u32] {
        &self.edge_tris[self.edge_tri_offsets[e] as usize..self.edge_tri_offsets[e + 1] as usize]
    }

    /// Vertices sharing an edge with `v`, ascending.
    pub fn neighbors(&self, v: usize) -> &[u32] {
        &self.ring_neighbors[self.ring_offsets[v] as usize..self.ring_offsets[v + 1] as usize]
    }

    /// The edges to [`Topology::neighbors`] of `v`, in the same order.
    pub fn neighbor_edges(&self, v: usize) -> &[u32] {
        &self.ring_edges[self.ring_offsets[v] as usize..self.ring_offsets[v + 1] as usize]
    }

    /// Triangles having `v` as a corner.
    pub fn vertex_triangles(&self, v: usize) -> &[u32] {
        &self.vertex_tris[self.vertex_tri_offsets[v] as usize..self.vertex_tri_offsets[v + 1] as usize]
    }

    /// Whether edge `e` lies on the mesh boundary (exactly one triangle).
    pub fn is_boundary_edge(&self, e: usize) -> bool {
        self.edge_triangles(e).len() == 1
    }

    /// Whether vertex `v` is an end of a boundary edge; such vertices are never moved by fairing.
    pub fn is_boundary_vertex(&self, v: usize) -> bool {
        self.boundary_vertex[v]
    }

    /// Number of boundary edges.
    pub fn boundary_edge_count(&self) -> usize {
        self.boundary_edge_count
    }

    /// Edges shared by three or more triangles; fairing refuses regions containing them.
    pub fn non_manifold_edges(&self) -> &[u32] {
        &self.non_manifold_edges
    }

    /// Whether edge `e` is shared by more than two triangles.
    pub fn is_non_manifold_edge(&self, e: usize) -> bool {
        self.edge_triangles(e).len() > 2
    }

    /// The edge joining `a` and `b`, if there is one (binary search in the sorted one-ring).
    pub fn edge_between(&self, a: u32, b: u32) -> Option<u32> {
        let ring = self.neighbors(a as usize);
        ring.binary_search(&b).ok().map(|k| self.neighbor_edges(a as usize)[k])
    }
}

/// Exclusive prefix sums with a trailing total: the offsets array of a CSR layout.
fn prefix_sums(counts: &[u32]) -> Vec<u32> {
    let mut offsets = Vec::with_capacity(counts.len() + 1);
    let mut total = 0u32;
    offsets.push(0);
    for &c in counts {
        total += c;
        offsets.push(total);
    }
    offsets
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec3;

    fn tetrahedron() -> Mesh {
        let p = vec![DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::Z];
        Mesh::new(p, vec![[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]]).expect("mesh")
    }

    #[test]
    fn repeated_faces_are_flagged_after_their_first_in_either_orientation() {
        let positions = vec![DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::new(1.0, 1.0, 0.0)];
        let tris = vec![[0, 1, 2], [1, 3, 2], [2, 1, 0], [0, 1, 2], [3, 2, 1]];
        let topo = Topology::new(&Mesh::new(positions.clone(), tris).expect("mesh"));
        let flags: Vec<bool> = (0..5).map(|t| topo.repeats_earlier_face(t)).collect();
        assert_eq!(flags, [false, false, true, true, true]);
        let single = Topology::new(&Mesh::new(positions, vec![[0, 1, 2], [1, 3, 2]]).expect("mesh"));
        assert!(!single.repeats_earlier_face(0) && !single.repeats_earlier_face(1));
    }

    #[test]
    fn closed_tetrahedron() {
        let topo = Topology::new(&tetrahedron());
        assert_eq!(topo.edges().len(), 6);
        assert_eq!(topo.boundary_edge_count(), 0);
        assert!(topo.non_manifold_edges().is_empty());
        for e in 0..6 {
            assert_eq!(topo.edge_triangles(e).len(), 2);
        }
        for v in 0..4 {
            assert_eq!(topo.neighbors(v).len(), 3);
            assert_eq!(topo.vertex_triangles(v).len(), 3);
            assert!(topo.neighbors(v).windows(2).all(|w| w[0] < w[1]));
        }
        for t in 0..4 {
            let tri = tetrahedron().triangles()[t];
            for k in 0..3 {
                let [a, b] = topo.edges()[topo.triangle_edges(t)[k] as usize];
                let (x, y) = (tri[k].min(tri[(k + 1) % 3]), tri[k].max(tri[(k + 1) % 3]));
                assert_eq!((a, b), (x, y));
            }
        }
        assert_eq!(topo.edge_between(3, 1), topo.edge_between(1, 3));
    }

    #[test]
    fn boundary_and_non_manifold() {
        // Three triangles sharing edge (0,1): a non-manifold "book".
        let p = vec![DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::Z, DVec3::NEG_Y];
        let mesh = Mesh::new(p, vec![[0, 1, 2], [1, 0, 3], [0, 1, 4]]).expect("mesh");
        let topo = Topology::new(&mesh);
        assert_eq!(topo.non_manifold_edges().len(), 1);
        assert_eq!(topo.edges()[topo.non_manifold_edges()[0] as usize], [0, 1]);
        assert_eq!(topo.boundary_edge_count(), 6);
        assert!(topo.is_boundary_vertex(4));
    }
}
