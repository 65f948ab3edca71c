//! Target highlight lines: for every run of a highlight line through the region, the OGH curve between the
//! nodes just outside it (method.md §3).

use glam::DVec3;

use super::patch::Patch;
use crate::core::dense::solve_dense;
use crate::core::fairing::ogh::Ogh;
use crate::core::highlight::{HighlightModel, NodeSite};

/// A run of a highlight line through the region, with the curve its inside nodes should follow.
#[derive(Debug, Clone)]
pub struct RunTarget {
    /// Which light array (index into the fairing's list).
    pub light: usize,
    /// The source index of the line.
    pub m: i64,
    /// Identity of the delimiting node before the run (outside the region, never moves).
    pub q0: NodeSite,
    /// Identity of the delimiting node after the run.
    pub q1: NodeSite,
    /// The target curve from Q0 to Q1.
    pub curve: Ogh,
}

/// Why a run through the region got no target.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NoTargetReason {
    /// The line is a closed loop entirely inside the region.
    LoopInside,
    /// The line ends inside the region (mesh boundary, silhouette or a branch point).
    EndsInside,
    /// The end points or tangents were degenerate (coincident delimiting nodes, zero tangent).
    Degenerate,
}

/// A run that has no target, reported to the user instead of silently dropped.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct UntargetedRun {
    /// Which light array.
    pub light: usize,
    /// The source index of the line.
    pub m: i64,
    /// Number of its nodes inside the region.
    pub inside_nodes: usize,
    /// Why.
    pub reason: NoTargetReason,
}

/// Whether a node lies inside the region: its edge has both ends in it, or its vertex is in it.
pub fn node_inside(patch: &Patch, site: NodeSite) -> bool {
    match site {
        NodeSite::Vertex(v) => patch.region.contains(v),
        NodeSite::Edge(e) => {
            let [a, b] = patch.surface.topology().edges()[e as usize];
            patch.region.contains_edge(a, b)
        }
    }
}

/// Whether a node is exact in the patch (its edge's vertices have complete stars).
fn node_trusted(patch: &Patch, site: NodeSite) -> bool {
    let ok = |v: u32| patch.trusted(v);
    match site {
        NodeSite::Vertex(v) => ok(v),
        NodeSite::Edge(e) => {
            let [a, b] = patch.surface.topology().edges()[e as usize];
            ok(a) && ok(b)
        }
    }
}

/// Unit tangent of a line at `p0`, travelling towards `p0` from the outside nodes `outside` (nearest first),
/// estimated from outside nodes only (method.md §3).
///
/// A highlight line on a mesh zigzags at the scale of the edges, so a tangent from the two or three nodes
/// next to `p0` is noisy (errors of 0.1 rad were measured on the benchmark, enough to bend the target by a
/// tenth of the spacing). Instead the nodes within arc length `window` of `p0` are fitted, in the least
/// squares sense with arc-length weights, by a parabola through `p0` (a cubic where its extra term
/// explains most of the parabola's residual, see [`CUBIC_SHARE`]); its derivative at `p0` is the tangent.
/// Falls back to the chord to the nearest outside node when fewer than two nodes are available or the fit is
/// singular.
pub fn end_tangent(p0: DVec3, outside: &[DVec3], window: f64) -> Option<DVec3> {
    end_tangent_of_degree(p0, outside, window, None)
}

/// [`end_tangent`] with the polynomial's degree fixed (`Some`, at most 3) or chosen by [`CUBIC_SHARE`] (`None`).
fn end_tangent_of_degree(p0: DVec3, outside: &[DVec3], window: f64, degree: Option<usize>) -> Option<DVec3> {
    let mut ts = Vec::new();
    let mut s = 0.0;
    let mut prev = p0;
    for &p in outside {
        s += prev.distance(p);
        prev = p;
        ts.push((-s, p));
        if s >= window {
            break;
        }
    }
    if ts.is_empty() {
        return None;
    }
    if ts.len() < 2 {
        return (p0 - ts[0].1).try_normalize();
    }
    // Weighted least squares for p(t) = p0 + Σ_k c_k t^k, k = 1..degree, weights = the arc length each node
    // stands for; the degree drops when there are too few nodes to determine it.
    let weights: Vec<f64> = (0..ts.len())
        .map(|k| {
            let t = ts[k].0;
            let next = ts.get(k + 1).map(|x| x.0).unwrap_or(t);
            let before = if k == 0 { 0.0 } else { ts[k - 1].0 };
            0.5 * (before - next).abs().max(f64::MIN_POSITIVE)
        })
        .collect();
    // The parameter runs over [−1, 0) (arc length over the fitted length), so that the normal equations'
    // pivots, and with them the choice of degree, do not depend on the model's units.
    let span = ts.last().map_or(1.0, |x| x.0.abs()).max(f64::MIN_POSITIVE);
    let fit = |degree: usize| -> Option<([DVec3; 3], f64)> {
        let mut normal = [[0.0f64; 3]; 3];
        let mut rhs = [DVec3::ZERO; 3];
        for (&(t, p), &w) in ts.iter().zip(&weights) {
            let t = t / span;
            let powers = [t, t * t, t * t * t];
            for r in 0..degree {
                rhs[r] += (p - p0) * (w * powers[r]);
                for c in 0..degree {
                    normal[r][c] += w * powers[r] * powers[c];
                }
            }
        }
        // Singular relative to the fitted block's largest diagonal entry; the unused rows (beyond
        // `degree`) are that entry times the identity, so their unknowns come out zero.
        let scale = (0..degree).map(|i| normal[i][i].abs()).fold(0.0, f64::max);
        for (k, row) in normal.iter_mut().enumerate().skip(degree) {
            row[k] = scale;
        }
        let c = solve_dense(normal, rhs, 1e-13 * scale)?;
        let rss = ts
            .iter()
            .zip(&weights)
            .map(|(&(t, p), &w)| {
                let t = t / span;
                let model = c[0] * t + c[1] * (t * t) + c[2] * (t * t * t);
                w * (p - p0 - model).length_squared()
            })
            .sum::<f64>();
        Some((c, rss))
    };
    // A parabola, unless the cubic term explains most of the parabola's residual (more than CUBIC_SHARE of
    // it): then that residual is the line's own bending (the fender), not the zigzag of the nodes, and the
    // cubic's tangent is several times better. Elsewhere the cubic's extra freedom follows the zigzag.
    let chosen = if let Some(d) = degree {
        fit(d.clamp(1, 3).min(ts.len())).map(|x| x.0)
    } else if ts.len() >= 6 {
        match (fit(2), fit(3)) {
            (Some((c2, r2)), Some((c3, r3))) => Some(if r2 - r3 > CUBIC_SHARE * r2 { c3 } else { c2 }),
            (two, three) => two.or(three).map(|x| x.0),
        }
    } else {
        fit(2.min(ts.len())).map(|x| x.0)
    };
    chosen.and_then(|c| c[0].try_normalize()).or_else(|| (p0 - ts[0].1).try_normalize())
}

/// An end tangent comes from a cubic instead of a parabola where the cubic's extra term removes more than
/// this share of the parabola's weighted residual. On the quality benchmark a parabola is better on the
/// panels and the coarse mesh, a cubic on the strongly curved fender; 0.8 picks the cubic there and almost
/// nowhere else (0.5 also took it on the panel ripple, 0.9 gave back some of the fender's gain). A
/// significance test instead (an F statistic) grows with the number of nodes in the window and took the
/// cubic on every fine mesh: the zigzag of the nodes is not independent noise.
pub const CUBIC_SHARE: f64 = 0.8;

/// Arc length of outside line fitted for each end tangent, as a fraction of the run's chord (at least three
/// mean edge lengths): long enough to average the zigzag of the nodes, short enough for a parabola to follow
/// the line's bending. Chosen on the quality benchmark.
pub const TANGENT_WINDOW: f64 = 1.0;

/// Builds the targets for every line of `model` (light array `light`) that crosses the patch's region.
pub fn build_targets(
    patch: &Patch,
    model: &HighlightModel,
    light: usize,
    step: f64,
) -> (Vec<RunTarget>, Vec<UntargetedRun>) {
    let mut targets = Vec::new();
    let mut untargeted = Vec::new();
    for line in &model.polylines {
        let inside: Vec<bool> = line.nodes.iter().map(|&k| node_inside(patch, model.nodes[k as usize].site)).collect();
        if !inside.iter().any(|&b| b) {
            continue;
        }
        let n = line.nodes.len();
        if line.closed && inside.iter().all(|&b| b) {
            untargeted.push(UntargetedRun { light, m: line.m, inside_nodes: n, reason: NoTargetReason::LoopInside });
            continue;
        }
        // Walk the runs; for a closed line start just after an outside node so no run wraps the start.
        let offset = if line.closed { inside.iter().position(|&b| !b).map(|i| i + 1).unwrap_or(0) } else { 0 };
        let at = |i: usize| (i + offset) % n;
        let mut i = 0;
        while i < n {
            if !inside[at(i)] {
                i += 1;
                continue;
            }
            let start = i;
            while i < n && inside[at(i)] {
                i += 1;
            }
            let end = i; // one past the run
            let has_before = line.closed || start > 0;
            let has_after = line.closed || end < n;
            if !(has_before && has_after) {
                untargeted.push(UntargetedRun {
                    light,
                    m: line.m,
                    inside_nodes: end - start,
                    reason: NoTargetReason::EndsInside,
                });
                continue;
            }
            let node_at = |i: usize| &model.nodes[line.nodes[at(i)] as usize];
            let q0 = node_at(start + n - 1);
            let q1 = node_at(end);
            // Outside nodes beyond Q0 (backwards) and beyond Q1 (forwards), trusted and outside only. `from`
            // is a run-relative index in 0..n.
            let collect = |from: usize, forward: bool| -> Vec<DVec3> {
                let mut out = Vec::new();
                let mut idx = from as i64;
                for _ in 1..n {
                    idx += if forward { 1 } else { -1 };
                    if line.closed {
                        idx = idx.rem_euclid(n as i64);
                    } else if idx < 0 || idx >= n as i64 {
                        break;
                    }
                    let node = node_at(idx as usize);
                    if inside[at(idx as usize)] || !node_trusted(patch, node.site) {
                        break;
                    }
                    out.push(node.position);
                    if out.len() >= 512 {
                        break;
                    }
                }
                out
            };
            let before = collect((start + n - 1) % n, false);
            let after = collect(end, true);
            let chord = q1.position - q0.position;
            let window = (TANGENT_WINDOW * chord.length()).max(3.0 * step);
            let t0 = end_tangent(q0.position, &before, window);
            let t1 = end_tangent(q1.position, &after, window).map(|t| -t);
            let curve = match (t0, t1) {
                (Some(t0), Some(t1)) => Ogh::new(q0.position, t0, q1.position, t1).ok(),
                // Without outside nodes to estimate from, the chord is the only unbiased direction.
                (Some(t0), None) => Ogh::new(q0.position, t0, q1.position, chord).ok(),
                (None, Some(t1)) => Ogh::new(q0.position, chord, q1.position, t1).ok(),
                (None, None) => Ogh::new(q0.position, chord, q1.position, chord).ok(),
            };
            match curve {
                Some(curve) => targets.push(RunTarget { light, m: line.m, q0: q0.site, q1: q1.site, curve }),
                None => untargeted.push(UntargetedRun {
                    light,
                    m: line.m,
                    inside_nodes: end - start,
                    reason: NoTargetReason::Degenerate,
                }),
            }
        }
    }
    (targets, untargeted)
}

/// The same node identity in another patch of the same mesh (through the full mesh's vertex numbers).
pub fn translate_site(site: NodeSite, from: &Patch, to: &Patch) -> Option<NodeSite> {
    match site {
        NodeSite::Vertex(v) => to.local(from.global_of_local[v as usize]).map(NodeSite::Vertex),
        NodeSite::Edge(e) => {
            let [a, b] = from.surface.topology().edges()[e as usize];
            let a = to.local(from.global_of_local[a as usize])?;
            let b = to.local(from.global_of_local[b as usize])?;
            to.surface.topology().edge_between(a, b).map(NodeSite::Edge)
        }
    }
}

/// For each node, the polylines it is on and its position there (nodes at branch points are on several).
pub fn node_places(model: &HighlightModel) -> Vec<Option<(u32, u32)>> {
    let mut places = vec![None; model.nodes.len()];
    for (p, line) in model.polylines.iter().enumerate() {
        for (i, &k) in line.nodes.iter().enumerate() {
            places[k as usize].get_or_insert((p as u32, i as u32));
        }
    }
    places
}

/// Finds a target's run in a (re-extracted) model: the node sequence `Q0, inside nodes…, Q1` along the line
/// of index m through Q0, trying both directions. `None` when the line no longer joins Q0 to Q1 through the
/// region.
pub fn match_run(
    patch: &Patch,
    model: &HighlightModel,
    places: &[Option<(u32, u32)>],
    target: &RunTarget,
) -> Option<Vec<u32>> {
    let q0 = model.find_node(target.q0, target.m)?;
    let q1 = model.find_node(target.q1, target.m)?;
    let (p, i) = places[q0 as usize]?;
    let line = &model.polylines[p as usize];
    let n = line.nodes.len() as i64;
    for dir in [1i64, -1] {
        let mut run = vec![q0];
        let mut k = i as i64;
        loop {
            k += dir;
            if line.closed {
                k = k.rem_euclid(n);
            } else if k < 0 || k >= n {
                break;
            }
            let node = line.nodes[k as usize];
            if node == q0 {
                break;
            }
            run.push(node);
            if node == q1 {
                return Some(run);
            }
            if !node_inside(patch, model.nodes[node as usize].site) {
                break;
            }
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn end_tangent_is_exact_on_a_parabola_and_a_line() {
        // Points on y = 0.3 x² approaching x = 0 from the negative side: tangent at 0 is +x.
        let outside: Vec<DVec3> =
            [-0.05, -0.1, -0.2, -0.3, -0.45].iter().map(|&x| DVec3::new(x, 0.3 * x * x, 0.0)).collect();
        let t = end_tangent(DVec3::ZERO, &outside, 0.5).expect("tangent");
        // Chord-length parameterization makes the estimate second-order, not exact, on a parabola.
        assert!((t - DVec3::X).length() < 1e-2, "{t}");
        let chord_only = (DVec3::ZERO - outside[2]).normalize();
        assert!((t - DVec3::X).length() < 0.2 * (chord_only - DVec3::X).length(), "no better than a chord");
        let line: Vec<DVec3> = [1.0, 2.0, 3.0].iter().map(|&s| DVec3::new(-s, -2.0 * s, 0.0)).collect();
        let t = end_tangent(DVec3::ZERO, &line, 5.0).expect("tangent");
        assert!((t - DVec3::new(1.0, 2.0, 0.0).normalize()).length() < 1e-12);
        assert!(end_tangent(DVec3::ZERO, &[], 1.0).is_none());
    }

    /// Points `curve(x)` at x = −1/80, −2/80, … down to −0.5, nearest first, with `zigzag` added across the line
    /// (alternating in sign, like the nodes of a highlight line on a mesh).
    fn sampled(curve: impl Fn(f64) -> DVec3, zigzag: f64) -> Vec<DVec3> {
        (1..=40)
            .map(|k| curve(-(k as f64) / 40.0) + DVec3::Y * (zigzag * if k % 2 == 0 { 1.0 } else { -1.0 }))
            .collect()
    }

    #[test]
    fn a_strong_cubic_term_is_fitted_and_a_zigzag_is_not() {
        let angle = |t: DVec3, want: DVec3| t.angle_between(want);
        // A strongly bending line (y = x² + 4x³, curvature changing sign along the window).
        let bending = sampled(|x| DVec3::new(x, x * x + 4.0 * x * x * x, 0.0), 0.0);
        let t = end_tangent(DVec3::ZERO, &bending, 2.0).expect("tangent");
        let cubic = end_tangent_of_degree(DVec3::ZERO, &bending, 2.0, Some(3)).expect("tangent");
        let parabola = end_tangent_of_degree(DVec3::ZERO, &bending, 2.0, Some(2)).expect("tangent");
        assert_eq!(t, cubic, "the cubic is chosen");
        assert!(angle(cubic, DVec3::X) < 0.3 * angle(parabola, DVec3::X), "{cubic} vs {parabola}");
        // A gently bending line with a zigzag of 0.5% of its length: the cubic term is not significant, and the
        // parabola's tangent stays close.
        let gentle = sampled(|x| DVec3::new(x, 0.3 * x * x, 0.0), 0.005);
        let t = end_tangent(DVec3::ZERO, &gentle, 2.0).expect("tangent");
        assert_eq!(t, end_tangent_of_degree(DVec3::ZERO, &gentle, 2.0, Some(2)).expect("tangent"), "the parabola");
        assert!(angle(t, DVec3::X) < 0.02, "parabola fit: {t}");
    }
}
