//! The region a user wants faired, and the vertices fairing may actually move (method.md §2).

use glam::{DMat4, DVec2, DVec3};

use crate::core::mesh::topology::Topology;

/// Why a region cannot be faired.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RegionError {
    /// A vertex index is not in the mesh.
    #[error("region vertex {index} does not exist (the mesh has {count} vertices)")]
    VertexOutOfRange {
        /// The offending (mesh) index.
        index: u64,
        /// Vertex count of the mesh.
        count: usize,
    },
    /// The region is empty.
    #[error("the region contains no vertices")]
    Empty,
    /// No vertex of the region is far enough from its border to move without disturbing the highlight lines
    /// outside.
    #[error(
        "the region has no movable vertices: only vertices at least three edges away from the region's border \
         (and off the mesh boundary) can move; enlarge the region by about {rings} more rings of vertices"
    )]
    NoMovable {
        /// How many rings to add, estimated from the region's depth.
        rings: usize,
    },
    /// Fairing needs a manifold neighbourhood.
    #[error(
        "the region contains {count} non-manifold edges (shared by three or more triangles); repair the mesh \
         there or choose a region away from them"
    )]
    NonManifold {
        /// How many such edges lie in the region.
        count: usize,
    },
    /// The region covers a whole connected part of the mesh, so nothing around it stays fixed: the
    /// bi-Laplacian has no boundary condition there (it collapsed a closed sphere to a point) and the
    /// highlight method has no lines outside to continue.
    #[error(
        "the region covers a whole connected part of the mesh ({vertices} vertices with no vertex outside the \
         region around them): fairing needs a fixed border; leave a band of at least three rings of that part \
         outside the region"
    )]
    NoFixedBorder {
        /// How many region vertices have no outside vertex in their part of the mesh.
        vertices: usize,
    },
    /// A sphere or lasso description is unusable.
    #[error("{0}")]
    Invalid(String),
}

/// The on-disk region description (`REGION.json`): file vertex indices or a sphere.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RegionJson {
    /// File vertex indices (see the README's "file vertex indices").
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub vertices: Option<Vec<u64>>,
    /// The vertices strictly inside a sphere.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sphere: Option<SphereJson>,
}

/// A sphere of `REGION.json`.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SphereJson {
    /// Centre.
    pub center: [f64; 3],
    /// Radius.
    pub radius: f64,
}

/// A set of mesh vertices chosen by the user: as a flag per vertex, so membership tests are O(1).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Region {
    inside: Vec<bool>,
}

impl Region {
    /// The empty region of a mesh with `vertex_count` vertices.
    pub fn empty(vertex_count: usize) -> Self {
        Self { inside: vec![false; vertex_count] }
    }

    /// The region made of the given mesh vertices.
    pub fn from_vertices(vertex_count: usize, vertices: &[u32]) -> Result<Self, RegionError> {
        let mut inside = vec![false; vertex_count];
        for &v in vertices {
            let slot = inside
                .get_mut(v as usize)
                .ok_or(RegionError::VertexOutOfRange { index: u64::from(v), count: vertex_count })?;
            *slot = true;
        }
        Ok(Self { inside })
    }

    /// Parses `REGION.json` for a mesh with `positions`, where file vertex `i` is mesh vertex
    /// `vertex_of_source[i]`.
    pub fn from_json(text: &str, positions: &[DVec3], vertex_of_source: &[u32]) -> Result<Self, RegionError> {
        let doc: RegionJson = serde_json::from_str(text).map_err(|e| RegionError::Invalid(e.to_string()))?;
        Self::from_description(&doc, positions, vertex_of_source)
    }

    /// The region a parsed `REGION.json` describes (see [`Region::from_json`]).
    pub fn from_description(
        doc: &RegionJson,
        positions: &[DVec3],
        vertex_of_source: &[u32],
    ) -> Result<Self, RegionError> {
        match (&doc.vertices, &doc.sphere) {
            (Some(vertices), None) => {
                let count = vertex_of_source.len();
                let mut mapped = Vec::with_capacity(vertices.len().min(count));
                for &v in vertices {
                    let m = usize::try_from(v)
                        .ok()
                        .and_then(|i| vertex_of_source.get(i))
                        .ok_or(RegionError::VertexOutOfRange { index: v, count })?;
                    mapped.push(*m);
                }
                Self::from_vertices(positions.len(), &mapped)
            }
            (None, Some(s)) => Self::from_sphere(positions, DVec3::from_array(s.center), s.radius),
            _ => Err(RegionError::Invalid("give exactly one of \"vertices\" or \"sphere\"".into())),
        }
    }

    /// The region as `REGION.json` (file vertex indices, the first file vertex of each welded vertex).
    pub fn to_description(&self, source_of_vertex: &[u32]) -> RegionJson {
        let vertices = (0..self.inside.len())
            .filter(|&v| self.inside[v])
            .map(|v| u64::from(source_of_vertex.get(v).copied().unwrap_or(v as u32)))
            .collect();
        RegionJson { vertices: Some(vertices), sphere: None }
    }

    /// The vertices strictly inside a sphere.
    pub fn from_sphere(positions: &[DVec3], center: DVec3, radius: f64) -> Result<Self, RegionError> {
        if !center.is_finite() || !radius.is_finite() || radius <= 0.0 {
            return Err(RegionError::Invalid(format!(
                "a region sphere needs a finite centre and a positive radius (got centre {center}, radius {radius})"
            )));
        }
        // The squares underflow or overflow at extreme scales: compare plain distances there.
        let r2 = radius * radius;
        if r2.is_normal() && r2 < 1e280 && r2 > 1e-280 {
            Ok(Self { inside: positions.iter().map(|p| p.distance_squared(center) < r2).collect() })
        } else {
            let d = crate::core::mesh::robust_distance;
            Ok(Self { inside: positions.iter().map(|p| d(*p, center) < radius).collect() })
        }
    }

    /// The vertices whose projection by `clip_from_world` falls inside `polygon_ndc` (normalized device
    /// coordinates, x and y in −1…1) and that `visible` accepts (a depth test, so a lasso on the near side
    /// of a car does not select the far side).
    pub fn from_lasso(
        positions: &[DVec3],
        clip_from_world: DMat4,
        polygon_ndc: &[DVec2],
        visible: impl Fn(u32) -> bool,
    ) -> Result<Self, RegionError> {
        if polygon_ndc.len() < 3 || polygon_ndc.iter().any(|p| !p.is_finite()) {
            return Err(RegionError::Invalid("a lasso needs at least three finite points".into()));
        }
        let inside = positions
            .iter()
            .enumerate()
            .map(|(v, p)| {
                let clip = clip_from_world * p.extend(1.0);
                if clip.w <= 0.0 {
                    return false;
                }
                let ndc = DVec2::new(clip.x / clip.w, clip.y / clip.w);
                point_in_polygon(ndc, polygon_ndc) && visible(v as u32)
            })
            .collect();
        Ok(Self { inside })
    }

    /// Whether vertex `v` is in the region.
    pub fn contains(&self, v: u32) -> bool {
        self.inside.get(v as usize).copied().unwrap_or(false)
    }

    /// Per-vertex membership flags.
    pub fn flags(&self) -> &[bool] {
        &self.inside
    }

    /// Number of vertices in the region.
    pub fn len(&self) -> usize {
        self.inside.iter().filter(|&&b| b).count()
    }

    /// Whether the region has no vertex.
    pub fn is_empty(&self) -> bool {
        !self.inside.iter().any(|&b| b)
    }

    /// The region's vertices, ascending.
    pub fn vertices(&self) -> Vec<u32> {
        self.inside.iter().enumerate().filter(|(_, &b)| b).map(|(v, _)| v as u32).collect()
    }

    /// Adds (Shift in the app) or removes (Ctrl) another region's vertices.
    pub fn combine(&mut self, other: &Region, add: bool) {
        for (a, &b) in self.inside.iter_mut().zip(&other.inside) {
            if b {
                *a = add;
            }
        }
    }

    /// Adds every vertex sharing an edge with the region.
    pub fn grow(&mut self, topology: &Topology) {
        let before = self.inside.clone();
        for &[a, b] in topology.edges() {
            if before[a as usize] || before[b as usize] {
                self.inside[a as usize] = true;
                self.inside[b as usize] = true;
            }
        }
    }

    /// Removes every region vertex that shares an edge with a vertex outside.
    pub fn shrink(&mut self, topology: &Topology) {
        let before = self.inside.clone();
        for &[a, b] in topology.edges() {
            if before[a as usize] != before[b as usize] {
                self.inside[a as usize] = false;
                self.inside[b as usize] = false;
            }
        }
    }

    /// Whether a node on edge `(a, b)` (or at vertex `a == b`) lies inside: both ends in the region.
    pub fn contains_edge(&self, a: u32, b: u32) -> bool {
        self.contains(a) && self.contains(b)
    }

    /// Whether a highlight node at `site` (of a mesh with `topology`) lies inside: its vertex, or both
    /// ends of its edge, in the region.
    pub fn contains_site(&self, site: crate::core::highlight::NodeSite, topology: &Topology) -> bool {
        match site {
            crate::core::highlight::NodeSite::Vertex(v) => self.contains(v),
            crate::core::highlight::NodeSite::Edge(e) => {
                let [a, b] = topology.edges()[e as usize];
                self.contains_edge(a, b)
            }
        }
    }
}

/// Even–odd test of a point against a closed polygon.
pub fn point_in_polygon(p: DVec2, polygon: &[DVec2]) -> bool {
    let mut inside = false;
    let mut j = polygon.len() - 1;
    for i in 0..polygon.len() {
        let (a, b) = (polygon[i], polygon[j]);
        if (a.y > p.y) != (b.y > p.y) && p.x < (b.x - a.x) * (p.y - a.y) / (b.y - a.y) + a.x {
            inside = !inside;
        }
        j = i;
    }
    inside
}

/// The vertices of `region` fairing may move: those in no support of a vertex or (potential) node outside
/// the region, and not on the mesh boundary.
///
/// The support of an outside vertex is its closed one-ring; the support of a node on an edge `(a, b)` is
/// both ends and their one-rings. Sheen treats every edge with an end outside the region as able to carry a
/// node (whatever the light array), so the movable set does not depend on the light and the highlight lines
/// outside the region provably stay where they are while the light is swept or a second array is added.
/// That leaves the region's vertices at graph distance three or more from the outside.
pub fn movable_vertices(region: &Region, topology: &Topology) -> Result<Vec<u32>, RegionError> {
    let n = topology.vertex_count();
    if region.inside.len() != n {
        return Err(RegionError::Invalid("the region was made for another mesh".into()));
    }
    if region.is_empty() {
        return Err(RegionError::Empty);
    }
    let non_manifold = topology.non_manifold_edges().iter().filter(|&&e| {
        let [a, b] = topology.edges()[e as usize];
        region.contains(a) || region.contains(b)
    });
    let count = non_manifold.count();
    if count > 0 {
        return Err(RegionError::NonManifold { count });
    }
    let depth = distance_to_outside(region, topology);
    let enclosed = (0..n).filter(|&v| depth[v] == u32::MAX && !topology.vertex_triangles(v).is_empty()).count();
    if enclosed > 0 {
        return Err(RegionError::NoFixedBorder { vertices: enclosed });
    }
    // A vertex of no triangle has no star to fair (and no place in the patch): never movable.
    let movable: Vec<u32> = (0..n as u32)
        .filter(|&v| {
            depth[v as usize] >= 3
                && !topology.is_boundary_vertex(v as usize)
                && !topology.vertex_triangles(v as usize).is_empty()
        })
        .collect();
    if movable.is_empty() {
        let deepest = depth.iter().copied().filter(|&d| d != u32::MAX).max().unwrap_or(0) as usize;
        return Err(RegionError::NoMovable { rings: 3usize.saturating_sub(deepest).max(1) });
    }
    Ok(movable)
}

/// Which region vertices the fairing may move.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Border {
    /// The paper's promise: the region's outer two rings stay fixed, so every highlight line outside the
    /// region is untouched (only vertices three or more edges inside move).
    #[default]
    Fixed,
    /// Every region vertex off the mesh boundary moves, as CGAL's `fair` frees them: the lines just
    /// outside the region change too (the nodes whose normals depend on a moved vertex).
    Free,
}

/// The region the fairing works on and the vertices it moves, for `border`. With [`Border::Fixed`] it is
/// the region and its [`movable_vertices`]; with [`Border::Free`] it is the region grown by two rings (the
/// support of the region's vertices: nodes there change when they move) and every region vertex that
/// would be movable in it, so nothing outside `region` moves.
///
/// Vertices on a design crease (`sharp`, [`crate::core::features`]) never move, like the mesh boundary.
pub fn working_region(
    region: &Region,
    topology: &Topology,
    border: Border,
    sharp: &[bool],
) -> Result<(Region, Vec<u32>), RegionError> {
    match border {
        Border::Fixed => Ok((region.clone(), movable_off_features(region, topology, sharp)?)),
        Border::Free => {
            if region.inside.len() != topology.vertex_count() {
                return Err(RegionError::Invalid("the region was made for another mesh".into()));
            }
            if region.is_empty() {
                return Err(RegionError::Empty);
            }
            let enclosed = distance_to_outside(region, topology)
                .iter()
                .enumerate()
                .filter(|&(v, &d)| d == u32::MAX && !topology.vertex_triangles(v).is_empty())
                .count();
            if enclosed > 0 {
                return Err(RegionError::NoFixedBorder { vertices: enclosed });
            }
            // Grown by two rings, but not onto a non-manifold edge: the fairing refuses a region that
            // touches one, and a user's region clear of it should not fail for the border rings around it.
            let mut on_non_manifold = vec![false; topology.vertex_count()];
            for &e in topology.non_manifold_edges() {
                for v in topology.edges()[e as usize] {
                    on_non_manifold[v as usize] = true;
                }
            }
            let seeds: Vec<u32> = (0..topology.vertex_count() as u32).filter(|&v| region.contains(v)).collect();
            let ring = rings_from_blocked(topology, seeds, 2, &on_non_manifold);
            let kept: Vec<u32> = (0..topology.vertex_count() as u32)
                .filter(|&v| ring[v as usize] == 0 || (ring[v as usize] <= 2 && !on_non_manifold[v as usize]))
                .collect();
            let grown = Region::from_vertices(topology.vertex_count(), &kept)?;
            let movable: Vec<u32> =
                movable_off_features(&grown, topology, sharp)?.into_iter().filter(|&v| region.contains(v)).collect();
            if movable.is_empty() {
                return Err(RegionError::NoMovable { rings: 1 });
            }
            Ok((grown, movable))
        }
    }
}

/// [`movable_vertices`] without the vertices on a design crease (`sharp`, per vertex; an empty slice for
/// none). Where every movable vertex lies on a crease (a region drawn along one), the crease is what the
/// user asked to fair, and they all stay movable.
pub fn movable_off_features(region: &Region, topology: &Topology, sharp: &[bool]) -> Result<Vec<u32>, RegionError> {
    let movable = movable_vertices(region, topology)?;
    if sharp.is_empty() {
        return Ok(movable);
    }
    let kept: Vec<u32> = movable.into_iter().filter(|&v| !sharp.get(v as usize).copied().unwrap_or(false)).collect();
    if kept.is_empty() {
        return movable_vertices(region, topology);
    }
    Ok(kept)
}

/// [`rings_from`] that does not pass through `blocked` vertices: they get their ring number but the search
/// does not continue from them (a fill's margin stops at a crease).
pub fn rings_from_blocked(topology: &Topology, seeds: Vec<u32>, max_rings: u32, blocked: &[bool]) -> Vec<u32> {
    let mut ring = vec![u32::MAX; topology.vertex_count()];
    for &v in &seeds {
        ring[v as usize] = 0;
    }
    let mut frontier: Vec<u32> =
        seeds.into_iter().filter(|&v| !blocked.get(v as usize).copied().unwrap_or(false)).collect();
    let mut d = 0;
    while !frontier.is_empty() && d < max_rings {
        d += 1;
        let mut next = Vec::new();
        for &v in &frontier {
            for &w in topology.neighbors(v as usize) {
                if ring[w as usize] == u32::MAX {
                    ring[w as usize] = d;
                    if !blocked.get(w as usize).copied().unwrap_or(false) {
                        next.push(w);
                    }
                }
            }
        }
        frontier = next;
    }
    ring
}

/// Graph distance (in edges) from each region vertex to the nearest vertex outside the region; 0 outside.
/// A region covering a whole component without outside vertices gets `u32::MAX` there.
pub fn distance_to_outside(region: &Region, topology: &Topology) -> Vec<u32> {
    let outside: Vec<u32> = (0..region.inside.len() as u32).filter(|&v| !region.inside[v as usize]).collect();
    rings_from(topology, outside, u32::MAX)
}

/// Graph distance (in edges) from the nearest of `seeds`, explored up to `max_rings`; `u32::MAX` beyond.
pub fn rings_from(topology: &Topology, seeds: Vec<u32>, max_rings: u32) -> Vec<u32> {
    rings_from_blocked(topology, seeds, max_rings, &[])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::testing::shapes;

    #[test]
    fn movable_is_three_rings_in_and_off_the_boundary() {
        let mesh = shapes::height_field(11, 11, (0.0, 1.0), (0.0, 1.0), 0.0, 0, |_, _| 0.0).expect("mesh");
        let topo = Topology::new(&mesh);
        // A 7×7 block of vertices in the middle of an 11×11 grid.
        let verts: Vec<u32> =
            (0..121u32).filter(|v| (2..9).contains(&(v % 11)) && (2..9).contains(&(v / 11))).collect();
        let region = Region::from_vertices(121, &verts).expect("region");
        let movable = movable_vertices(&region, &topo).expect("movable");
        assert!(!movable.is_empty());
        for &v in &movable {
            assert!(region.contains(v));
            assert!(!topo.is_boundary_vertex(v as usize));
            // At least three edges from any outside vertex.
            for &w in topo.neighbors(v as usize) {
                assert!(region.contains(w));
                for &x in topo.neighbors(w as usize) {
                    assert!(region.contains(x));
                }
            }
        }
        let small = Region::from_vertices(121, &[60, 61, 49]).expect("region");
        assert!(matches!(movable_vertices(&small, &topo), Err(RegionError::NoMovable { .. })));
        let mut grown = small.clone();
        grown.grow(&topo);
        assert!(grown.len() > small.len());
        grown.shrink(&topo);
        assert!(small.vertices().iter().all(|&v| grown.contains(v)), "grow then shrink keeps the original");
    }

    #[test]
    fn lasso_and_sphere() {
        let p = vec![DVec3::ZERO, DVec3::X, DVec3::new(5.0, 5.0, 0.0)];
        let square = [DVec2::new(-0.5, -0.5), DVec2::new(1.5, -0.5), DVec2::new(1.5, 0.5), DVec2::new(-0.5, 0.5)];
        let r = Region::from_lasso(&p, DMat4::IDENTITY, &square, |_| true).expect("lasso");
        assert_eq!(r.vertices(), vec![0, 1]);
        let hidden = Region::from_lasso(&p, DMat4::IDENTITY, &square, |v| v != 1).expect("lasso");
        assert_eq!(hidden.vertices(), vec![0]);
        let s = Region::from_sphere(&p, DVec3::ZERO, 1.0).expect("sphere");
        assert_eq!(s.vertices(), vec![0], "strictly inside");
        assert!(Region::from_sphere(&p, DVec3::ZERO, -1.0).is_err());
        assert!(Region::from_vertices(3, &[3]).is_err());
    }
}
