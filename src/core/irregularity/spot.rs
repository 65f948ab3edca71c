//! The worst spots: clusters of high-scoring highlight nodes, across neighbouring lines and light arrays.

use std::collections::HashMap;

use glam::DVec3;

use super::score::LineScores;
use crate::core::highlight::{HighlightModel, NodeSite};
use crate::core::mesh::topology::Topology;

/// Fraction of the threshold (or of the worst score, if lower) a node needs to belong to a spot: low, so a
/// spot spans the whole disturbance, not only its peak.
pub const MEMBER_FRACTION: f64 = 0.1;

/// A member scores at least this fraction of its spot's peak, up to [`THRESHOLD_FRACTION`] of the
/// threshold: a design feature scoring a little (a crown line) next to a defect stays out of its spot.
pub const PEAK_FRACTION: f64 = 0.25;

/// See [`PEAK_FRACTION`]: the threshold sits above what fair designs score, so most of it is design.
pub const THRESHOLD_FRACTION: f64 = 0.6;

/// A member scores at least this many times the median score of all nodes (the background).
pub const BACKGROUND_FACTOR: f64 = 3.0;

/// Fraction of the peak the core of a spot scores at least.
pub const CORE_FRACTION: f64 = 0.5;

/// How far past twice its core's radius a spot may reach, in line spacings.
pub const CAP_SPACINGS: f64 = 3.0;

/// Spots whose footprints come this close (in line spacings) are one defect to [`touching`].
pub const MERGE_SPACINGS: f64 = 0.3;

/// How close (in line spacings) a node must be to a spot to join it: neighbouring lines join.
pub const LINK_SPACINGS: f64 = 2.5;

/// One irregular spot on the surface.
#[derive(Debug, Clone, PartialEq)]
pub struct Spot {
    /// Its highest score.
    pub score: f64,
    /// The node with that score, in world space.
    pub peak_world: DVec3,
    /// Score-weighted centre of its nodes, in world space.
    pub center_world: DVec3,
    /// Largest distance from the centre to one of its nodes.
    pub radius: f64,
    /// Index of the light array (in the slice given to [`find_spots`]) and of the source of the peak.
    pub light: usize,
    /// Source index m of the line through the peak.
    pub m: i64,
    /// Spacing of the highlight lines at the peak, in world units.
    pub spacing: f64,
    /// Length of the window that scored the peak, in world units: about the size of the disturbance along
    /// the line.
    pub window: f64,
    /// The mesh vertices under its nodes (the ends of their edges), ascending: what a region must let move.
    pub vertices: Vec<u32>,
}

/// Clusters the nodes scoring at least `threshold` into spots, worst first, at most `limit` of them; with
/// `threshold` 0, the worst spots whatever their score.
///
/// A spot is grown from its worst node through every node scoring at least [`MEMBER_FRACTION`] of the threshold (or
/// of the worst score, if lower) within
/// [`LINK_SPACINGS`] line spacings of one already in it, on any line of any of the `lines` (one model and its scores per
/// light array), so one dent seen by several lines and arrays is one spot.
pub fn find_spots(
    topology: &Topology,
    lines: &[(&HighlightModel, &LineScores)],
    threshold: f64,
    limit: usize,
) -> Vec<Spot> {
    struct Hot {
        light: usize,
        node: u32,
        score: f64,
        position: DVec3,
        spacing: f64,
        window: f64,
    }
    // Members score at least a fraction of the threshold, or of the worst score where nothing reaches it (so
    // `threshold` 0 finds the worst spot, whatever its score).
    let worst = lines.iter().map(|(_, s)| s.max_score()).fold(0.0, f64::max);
    // Never below a few times the typical score, so a weak worst spot does not spread over the whole model.
    let mut all: Vec<f32> = lines.iter().flat_map(|(_, s)| s.node_score.iter().copied().filter(|x| *x > 0.0)).collect();
    let typical = if all.is_empty() {
        0.0
    } else {
        let mid = all.len() / 2;
        *all.select_nth_unstable_by(mid, f32::total_cmp).1 as f64
    };
    let floor =
        (MEMBER_FRACTION * if threshold > 0.0 { threshold.min(worst) } else { worst }).max(BACKGROUND_FACTOR * typical);
    let own_floor = |peak: f64| {
        if threshold > 0.0 && peak >= threshold {
            (PEAK_FRACTION * peak).min(THRESHOLD_FRACTION * threshold).max(floor)
        } else {
            // Nothing reaches the threshold: a weak, broad disturbance; take in all of it.
            (MEMBER_FRACTION * peak).max(floor)
        }
    };
    if worst.is_nan() || worst <= 0.0 {
        return Vec::new();
    }
    let mut hot: Vec<Hot> = Vec::new();
    for (light, (model, scores)) in lines.iter().enumerate() {
        for (k, &s) in scores.node_score.iter().enumerate() {
            if (s as f64) >= floor && k < model.nodes.len() {
                hot.push(Hot {
                    light,
                    node: k as u32,
                    score: s as f64,
                    position: model.nodes[k].position,
                    spacing: scores.node_spacing.get(k).copied().unwrap_or(0.0) as f64,
                    window: scores.node_window.get(k).copied().unwrap_or(0.0) as f64,
                });
            }
        }
    }
    if hot.is_empty() {
        return Vec::new();
    }
    // Linking distance: a multiple of the median spacing of the hot nodes (a spot spans neighbouring lines).
    let mut spacings: Vec<f64> = hot.iter().map(|h| h.spacing).filter(|d| *d > 0.0 && d.is_finite()).collect();
    let link = if spacings.is_empty() {
        return Vec::new();
    } else {
        let mid = spacings.len() / 2;
        LINK_SPACINGS * *spacings.select_nth_unstable_by(mid, f64::total_cmp).1
    };
    let cell = |p: DVec3| ((p.x / link).floor() as i64, (p.y / link).floor() as i64, (p.z / link).floor() as i64);
    let mut grid: HashMap<(i64, i64, i64), Vec<usize>> = HashMap::new();
    for (i, h) in hot.iter().enumerate() {
        grid.entry(cell(h.position)).or_default().push(i);
    }
    let mut order: Vec<usize> = (0..hot.len()).collect();
    order.sort_by(|&a, &b| hot[b].score.total_cmp(&hot[a].score).then(a.cmp(&b)));
    // Every unassigned node reachable from `seed` through nodes scoring at least `floor`, each within
    // `link` of the one before and within `cap` of the seed.
    let flood = |seed: usize, floor: f64, cap: f64, assigned: &[bool]| -> Vec<usize> {
        let origin = hot[seed].position;
        let mut taken = std::collections::HashSet::from([seed]);
        let mut members = vec![seed];
        let mut i = 0;
        while i < members.len() {
            let p = hot[members[i]].position;
            let (cx, cy, cz) = cell(p);
            for dx in -1..=1 {
                for dy in -1..=1 {
                    for dz in -1..=1 {
                        let Some(list) = grid.get(&(cx + dx, cy + dy, cz + dz)) else { continue };
                        for &j in list {
                            let h = &hot[j];
                            if !assigned[j]
                                && h.score >= floor
                                && h.position.distance(p) <= link
                                && h.position.distance(origin) <= cap
                                && taken.insert(j)
                            {
                                members.push(j);
                            }
                        }
                    }
                }
            }
            i += 1;
        }
        members
    };
    let mut assigned = vec![false; hot.len()];
    let mut spots = Vec::new();
    for &seed in &order {
        if spots.len() >= limit || hot[seed].score < threshold {
            break;
        }
        if assigned[seed] {
            continue;
        }
        // The core (at least CORE_FRACTION of the peak) tells the spot's size; the members reach at most a core
        // diameter plus a few spacings past it, so a faint design feature beside a defect is not swallowed.
        let peak_at = hot[seed].position;
        let no_cap = f64::INFINITY;
        let core = flood(seed, CORE_FRACTION * hot[seed].score, no_cap, &assigned);
        let core_radius = core.iter().map(|&j| hot[j].position.distance(peak_at)).fold(0.0, f64::max);
        let spacing = if hot[seed].spacing > 0.0 { hot[seed].spacing } else { link / LINK_SPACINGS };
        let cap = core_radius + CAP_SPACINGS * spacing;
        let members = flood(seed, own_floor(hot[seed].score), cap, &assigned);
        for &j in &members {
            assigned[j] = true;
        }
        let weight: f64 = members.iter().map(|&j| hot[j].score).sum();
        let center = members.iter().map(|&j| hot[j].position * hot[j].score).sum::<DVec3>() / weight;
        let radius = members.iter().map(|&j| hot[j].position.distance(center)).fold(0.0, f64::max);
        let mut vertices: Vec<u32> = Vec::new();
        for &j in &members {
            let model = lines[hot[j].light].0;
            match model.nodes[hot[j].node as usize].site {
                NodeSite::Vertex(v) => vertices.push(v),
                NodeSite::Edge(e) => vertices.extend(topology.edges()[e as usize]),
            }
        }
        vertices.sort_unstable();
        vertices.dedup();
        let peak = &hot[seed];
        spots.push(Spot {
            score: peak.score,
            peak_world: peak.position,
            center_world: center,
            radius,
            light: peak.light,
            m: lines[peak.light].0.nodes[peak.node as usize].m,
            spacing: if peak.spacing > 0.0 { peak.spacing } else { link / LINK_SPACINGS },
            window: peak.window,
            vertices,
        });
    }
    spots
}

/// Spot `index` and every spot touching it, directly or through others (some vertex of one within
/// [`MERGE_SPACINGS`] line spacings of some vertex of the other; `positions` are the mesh's): one defect
/// seen as several spots, such as a long scratch that lines cross only near its ends. In the order of
/// `spots`; what "Suggest region" covers.
pub fn touching(spots: &[Spot], index: usize, positions: &[DVec3]) -> Vec<Spot> {
    if index >= spots.len() {
        return Vec::new();
    }
    let at = |v: u32| positions.get(v as usize).copied().unwrap_or(DVec3::splat(f64::NAN));
    let close = |a: &Spot, b: &Spot| {
        let gap = MERGE_SPACINGS * a.spacing.max(b.spacing);
        // Cheap rejection by the bounding spheres first.
        if a.center_world.distance(b.center_world) > a.radius + b.radius + gap + 2.0 * (a.spacing + b.spacing) {
            return false;
        }
        a.vertices.iter().any(|&va| {
            let pa = at(va);
            b.vertices.iter().any(|&vb| pa.distance(at(vb)) <= gap)
        })
    };
    let mut group = vec![index];
    let mut taken = vec![false; spots.len()];
    taken[index] = true;
    let mut i = 0;
    while i < group.len() {
        let a = &spots[group[i]];
        for (j, b) in spots.iter().enumerate() {
            if !taken[j] && close(a, b) {
                taken[j] = true;
                group.push(j);
            }
        }
        i += 1;
    }
    group.sort_unstable();
    group.into_iter().map(|k| spots[k].clone()).collect()
}
