//! Extraction of the highlight line model: nodes, segments and polylines.

use glam::DVec3;
use rayon::prelude::*;

use super::field::HighlightField;
use super::node::{Node, NodeSite};
use super::polyline::{chain, Polyline};
use crate::core::light::LightArray;
use crate::core::mesh::topology::Topology;

/// Most nodes one extraction may produce (about 2 GB of model). Near a silhouette the highlight distance
/// grows without bound and an edge can cross millions of sources; past this budget the light array is
/// reported as (nearly) parallel to the surface instead of exhausting memory.
pub const MAX_NODES: usize = 50_000_000;

/// The node budget of a mesh: [`MAX_NODES`] for large meshes, less for small ones, where a few edges
/// spanning millions of levels can only mean a near-silhouette and must not cost seconds (fuzzing found a
/// five-vertex OBJ that produced 50 million nodes).
pub fn node_budget(triangle_count: usize) -> usize {
    triangle_count.saturating_mul(256).clamp(1_000_000, MAX_NODES)
}

/// Why no highlight model could be extracted.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum HighlightError {
    /// Too many nodes: the light plane is nearly perpendicular to the surface somewhere, or the spacing is
    /// tiny compared to the model.
    #[error(
        "the highlight lines would need more than {limit} nodes: the light plane is nearly perpendicular to the \
         surface or the spacing is too small for this model (tilt the plane, increase the spacing or set a count)"
    )]
    TooManyNodes {
        /// The budget that was exceeded.
        limit: usize,
    },
    /// The light sources over the mesh would be numbered beyond what an `i32` holds: the spacing is tiny
    /// against the model's distance from the array's origin (a spacing of 1e-300, an origin at 1e300).
    #[error(
        "the light array numbers its sources beyond ±2^31 over this mesh (spacing {spacing:e}, model up to \
         {reach:e} from the array's origin): increase the spacing or move the origin to the model"
    )]
    IndexRange {
        /// The array's spacing.
        spacing: f64,
        /// The largest distance from the origin to a corner of the mesh's bounding box.
        reach: f64,
    },
    /// The inputs do not belong together.
    #[error("{0}")]
    Mismatch(String),
}

/// Largest |m| a light source index may take over a mesh (the indices are stored and written as i64, but
/// beyond i32 they only arise from nonsense arrays and would fill the model with meaningless levels).
pub const MAX_SOURCE_INDEX: f64 = 2_147_483_647.0;

/// Refuses a light array whose source indices over the bounding box of `positions` leave the i32 range: the
/// highlight distance of eq. 1 is the distance from the origin to the point's normal line, measured in the
/// plane, over `Z·N`; its numerator is at most the distance from the origin to the box's farthest corner.
pub fn check_index_range(positions: &[DVec3], light: &LightArray) -> Result<(), HighlightError> {
    let (lo, hi) = positions
        .par_iter()
        .fold(|| (DVec3::INFINITY, DVec3::NEG_INFINITY), |(lo, hi), p| (lo.min(*p), hi.max(*p)))
        .reduce(|| (DVec3::INFINITY, DVec3::NEG_INFINITY), |(a, b), (c, d)| (a.min(c), b.max(d)));
    if positions.is_empty() {
        return Ok(());
    }
    let origin = light.origin();
    let reach = (0..8)
        .map(|k| {
            let corner = DVec3::new(
                if k & 1 == 0 { lo.x } else { hi.x },
                if k & 2 == 0 { lo.y } else { hi.y },
                if k & 4 == 0 { lo.z } else { hi.z },
            );
            crate::core::mesh::robust_distance(origin, corner)
        })
        .fold(0.0, f64::max);
    let spacing = light.spacing();
    if !(reach / spacing <= MAX_SOURCE_INDEX) {
        return Err(HighlightError::IndexRange { spacing, reach });
    }
    Ok(())
}

/// A straight piece of a highlight line inside one triangle, between two nodes of the same index.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Segment {
    /// The two nodes, ordered so the higher highlight distance is on the left seen from the triangle's front.
    pub nodes: [u32; 2],
    /// The triangle it crosses (for a highlight edge: one of the triangles at that edge).
    pub triangle: u32,
    /// Index of the light source.
    pub m: i64,
}

/// The highlight line model of a mesh for one light array.
#[derive(Debug, Clone, Default)]
pub struct HighlightModel {
    /// Per-vertex highlight distances it was built from.
    pub field: HighlightField,
    /// All nodes: vertex nodes first (by vertex), then edge nodes (by edge, then m).
    pub nodes: Vec<Node>,
    /// All segments, each once.
    pub segments: Vec<Segment>,
    /// The segments chained into polylines (a partition of the segments).
    pub polylines: Vec<Polyline>,
    /// For edge e, its strictly interior nodes are `nodes[edge_node_start[e]..edge_node_start[e + 1]]`.
    edge_node_start: Vec<u32>,
    /// For vertex v, the index of its node, or `u32::MAX`.
    vertex_node: Vec<u32>,
    /// Per vertex, `[floor(u), ceil(u)]` ([`vertex_levels`]): scratch kept with the model so that a
    /// re-extraction into it reuses the buffer.
    levels: Vec<[i32; 2]>,
    /// With a grazing cut-off, each edge's first level (meaningful where it has nodes); scratch like
    /// `levels`.
    edge_first: Vec<i32>,
    /// The segment pass's per-block buffers (segments, highlight edges); scratch like `levels`.
    segment_blocks: Vec<(Vec<Segment>, Vec<Segment>)>,
    /// Per block of edges, the edges that carry nodes, so that the node pass visits only those (about a
    /// quarter of them on the 1M panel's sweep); scratch like `levels`.
    edge_blocks: Vec<Vec<u32>>,
    /// Nodes the light's grazing cut-off left out ([`LightArray::with_grazing`]), so that the app and
    /// `sheen lines` can say how many; 0 without a cut-off.
    pub grazing_left_out: u64,
}

impl HighlightModel {
    /// Empties the model, keeping its buffers for the next [`extract_into`].
    fn clear(&mut self) {
        self.nodes.clear();
        self.segments.clear();
        self.polylines.clear();
        self.edge_node_start.clear();
        self.vertex_node.clear();
        self.grazing_left_out = 0;
    }

    /// How many nodes the site carries: those strictly inside edge `e`, or 1 for a vertex node.
    pub fn nodes_at(&self, site: NodeSite) -> usize {
        match site {
            NodeSite::Vertex(_) => 1,
            NodeSite::Edge(e) => match (self.edge_node_start.get(e as usize), self.edge_node_start.get(e as usize + 1))
            {
                (Some(&lo), Some(&hi)) => hi.saturating_sub(lo) as usize,
                _ => 0,
            },
        }
    }

    /// The node of source `m` at `site`, if the model has one.
    pub fn find_node(&self, site: NodeSite, m: i64) -> Option<u32> {
        match site {
            NodeSite::Vertex(v) => {
                let k = *self.vertex_node.get(v as usize)?;
                (k != u32::MAX && self.nodes[k as usize].m == m).then_some(k)
            }
            NodeSite::Edge(e) => {
                let (lo, hi) = (*self.edge_node_start.get(e as usize)?, *self.edge_node_start.get(e as usize + 1)?);
                let first = self.nodes.get(lo as usize)?.m;
                let k = lo as i64 + (m - first);
                (k >= lo as i64 && k < hi as i64).then_some(k as u32)
            }
        }
    }
}

/// `x.floor()` without the libm call the baseline x86-64 target makes of it (no SSE4.1 `roundsd`); exact for
/// |x| < 2⁵³ and saturating beyond, where the level counts are clamped anyway.
#[inline(always)]
fn floor(x: f64) -> f64 {
    let i = x as i64;
    let f = i as f64;
    if f > x {
        f - 1.0
    } else if x.abs() < 9.0e15 {
        f
    } else {
        x.floor()
    }
}

/// `x.ceil()`, like [`floor`].
#[inline(always)]
fn ceil(x: f64) -> f64 {
    -floor(-x)
}

/// Per vertex, the integers next to its distance, `[floor(u), ceil(u)]` (both u where u is an integer;
/// `[0, 0]` where it is undefined): computed once per extraction, so the passes over the edges and the
/// triangles decide which levels they span with integer comparisons only (a floating-point floor per edge
/// end cost more than everything else in the edge pass).
fn vertex_levels(field: &HighlightField, levels: &mut Vec<[i32; 2]>) {
    levels.resize(field.u.len(), [0, 0]);
    levels.par_iter_mut().zip(field.u.par_iter().zip(field.side.par_iter())).for_each(|(l, (&u, &side))| {
        *l = if side == 0 { [0, 0] } else { [floor(u) as i32, ceil(u) as i32] };
    });
}

/// Integers strictly between the distances of two vertices with levels `la` and `lb`
/// ([`vertex_levels`]), intersected with `[lo, hi]`, as an inclusive range (may be empty).
#[inline(always)]
fn interior_levels(la: [i32; 2], lb: [i32; 2], lo: i64, hi: i64) -> (i64, i64) {
    let first = (i64::from(la[0].min(lb[0])) + 1).max(lo);
    let last = (i64::from(la[1].max(lb[1])) - 1).min(hi);
    (first, last)
}

/// The source indices whose nodes edge `a`–`b` carries, as an inclusive range (may be empty): those strictly
/// between the ends' distances, within the array's range and, with a grazing cut-off, where the
/// interpolated normal passes it ([`HighlightField::lit_interval`]). Also the count before the cut-off.
#[inline]
fn edge_levels(
    field: &HighlightField,
    levels: &[[i32; 2]],
    a: usize,
    b: usize,
    m_lo: i64,
    m_hi: i64,
) -> ((i64, i64), i128) {
    let (ua, ub) = (field.u[a], field.u[b]);
    let (first, last) = interior_levels(levels[a], levels[b], m_lo, m_hi);
    let all = (i128::from(last) - i128::from(first) + 1).max(0);
    if field.grazing.is_none() || all == 0 {
        return ((first, last), all);
    }
    let Some((t0, t1)) = field.lit_interval(a, b) else { return ((0, -1), all) };
    let (u0, u1) = (ua + t0 * (ub - ua), ua + t1 * (ub - ua));
    let (lo, hi) = (u0.min(u1), u0.max(u1));
    let first = first.max(ceil(lo).clamp(i64::MIN as f64, i64::MAX as f64) as i64);
    let last = last.min(floor(hi).clamp(i64::MIN as f64, i64::MAX as f64) as i64);
    ((first, last), all)
}

/// Extracts the highlight line model of a mesh for `light`, given its topology and vertex normals (computed
/// once per mesh state, not per light).
pub fn extract(
    positions: &[DVec3],
    triangles: &[[u32; 3]],
    topology: &Topology,
    normals: &[DVec3],
    light: &LightArray,
) -> Result<HighlightModel, HighlightError> {
    let mut model = HighlightModel::default();
    extract_into(&mut model, positions, triangles, topology, normals, light)?;
    Ok(model)
}

/// [`extract`] into `model`, reusing its buffers: what sweeping the light calls every frame, where
/// allocating and touching fresh memory for a million nodes would cost as much as computing them. On an
/// error `model` is left empty (its buffers kept).
pub fn extract_into(
    model: &mut HighlightModel,
    positions: &[DVec3],
    triangles: &[[u32; 3]],
    topology: &Topology,
    normals: &[DVec3],
    light: &LightArray,
) -> Result<(), HighlightError> {
    let result = (|| {
        if positions.len() != topology.vertex_count() || normals.len() != positions.len() {
            return Err(HighlightError::Mismatch("positions, normals and topology disagree in size".into()));
        }
        check_index_range(positions, light)?;
        model.field.refill(positions, normals, light);
        build(model, positions, triangles, topology, light)
    })();
    if result.is_err() {
        model.clear();
    }
    result
}

/// Extracts the highlight lines of a given distance field `field` over the mesh `positions`: the lines a
/// predicted or target field would draw on the present surface, for comparing them with its own lines.
pub fn extract_field(
    positions: &[DVec3],
    triangles: &[[u32; 3]],
    topology: &Topology,
    field: HighlightField,
    light: &LightArray,
) -> Result<HighlightModel, HighlightError> {
    if positions.len() != topology.vertex_count()
        || field.u.len() != positions.len()
        || field.side.len() != positions.len()
    {
        return Err(HighlightError::Mismatch("positions, field and topology disagree in size".into()));
    }
    let mut model = HighlightModel { field, ..HighlightModel::default() };
    build(&mut model, positions, triangles, topology, light)?;
    Ok(model)
}

/// Fills `model`'s nodes, segments and polylines from its field, in its buffers.
fn build(
    model: &mut HighlightModel,
    positions: &[DVec3],
    triangles: &[[u32; 3]],
    topology: &Topology,
    light: &LightArray,
) -> Result<(), HighlightError> {
    let HighlightModel {
        field,
        nodes,
        segments,
        polylines,
        edge_node_start,
        vertex_node,
        grazing_left_out,
        levels,
        edge_first,
        segment_blocks,
        edge_blocks,
    } = model;
    let field = &*field;
    let (m_lo, m_hi) = light.index_range();
    let edges = topology.edges();

    // Pass 1: how many interior nodes each edge carries, with the total checked against the budget before
    // anything is allocated.
    // Each block writes its local running sums into its part of `edge_node_start`; the block totals are
    // then scanned and added back, all without a separate counts array.
    // Every slot is written below; resizing only touches new memory.
    edge_node_start.resize(edges.len() + 1, 0);
    let plain = field.grazing.is_none();
    vertex_levels(field, levels);
    let levels = &levels[..];
    edge_blocks.resize_with(edges.len().div_ceil(BLOCK), Vec::new);
    let (block_totals, block_left_out): (Vec<u64>, Vec<u64>) = edge_node_start[1..]
        .par_chunks_mut(BLOCK)
        .zip(edges.par_chunks(BLOCK))
        .zip(edge_blocks.par_iter_mut())
        .enumerate()
        .map(|(block, ((out, block_edges), carrying))| {
            let (mut local, mut left_out) = (0u64, 0u64);
            carrying.clear();
            for (i, (slot, &[a, b])) in out.iter_mut().zip(block_edges).enumerate() {
                let (a, b) = (a as usize, b as usize);
                if field.edge_valid(a, b) {
                    let before = local;
                    if plain {
                        let (first, last) = interior_levels(levels[a], levels[b], m_lo, m_hi);
                        local += (last - first + 1).max(0) as u64;
                    } else {
                        let ((first, last), all) = edge_levels(field, levels, a, b, m_lo, m_hi);
                        let count = (i128::from(last) - i128::from(first) + 1).max(0);
                        local = local.saturating_add(u64::try_from(count).unwrap_or(u64::MAX));
                        left_out = left_out.saturating_add(u64::try_from(all - count).unwrap_or(u64::MAX));
                    }
                    if local != before {
                        carrying.push((block * BLOCK + i) as u32);
                    }
                }
                // Clamped here; the total check below rejects anything that does not fit.
                *slot = local.min(u64::from(u32::MAX)) as u32;
            }
            (local, left_out)
        })
        .unzip();
    *grazing_left_out = block_left_out.iter().fold(0u64, |s, &x| s.saturating_add(x));
    let budget = node_budget(triangles.len());
    let mut total = 0u64;
    for &t in &block_totals {
        total = total.saturating_add(t);
        if total > budget as u64 {
            return Err(HighlightError::TooManyNodes { limit: budget });
        }
    }

    // Vertex nodes: a vertex whose u is exactly an integer m, reached by at least one valid edge. Found block
    // by block in parallel, in vertex order.
    let vertex_blocks: Vec<(Vec<Node>, u64)> = block_ranges(positions.len())
        .into_par_iter()
        .map(|range| {
            let (mut found, mut left_out) = (Vec::new(), 0u64);
            for v in range {
                let u = field.u[v];
                if field.side[v] == 0 || levels[v][0] != levels[v][1] {
                    continue;
                }
                let m = u as i64;
                if m < m_lo || m > m_hi || !topology.neighbors(v).iter().any(|&w| field.edge_valid(v, w as usize)) {
                    continue;
                }
                if field.vertex_lit(v) {
                    found.push(Node { position: positions[v], m, site: NodeSite::Vertex(v as u32) });
                } else {
                    left_out += 1;
                }
            }
            (found, left_out)
        })
        .collect();
    let vertex_count: usize = vertex_blocks.iter().map(|(found, _)| found.len()).sum();
    if total as usize + vertex_count > budget {
        return Err(HighlightError::TooManyNodes { limit: budget });
    }
    vertex_node.resize(positions.len(), u32::MAX);
    vertex_node.par_iter_mut().for_each(|k| *k = u32::MAX);
    // Resized without clearing, so that only new memory is written before the passes overwrite it.
    let placeholder = Node { position: DVec3::ZERO, m: 0, site: NodeSite::Vertex(0) };
    nodes.resize(vertex_count + total as usize, placeholder);
    let mut k = 0;
    for (found, left_out) in vertex_blocks {
        *grazing_left_out += left_out;
        for node in found {
            if let NodeSite::Vertex(v) = node.site {
                vertex_node[v as usize] = k as u32;
            }
            nodes[k] = node;
            k += 1;
        }
    }

    // The running sums become node indices: each block's offset (the vertex nodes, then the blocks before
    // it) is added back in parallel.
    let mut block_offsets = Vec::with_capacity(block_totals.len());
    let mut offset = vertex_count as u32;
    for &t in &block_totals {
        block_offsets.push(offset);
        offset += t as u32;
    }
    edge_node_start[0] = vertex_count as u32;
    edge_node_start[1..].par_chunks_mut(BLOCK).zip(block_offsets.par_iter()).for_each(|(out, &offset)| {
        for slot in out {
            *slot += offset;
        }
    });

    // Pass 2: the edge nodes (eq. 4 in units of s), block by block in parallel, each block written straight
    // into its part of `nodes`, so the result is the same as a sequential pass in edge order.
    // With a cut-off an edge's run of levels may start above its first interior integer: each edge's
    // first level is kept, so that the segment pass finds its nodes without reading them.
    if plain {
        edge_first.clear();
    } else {
        edge_first.resize(edges.len(), 0);
    }
    let mut first_parts = edge_first.chunks_mut(BLOCK);
    let mut parts = Vec::with_capacity(block_totals.len());
    let mut rest = &mut nodes[vertex_count..];
    for (b, &t) in block_totals.iter().enumerate() {
        let (part, tail) = rest.split_at_mut(t as usize);
        parts.push((b, part, first_parts.next().unwrap_or_default()));
        rest = tail;
    }
    let edge_blocks = &edge_blocks[..];
    parts.into_par_iter().for_each(|(b, part, firsts)| {
        let mut k = 0;
        let block_start = b * BLOCK;
        for &e in &edge_blocks[b] {
            let e = e as usize;
            let [a, b] = edges[e];
            let (ua, ub) = (field.u[a as usize], field.u[b as usize]);
            let (pa, pb) = (positions[a as usize], positions[b as usize]);
            let ((first, last), _) = edge_levels(field, levels, a as usize, b as usize, m_lo, m_hi);
            if let Some(f) = firsts.get_mut(e - block_start) {
                *f = first as i32;
            }
            let inv = 1.0 / (ua - ub);
            for m in first..=last {
                let mf = m as f64;
                let position = pa * ((mf - ub) * inv) + pb * ((ua - mf) * inv);
                part[k] = Node { position, m, site: NodeSite::Edge(e as u32) };
                k += 1;
            }
        }
    });

    let ctx = SegmentContext { topology, field, levels, edge_node_start, edge_first, vertex_node, m_lo, m_hi };
    triangle_segments(triangles, &ctx, segments, segment_blocks);
    if segments.len() > super::polyline::MAX_SEGMENTS {
        return Err(HighlightError::TooManyNodes { limit: budget });
    }
    // The old lines' node lists become the new lines' buffers.
    let buffers = polylines.drain(..).map(|p| p.nodes).collect();
    *polylines = chain(segments, nodes.len(), buffers);
    Ok(())
}

/// Connects, inside every triangle whose three vertices have valid distances on the same side, the nodes of
/// equal index (the paper's Figure 2 cases): two edge crossings, a vertex and the opposite crossing, or a
/// highlight edge (both its vertices at the level; emitted once even though two triangles share it). A
/// duplicated face ([`Topology::repeats_earlier_face`]) adds nothing: its segments would repeat its
/// original's and end every line at the patch's edges.
fn triangle_segments(
    triangles: &[[u32; 3]],
    ctx: &SegmentContext,
    segments: &mut Vec<Segment>,
    blocks: &mut Vec<(Vec<Segment>, Vec<Segment>)>,
) {
    // Each block collects into its own pair of buffers (kept with the model between extractions), reserved
    // at a segment per node, the usual count (a line enters and leaves each triangle through its edges'
    // nodes, and each node is shared by two triangles).
    let node_count = ctx.edge_node_start.last().copied().unwrap_or(0) as usize;
    let per_triangle = node_count as f64 / triangles.len().max(1) as f64;
    let ranges = block_ranges(triangles.len());
    blocks.resize_with(ranges.len(), Default::default);
    blocks.par_iter_mut().zip(ranges.into_par_iter()).for_each(|((segments, highlight_edges), range)| {
        segments.clear();
        highlight_edges.clear();
        segments.reserve((range.len() as f64 * per_triangle * 1.1) as usize + 16);
        for t in range {
            segments_of_triangle(t, &triangles[t], ctx, segments, highlight_edges);
        }
    });
    // The blocks are concatenated in parallel, each copied into its part of the result.
    let count: usize = blocks.iter().map(|b| b.0.len()).sum();
    segments.resize(count, Segment { nodes: [0, 0], triangle: 0, m: 0 });
    let mut parts = Vec::with_capacity(blocks.len());
    let mut rest = &mut segments[..];
    for (block, _) in blocks.iter() {
        let (part, tail) = rest.split_at_mut(block.len());
        parts.push((part, block));
        rest = tail;
    }
    parts.into_par_iter().for_each(|(part, block)| part.copy_from_slice(block));
    let mut highlight_edges = Vec::new();
    for (_, h) in blocks.iter() {
        highlight_edges.extend_from_slice(h);
    }
    // A highlight edge is seen from each of its triangles: keep one copy per (node pair, m).
    highlight_edges.sort_by_key(|s| (s.nodes[0].min(s.nodes[1]), s.nodes[0].max(s.nodes[1]), s.m, s.triangle));
    highlight_edges.dedup_by_key(|s| (s.nodes[0].min(s.nodes[1]), s.nodes[0].max(s.nodes[1]), s.m));
    segments.extend(highlight_edges);
}

/// What the segment pass reads: the extraction so far.
struct SegmentContext<'a> {
    topology: &'a Topology,
    field: &'a HighlightField,
    levels: &'a [[i32; 2]],
    edge_node_start: &'a [u32],
    edge_first: &'a [i32],
    vertex_node: &'a [u32],
    m_lo: i64,
    m_hi: i64,
}

/// The first corner with a non-zero level sign strictly after cyclic position `from` and before `to`
/// (vertex k at 2k, edge k at 2k + 1): whether it lies above the level.
#[inline]
fn corner_above_between(c: &[i8; 3], from: usize, to: usize) -> Option<bool> {
    let mut pos = (from + 1) % 6;
    while pos != to {
        if pos.is_multiple_of(2) && c[pos / 2] != 0 {
            return Some(c[pos / 2] > 0);
        }
        pos = (pos + 1) % 6;
    }
    None
}

/// The segments of one triangle (see [`triangle_segments`]); highlight edges go to their own list.
#[inline]
fn segments_of_triangle(
    t: usize,
    tri: &[u32; 3],
    ctx: &SegmentContext,
    segments: &mut Vec<Segment>,
    highlight_edges: &mut Vec<Segment>,
) {
    let SegmentContext { topology, field, levels, edge_node_start, edge_first, vertex_node, m_lo, m_hi } = *ctx;
    let [i0, i1, i2] = tri.map(|i| i as usize);
    let side = field.side[i0];
    if side == 0 || field.side[i1] != side || field.side[i2] != side || topology.repeats_earlier_face(t) {
        return;
    }
    let l = [levels[i0], levels[i1], levels[i2]];
    // Levels m with min u ≤ m ≤ max u: from the smallest ceiling to the largest floor.
    let first = i64::from(l[0][1].min(l[1][1]).min(l[2][1])).max(m_lo);
    let last = i64::from(l[0][0].max(l[1][0]).max(l[2][0])).min(m_hi);
    if last < first {
        return;
    }
    let tri_edges = topology.triangle_edges(t);
    if field.grazing.is_none() && l.iter().all(|&[fl, ce]| fl != ce) {
        // The common case, no corner exactly at a level and no cut-off: at each level one corner lies
        // alone on its side, the two edges beside it carry the level's nodes at their known places, and
        // the corner after the first of them decides the orientation (what the general case below finds
        // by its search).
        for m in first..=last {
            // u > m exactly where floor(u) ≥ m (u is no integer).
            let above = l.map(|[fl, _]| i64::from(fl) >= m);
            let mut crossing = [(0u32, 0usize); 2];
            let mut count = 0;
            for k in 0..3 {
                let k1 = (k + 1) % 3;
                if above[k] != above[k1] && count < 2 {
                    let (from, _) = interior_levels(l[k], l[k1], m_lo, m_hi);
                    crossing[count] = (edge_node_start[tri_edges[k] as usize] + (m - from) as u32, k);
                    count += 1;
                }
            }
            if count != 2 {
                continue;
            }
            let (p, q) = (crossing[0], crossing[1]);
            let pair = if above[(p.1 + 1) % 3] { [q.0, p.0] } else { [p.0, q.0] };
            segments.push(Segment { nodes: pair, triangle: t as u32, m });
        }
        return;
    }
    for m in first..=last {
        // u > m exactly where ceil(u) > m, and u < m where floor(u) < m.
        let c = l.map(|[fl, ce]| (i64::from(ce) > m) as i8 - (i64::from(fl) < m) as i8);
        let zeros = c.iter().filter(|&&x| x == 0).count();
        if zeros == 3 {
            continue;
        }
        // Points on the triangle's boundary at level m, with their cyclic position (vertex k at 2k,
        // edge k between corners k and k+1 at 2k+1).
        let mut points = [(0u32, 0usize); 3];
        let mut count = 0;
        for k in 0..3 {
            let k1 = (k + 1) % 3;
            if c[k] == 0 {
                points[count] = (vertex_node[tri[k] as usize], 2 * k);
                count += 1;
            } else if c[k] * c[k1] < 0 {
                let e = tri_edges[k] as usize;
                let start = edge_node_start[e];
                // The edge's nodes are a run of consecutive levels. Without a cut-off the run starts at the
                // first integer above the lower end and holds m; with one it may have left this one out.
                let node = if field.grazing.is_none() {
                    let (first, _) = interior_levels(l[k], l[k1], m_lo, m_hi);
                    start + (m - first) as u32
                } else {
                    let (end, first) = (edge_node_start[e + 1], i64::from(edge_first[e]));
                    if start < end && m >= first && m - first < i64::from(end - start) {
                        start + (m - first) as u32
                    } else {
                        u32::MAX
                    }
                };
                points[count] = (node, 2 * k + 1);
                count += 1;
            }
        }
        if count != 2 {
            continue;
        }
        let (p, q) = (points[0], points[1]);
        if p.0 == u32::MAX || q.0 == u32::MAX {
            continue;
        }
        // Orientation: find a corner strictly on the counter-clockwise arc from p to q; if it is above the
        // level, the region above lies to the left of q→p. With nothing between p and q going forward, the
        // other arc holds the off-level corner and the answer flips.
        let q_to_p = match corner_above_between(&c, p.1, q.1) {
            Some(above) => above,
            None => !corner_above_between(&c, q.1, p.1).unwrap_or(false),
        };
        let pair = if q_to_p { [q.0, p.0] } else { [p.0, q.0] };
        let segment = Segment { nodes: pair, triangle: t as u32, m };
        if zeros == 2 {
            highlight_edges.push(segment);
        } else {
            segments.push(segment);
        }
    }
}

/// Size of the blocks of the parallel passes.
const BLOCK: usize = 16 * 1024;

/// Splits `0..n` into contiguous blocks for parallel passes whose outputs are concatenated in order.
fn block_ranges(n: usize) -> Vec<std::ops::Range<usize>> {
    (0..n.div_ceil(BLOCK)).map(|b| b * BLOCK..((b + 1) * BLOCK).min(n)).collect()
}
