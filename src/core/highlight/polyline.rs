//! Chaining segments into polylines.

use std::sync::atomic::{AtomicBool, Ordering};

use rayon::prelude::*;

use super::model::Segment;

/// A highlight line of one source: node indices in order along it.
///
/// Open polylines end at the mesh boundary, at an edge without valid nodes, or where three or more segments
/// meet (a saddle through a vertex, a non-manifold edge); closed ones return to their first node, which is
/// not repeated at the end.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Polyline {
    /// Index of the light source.
    pub m: i64,
    /// Whether the last node connects back to the first.
    pub closed: bool,
    /// Indices into [`super::HighlightModel::nodes`].
    pub nodes: Vec<u32>,
}

/// Most segments [`chain`] takes: a segment's index and one bit share a `u32` in its adjacency, below the
/// two codes that mark empty slots and junctions (the node budget keeps real models far below).
pub const MAX_SEGMENTS: usize = (1 << 31) - 2;

/// Chains `segments` (over `node_count` nodes) into polylines that partition them: every segment is used by
/// exactly one polyline, once. Each polyline is oriented along the majority direction of its segments (the
/// direction with the higher highlight distance on the left, seen from the front of the surface), and the
/// list is sorted by `m`, then by first node (then by the order of the walks), so the output is
/// deterministic. At most [`MAX_SEGMENTS`] segments. The polylines' node lists reuse `buffers` (the
/// previous model's, when a sweep re-extracts), so that a model of many short lines is not a heap
/// allocation per line per frame.
///
/// Lines of different sources never share a node, so the sources are dealt into classes (m modulo
/// [`WALK_GROUPS`] × [`WALK_LANES`]) that chain independently: the groups in parallel, and within a group
/// its lanes one step each in turn, so that the scattered read each step makes overlaps with the other
/// lanes' instead of waiting alone (the walk is bound by memory latency, not by arithmetic). Within a
/// class the walks run in the sequential order (from the nodes that are not in the middle of a line, in
/// node order, then the loops from their first segment), so the result is that of one sequential walk.
pub fn chain(segments: &[Segment], node_count: usize, buffers: Vec<Vec<u32>>) -> Vec<Polyline> {
    assert!(segments.len() <= MAX_SEGMENTS, "chain: more than 2^31 segments");
    // Nearly always every node has at most two segments: a fixed two-slot adjacency, holding for each node
    // the segment and the node at its other end, is built in one pass; the rare junctions of three or more
    // (a saddle through a vertex, a non-manifold edge) keep their links in an overflow list.
    let mut slots = vec![[Link::NONE; 2]; node_count];
    let mut overflow: Vec<Vec<Link>> = Vec::new();
    for (k, s) in segments.iter().enumerate() {
        for (end, &n) in s.nodes.iter().enumerate() {
            let link = Link::new(k, end, s);
            let here = &mut slots[n as usize];
            if here[0].code == u32::MAX {
                here[0] = link;
            } else if here[0].code == Link::JUNCTION {
                overflow[here[1].code as usize].push(link);
            } else if here[1].code == u32::MAX {
                here[1] = link;
            } else {
                overflow.push(vec![here[0], here[1], link]);
                *here = [Link { code: Link::JUNCTION, other: 0 }, Link { code: (overflow.len() - 1) as u32, other: 0 }];
            }
        }
    }
    chain_over(segments, &Adjacency { slots, overflow }, buffers)
}

/// One end of a segment as seen from a node: the segment (`code >> 1`), whether the node is the segment's
/// first node (`code & 1`: leaving by it runs the segment forward), and the node at its other end.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Link {
    code: u32,
    other: u32,
}

impl Link {
    /// An empty slot.
    const NONE: Link = Link { code: u32::MAX, other: u32::MAX };
    /// The first slot of a junction, whose second slot's code indexes its overflow list.
    const JUNCTION: u32 = u32::MAX - 1;

    /// Segment `k` (`s`) seen from its node `end` (0 or 1).
    fn new(k: usize, end: usize, s: &Segment) -> Self {
        Link { code: (k as u32) << 1 | u32::from(end == 0), other: s.nodes[1 - end] }
    }

    /// The segment's index.
    #[inline(always)]
    fn segment(self) -> usize {
        (self.code >> 1) as usize
    }
}

/// The segments at each node, in segment order: two slots per node ([`Link::NONE`] where empty, always
/// after the filled ones), or for a junction its overflow list.
struct Adjacency {
    slots: Vec<[Link; 2]>,
    overflow: Vec<Vec<Link>>,
}

impl Adjacency {
    /// The links of node `n`.
    #[inline(always)]
    fn links(&self, n: u32) -> &[Link] {
        let here = &self.slots[n as usize];
        if here[0].code == Link::JUNCTION {
            return &self.overflow[here[1].code as usize];
        }
        let len = usize::from(here[0].code != u32::MAX) + usize::from(here[1].code != u32::MAX);
        &here[..len]
    }

    /// How many nodes.
    fn node_count(&self) -> usize {
        self.slots.len()
    }
}

/// Groups of source classes chained in parallel by [`chain`].
const WALK_GROUPS: usize = 4;
/// Classes one group walks at once, one step each in turn.
const WALK_LANES: usize = 16;

/// Where a walk begins: its node, the segment it leaves by, and the line's source.
#[derive(Debug, Clone, Copy)]
struct Start {
    node: u32,
    link: Link,
    m: i64,
}

/// [`chain`] over its adjacency: walks continue through nodes of two segments and end anywhere else.
fn chain_over(segments: &[Segment], adjacency: &Adjacency, mut buffers: Vec<Vec<u32>>) -> Vec<Polyline> {
    let mut pools: Vec<Vec<Vec<u32>>> = (0..WALK_GROUPS)
        .map(|g| buffers.split_off(buffers.len() * (WALK_GROUPS - 1 - g) / (WALK_GROUPS - g)))
        .collect();
    let used: Vec<AtomicBool> = (0..segments.len()).map(|_| AtomicBool::new(false)).collect();
    let classes = WALK_GROUPS * WALK_LANES;
    let class_of = |m: i64| m.rem_euclid(classes as i64) as usize;
    // Open lines start at the nodes that are not in the middle of one, by each of their segments.
    let mut starts: Vec<Vec<Start>> = vec![Vec::new(); classes];
    for n in 0..adjacency.node_count() as u32 {
        let links = adjacency.links(n);
        if links.len() != 2 {
            for &link in links {
                let m = segments[link.segment()].m;
                starts[class_of(m)].push(Start { node: n, link, m });
            }
        }
    }
    let mut polylines = walk_classes(&starts, adjacency, &used, &mut pools);
    // What is left are loops through nodes of two segments only, started at their first unused segment.
    let loops: Vec<usize> = (0..segments.len()).into_par_iter().filter(|&k| !used[k].load(Ordering::Relaxed)).collect();
    if !loops.is_empty() {
        let mut starts: Vec<Vec<Start>> = vec![Vec::new(); classes];
        for k in loops {
            let s = &segments[k];
            let node = s.nodes[0];
            let link = adjacency.links(node).iter().copied().find(|l| l.segment() == k).unwrap_or(Link::NONE);
            starts[class_of(s.m)].push(Start { node, link, m: s.m });
        }
        polylines.extend(walk_classes(&starts, adjacency, &used, &mut pools));
    }
    // Sorted by cached keys (the first node's index lies behind a pointer); ties (lines of one source
    // from one node) keep their walk order, which within a class is the sequential one.
    let mut keys: Vec<(i64, u32, u32)> =
        polylines.iter().enumerate().map(|(k, p)| (p.m, p.nodes.first().copied().unwrap_or(0), k as u32)).collect();
    keys.par_sort_unstable();
    let mut slots: Vec<Option<Polyline>> = polylines.into_iter().map(Some).collect();
    keys.iter().filter_map(|&(_, _, k)| slots[k as usize].take()).collect()
}

/// A walk under way.
struct Walk {
    start: u32,
    m: i64,
    link: Link,
    nodes: Vec<u32>,
    forward: usize,
    count: usize,
}

impl Walk {
    /// Takes one segment; the finished polyline when the walk ends (back at its start, or at a node that
    /// is not in the middle of a line, or before a segment already taken).
    #[inline(always)]
    fn step(&mut self, adjacency: &Adjacency, used: &[AtomicBool]) -> Option<Polyline> {
        let seg = self.link.segment();
        used[seg].store(true, Ordering::Relaxed);
        self.count += 1;
        self.forward += (self.link.code & 1) as usize;
        let current = self.link.other;
        let closed = current == self.start;
        if !closed {
            self.nodes.push(current);
            if let [a, b] = *adjacency.links(current) {
                self.link = if a.segment() != seg { a } else { b };
                if !used[self.link.segment()].load(Ordering::Relaxed) {
                    return None;
                }
            }
        }
        let mut nodes = std::mem::take(&mut self.nodes);
        if self.forward * 2 < self.count {
            nodes.reverse();
            if closed {
                nodes.rotate_right(1);
            }
        }
        Some(Polyline { m: self.m, closed, nodes })
    }
}

/// Walks every class's starts (`starts[class]`, in order), [`WALK_LANES`] classes at a time per group.
fn walk_classes(
    starts: &[Vec<Start>],
    adjacency: &Adjacency,
    used: &[AtomicBool],
    pools: &mut [Vec<Vec<u32>>],
) -> Vec<Polyline> {
    let per_group: Vec<Vec<Polyline>> = pools
        .par_iter_mut()
        .enumerate()
        .map(|(g, pool)| {
            let mut out = Vec::new();
            let mut queues: Vec<std::slice::Iter<Start>> =
                (0..WALK_LANES).map(|lane| starts[g + WALK_GROUPS * lane].iter()).collect();
            // The next walk of a lane: its next start whose segment no earlier walk of the class took.
            let mut next = |queue: &mut std::slice::Iter<Start>| {
                queue.find(|s| !used[s.link.segment()].load(Ordering::Relaxed)).map(|s| {
                    let mut nodes = pool.pop().unwrap_or_else(|| Vec::with_capacity(8));
                    nodes.clear();
                    nodes.push(s.node);
                    Walk { start: s.node, m: s.m, link: s.link, nodes, forward: 0, count: 0 }
                })
            };
            let mut lanes: Vec<Option<Walk>> = queues.iter_mut().map(&mut next).collect();
            while lanes.iter().any(Option::is_some) {
                for (lane, queue) in lanes.iter_mut().zip(queues.iter_mut()) {
                    if let Some(walk) = lane {
                        if let Some(done) = walk.step(adjacency, used) {
                            out.push(done);
                            *lane = next(queue);
                        }
                    }
                }
            }
            out
        })
        .collect();
    per_group.into_iter().flatten().collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn seg(a: u32, b: u32) -> Segment {
        Segment { nodes: [a, b], triangle: 0, m: 0 }
    }

    #[test]
    fn paths_loops_and_branches() {
        // 0-1-2-3 path (segments given out of order and reversed), a loop 4-5-6, and a Y at node 7.
        let segments = vec![seg(2, 1), seg(0, 1), seg(2, 3), seg(4, 5), seg(5, 6), seg(6, 4)];
        let lines = chain(&segments, 7, Vec::new());
        assert_eq!(lines.len(), 2);
        let path = lines.iter().find(|p| !p.closed).expect("path");
        assert!(path.nodes == vec![0, 1, 2, 3] || path.nodes == vec![3, 2, 1, 0]);
        let ring = lines.iter().find(|p| p.closed).expect("loop");
        assert_eq!(ring.nodes.len(), 3);
        // Majority orientation: two of three segments run 3→2→1, so the path is reversed to follow them.
        let segments = vec![seg(3, 2), seg(2, 1), seg(0, 1)];
        assert_eq!(chain(&segments, 4, Vec::new())[0].nodes, vec![3, 2, 1, 0]);
        // A branch point (degree 3) ends three polylines there; the general path handles it.
        let segments = vec![seg(0, 7), seg(1, 7), seg(7, 2), seg(2, 3)];
        let lines = chain(&segments, 8, Vec::new());
        assert_eq!(lines.len(), 3);
        let total: usize = lines.iter().map(|p| p.nodes.len() - 1).sum();
        assert_eq!(total, segments.len());
        assert!(lines.iter().all(|p| p.nodes.first() == Some(&7) || p.nodes.last() == Some(&7)));
    }
}
