//! Preparing a run: the working region (off the design creases, border fixed or free), the patch around
//! it, its length scales and the OGH targets of every line through it; also used by the app to preview
//! the blue curves before a run.

use std::sync::atomic::AtomicBool;
use std::time::Instant;

use glam::DVec3;

use super::energy::FieldTarget;
use super::patch::{self, Patch};
use super::region::{self, Border, Region};
use super::report::PhaseTimes;
use super::targets::{build_targets, translate_site, RunTarget, UntargetedRun};
use super::{anisotropy, bilaplacian, choice, targets};
use super::{FairingError, FAIRING_LENGTHS};
use crate::core::light::LightArray;
use crate::core::mesh::normals::triangle_cross;
use crate::core::mesh::surface::Surface;

/// Everything prepared before the first iteration: the patch, the targets and the objective's fixed data.
pub struct Prepared {
    /// The region the fairing works on (with [`Border::Free`], the user's region grown by two rings; see
    /// [`region::working_region`]), on the full mesh.
    pub region: Region,
    /// Whether the user's region's outer rings stay fixed.
    pub border: Border,
    /// The region's neighbourhood.
    pub patch: Patch,
    /// The targets of every light array.
    pub targets: Vec<RunTarget>,
    /// Runs without targets.
    pub untargeted: Vec<UntargetedRun>,
    /// Region vertices off the mesh boundary.
    pub fair_vertices: Vec<u32>,
    /// Region length scale L_R.
    pub length_scale: f64,
    /// Mean edge length of the region ē.
    pub mean_edge_length: f64,
    /// Area of the region.
    pub region_area: f64,
    /// Field targets per light array (where the highlight distance is defined over the whole region);
    /// computed by the fairing only in [`TargetSource::Field`].
    pub fields: Vec<FieldTarget>,
    /// How [`TargetSource::Auto`] chose the targets, once [`resolve_targets`] ran.
    pub choice: Option<choice::TargetChoice>,
    /// The lines of the chosen source inside the region (per array; empty where the source is the OGH
    /// curves or was not chosen by validation), against which the result is checked.
    pub source_lines: Vec<Option<crate::core::highlight::HighlightModel>>,
    /// The patch's present lines (one model per array), as the validated choice drew them to measure the
    /// sources' change, kept so that the result guard compares the result with the same lines instead of
    /// drawing them again; empty until [`resolve_targets`] chose by validation.
    pub present_lines: Vec<crate::core::highlight::HighlightModel>,
    /// [`TargetSource::Auto`] found nothing to validate a source on ([`resolve_targets`]): the run leaves
    /// the region as it is.
    pub unvalidated: bool,
    /// Time spent.
    pub times: PhaseTimes,
}

impl Prepared {
    /// The resolved choice leaves the region as it is: nothing to validate a source on, or no source shown
    /// to improve it (do no harm); the result guard may still decide so after the iterations.
    pub fn left_as_is(&self) -> bool {
        self.unvalidated || self.choice.as_ref().is_some_and(|c| c.do_no_harm)
    }

    /// The patch's present lines per array of `lights`: those the validated choice measured its change on
    /// ([`Prepared::present_lines`]), drawn afresh only where it kept none, so that later measures compare
    /// with the same lines.
    pub fn present_lines_for(
        &self,
        lights: &[LightArray],
    ) -> std::borrow::Cow<'_, [crate::core::highlight::HighlightModel]> {
        if self.present_lines.len() == lights.len() {
            std::borrow::Cow::Borrowed(&self.present_lines)
        } else {
            std::borrow::Cow::Owned(
                lights.iter().map(|l| self.patch.surface.highlight_lines(l).unwrap_or_default()).collect(),
            )
        }
    }
}

/// Dihedral angle above which an edge counts as a crease.
pub const CREASE_ANGLE_DEGREES: f64 = 30.0;

/// Number of edges with both ends in the region whose two triangles meet at more than
/// [`CREASE_ANGLE_DEGREES`].
pub(crate) fn crease_edges(patch: &Patch) -> usize {
    let mesh = patch.surface.mesh();
    let topo = patch.surface.topology();
    let cos_limit = CREASE_ANGLE_DEGREES.to_radians().cos();
    let normal = |t: u32| {
        let [a, b, c] = mesh.corners(t as usize);
        triangle_cross(a, b, c).normalize_or_zero()
    };
    (0..topo.edges().len())
        .filter(|&e| {
            let [a, b] = topo.edges()[e];
            let tris = topo.edge_triangles(e);
            patch.region.contains_edge(a, b) && tris.len() == 2 && normal(tris[0]).dot(normal(tris[1])) < cos_limit
        })
        .count()
}

/// Cuts out the patch and builds the targets (also used by the app to preview the blue curves).
pub fn prepare(
    surface: &Surface,
    region: &Region,
    lights: &[LightArray],
    border: Border,
) -> Result<Prepared, FairingError> {
    let t0 = Instant::now();
    let mut times = PhaseTimes::default();
    let sharp = crate::core::features::design_creases_of(surface, region);
    let (work, movable) = region::working_region(region, surface.topology(), border, &sharp)?;
    let region = &work;
    let patch = Patch::new(surface.mesh(), surface.topology(), region, &movable, patch::PATCH_RINGS)?;
    let rings = patch::target_rings(surface.mesh(), surface.topology(), region);
    let target_patch = Patch::new(surface.mesh(), surface.topology(), region, &movable, rings)?;
    let pmesh = patch.surface.mesh();
    let ptopo = patch.surface.topology();
    let p = pmesh.positions();
    let (mut sum, mut count) = (0.0, 0usize);
    for &[a, b] in ptopo.edges() {
        if patch.region.contains_edge(a, b) {
            sum += crate::core::mesh::robust_distance(p[a as usize], p[b as usize]);
            count += 1;
        }
    }
    let mean_edge_length = if count > 0 { sum / count as f64 } else { patch.surface.mean_edge_length() };
    let (lo, hi) = pmesh.bounding_box();
    let extent = crate::core::mesh::robust_distance(lo, hi);
    let representable = |x: f64| (FAIRING_LENGTHS.0..=FAIRING_LENGTHS.1).contains(&x);
    if !representable(mean_edge_length) || !representable(extent) {
        return Err(FairingError::Scale { mean_edge_length, extent });
    }
    let area: f64 = pmesh
        .triangles()
        .iter()
        .filter(|t| t.iter().all(|&v| patch.region.contains(v)))
        .map(|&[a, b, c]| triangle_cross(p[a as usize], p[b as usize], p[c as usize]).length() / 2.0)
        .sum();
    let length_scale = if area > 0.0 { area.sqrt() } else { mean_edge_length.max(f64::MIN_POSITIVE) };
    // A crease's one-sided curvature is the design's, not a defect's.
    let fair_vertices: Vec<u32> = (0..pmesh.vertex_count() as u32)
        .filter(|&v| {
            patch.region.contains(v)
                && !ptopo.is_boundary_vertex(v as usize)
                && !sharp[patch.global_of_local[v as usize] as usize]
        })
        .collect();
    times.setup = t0.elapsed().as_secs_f64();
    let t1 = Instant::now();
    let mut targets = Vec::new();
    let mut untargeted = Vec::new();
    for (k, light) in lights.iter().enumerate() {
        let model = target_patch.surface.highlight_lines(light)?;
        let (t, u) = build_targets(&target_patch, &model, k, mean_edge_length);
        for mut target in t {
            // Q0 and Q1 lie next to the region, so they exist in the smaller iteration patch too.
            match (translate_site(target.q0, &target_patch, &patch), translate_site(target.q1, &target_patch, &patch)) {
                (Some(q0), Some(q1)) => {
                    target.q0 = q0;
                    target.q1 = q1;
                    targets.push(target);
                }
                _ => untargeted.push(UntargetedRun {
                    light: k,
                    m: target.m,
                    inside_nodes: 0,
                    reason: targets::NoTargetReason::Degenerate,
                }),
            }
        }
        untargeted.extend(u);
    }
    times.targets = t1.elapsed().as_secs_f64();
    Ok(Prepared {
        region: work.clone(),
        border,
        patch,
        targets,
        untargeted,
        fair_vertices,
        length_scale,
        mean_edge_length,
        region_area: area.max(f64::MIN_POSITIVE),
        fields: Vec::new(),
        choice: None,
        source_lines: Vec::new(),
        present_lines: Vec::new(),
        unvalidated: false,
        times,
    })
}

/// The bi-harmonic fill of each light's highlight distance field over the region, from the vertices whose
/// u never changes (those within one edge of the outside). A light whose distance is undefined or changes
/// side somewhere in the region gets no field target. `cancel` is polled by the fill's solve.
pub fn field_targets(
    patch: &Patch,
    lights: &[LightArray],
    cancel: &AtomicBool,
) -> Result<Vec<FieldTarget>, FairingError> {
    let depth = region::distance_to_outside(&patch.region, patch.surface.topology());
    let mut fields = Vec::new();
    // Every light's fill has the same unknowns on the same patch, so one pattern.
    let analysis = crate::core::qp::SharedAnalysis::default();
    for (k, light) in lights.iter().enumerate() {
        let model = patch.surface.highlight_lines(light)?;
        let field = &model.field;
        let vertices: Vec<u32> =
            (0..depth.len() as u32).filter(|&v| depth[v as usize] >= 2 && depth[v as usize] != u32::MAX).collect();
        if vertices.is_empty() || region_side(&field.side, &depth).is_none() {
            continue;
        }
        let mut variable = vec![u32::MAX; depth.len()];
        for (i, &v) in vertices.iter().enumerate() {
            variable[v as usize] = i as u32;
        }
        let values: Vec<DVec3> = field.u.iter().map(|&u| DVec3::new(u, 0.0, 0.0)).collect();
        let filled = bilaplacian::fill(
            patch,
            &values,
            &variable,
            vertices.len(),
            bilaplacian::Rows::All,
            anisotropy::Anisotropy::ISOTROPIC,
            &analysis,
            cancel,
        )?;
        let target = vertices.iter().map(|&v| filled[v as usize].x).collect();
        fields.push(FieldTarget { light: k, vertices, target });
    }
    Ok(fields)
}

/// The side of the light plane every normal in the region faces (`depth`: rings to the outside, 0 outside
/// the region), or `None` where the highlight distance is undefined at some region vertex or changes side
/// inside the region (it jumps through infinity there, so no field of it can be filled or targeted).
pub(crate) fn region_side(side: &[i8], depth: &[u32]) -> Option<i8> {
    let mut inside = (0..depth.len()).filter(|&v| depth[v] >= 1 && depth[v] != u32::MAX);
    let first = side[inside.next()?];
    (first != 0 && inside.all(|v| side[v] == first)).then_some(first)
}
