//! How far a target source's lines lie from the region's present lines: its change c, which the do-no-harm
//! rule weighs against the source's validation error ([`super::choice`]), the share of the nodes that can
//! be compared at all (the coverage), and the lines the sources draw on a patch.

use glam::DVec3;

#[cfg(doc)]
use super::choice::{TargetChoice, MIN_COVERAGE};
use super::energy::FieldTarget;
use super::line_distance::{add_distances, count_matched, judged_distances, Beyond, LinesByIndex, MeshLines, Rms};
use super::patch::Patch;
use super::targets::{match_run, node_places, RunTarget};
use crate::core::highlight::{extract, extract_field, HighlightField, HighlightModel, NodeSite};
use crate::core::light::LightArray;
use crate::core::mesh::normals::vertex_normals_of;

/// The highlight lines of the surface with `patch`'s triangles at `positions`, for the arrays `want` keeps
/// (`None` for the others and where the lines cannot be drawn).
pub fn surface_lines(
    patch: &Patch,
    positions: &[DVec3],
    lights: &[LightArray],
    want: impl Fn(usize) -> bool,
) -> Vec<Option<HighlightModel>> {
    let triangles = patch.surface.mesh().triangles();
    let normals = vertex_normals_of(positions, triangles);
    let topology = patch.surface.topology();
    (0..lights.len())
        .map(|k| want(k).then(|| extract(positions, triangles, topology, &normals, &lights[k]).ok()).flatten())
        .collect()
}

/// The lines that the field targets `fields` draw on `patch`'s present surface (`models`: its present
/// lines), per array (`None` for the arrays without a field target).
pub fn target_lines(
    patch: &Patch,
    models: &[HighlightModel],
    fields: &[FieldTarget],
    lights: &[LightArray],
) -> Vec<Option<HighlightModel>> {
    let mesh = patch.surface.mesh();
    (0..lights.len())
        .map(|k| {
            let target = fields.iter().find(|f| f.light == k)?;
            let field = overlay(&models.get(k)?.field, target);
            extract_field(mesh.positions(), mesh.triangles(), patch.surface.topology(), field, &lights[k]).ok()
        })
        .collect()
}

/// A field with the values of `target` put in.
fn overlay(field: &HighlightField, target: &FieldTarget) -> HighlightField {
    let mut out = field.clone();
    for (&v, &u) in target.vertices.iter().zip(&target.target) {
        out.u[v as usize] = u;
    }
    out
}

/// RMS distance, in spacings, between the region's present lines (`models`, on `patch`) and the lines
/// `lines`, both ways (each node inside the region to the other set's line of its index): how far those
/// lines would move the region's lines, as the result is scored; `None` where no node has a line to
/// compare with.
pub fn lines_change(
    patch: &Patch,
    models: &[HighlightModel],
    lines: &[Option<HighlightModel>],
    lights: &[LightArray],
) -> Option<f64> {
    lines_compared(patch, models, lines, lights).change
}

/// [`lines_change`] over the nodes of the region's fixed outer rings only: those on an edge of the
/// region with an end that does not move. With fixed rings these are the baseline's data; a fill from a
/// margin predicts them like the rest, so its change there shows whether the defect reaches into them.
pub fn tail_change(
    patch: &Patch,
    models: &[HighlightModel],
    lines: &[Option<HighlightModel>],
    lights: &[LightArray],
) -> Option<f64> {
    let topology = patch.surface.topology();
    let region = &patch.region;
    let fixed = |v: u32| region.contains(v) && !patch.is_movable(v);
    compare_where(patch, models, lines, lights, |site| {
        region.contains_site(site, topology)
            && match site {
                NodeSite::Vertex(v) => fixed(v),
                NodeSite::Edge(e) => topology.edges()[e as usize].iter().any(|&v| fixed(v)),
            }
    })
    .change
}

/// How two sets of lines over the same nodes compare ([`lines_compared`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinesCompared {
    /// RMS distance, both ways, in spacings, over the nodes with a line of their index in the other set;
    /// `None` where no node has one.
    pub change: Option<f64>,
    /// The share of the nodes, of both sets together, that have a line of their index in the other
    /// ([`count_matched`]): how much of the two sets `change` compares at all; `None` where there are no
    /// nodes.
    pub coverage: Option<f64>,
}

/// [`lines_change`] and, beside it, the share of the region's nodes of `models` and of `lines` together
/// that have a line of their index in the other: below [`MIN_COVERAGE`] the change is measured on a
/// minority of the lines, and one set draws lines the other does not have.
pub fn lines_compared(
    patch: &Patch,
    models: &[HighlightModel],
    lines: &[Option<HighlightModel>],
    lights: &[LightArray],
) -> LinesCompared {
    let topology = patch.surface.topology();
    let region = &patch.region;
    compare_where(patch, models, lines, lights, |site| region.contains_site(site, topology))
}

/// What a source's lines (`lines`) are measured by against the region's present lines (`models`), from one
/// index of each set's lines per array ([`source_change`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SourceChange {
    /// The two sets compared over the region's nodes ([`lines_compared`]): whether the source draws the
    /// region's lines at all.
    pub compared: LinesCompared,
    /// The change the source would make, every present node counted ([`source_change`]); `None` where the
    /// region has no node with a measure.
    pub change: Option<f64>,
    /// The source's unconfirmed claims ([`TargetChoice::unconfirmed`]), where measured.
    pub unconfirmed: Option<f64>,
}

/// How far a source's lines (`lines`) lie from the region's present lines (`models`), the change the source
/// would make: RMS both ways over the region's nodes, in spacings, as [`lines_compared`] measures it, but
/// with every present node counted, one whose line the source does not have in the patch at its distance to
/// that line on the rest of the mesh, where the source's surface is the mesh as it is ([`Beyond`]:
/// `mesh_lines`, the whole mesh's lines per array, on its `triangles`). The present lines are the ones
/// judged: the score counts each of their nodes at its line on the fair surface wherever that runs, and a
/// deep ripple's loops and extra lines, whose indices the fair surface has only outside the region, are
/// the defect's largest part. Leaving them out measured a ripple that moves the lines by 3 spacings (as
/// scored) at 0.5 and left it as it was (BENCHMARKS.md, Real meshes, Session 20). Lines that only the
/// source draws are left out of the change: they are the source's claims, which the region cannot
/// confirm, and count in its expected error instead ([`SourceChange::unconfirmed`],
/// [`TargetChoice::expected_error`]). Beside it, the plain comparison ([`SourceChange::compared`]), from
/// the same indexes. Every index leaves out the patch's border pieces ([`LinesByIndex::on_patch`]).
pub fn source_change(
    patch: &Patch,
    models: &[HighlightModel],
    lines: &[Option<HighlightModel>],
    lights: &[LightArray],
    mesh_lines: &[Option<MeshLines>],
    triangles: &[[u32; 3]],
) -> SourceChange {
    let topology = patch.surface.topology();
    let region = &patch.region;
    let beyond = beyond_of(patch, mesh_lines, triangles, lights.len());
    let inside = |site: NodeSite| region.contains_site(site, topology);
    let (mut compared, mut judged) = (Rms::default(), Rms::default());
    let (mut matched_source, mut all_source) = (Rms::default(), Rms::default());
    let (mut matched, mut total) = (0, 0);
    for (k, light) in lights.iter().enumerate() {
        let (Some(present), Some(Some(source))) = (models.get(k), lines.get(k)) else { continue };
        let (present_lines, source_lines) =
            (LinesByIndex::on_patch(present, patch), LinesByIndex::on_patch(source, patch));
        let spacing = light.spacing();
        // One query per node serves every measure: the plain comparison and the share with a line take
        // the nodes whose line the other set has, the judged ones every node.
        for (d, found) in judged_distances(present, &source_lines, spacing, &beyond[k], inside) {
            judged.add(d);
            total += 1;
            if found {
                compared.add(d);
                matched += 1;
            }
        }
        // Both measures count the source's nodes at the present lines alike; those without a line there
        // are its unconfirmed claims.
        for (d, found) in judged_distances(source, &present_lines, spacing, &beyond[k], inside) {
            all_source.add(d);
            total += 1;
            if found {
                compared.add(d);
                judged.add(d);
                matched_source.add(d);
                matched += 1;
            }
        }
    }
    SourceChange {
        compared: LinesCompared {
            change: compared.value().map(|(v, _)| v),
            coverage: (total > 0).then(|| matched as f64 / total as f64),
        },
        change: judged.value().map(|(v, _)| v),
        unconfirmed: all_source.value().map(|(all, n)| {
            let matched = matched_source.value().map_or(0.0, |(m, k)| m * m * k as f64);
            ((all * all * n as f64 - matched).max(0.0) / n as f64).sqrt()
        }),
    }
}

/// Per array, where a line that `patch` does not have runs ([`Beyond`]): on `mesh_lines` (the whole mesh's
/// lines, on `triangles`) outside the patch's interior, else at the patch's border.
pub(super) fn beyond_of<'a>(
    patch: &'a Patch,
    mesh_lines: &'a [Option<MeshLines>],
    triangles: &'a [[u32; 3]],
    arrays: usize,
) -> Vec<Beyond<'a>> {
    (0..arrays)
        .map(|k| Beyond::new(patch, mesh_lines.get(k).and_then(Option::as_ref).map(|m| (m, triangles))))
        .collect()
}

/// [`LinesCompared`] of `models` and `lines` (drawn on `patch`) over the nodes `inside` keeps.
fn compare_where(
    patch: &Patch,
    models: &[HighlightModel],
    lines: &[Option<HighlightModel>],
    lights: &[LightArray],
    inside: impl Fn(NodeSite) -> bool + Copy,
) -> LinesCompared {
    let mut rms = Rms::default();
    let (mut matched, mut total) = (0, 0);
    for (k, light) in lights.iter().enumerate() {
        let (Some(model), Some(Some(other))) = (models.get(k), lines.get(k)) else { continue };
        for (from, to) in [(model, LinesByIndex::on_patch(other, patch)), (other, LinesByIndex::on_patch(model, patch))]
        {
            add_distances(&mut rms, from, &to, light.spacing(), inside);
            let (m, t) = count_matched(from, &to, inside);
            matched += m;
            total += t;
        }
    }
    LinesCompared { change: rms.value().map(|(v, _)| v), coverage: (total > 0).then(|| matched as f64 / total as f64) }
}

/// The share of the region's nodes (of the arrays in `with_runs`, and as the line measures count them) that
/// lie on a run with an OGH curve in `targets`. The OGH curves predict nothing for the rest (lines that end
/// inside the region, loops): where they reach few of the region's lines, their validation says nothing
/// about what the run would do to the others, and their change cannot show that following them helps.
pub fn ogh_coverage(
    patch: &Patch,
    models: &[HighlightModel],
    targets: &[RunTarget],
    with_runs: &[bool],
) -> Option<f64> {
    let topology = patch.surface.topology();
    let counted = |model: &HighlightModel, n: usize| {
        patch.region.contains_site(model.nodes[n].site, topology) && super::line_distance::is_measured(model, n)
    };
    let all: usize = models
        .iter()
        .enumerate()
        .filter(|&(k, _)| with_runs.get(k).copied().unwrap_or(false))
        .map(|(_, model)| (0..model.nodes.len()).filter(|&n| counted(model, n)).count())
        .sum();
    let places: Vec<Vec<Option<(u32, u32)>>> = models.iter().map(node_places).collect();
    let mut covered = 0usize;
    for target in targets {
        let Some(model) = models.get(target.light) else { continue };
        let Some(run) = match_run(patch, model, &places[target.light], target) else { continue };
        covered += run[1..run.len().saturating_sub(1)].iter().filter(|&&n| counted(model, n as usize)).count();
    }
    (all > 0).then(|| covered as f64 / all as f64)
}

/// RMS distance, in spacings, from the region's nodes on the runs of `targets` to their OGH curves.
pub fn ogh_change(
    patch: &Patch,
    models: &[HighlightModel],
    targets: &[RunTarget],
    lights: &[LightArray],
) -> Option<f64> {
    let (mut sum, mut count) = (0.0, 0usize);
    let places: Vec<Vec<Option<(u32, u32)>>> = models.iter().map(node_places).collect();
    for target in targets {
        let (Some(model), Some(light)) = (models.get(target.light), lights.get(target.light)) else { continue };
        let Some(run) = match_run(patch, model, &places[target.light], target) else { continue };
        let curve = sample_curve(target);
        for &node in &run[1..run.len().saturating_sub(1)] {
            let d = distance_to_polyline(model.nodes[node as usize].position, &curve) / light.spacing();
            sum += d * d;
            count += 1;
        }
    }
    (count > 0).then(|| (sum / count as f64).sqrt())
}

/// Points along a target's OGH curve, dense enough for distances to it.
pub(super) fn sample_curve(target: &RunTarget) -> Vec<DVec3> {
    const SAMPLES: usize = 128;
    (0..=SAMPLES).map(|i| target.curve.point(i as f64 / SAMPLES as f64)).collect()
}

/// Distance from `p` to a polyline.
pub(super) fn distance_to_polyline(p: DVec3, line: &[DVec3]) -> f64 {
    line.windows(2)
        .map(|w| {
            let d = w[1] - w[0];
            let t =
                if d.length_squared() > 0.0 { ((p - w[0]).dot(d) / d.length_squared()).clamp(0.0, 1.0) } else { 0.0 };
            p.distance(w[0] + d * t)
        })
        .fold(f64::INFINITY, f64::min)
}
