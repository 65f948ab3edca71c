//! The baseline's fill measured on holes like the region, near it ([`probe_baseline`]): where the band's
//! validation leaves a region as it is, how far the bi-Laplacian fill misplaces the lines of holes of the
//! region's own size cut out of the clean surface around it.
//!
//! Why: the band's validation hides the region and two rings more, and fills that larger hole from rings
//! further out; on a small region the fill's error grows with the hole, so the band charges the baseline
//! with the error of a hole twice as wide as the region (on the real flange-crease draws: 0.86 spacings
//! on the band, 0.10 in the region). Holes of the region's depth in rings, whose present lines are the
//! truth, measure the error of the fill the run would make. BENCHMARKS.md, Real meshes, Session 30.

use std::sync::atomic::AtomicBool;

use serde::Serialize;

use glam::DVec3;

use super::choice::{self, Candidate, TargetChoice, MIN_COVERAGE};
use super::fill_memo::FillMemo;
use super::line_change::{source_change, surface_lines};
use super::line_distance::MeshLines;
use super::patch::{Patch, PATCH_RINGS};
use super::predict::band_anisotropy;
use super::prepare::Prepared;
use super::region::{self, Border, Region};
use super::validation::{tail_of_baseline, HIDDEN_RINGS};
use super::{bilaplacian, iteration, resolve, FairingError};
use crate::core::highlight::HighlightModel;
use crate::core::light::LightArray;
use crate::core::mesh::surface::Surface;

/// The most holes measured: enough to go round a region with holes a depth apart (a ring of them at twice
/// the depth out has a circumference of about 12 depths), few enough that a run pays a bounded number of
/// fills of the region's size.
pub const MAX_PROBES: usize = 16;

/// The fewest holes whose measure speaks for the surroundings: with one, a single stretch of surface
/// would vouch for the region alone.
pub const MIN_PROBES: usize = 2;

/// What [`probe_baseline`] measured.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ProbeCheck {
    /// The holes' depth in rings: the region's own (the most rings any region vertex lies from outside it).
    pub rings: u32,
    /// Per hole, how far the baseline's fill of it moves its lines (spacings, every present node counted,
    /// as a source's change is measured): its error, the present lines there being the truth. Only holes
    /// whose fill's lines can be compared with the present ones (coverage at least [`MIN_COVERAGE`]), and
    /// only until one exceeds what the region's change could accept ([`baseline_on_probes`]).
    pub errors: Vec<f64>,
    /// The baseline's fill was followed on this measure (its change exceeds twice the worst hole's error
    /// and its unconfirmed claims together, [`super::choice::shown_to_improve`]).
    pub followed: bool,
}

impl ProbeCheck {
    /// The largest error over the holes (spacings): the worst case the do-no-harm test asks for.
    pub fn worst(&self) -> Option<f64> {
        self.errors.iter().copied().reduce(f64::max)
    }
}

/// Holes like `region` around it: balls of the region's depth in rings (every vertex fewer rings from its
/// centre than the region's deepest vertex lies from outside it), centred as near the region as keeps
/// them [`HIDDEN_RINGS`] rings clear of it (past the band the validation hides, where a defect's tail may
/// still lie), each centre more than a depth from the others (the holes overlap by up to half), off the
/// mesh boundary; at most [`MAX_PROBES`].
/// Returns the depth and the holes; none where the region has no vertex three rings deep (then nothing of
/// it moves).
pub fn probe_holes(surface: &Surface, region: &Region) -> (u32, Vec<Region>) {
    let topology = surface.topology();
    let n = topology.vertex_count();
    let inside = region.vertices();
    let depth_of = region::distance_to_outside(region, topology);
    let depth = inside.iter().map(|&v| depth_of[v as usize]).filter(|&d| d != u32::MAX).max().unwrap_or(0);
    if depth < 3 {
        return (depth, Vec::new());
    }
    let centre_ring = 2 * depth + HIDDEN_RINGS;
    let from_region = region::rings_from(topology, inside, centre_ring);
    // The centres in an order of their positions, not of the file's vertex numbers, so that the same part
    // gets the same holes however its file lists the vertices.
    let positions = surface.mesh().positions();
    let mut centres: Vec<u32> = (0..n as u32).filter(|&v| from_region[v as usize] == centre_ring).collect();
    centres.sort_by(|&a, &b| {
        let (p, q) = (positions[a as usize], positions[b as usize]);
        p.x.total_cmp(&q.x).then(p.y.total_cmp(&q.y)).then(p.z.total_cmp(&q.z))
    });
    let mut blocked = vec![false; n];
    let mut holes = Vec::new();
    for centre in centres {
        if holes.len() >= MAX_PROBES {
            break;
        }
        if blocked[centre as usize] {
            continue;
        }
        let ring = region::rings_from(topology, vec![centre], depth);
        for (b, &r) in blocked.iter_mut().zip(&ring) {
            *b |= r != u32::MAX;
        }
        let ball: Vec<u32> = (0..n as u32).filter(|&v| ring[v as usize] < depth).collect();
        if ball
            .iter()
            .any(|&v| topology.is_boundary_vertex(v as usize) || topology.vertex_triangles(v as usize).is_empty())
        {
            continue;
        }
        if let Ok(hole) = Region::from_vertices(n, &ball) {
            holes.push(hole);
        }
    }
    (depth, holes)
}

/// The baseline's fill's error on holes like `region` around it ([`probe_holes`]): each hole is cut out
/// with its outer rings fixed as a run would, filled by the bi-Laplacian (CGAL's `fair`, to rounding), and
/// its lines for the arrays `with_runs` names measured against the present ones, as the region's change
/// is ([`source_change`]), until one's error reaches `bound` (the largest a caller can accept: the rest
/// would not change its verdict). `None` where fewer than [`MIN_PROBES`] holes could be measured and none
/// reached the bound.
pub fn probe_baseline(
    surface: &Surface,
    region: &Region,
    lights: &[LightArray],
    with_runs: &[bool],
    bound: f64,
    cancel: &AtomicBool,
) -> Result<Option<ProbeCheck>, FairingError> {
    let (rings, holes) = probe_holes(surface, region);
    // A hole's line that its fill does not draw in the patch counts at the patch's border: the whole mesh's
    // lines, which the region's own change reads, would cost a drawing of every line of the part (seconds
    // on a 116k-triangle hull) for holes that only vouch, and the border is the farther, the safer bound.
    let at_border: Vec<Option<MeshLines>> = lights.iter().map(|_| None).collect();
    let with = |k: usize| with_runs.get(k).copied().unwrap_or(false);
    let mut errors = Vec::new();
    for hole in &holes {
        let sharp = crate::core::features::design_creases_of(surface, hole);
        let Ok((work, movable)) = region::working_region(hole, surface.topology(), Border::Fixed, &sharp) else {
            continue;
        };
        let Ok(patch) = Patch::new(surface.mesh(), surface.topology(), &work, &movable, PATCH_RINGS) else {
            continue;
        };
        let filled = match bilaplacian::solve(&patch, cancel) {
            Ok(filled) => filled,
            Err(FairingError::Cancelled) => return Err(FairingError::Cancelled),
            Err(_) => continue,
        };
        let present: Vec<HighlightModel> =
            lights.iter().map(|l| patch.surface.highlight_lines(l).unwrap_or_default()).collect();
        let lines = surface_lines(&patch, &filled, lights, with);
        let measured = source_change(&patch, &present, &lines, lights, &at_border, surface.mesh().triangles());
        if let (Some(error), Some(coverage)) = (measured.change, measured.compared.coverage) {
            if coverage >= MIN_COVERAGE {
                errors.push(error);
                if error >= bound {
                    // One hole past the bound settles it.
                    return Ok(Some(ProbeCheck { rings, errors, followed: false }));
                }
            }
        }
    }
    Ok((errors.len() >= MIN_PROBES).then_some(ProbeCheck { rings, errors, followed: false }))
}

/// The baseline's fill where the automatic choice of a run with fixed rings left the region as it is
/// (`choice` says do no harm; not for a folded input, whose own rules stand, nor where nothing could be
/// validated, nor for a region that reaches the mesh's boundary, unlike the holes): followed where it
/// shows, on holes like the region around it ([`probe_baseline`]), that it improves the region even in
/// the worst case, its change exceeding twice the worst hole's error and its unconfirmed claims together
/// ([`choice::shown_to_improve`], the test the band's validation asks). Not where its lines cannot be
/// compared with the region's (coverage below [`MIN_COVERAGE`]), nor where the defect reaches the fixed
/// rings it rests on ([`tail_of_baseline`]). Where followed, `choice` names the baseline's fill with its
/// own figures and the fill's patch positions are returned (the same fill as
/// [`super::Method::Bilaplacian`] writes); where measured but not followed, `choice.probes` says so.
/// [`super::fair`] asks this after its result guard, the app's preview after resolving the targets.
pub fn baseline_on_probes(
    surface: &Surface,
    prepared: &Prepared,
    lights: &[LightArray],
    choice: &mut TargetChoice,
    cancel: &AtomicBool,
) -> Result<Option<Vec<DVec3>>, FairingError> {
    if prepared.border != Border::Fixed || prepared.unvalidated || !choice.do_no_harm {
        return Ok(None);
    }
    let patch = &prepared.patch;
    if iteration::folded_triangles(patch, &patch.moving_triangles()).into_iter().any(|f| f) {
        return Ok(None);
    }
    // The holes lie off the mesh's boundary; a region that reaches it is not like them (its fill has no
    // data past the boundary). On a fresh draw's wigley-side the holes vouched for a fill that the band
    // put at 4.8 spacings off, and it ended at 1.23 of the input.
    let topology = surface.topology();
    if prepared.region.vertices().iter().any(|&v| topology.is_boundary_vertex(v as usize)) {
        return Ok(None);
    }
    let baseline = Candidate::Fill { margin: 0, anisotropic: false };
    let Some(band_error) = choice.error_of(baseline) else { return Ok(None) };
    let present = prepared.present_lines_for(lights);
    let models: &[HighlightModel] = &present;
    let with_runs = resolve::arrays_with_runs(prepared, lights);
    let tail = match choice.tail {
        Some(tail) => Some(tail),
        None => {
            let depth = region::distance_to_outside(&patch.region, patch.surface.topology());
            let deepest = depth.iter().copied().filter(|&d| d != u32::MAX).max().unwrap_or(0);
            tail_of_baseline(
                surface,
                &prepared.region,
                patch,
                choice,
                band_anisotropy(patch, deepest),
                models,
                lights,
                &with_runs,
                &FillMemo::default(),
                cancel,
            )?
            .map(|t| (t.change, t.error))
        }
    };
    if tail.is_some_and(|(change, error)| choice::improves(change, error, 0.0)) {
        return Ok(None);
    }
    let positions = iteration::baseline_positions(patch, cancel)?;
    let with = |k: usize| with_runs.get(k).copied().unwrap_or(false);
    let lines = surface_lines(patch, &positions, lights, with);
    let mesh_lines = resolve::whole_mesh_lines(surface, lights);
    let measured = source_change(patch, models, &lines, lights, &mesh_lines, surface.mesh().triangles());
    let (Some(change), Some(coverage)) = (measured.change, measured.compared.coverage) else { return Ok(None) };
    if coverage < MIN_COVERAGE {
        return Ok(None);
    }
    // The worst hole's error that still lets the fill show its improvement: the holes are measured only
    // until one exceeds it.
    let unconfirmed = measured.unconfirmed.unwrap_or(0.0);
    let half = change / 2.0;
    if half <= unconfirmed {
        return Ok(None);
    }
    let bound = (half * half - unconfirmed * unconfirmed).sqrt().min(choice::MAX_SOURCE_ERROR);
    let Some(mut check) = probe_baseline(surface, &prepared.region, lights, &with_runs, bound, cancel)? else {
        return Ok(None);
    };
    let worst = check.worst().unwrap_or(f64::INFINITY);
    check.followed = choice::shown_to_improve(change, (worst * worst + unconfirmed * unconfirmed).sqrt(), 0.0);
    let followed = check.followed;
    choice.probes = Some(check);
    if !followed {
        return Ok(None);
    }
    choice.chosen = baseline;
    choice.validation_error = band_error;
    choice.change = Some(change);
    choice.change_coverage = Some(coverage);
    choice.unconfirmed = measured.unconfirmed;
    // The result is the fill itself: on its own lines.
    choice.result_error = Some(0.0);
    choice.result_change = Some(change);
    choice.result_coverage = Some(1.0);
    choice.baseline_error = None;
    choice.baseline_coverage = None;
    choice.fell_back_to_baseline = false;
    choice.unfold_refused = None;
    choice.fold_needs_larger_region = false;
    choice.do_no_harm = false;
    Ok(Some(positions))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::testing::shapes;

    #[test]
    fn holes_are_balls_of_the_regions_depth_clear_of_it_and_of_each_other() {
        let side = 61u32;
        let mesh = shapes::height_field(side as usize, side as usize, (0.0, 1.0), (0.0, 1.0), 0.0, 0, |x, y| {
            0.1 * (x * x + y * y)
        })
        .expect("mesh");
        let surface = Surface::new(mesh);
        let topology = surface.topology();
        // A 9×9 block of vertices in the middle of the grid: depth 5 rings.
        let centre = side / 2;
        let verts: Vec<u32> =
            (0..side * side).filter(|v| (v % side).abs_diff(centre) <= 4 && (v / side).abs_diff(centre) <= 4).collect();
        let region = Region::from_vertices((side * side) as usize, &verts).expect("region");
        let (depth, holes) = probe_holes(&surface, &region);
        assert_eq!(depth, 5);
        assert!(holes.len() >= MIN_PROBES && holes.len() <= MAX_PROBES, "{} holes", holes.len());
        let from_region = region::rings_from(topology, region.vertices(), u32::MAX);
        let mut centres = Vec::new();
        for hole in &holes {
            let vs = hole.vertices();
            let hole_depth = region::distance_to_outside(hole, topology);
            assert_eq!(vs.iter().map(|&v| hole_depth[v as usize]).max(), Some(depth));
            for &v in &vs {
                assert!(from_region[v as usize] > HIDDEN_RINGS, "a hole touches the region's band");
                assert!(!topology.is_boundary_vertex(v as usize));
            }
            centres.extend(vs.iter().copied().filter(|&v| hole_depth[v as usize] == depth));
        }
        // One centre per hole, none inside another hole.
        assert_eq!(centres.len(), holes.len());
        for (i, hole) in holes.iter().enumerate() {
            for (j, &c) in centres.iter().enumerate() {
                assert!(i == j || !hole.contains(c), "hole {i} holds the centre of hole {j}");
            }
        }
        // Too shallow a region has nothing that moves: no holes.
        let thin: Vec<u32> = (0..side * side).filter(|v| (v % side).abs_diff(centre) <= 1).collect();
        let (_, none) = probe_holes(&surface, &Region::from_vertices((side * side) as usize, &thin).expect("region"));
        assert!(none.is_empty());
    }
}
