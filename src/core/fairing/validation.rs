//! The validation of the candidate target sources on a band of known rings just outside the region
//! (the concept is in [`super::choice`]): the band is hidden with the region and the rings every fill keeps
//! fixed, each candidate predicts it from further out, and its error is the RMS distance, in spacings, of
//! its band lines from the known ones. Also the baseline's tail test, which the band cannot judge.

use std::sync::atomic::AtomicBool;

use glam::DVec3;
use rayon::prelude::*;

use super::anisotropy::Anisotropy;
use super::choice::{pick, Candidate, CandidateScore, TargetChoice, MIN_COVERAGE};
use super::fill_memo::FillMemo;
use super::line_change::{beyond_of, distance_to_polyline, sample_curve, surface_lines, tail_change, target_lines};
#[cfg(doc)]
use super::line_distance::Beyond;
use super::line_distance::{add_distances, add_judged_distances, is_measured, LinesByIndex, MeshLines, Rms};
use super::patch::{target_rings, Patch, PATCH_RINGS};
use super::predict::{band_anisotropy, grow_rings_for, predicted_positions};
use super::region::{distance_to_outside, movable_off_features, rings_from_blocked, Region};
use super::targets::{build_targets, match_run, node_places};
use super::FairingError;
use crate::core::highlight::{HighlightModel, NodeSite};
use crate::core::light::LightArray;
use crate::core::mesh::surface::Surface;

/// Width, in rings, of the known band just outside the region on which the candidates are validated.
pub const HIDDEN_RINGS: u32 = 2;

/// Rings beyond the band hidden as well: every fill keeps the outer two rings of what it fills fixed
/// (method.md §2), so hiding them too lets the band itself be predicted, by every candidate alike.
pub const KEPT_RINGS: u32 = 2;

/// Validates the candidates for the region `region` (the fairing's working region on the full mesh) of
/// `surface`, whose fairing patch is `patch`, for the arrays with runs (`with_runs`). `Ok(None)` where the
/// band cannot be hidden (the region and its band reach the mesh's border all round, or non-manifold
/// edges) or holds no line. `mesh_lines` are the whole mesh's lines per array ([`Beyond`]).
#[allow(clippy::too_many_arguments)]
pub fn validate(
    surface: &Surface,
    region: &Region,
    patch: &Patch,
    lights: &[LightArray],
    with_runs: &[bool],
    mean_edge_length: f64,
    mesh_lines: &[Option<MeshLines>],
    memo: &FillMemo,
    cancel: &AtomicBool,
) -> Result<Option<Validation>, FairingError> {
    let topology = surface.topology();
    let mesh = surface.mesh();
    let mut held = region.clone();
    for _ in 0..HIDDEN_RINGS + KEPT_RINGS {
        held.grow(topology);
    }
    let sharp = crate::core::features::design_creases_of(surface, region);
    let Ok(movable) = movable_off_features(&held, topology, &sharp) else { return Ok(None) };
    let Ok(vpatch) = Patch::new(mesh, topology, &held, &movable, PATCH_RINGS) else { return Ok(None) };
    let models: Vec<Option<HighlightModel>> = lights
        .iter()
        .enumerate()
        .map(|(k, light)| match with_runs.get(k) {
            Some(true) => vpatch.surface.highlight_lines(light).ok(),
            _ => None,
        })
        .collect();
    // The band's nodes that a measure counts ([`is_measured`]), and the lines (array and index) they lie on:
    // a grazing bunch's nodes are in no measure, so they are not in the total the candidates' coverage is
    // judged against either (on a fresh draw's propeller face, one bunch of 30,840 nodes per edge made
    // 80,000 of the band's 105,000 nodes, and every candidate then failed the coverage).
    let measured_in = |in_band: &dyn Fn(NodeSite) -> bool| -> (usize, usize) {
        let mut lines: Vec<(usize, i64)> = models
            .iter()
            .enumerate()
            .filter_map(|(k, m)| m.as_ref().map(|m| (k, m)))
            .flat_map(|(k, m)| {
                m.nodes
                    .iter()
                    .enumerate()
                    .filter(|&(i, n)| in_band(n.site) && is_measured(m, i))
                    .map(move |(_, n)| (k, n.m))
            })
            .collect();
        let nodes = lines.len();
        lines.sort_unstable();
        lines.dedup();
        (nodes, lines.len())
    };
    // The band stops at the design creases beside the region; where they leave it fewer than two lines (a
    // region closed in by creases: on a real anchor part's narrow faces the band held none, or one line's
    // single node), it is counted over them, as before session 33, rather than leaving the region without
    // a validation or resting it on one line: the band's error is an RMS across lines.
    let mut band_sharp = sharp.clone();
    let mut in_band = band_filter(&vpatch, region, &band_sharp);
    let (mut band_nodes, band_lines) = measured_in(&in_band);
    if band_sharp.iter().any(|&s| s) && band_lines < 2 {
        band_sharp.clear();
        in_band = band_filter(&vpatch, region, &band_sharp);
        band_nodes = measured_in(&in_band).0;
    }
    if band_nodes == 0 {
        return Ok(None);
    }
    let known: Vec<Option<LinesByIndex>> =
        models.iter().map(|m| m.as_ref().map(|m| LinesByIndex::on_patch(m, &vpatch))).collect();
    // Both ways: the predicted band nodes to the known lines (as the result is scored) and the known band
    // nodes to the predicted lines (so that a prediction cannot do well by drawing fewer lines). The
    // coverage is the share of the known nodes that have a predicted line of their index. The predicted
    // nodes are the ones judged: one whose index the known lines lack in the validation patch counts at
    // its distance to that line on the rest of the mesh, as the score counts a node at its line wherever
    // that runs (`add_judged_distances`, `Beyond`; BENCHMARKS.md, Real meshes, Sessions 20 and 22).
    let vbeyond = beyond_of(&vpatch, mesh_lines, mesh.triangles(), lights.len());
    let band_error = |lines: &[Option<HighlightModel>]| {
        let (mut rms, mut covered) = (Rms::default(), Rms::default());
        for (k, light) in lights.iter().enumerate() {
            let (Some(Some(lines)), Some(Some(known)), Some(Some(model))) = (lines.get(k), known.get(k), models.get(k))
            else {
                continue;
            };
            add_judged_distances(&mut rms, lines, known, light.spacing(), &vbeyond[k], &in_band);
            add_distances(&mut covered, model, &LinesByIndex::on_patch(lines, &vpatch), light.spacing(), &in_band);
        }
        let count = covered.count();
        rms.merge(covered);
        rms.value().map(|(e, _)| (e, count))
    };
    // The candidates' fills, one per core.
    let depth = distance_to_outside(&patch.region, patch.surface.topology());
    let deepest = depth.iter().copied().filter(|&d| d != u32::MAX).max().unwrap_or(0);
    let margin = grow_rings_for(deepest);
    let anisotropy = band_anisotropy(patch, deepest);
    let mut fills = vec![(0, false), (margin, false), (2 * margin, false)];
    if !anisotropy.is_isotropic() {
        fills.extend([(margin, true), (2 * margin, true)]);
    }
    let with = |k: usize| models[k].is_some();
    // The fills (each scored where it is made) and, beside them, the field fill and the OGH curves: all
    // independent, spread over the cores.
    let (filled, (field, ogh)) = rayon::join(
        || {
            fills
                .par_iter()
                .map(|&(g, aniso)| {
                    let a = if aniso { anisotropy } else { Anisotropy::ISOTROPIC };
                    let predicted = predicted_positions(surface, &held, &vpatch, g, a, memo, cancel)?;
                    Ok(predicted.and_then(|p| band_error(&surface_lines(&vpatch, &p, lights, with))))
                })
                .collect::<Vec<Result<Option<(f64, usize)>, FairingError>>>()
        },
        || {
            let field = super::field_targets(&vpatch, lights, cancel).map(|fields| {
                let known_models: Vec<HighlightModel> = models.iter().map(|m| m.clone().unwrap_or_default()).collect();
                band_error(&target_lines(&vpatch, &known_models, &fields, lights))
            });
            // The OGH curves, built exactly as the fairing builds them, for the held region.
            let ogh = ogh_error(surface, &held, &movable, region, &band_sharp, lights, with_runs, mean_edge_length);
            (field, ogh)
        },
    );
    let mut scores = Vec::new();
    for (&(g, aniso), error) in fills.iter().zip(filled) {
        scores.push(score(Candidate::Fill { margin: g, anisotropic: aniso }, error?, band_nodes));
    }
    // A field that cannot be filled (its lines too dense for the node budget on the patch, say) is a
    // candidate less, not the end of the run.
    let field = match field {
        Err(FairingError::Cancelled) => return Err(FairingError::Cancelled),
        Err(_) => None,
        Ok(error) => error,
    };
    scores.push(score(Candidate::Field, field, band_nodes));
    scores.push(score(Candidate::Ogh, ogh, band_nodes));
    if cancel.load(std::sync::atomic::Ordering::Relaxed) {
        return Err(FairingError::Cancelled);
    }
    let Some((validation_error, chosen)) = pick(&scores) else { return Ok(None) };
    Ok(Some(Validation { choice: TargetChoice::validated(scores, chosen, validation_error, band_nodes), anisotropy }))
}

/// What [`validate`] found, with what is needed to build the chosen targets.
#[derive(Debug, Clone)]
pub struct Validation {
    /// The scores and the choice (its `change` is filled in by the caller, `resolve`, once the chosen
    /// source's lines in the region are drawn).
    pub choice: TargetChoice,
    /// The anisotropic Laplacian the anisotropic fills used.
    pub anisotropy: Anisotropy,
}

fn score(candidate: Candidate, error: Option<(f64, usize)>, total: usize) -> CandidateScore {
    let (validation_error, samples) = match error {
        Some((e, n)) if n as f64 >= MIN_COVERAGE * total as f64 && e.is_finite() => (Some(e), n),
        Some((_, n)) => (None, n),
        None => (None, 0),
    };
    CandidateScore { candidate, name: candidate.name(), validation_error, samples }
}

/// RMS distance, in spacings, from the band nodes of every run through `held` to the run's OGH curve, built
/// as the fairing builds it, on the band counted with the creases `band_sharp` ([`band_filter`]); `None`
/// where no curve could be built.
#[allow(clippy::too_many_arguments)]
fn ogh_error(
    surface: &Surface,
    held: &Region,
    movable: &[u32],
    region: &Region,
    band_sharp: &[bool],
    lights: &[LightArray],
    with_runs: &[bool],
    step: f64,
) -> Option<(f64, usize)> {
    let mesh = surface.mesh();
    let topology = surface.topology();
    let rings = target_rings(mesh, topology, held);
    let tpatch = Patch::new(mesh, topology, held, movable, rings).ok()?;
    let in_band = band_filter(&tpatch, region, band_sharp);
    let mut rms = Rms::default();
    for (k, light) in lights.iter().enumerate() {
        if !with_runs.get(k).copied().unwrap_or(false) {
            continue;
        }
        let Ok(model) = tpatch.surface.highlight_lines(light) else { continue };
        let (targets, _) = build_targets(&tpatch, &model, k, step);
        let places = node_places(&model);
        for target in &targets {
            let Some(run) = match_run(&tpatch, &model, &places, target) else { continue };
            let curve = sample_curve(target);
            for &node in &run[1..run.len().saturating_sub(1)] {
                let node = &model.nodes[node as usize];
                if in_band(node.site) {
                    rms.add(distance_to_polyline(node.position, &curve) / light.spacing());
                }
            }
        }
    }
    rms.value()
}

/// A test for the nodes of `patch`'s lines that lie in the hidden band: on an edge (or at a vertex) whose
/// ends are `1..=HIDDEN_RINGS` rings from `region` (full-mesh vertices) and trusted by the patch, counted
/// without crossing a design crease (`sharp`, full-mesh vertices, [`design_creases_of`]) and off it.
///
/// Why off the creases: no candidate predicts across one (every fill keeps a crease fixed and is not
/// asked to bend the surface there), and the region does not either; a band over a crease near the region
/// scored the fills' failure to carry a design edge, not how they predict the region. On a fresh draw's
/// shallow dent on a CAD face three rings from a crease, the free border's band crossed it: the baseline's
/// fill validated at 0.059 spacings (against 0.0014 on the fixed border's band, inside the crease) and the
/// region was refused the free fill that reproduces the face exactly. The ring count does not leave the
/// crease's vertices inside the region either: a free border's working region ends on a crease two rings
/// past the lasso, and counted from there its band lay wholly on the other face (another draw's fandisk
/// face, refused CGAL's exact fill at 0.073). A region the crease runs through still has its band on
/// both sides, counted from its other vertices.
///
/// [`design_creases_of`]: crate::core::features::design_creases_of
fn band_filter<'a>(patch: &'a Patch, region: &Region, sharp: &[bool]) -> impl Fn(NodeSite) -> bool + 'a {
    let seeds: Vec<u32> = (0..patch.global_of_local.len() as u32)
        .filter(|&l| region.contains(patch.global_of_local[l as usize]))
        .collect();
    let crease: Vec<bool> =
        patch.global_of_local.iter().map(|&g| sharp.get(g as usize).copied().unwrap_or(false)).collect();
    let ring = rings_from_blocked(patch.surface.topology(), seeds, HIDDEN_RINGS + 1, &crease);
    move |site| {
        let (a, b) = ends(patch, site);
        let (ra, rb) = (ring[a as usize], ring[b as usize]);
        ra != 0
            && rb != 0
            && ra.min(rb) <= HIDDEN_RINGS
            && !crease[a as usize]
            && !crease[b as usize]
            && patch.trusted(a)
            && patch.trusted(b)
    }
}

/// The two vertices of a node's edge (its vertex twice for a node at a vertex).
fn ends(patch: &Patch, site: NodeSite) -> (u32, u32) {
    match site {
        NodeSite::Vertex(v) => (v, v),
        NodeSite::Edge(e) => {
            let [a, b] = patch.surface.topology().edges()[e as usize];
            (a, b)
        }
    }
}

/// What [`tail_of_baseline`] measured, with the fill it made, so that a run that then chooses that fill
/// need not make it again.
pub struct BaselineTail {
    /// How far the fill moves the lines of the region's fixed outer rings ([`tail_change`]), in spacings.
    pub change: f64,
    /// The fill's validation error, in spacings.
    pub error: f64,
    /// The fill measured: the best fill from a margin.
    pub fill: Candidate,
    /// The patch's positions on that fill.
    pub predicted: Vec<DVec3>,
    /// Its lines, as [`surface_lines`] draws them for the arrays with runs.
    pub lines: Vec<Option<HighlightModel>>,
}

/// Where the baseline's fill validated best with the region's outer rings fixed: how far the best fill
/// from a margin moves the lines of those rings ([`tail_change`]), and that fill's validation error; `None`
/// where no fill from a margin validated or could be made.
///
/// The validation cannot see the baseline's one weakness there: its data are the region's own fixed outer
/// rings, where a defect's tail may lie, while in the validation every candidate predicts the band from
/// clean rings further out. A fill from a margin predicts the fixed rings like the rest of the region; where
/// it moves their lines by more than its own error can explain, the defect reaches into the baseline's data.
/// This replaced a factor by which the baseline had to validate better than the other candidates (2,
/// set on the built-in panels); BENCHMARKS.md (Real meshes, Session 17) compares the two.
#[allow(clippy::too_many_arguments)]
pub fn tail_of_baseline(
    surface: &Surface,
    region: &Region,
    patch: &Patch,
    choice: &TargetChoice,
    anisotropy: Anisotropy,
    models: &[HighlightModel],
    lights: &[LightArray],
    with_runs: &[bool],
    memo: &FillMemo,
    cancel: &AtomicBool,
) -> Result<Option<BaselineTail>, FairingError> {
    let best_margin = choice
        .candidates
        .iter()
        .filter_map(|s| match (s.candidate, s.validation_error) {
            (Candidate::Fill { margin, anisotropic }, Some(e)) if margin > 0 => Some((e, margin, anisotropic)),
            _ => None,
        })
        .min_by(|a, b| a.0.total_cmp(&b.0));
    let Some((error, margin, anisotropic)) = best_margin else { return Ok(None) };
    let a = if anisotropic { anisotropy } else { Anisotropy::ISOTROPIC };
    let Some(predicted) = predicted_positions(surface, region, patch, margin, a, memo, cancel)? else {
        return Ok(None);
    };
    let with = |k: usize| with_runs.get(k).copied().unwrap_or(false);
    let lines = surface_lines(patch, &predicted, lights, with);
    let fill = Candidate::Fill { margin, anisotropic };
    Ok(tail_change(patch, models, &lines, lights).map(|change| BaselineTail { change, error, fill, predicted, lines }))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::fairing::region::movable_vertices;
    use crate::core::testing::shapes;

    /// The x coordinates of the ends of every band edge of `inside` (vertex ids of `surface`), with the
    /// crease check that the roof's ridge (x = 0) is the design crease; and whether the plain ring count
    /// (the band before session 33) reaches the ridge.
    fn band_edges(surface: &Surface, inside: &[u32]) -> (Vec<(f64, f64)>, bool) {
        let p = surface.mesh().positions();
        let region = Region::from_vertices(p.len(), inside).expect("region");
        let sharp = crate::core::features::design_creases_of(surface, &region);
        assert!(p.iter().zip(&sharp).all(|(q, &s)| s == (q.x.abs() < 1e-9)), "the ridge is the design crease");
        let movable = movable_vertices(&region, surface.topology()).expect("movable");
        let patch = Patch::new(surface.mesh(), surface.topology(), &region, &movable, PATCH_RINGS).expect("patch");
        let in_band = band_filter(&patch, &region, &sharp);
        let x_of = |l: u32| p[patch.global_of_local[l as usize] as usize].x;
        let edges = patch.surface.topology().edges();
        let banded: Vec<(f64, f64)> = (0..edges.len())
            .filter(|&e| in_band(NodeSite::Edge(e as u32)))
            .map(|e| (x_of(edges[e][0]), x_of(edges[e][1])))
            .collect();
        let seeds: Vec<u32> = (0..patch.global_of_local.len() as u32)
            .filter(|&l| region.contains(patch.global_of_local[l as usize]))
            .collect();
        let plain = crate::core::fairing::region::rings_from(patch.surface.topology(), seeds, HIDDEN_RINGS + 1);
        let reaches = (0..plain.len() as u32).any(|l| plain[l as usize] <= HIDDEN_RINGS + 1 && x_of(l).abs() < 1e-9);
        (banded, reaches)
    }

    /// The band is counted from the region without crossing a design crease, and holds no edge on one:
    /// on a roof whose ridge lies two rings past the region, no band node lies on the ridge or beyond it,
    /// where the plain ring count (the band before session 33) reached over it; and a region that ends on
    /// the ridge, as a free border's working region can, keeps its band on its own face.
    #[test]
    fn the_band_does_not_cross_a_crease_beside_the_region() {
        let roof = |x: f64, _y: f64| 0.6 * (1.0 - x.abs());
        let mesh = shapes::height_field(41, 41, (-1.0, 1.0), (-1.0, 1.0), 0.0, 1, roof).expect("mesh");
        let surface = Surface::new(mesh);
        let p = surface.mesh().positions();
        // Every vertex with x ≥ 0.15 (the ridge, x = 0, is three columns of 0.05 away).
        let beside: Vec<u32> = (0..p.len() as u32).filter(|&v| p[v as usize].x > 0.149).collect();
        let (banded, reaches) = band_edges(&surface, &beside);
        assert!(reaches, "the ridge lies within the band's reach");
        assert!(!banded.is_empty(), "the band holds edges");
        for &(a, b) in &banded {
            assert!(a > 1e-9 && b > 1e-9, "a band edge at x = {a}, {b} reaches the ridge");
            assert!(a.min(b) >= 0.049, "a band edge at x = {a}, {b} lies more than two rings out");
        }
        // Ending on the ridge, which runs on past the region.
        let on_ridge: Vec<u32> =
            (0..p.len() as u32).filter(|&v| p[v as usize].x > -1e-9 && p[v as usize].y.abs() < 0.5).collect();
        let (banded, _) = band_edges(&surface, &on_ridge);
        assert!(!banded.is_empty(), "the band holds edges");
        for &(a, b) in &banded {
            assert!(a > 1e-9 && b > 1e-9, "a band edge at x = {a}, {b} is on the other face");
        }
    }
}
