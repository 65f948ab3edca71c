//! How far one set of highlight lines lies from another, measured the way the lines are judged: each node
//! of one set, at its distance to the nearest segment of the same index in the other, RMS, in spacings.
//!
//! The target choice ([`super::choice`]) asks two questions with it: how close a candidate's lines come to
//! the known lines of the hidden band (its validation error), and how far its lines lie from the region's
//! present lines (how large the defect looks to it). Measuring both as the result is scored, rather than by
//! a linearised change of the highlight distance, keeps them honest where lines turn, end or close into
//! small loops inside the region: there a small change of the distance moves or removes a whole line.

use std::collections::HashMap;
use std::sync::OnceLock;

use glam::DVec3;

use super::patch::Patch;
use super::quality::point_segment_distance;
use crate::core::highlight::{HighlightModel, NodeSite};
use crate::core::light::LightArray;
use crate::core::mesh::surface::Surface;

/// Most nodes an edge may carry for them to count as lines in a measure. An edge crossed by more lines
/// than this lies where the normal all but lies in the light plane: its ends' distances differ by that
/// many spacings, and its nodes are one grazing bunch, not lines anyone can judge (on bunny-large, three
/// edges at one vertex carried 58,000 of the region's 77,000 nodes). They are left out of every
/// measure, as the independent scorer `../shared/tools/hleval.py` leaves out edges spanning more than 10⁴
/// levels, so that the run's own measures and the benchmark's score judge what it judges.
pub const MAX_MEASURED_NODES_PER_EDGE: usize = 10_000;

/// Whether node `k` of `model` counts in a measure ([`MAX_MEASURED_NODES_PER_EDGE`]).
#[inline]
pub fn is_measured(model: &HighlightModel, k: usize) -> bool {
    model.nodes.get(k).is_some_and(|node| model.nodes_at(node.site) <= MAX_MEASURED_NODES_PER_EDGE)
}

/// The segments of one set of lines, by index, for nearest-segment queries.
///
/// Every measure asks, for each of thousands of nodes, for the nearest segment of its line, and a line
/// over a 10k-vertex region has hundreds of segments: scanning them all was a tenth of a whole fairing.
/// Each line's segments are kept in spatially coherent chunks with their bounding boxes, and a query
/// reads only the chunks whose box is nearer than the best segment found so far. The answer is the same
/// minimum over the same distances, to the bit.
#[derive(Debug, Clone, Default)]
pub struct LinesByIndex {
    by_m: HashMap<i64, Line>,
}

/// One line's segments, in chunks of at most [`CHUNK`] with their bounding boxes.
#[derive(Debug, Clone, Default)]
struct Line {
    segments: Vec<(DVec3, DVec3)>,
    /// Per chunk: the box's corners and the chunk's first segment (the next chunk's first ends it).
    chunks: Vec<(DVec3, DVec3, usize)>,
}

/// Segments per chunk of a [`Line`].
const CHUNK: usize = 8;

impl Line {
    /// Sorts the segments along a Morton curve of their midpoints, so that each chunk is compact, and
    /// boxes the chunks.
    fn build(mut segments: Vec<(DVec3, DVec3)>) -> Self {
        let (lo, hi) = segments
            .iter()
            .fold((DVec3::INFINITY, DVec3::NEG_INFINITY), |(lo, hi), &(a, b)| (lo.min(a).min(b), hi.max(a).max(b)));
        let scale = (hi - lo).max(DVec3::splat(f64::MIN_POSITIVE));
        let key = |&(a, b): &(DVec3, DVec3)| {
            let q = (((a + b) * 0.5 - lo) / scale * 1023.0).clamp(DVec3::ZERO, DVec3::splat(1023.0));
            morton(q.x as u32, q.y as u32, q.z as u32)
        };
        segments.sort_by_cached_key(key);
        let chunks = segments
            .chunks(CHUNK)
            .enumerate()
            .map(|(c, chunk)| {
                let (lo, hi) = chunk.iter().fold((DVec3::INFINITY, DVec3::NEG_INFINITY), |(lo, hi), &(a, b)| {
                    (lo.min(a).min(b), hi.max(a).max(b))
                });
                (lo, hi, c * CHUNK)
            })
            .collect();
        Self { segments, chunks }
    }

    /// The nearest of chunk `c`'s segments to `p`.
    fn chunk_distance(&self, c: usize, p: DVec3) -> f64 {
        let start = self.chunks[c].2;
        let end = (start + CHUNK).min(self.segments.len());
        self.segments[start..end].iter().map(|&(a, b)| point_segment_distance(p, a, b)).fold(f64::INFINITY, f64::min)
    }

    /// A lower bound of chunk `c`'s distance to `p`: the distance to its box, shrunk by a hair so that
    /// rounding can never prune the chunk holding the minimum.
    fn chunk_bound(&self, c: usize, p: DVec3) -> f64 {
        let (lo, hi, _) = self.chunks[c];
        let outside = (lo - p).max(p - hi).max(DVec3::ZERO);
        outside.length() * (1.0 - 1e-9)
    }

    /// The distance from `p` to the nearest segment.
    fn distance(&self, p: DVec3) -> f64 {
        let Some(first) =
            (0..self.chunks.len()).min_by(|&a, &b| self.chunk_bound(a, p).total_cmp(&self.chunk_bound(b, p)))
        else {
            return f64::INFINITY;
        };
        let mut best = self.chunk_distance(first, p);
        for c in 0..self.chunks.len() {
            if c != first && self.chunk_bound(c, p) <= best {
                best = best.min(self.chunk_distance(c, p));
            }
        }
        best
    }
}

/// The Morton code of a point on a 1024³ grid.
fn morton(x: u32, y: u32, z: u32) -> u32 {
    let spread = |v: u32| {
        let mut v = v & 0x3ff;
        v = (v | (v << 16)) & 0x030000ff;
        v = (v | (v << 8)) & 0x0300f00f;
        v = (v | (v << 4)) & 0x030c30c3;
        (v | (v << 2)) & 0x09249249
    };
    spread(x) | (spread(y) << 1) | (spread(z) << 2)
}

impl LinesByIndex {
    /// The segments of `model`.
    pub fn new(model: &HighlightModel) -> Self {
        Self::keeping(model, |_| true)
    }

    /// The lines of `model`, drawn on `patch`'s surface, without the pieces in triangles at the patch's
    /// border: a vertex whose star the patch cuts has a normal the full mesh does not give it, so the lines
    /// there are the cut's, not the surface's, and a node looking for its line would find a piece of it
    /// that does not exist (on a thin propeller tip, a result 1.2 spacings from the present lines as scored
    /// measured 0.5 against the patch's).
    pub fn on_patch(model: &HighlightModel, patch: &Patch) -> Self {
        let triangles = patch.surface.mesh().triangles();
        Self::keeping(model, |t| triangles.get(t as usize).is_some_and(|tri| tri.iter().all(|&v| patch.has_star(v))))
    }

    /// The lines of `model` made of the segments whose triangle `keep` keeps.
    fn keeping(model: &HighlightModel, keep: impl Fn(u32) -> bool) -> Self {
        let mut by_m: HashMap<i64, Vec<(DVec3, DVec3)>> = HashMap::new();
        for s in &model.segments {
            if !(is_measured(model, s.nodes[0] as usize) && is_measured(model, s.nodes[1] as usize) && keep(s.triangle))
            {
                continue;
            }
            let a = model.nodes[s.nodes[0] as usize].position;
            let b = model.nodes[s.nodes[1] as usize].position;
            by_m.entry(s.m).or_default().push((a, b));
        }
        Self { by_m: by_m.into_iter().map(|(m, segments)| (m, Line::build(segments))).collect() }
    }

    /// Whether there is a line `m`.
    pub fn has(&self, m: i64) -> bool {
        self.by_m.contains_key(&m)
    }

    /// Distance from `p` to the nearest segment of line `m`; `None` where there is no line `m`.
    pub fn distance(&self, p: DVec3, m: i64) -> Option<f64> {
        let d = self.by_m.get(&m)?.distance(p);
        d.is_finite().then_some(d)
    }
}

/// A mesh's whole lines for one array, grouped by index: where a line that a patch lacks runs on the
/// rest of the mesh ([`Beyond`]). Drawn on first use ([`MeshLines::lazy`]): most runs never ask for a
/// line their patches lack, and on a large part under a dense array the whole mesh's lines cost most of
/// the run (a 116k-triangle hull: 10.9 million nodes, seconds for a 53-vertex region).
#[derive(Debug)]
pub struct MeshLines<'a> {
    /// The surface and array to draw the lines of, where they are drawn on first use.
    source: Option<(&'a Surface, LightArray)>,
    /// The lines by index, once drawn; `None` where they cannot be (too many nodes, say).
    grouped: OnceLock<Option<GroupedLines>>,
}

/// A model's measured segments by index.
#[derive(Debug)]
struct GroupedLines {
    model: HighlightModel,
    /// Per index, the measured segments ([`is_measured`]).
    by_m: HashMap<i64, Vec<u32>>,
}

impl GroupedLines {
    fn new(model: HighlightModel) -> Self {
        let mut by_m: HashMap<i64, Vec<u32>> = HashMap::new();
        for (k, s) in model.segments.iter().enumerate() {
            if is_measured(&model, s.nodes[0] as usize) && is_measured(&model, s.nodes[1] as usize) {
                by_m.entry(s.m).or_default().push(k as u32);
            }
        }
        Self { model, by_m }
    }
}

impl<'a> MeshLines<'a> {
    /// Groups `model` (the lines of the whole mesh) by index.
    pub fn new(model: HighlightModel) -> Self {
        Self { source: None, grouped: OnceLock::from(Some(GroupedLines::new(model))) }
    }

    /// The lines of `light` on the whole of `surface`, drawn when first asked for.
    pub fn lazy(surface: &'a Surface, light: &LightArray) -> Self {
        Self { source: Some((surface, *light)), grouped: OnceLock::new() }
    }

    /// The lines by index; `None` where they cannot be drawn. Never waits for another thread drawing
    /// them: they are asked for inside the validation's parallel tasks, and the drawing runs parallel
    /// passes of its own, so a thread waiting here (or, while it draws them, one that picks up another
    /// task asking for them) could hold up the very workers the drawing needs. A second thread that finds
    /// them not yet drawn draws them too (the same lines, bit for bit); the first kept is used.
    fn grouped(&self) -> Option<&GroupedLines> {
        if let Some(kept) = self.grouped.get() {
            return kept.as_ref();
        }
        let (surface, light) = self.source.as_ref()?;
        let drawn = surface.highlight_lines(light).ok().map(GroupedLines::new);
        // Whichever thread set them first, they are the same lines.
        let _ = self.grouped.set(drawn);
        self.grouped.get().and_then(Option::as_ref)
    }
}

/// Where a judged node whose line a patch's set lacks finds that line, as the score finds it on the whole
/// mesh: on the mesh's lines outside the patch's interior (the triangles with a corner whose star the patch
/// cuts, and the rest of the mesh). Every surface a run compares differs from the mesh only in the patch's
/// vertices, and the patch reaches [`PATCH_RINGS`](super::patch::PATCH_RINGS) rings past the region that a
/// fairing moves, so out there each of them has the mesh's own lines. For an index the mesh's lines do not
/// have there, the node counts at the patch's border, the least the score could find. Each index's lines
/// are gathered on first use, as few indices are asked for.
pub struct Beyond<'a> {
    /// The whole mesh's lines, its triangles, and the patch whose interior is left out.
    lines: Option<(&'a MeshLines<'a>, &'a [[u32; 3]], &'a Patch)>,
    /// The patch's border vertices.
    border: Vec<DVec3>,
    cache: std::sync::Mutex<HashMap<i64, Option<Line>>>,
}

impl<'a> Beyond<'a> {
    /// The lines outside `patch`'s interior of `lines` (the mesh's lines, on `triangles`), and the patch's
    /// border; without `lines`, the border only.
    pub fn new(patch: &'a Patch, lines: Option<(&'a MeshLines<'a>, &'a [[u32; 3]])>) -> Self {
        let positions = patch.surface.mesh().positions();
        let topology = patch.surface.topology();
        let border = (0..positions.len()).filter(|&v| topology.is_boundary_vertex(v)).map(|v| positions[v]).collect();
        Self { lines: lines.map(|(l, t)| (l, t, patch)), border, cache: std::sync::Mutex::new(HashMap::new()) }
    }

    /// Only a border, at `points`: where no mesh's lines are known.
    #[cfg(test)]
    pub fn at_border(points: Vec<DVec3>) -> Self {
        Self { lines: None, border: points, cache: std::sync::Mutex::new(HashMap::new()) }
    }

    /// The distance from `p` to line `m` beyond the patch's interior (or to the patch's border).
    fn distance(&self, p: DVec3, m: i64) -> f64 {
        let on_lines = self.lines.and_then(|(lines, triangles, patch)| {
            let lines = lines.grouped()?;
            let mut cache = self.cache.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
            let line = cache.entry(m).or_insert_with(|| {
                let interior = |t: u32| {
                    triangles
                        .get(t as usize)
                        .is_some_and(|tri| tri.iter().all(|&v| patch.local(v).is_some_and(|l| patch.has_star(l))))
                };
                let at = |k: u32| lines.model.nodes[k as usize].position;
                let segments: Vec<(DVec3, DVec3)> = lines
                    .by_m
                    .get(&m)?
                    .iter()
                    .map(|&k| &lines.model.segments[k as usize])
                    .filter(|s| !interior(s.triangle))
                    .map(|s| (at(s.nodes[0]), at(s.nodes[1])))
                    .collect();
                (!segments.is_empty()).then(|| Line::build(segments))
            });
            line.as_ref().map(|l| l.distance(p)).filter(|d| d.is_finite())
        });
        on_lines.unwrap_or_else(|| self.border.iter().map(|b| b.distance(p)).fold(f64::INFINITY, f64::min))
    }
}

/// Running sum of squared distances, in spacings.
#[derive(Debug, Clone, Copy, Default)]
pub struct Rms {
    sum: f64,
    count: usize,
}

impl Rms {
    /// Adds one distance (non-finite ones are left out).
    pub fn add(&mut self, d: f64) {
        if d.is_finite() {
            self.sum += d * d;
            self.count += 1;
        }
    }

    /// Adds the distances of another sum.
    pub fn merge(&mut self, other: Rms) {
        self.sum += other.sum;
        self.count += other.count;
    }

    /// How many distances were added.
    pub fn count(&self) -> usize {
        self.count
    }

    /// The RMS and how many distances it is over; `None` where there were none.
    pub fn value(&self) -> Option<(f64, usize)> {
        (self.count > 0).then(|| ((self.sum / self.count as f64).sqrt(), self.count))
    }
}

/// Adds, for every node of `from` whose site `select` keeps (and that [`is_measured`]), its distance to the
/// line of the same index in `to`, over `spacing`. Nodes whose line `to` does not have are left out (a
/// penalty at their distance to the patch's border, in every measure, was tried and lost on the tune half
/// of the real-mesh benchmark: BENCHMARKS.md, "Real meshes"; only the nodes of the set being judged are
/// counted so, the region's present nodes in the change a source makes and a candidate's predicted nodes
/// in its validation: [`add_judged_distances`]).
pub fn add_distances(
    rms: &mut Rms,
    from: &HighlightModel,
    to: &LinesByIndex,
    spacing: f64,
    select: impl FnMut(NodeSite) -> bool,
) {
    for d in distances(from, to, spacing, select) {
        rms.add(d);
    }
}

/// The distances [`add_distances`] adds, in the same order.
fn distances<'a>(
    from: &'a HighlightModel,
    to: &'a LinesByIndex,
    spacing: f64,
    mut select: impl FnMut(NodeSite) -> bool + 'a,
) -> impl Iterator<Item = f64> + 'a {
    from.nodes.iter().enumerate().filter_map(move |(k, node)| {
        if !select(node.site) || !is_measured(from, k) {
            return None;
        }
        to.distance(node.position, node.m).map(|d| d / spacing)
    })
}

/// [`add_distances`] for the nodes of a set that is being judged against `to`, as the score judges the nodes
/// of a surface against the clean one's lines: a node whose line `to` does not have in the patch is not
/// left out but counts at its distance to that line where it runs on the rest of the mesh (`beyond`), as
/// the score finds it there, or at the patch's border for an index the mesh has nowhere outside the patch.
/// Used where leaving such nodes out would understate a defect: a deep ripple's closed loops and extra
/// lines have indices that the fair surface has only outside the region, and they are what the score
/// counts most.
pub fn add_judged_distances(
    rms: &mut Rms,
    from: &HighlightModel,
    to: &LinesByIndex,
    spacing: f64,
    beyond: &Beyond,
    select: impl FnMut(NodeSite) -> bool,
) {
    for (d, _) in judged_distances(from, to, spacing, beyond, select) {
        rms.add(d);
    }
}

/// The distances [`add_judged_distances`] adds, in the same order, each with whether `to` has the node's
/// line (else the distance is the one `beyond` the patch): for a caller that also wants the plain measure
/// ([`add_distances`]) or the share of nodes with a line ([`count_matched`]) of the same nodes.
pub fn judged_distances<'a>(
    from: &'a HighlightModel,
    to: &'a LinesByIndex,
    spacing: f64,
    beyond: &'a Beyond<'a>,
    mut select: impl FnMut(NodeSite) -> bool + 'a,
) -> impl Iterator<Item = (f64, bool)> + 'a {
    from.nodes.iter().enumerate().filter_map(move |(k, node)| {
        if !select(node.site) || !is_measured(from, k) {
            return None;
        }
        Some(match to.distance(node.position, node.m) {
            Some(d) => (d / spacing, true),
            None => (beyond.distance(node.position, node.m) / spacing, false),
        })
    })
}

/// Of the nodes of `from` that `select` keeps (and that [`is_measured`]), how many have a line of their index
/// in `to`, and how many there are: the share [`add_distances`] can measure at all.
pub fn count_matched(
    from: &HighlightModel,
    to: &LinesByIndex,
    mut select: impl FnMut(NodeSite) -> bool,
) -> (usize, usize) {
    let (mut matched, mut total) = (0, 0);
    for (k, node) in from.nodes.iter().enumerate() {
        if !select(node.site) || !is_measured(from, k) {
            continue;
        }
        total += 1;
        matched += usize::from(to.has(node.m));
    }
    (matched, total)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::fairing::patch::Patch;
    use crate::core::fairing::region::Region;
    use crate::core::light::LightArray;
    use crate::core::mesh::surface::Surface;
    use crate::core::testing::shapes;

    /// The same lines are at distance zero; a surface tilted a little moves every line, and the distance
    /// grows with the tilt.
    #[test]
    fn distance_is_zero_for_the_same_lines_and_grows_with_the_change() {
        let light = LightArray::new(DVec3::new(0.0, 0.0, 2.0), DVec3::Z, DVec3::X, 0.05, None).expect("light");
        let lines_of = |tilt: f64| {
            let mesh = shapes::height_field(21, 21, (-1.0, 1.0), (-1.0, 1.0), 0.0, 0, |x, y| {
                0.3 * x * x + 0.2 * y * y + tilt * x
            })
            .expect("mesh");
            Surface::new(mesh).highlight_lines(&light).expect("lines")
        };
        let base = lines_of(0.0);
        let index = LinesByIndex::new(&base);
        let rms_to = |model: &HighlightModel| {
            let mut rms = Rms::default();
            add_distances(&mut rms, model, &index, light.spacing(), |_| true);
            rms.value().expect("nodes").0
        };
        assert!(rms_to(&base) < 1e-12);
        let small = rms_to(&lines_of(0.01));
        let large = rms_to(&lines_of(0.03));
        assert!(small > 1e-4, "{small}");
        assert!(large > 2.0 * small, "{large} against {small}");
        assert_eq!(index.distance(DVec3::ZERO, i64::MAX), None);
    }

    /// A doubly curved, wavy sheet over [−1, 1]², with a bump of height `bump` (compact, radius 0.3) in the
    /// middle.
    fn wavy_sheet(bump: f64) -> crate::core::mesh::Mesh {
        shapes::height_field(41, 41, (-1.0, 1.0), (-1.0, 1.0), 0.0, 0, |x, y| {
            0.3 * x * x
                + 0.2 * y * y
                + 0.05 * (5.0 * x).sin() * (4.0 * y).cos()
                + bump * (1.0 - (x * x + y * y) / 0.09).max(0.0).powi(3)
        })
        .expect("mesh")
    }

    /// The array the wavy sheet's tests look at it with.
    fn sheet_light() -> LightArray {
        LightArray::new(DVec3::new(0.0, 0.0, 2.0), DVec3::Z, DVec3::X, 0.02, None).expect("light")
    }

    /// The wavy sheet's vertices within 0.3 of its middle (the same on every sheet of the grid).
    fn centre_of_sheet() -> Region {
        let mesh = wavy_sheet(0.0);
        let centre: Vec<u32> = (0..mesh.vertex_count() as u32)
            .filter(|&v| mesh.positions()[v as usize].truncate().length() < 0.3)
            .collect();
        Region::from_vertices(mesh.vertex_count(), &centre).expect("region")
    }

    /// Regression (session 21): a patch cuts the stars of its border vertices, so their normals, and the
    /// lines next to them, are not the full mesh's. On a thin propeller tip the region's present lines
    /// measured 0.5 spacings from a fill's where the score, on the full mesh, found 1.2, because a node of
    /// the fill found a piece of its line that only the cut draws. A patch's lines without those pieces
    /// are a part of the full mesh's lines: no node is nearer to them than to the full mesh's.
    #[test]
    fn a_patch_border_draws_no_line_the_full_mesh_lacks() {
        // A doubly curved, wavy sheet: every cut star turns its vertex's normal.
        let (mesh, light, region) = (wavy_sheet(0.0), sheet_light(), centre_of_sheet());
        let full = Surface::new(mesh.clone());
        let full_lines = full.highlight_lines(&light).expect("lines");
        let patch = Patch::new(&mesh, full.topology(), &region, &[], 3).expect("patch");
        let patch_lines = patch.surface.highlight_lines(&light).expect("lines");
        let (all, exact, truth) = (
            LinesByIndex::new(&patch_lines),
            LinesByIndex::on_patch(&patch_lines, &patch),
            LinesByIndex::new(&full_lines),
        );
        let (mut nearer_than_truth, mut compared) = (0, 0);
        for node in &patch_lines.nodes {
            let Some(t) = truth.distance(node.position, node.m) else { continue };
            if let Some(d) = exact.distance(node.position, node.m) {
                assert!(d >= t - 1e-12, "the exact lines run nearer ({d}) than the full mesh's ({t})");
                compared += 1;
            }
            if all.distance(node.position, node.m).is_some_and(|d| d < t - 1e-9) {
                nearer_than_truth += 1;
            }
        }
        assert!(compared > 1000, "{compared}");
        // Without the filter the cut's own pieces are found: the case this pins.
        assert!(nearer_than_truth > 0);
    }

    /// Regression (session 22): a node whose line a patch lacks was counted at the patch's border, the
    /// least the score could find. On a region smaller than a spacing, near grazing (bunny-back-f4000), a
    /// third of the present nodes had no line of their index in the fill's patch: their lines run far
    /// outside it, and the change measured 0.41 spacings where the score, on the whole mesh, finds 1.69.
    /// Such a node now counts at its line on the rest of the mesh, as a scan over the mesh's segments
    /// outside the patch's interior finds it.
    #[test]
    fn a_node_without_its_line_in_the_patch_counts_at_that_line_on_the_rest_of_the_mesh() {
        // The wavy sheet, and the same sheet with a steep bump in the middle: the bump's lines there take
        // indices that the sheet's lines have only far from the region.
        let (mesh, bumped, light, region) = (wavy_sheet(0.0), wavy_sheet(0.08), sheet_light(), centre_of_sheet());
        let full = Surface::new(mesh.clone());
        let full_lines = full.highlight_lines(&light).expect("lines");
        let patch = Patch::new(&mesh, full.topology(), &region, &[], 3).expect("patch");
        let bumped_patch = Patch::new(&bumped, full.topology(), &region, &[], 3).expect("patch");
        let present = LinesByIndex::on_patch(&patch.surface.highlight_lines(&light).expect("lines"), &patch);
        let judged_lines = bumped_patch.surface.highlight_lines(&light).expect("lines");
        let spacing = light.spacing();
        let mesh_lines = MeshLines::new(full_lines.clone());
        let beyond = Beyond::new(&bumped_patch, Some((&mesh_lines, mesh.triangles())));
        let border = Beyond::new(&bumped_patch, None);
        let interior = |t: u32| {
            mesh.triangles()[t as usize]
                .iter()
                .all(|&v| bumped_patch.local(v).is_some_and(|l| bumped_patch.has_star(l)))
        };
        let inside = |site: NodeSite| bumped_patch.region.contains_site(site, bumped_patch.surface.topology());
        let with_lines: Vec<(f64, bool)> =
            judged_distances(&judged_lines, &present, spacing, &beyond, inside).collect();
        let at_border: Vec<(f64, bool)> = judged_distances(&judged_lines, &present, spacing, &border, inside).collect();
        let nodes =
            judged_lines.nodes.iter().enumerate().filter(|&(k, n)| inside(n.site) && is_measured(&judged_lines, k));
        let (mut farther, mut judged) = (0, 0);
        for (((_, node), &(d, matched)), &(b, _)) in nodes.zip(&with_lines).zip(&at_border) {
            if matched {
                assert_eq!(d, b, "a node whose line the patch has is measured to it");
                continue;
            }
            let scan = full_lines
                .segments
                .iter()
                .filter(|s| s.m == node.m && !interior(s.triangle))
                .map(|s| {
                    let at = |k: u32| full_lines.nodes[k as usize].position;
                    point_segment_distance(node.position, at(s.nodes[0]), at(s.nodes[1]))
                })
                .fold(f64::INFINITY, f64::min);
            if !scan.is_finite() {
                // An index the sheet has nowhere: the border is all there is.
                assert_eq!(d, b);
                continue;
            }
            assert!((d - scan / spacing).abs() < 1e-12, "{d} against the scan's {}", scan / spacing);
            farther += usize::from(d > 2.0 * b);
            judged += 1;
        }
        assert!(judged > 100, "{judged}");
        assert!(farther > judged / 2, "{farther} of {judged}: the border alone would do");
    }

    /// The lines of a bowl, the lines of the same bowl under the same array shifted by a thousand spacings
    /// across its sources (every index moves by a thousand), and the spacing.
    fn lines_and_shifted_lines() -> (HighlightModel, HighlightModel, f64) {
        let mesh = shapes::height_field(21, 21, (-1.0, 1.0), (-1.0, 1.0), 0.0, 0, |x, y| 0.3 * x * x + 0.2 * y * y)
            .expect("mesh");
        let surface = Surface::new(mesh);
        let spacing = 0.05;
        let light = LightArray::new(DVec3::new(0.0, 0.0, 2.0), DVec3::Z, DVec3::X, spacing, None).expect("light");
        // The sources lie along X in the plane z = 2; moving the origin across them shifts every index.
        let shifted =
            LightArray::new(DVec3::new(0.0, 1000.0 * spacing, 2.0), DVec3::Z, DVec3::X, spacing, None).expect("light");
        (surface.highlight_lines(&light).expect("lines"), surface.highlight_lines(&shifted).expect("lines"), spacing)
    }

    /// Every node of a set of lines has its index in the same set; none has it in the lines of the same
    /// surface under an array shifted by a thousand spacings across its lines (every index moves by a
    /// thousand); of the nodes a selection keeps, only those are counted.
    #[test]
    fn nodes_are_matched_where_the_other_lines_have_their_index() {
        let (model, other, _) = lines_and_shifted_lines();
        let (matched, total) = count_matched(&model, &LinesByIndex::new(&model), |_| true);
        assert!(total > 100 && matched == total, "{matched} of {total}");
        let (m_index, o_index): (Vec<i64>, Vec<i64>) =
            (model.nodes.iter().map(|n| n.m).collect(), other.nodes.iter().map(|n| n.m).collect());
        assert!(m_index.iter().all(|m| !o_index.contains(m)), "the shift moves every index out of the other's range");
        assert_eq!(count_matched(&model, &LinesByIndex::new(&other), |_| true), (0, total));
        let half =
            count_matched(&model, &LinesByIndex::new(&model), |site| matches!(site, NodeSite::Edge(e) if e % 2 == 0));
        assert!(half.1 > 0 && half.1 < total && half.0 == half.1, "{half:?} of {total}");
    }

    /// A judged node whose line the other set lacks counts at its distance to the nearest border point;
    /// one whose line it has, at its distance to that line, as in [`add_distances`]; with no border point
    /// a missing line is left out.
    #[test]
    fn a_judged_node_without_its_line_counts_at_the_border() {
        let (model, shifted, spacing) = lines_and_shifted_lines();
        let other = LinesByIndex::new(&shifted);
        let border = [DVec3::new(5.0, 0.0, 0.0), DVec3::new(0.0, -7.0, 0.0)];
        let mut judged = Rms::default();
        add_judged_distances(&mut judged, &model, &other, spacing, &Beyond::at_border(border.to_vec()), |_| true);
        let expected = {
            let mut rms = Rms::default();
            for node in &model.nodes {
                rms.add(border.iter().map(|b| b.distance(node.position)).fold(f64::INFINITY, f64::min) / spacing);
            }
            rms.value().expect("nodes")
        };
        assert_eq!(judged.value(), Some(expected));
        // Against its own lines every node is matched: the border plays no part.
        let (mut own, mut plain) = (Rms::default(), Rms::default());
        add_judged_distances(
            &mut own,
            &model,
            &LinesByIndex::new(&model),
            spacing,
            &Beyond::at_border(border.to_vec()),
            |_| true,
        );
        add_distances(&mut plain, &model, &LinesByIndex::new(&model), spacing, |_| true);
        assert_eq!(own.value(), plain.value());
        let mut none = Rms::default();
        add_judged_distances(&mut none, &model, &other, spacing, &Beyond::at_border(Vec::new()), |_| true);
        assert_eq!(none.value(), None);
    }

    /// The chunked search answers what scanning every segment answers, to the bit: on wandering lines of
    /// a few to a few thousand segments, for points near them, far from them and on them.
    #[test]
    fn the_chunked_search_finds_the_same_nearest_segment_as_a_full_scan() {
        let mut rng = shapes::SplitMix(17);
        for (lines, length) in [(1usize, 1usize), (3, 7), (5, 60), (2, 3000)] {
            let mut by_m: HashMap<i64, Vec<(DVec3, DVec3)>> = HashMap::new();
            for m in 0..lines as i64 {
                let mut at = DVec3::new(rng.next_f64(), rng.next_f64(), rng.next_f64());
                for _ in 0..length {
                    let step = DVec3::new(rng.next_f64() - 0.5, rng.next_f64() - 0.5, 0.1 * (rng.next_f64() - 0.5));
                    let next = at + step * 0.05;
                    by_m.entry(m).or_default().push((at, next));
                    at = next;
                }
            }
            let index = LinesByIndex { by_m: by_m.iter().map(|(&m, s)| (m, Line::build(s.clone()))).collect() };
            for q in 0..400 {
                let m = (q % lines) as i64;
                let segments = &by_m[&m];
                let p = match q % 3 {
                    // On a segment's end, near the lines, or far off.
                    0 => segments[q % segments.len()].1,
                    1 => DVec3::new(rng.next_f64(), rng.next_f64(), rng.next_f64()),
                    _ => DVec3::new(rng.next_f64(), rng.next_f64(), rng.next_f64()) * 50.0 - DVec3::splat(25.0),
                };
                let scan = segments.iter().map(|&(a, b)| point_segment_distance(p, a, b)).fold(f64::INFINITY, f64::min);
                let found = index.distance(p, m).expect("a line");
                assert_eq!(found.to_bits(), scan.to_bits(), "line {m} of {length} segments, point {p:?}");
            }
        }
    }
}
