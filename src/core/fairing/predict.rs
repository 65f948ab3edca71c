//! Predicted targets ([`TargetSource::Predicted`], beyond the paper): the highlight distance field of the
//! surface as it would be without the defect, predicted from the surface around the region.
//!
//! An OGH curve knows only the two ends of its line and their tangents: on the quality benchmark its
//! targets are 0.01–0.02 spacings off the true lines even on a clean surface, and a user's region usually
//! cuts through the tail of the defect, which bends the tangents further. The prediction is the
//! bi-Laplacian fill of the region grown by a few rings, so it rests on surface data past that tail and uses
//! the whole border in two dimensions. Its targets are 5–20 times closer to the true lines (BENCHMARKS.md).
//!
//! A fill is only as good as the surface is smooth at the scale of the region: across a strongly curved
//! ridge an isotropic fill rounds the design off. Where the part bends much more one way than the other
//! the fill's Laplacian is made soft across the bend ([`Anisotropy`], estimated from the surface around the
//! region), so that it interpolates along the ridge, where the surface is nearly straight. Where the fill
//! still cannot follow the shape (a small sphere, a coarse mesh) it bends away from the design, so the
//! prediction is made twice, from twice the margin as well, and the spread between the two says how far
//! it can be trusted.

use std::sync::atomic::AtomicBool;

use glam::DVec3;

use super::anisotropy::Anisotropy;
use super::bilaplacian::{self, Rows};
use super::energy::FieldTarget;
#[cfg(doc)]
use super::energy::TargetSource;
use super::fill_memo::FillMemo;
use super::patch::{Patch, PATCH_RINGS};
use super::region::{distance_to_outside, movable_off_features, rings_from, rings_from_blocked, Region};
use super::{region_side, FairingError};
use crate::core::highlight::HighlightField;
use crate::core::light::LightArray;
use crate::core::mesh::areas::barycentric_areas;
use crate::core::mesh::normals::vertex_normals_of;
use crate::core::mesh::surface::Surface;

/// Fewest rings the region is grown by for the prediction: the fill needs a few rings to leave the
/// defect's tail behind.
pub const MIN_GROW_RINGS: u32 = 4;

/// Most rings the region is grown by (each ring adds to the fill's size).
pub const MAX_GROW_RINGS: u32 = 16;

/// The margin is this fraction of the region's depth (its largest ring distance to the outside): a
/// defect's tail reaches past a region drawn around it in proportion to the region's size.
pub const GROW_FRACTION: f64 = 0.25;

/// The margin stays this many rings away from the mesh's border. A fill bends the surface next to a
/// border, whose vertices have only a one-sided neighbourhood; near a border the margin is given up rather
/// than the prediction (on the benchmark's defects near a corner the spread fell from 0.03–0.09 to 0.001).
pub const BORDER_RINGS: u32 = 3;

/// The predictions from the margin and from twice the margin were trusted where they agree to this RMS, in
/// spacings: the default's rule before [`TargetSource::Auto`] chose by validation, now only reported (with
/// [`Prediction::trusted`]) for an explicit [`TargetSource::Predicted`]. Calibrated on the quality
/// benchmark and on dents in cylinders and spheres (docs/experiments.md, "Trust").
pub const SPREAD_LIMIT: f64 = 0.05;

/// The predicted target field of each light array, with how far it can be trusted.
#[derive(Debug, Clone)]
pub struct Prediction {
    /// Field targets per light array, for the energy's field term.
    pub fields: Vec<FieldTarget>,
    /// Rings the region was grown by for the prediction.
    pub grow_rings: u32,
    /// The fills' Laplacian, from the surface around the region.
    pub anisotropy: Anisotropy,
    /// Area-weighted RMS difference, in spacings, between the predicted highlight distance and the one
    /// predicted from twice the margin, over the vertices whose distance the fairing can change.
    pub spread: f64,
}

impl Prediction {
    /// Whether the two predictions agree (see [`SPREAD_LIMIT`]).
    pub fn trusted(&self) -> bool {
        self.spread <= SPREAD_LIMIT
    }
}

/// The margin for a region whose deepest vertex is `depth` rings from the outside.
pub fn grow_rings_for(depth: u32) -> u32 {
    ((f64::from(depth) * GROW_FRACTION).round() as u32).clamp(MIN_GROW_RINGS, MAX_GROW_RINGS)
}

/// Predicts the target field of the light arrays with runs through the region (`with_runs[k]`) for the
/// fairing `patch` around `region` of `surface`; arrays without runs get no field, as they get no term
/// from the OGH curves either.
///
/// `Ok(None)` where there is no usable prediction: the grown region has no movable vertex or is otherwise
/// unusable (it reached non-manifold edges, for example), its fill failed, no array has runs, or the
/// highlight distance is undefined or changes side somewhere in the region for an array that has runs.
pub fn predict_targets(
    surface: &Surface,
    region: &Region,
    patch: &Patch,
    lights: &[LightArray],
    with_runs: &[bool],
    memo: &FillMemo,
    cancel: &AtomicBool,
) -> Result<Option<Prediction>, FairingError> {
    let depth = distance_to_outside(&patch.region, patch.surface.topology());
    let deepest = depth.iter().copied().filter(|&d| d != u32::MAX).max().unwrap_or(0);
    let grow_rings = grow_rings_for(deepest);
    if !with_runs.iter().any(|&r| r) {
        return Ok(None);
    }
    // One operator for both fills, from the surface around the region.
    let anisotropy = band_anisotropy(patch, deepest);
    // The two fills are independent: one per core.
    let (near, far) = rayon::join(
        || predicted_positions(surface, region, patch, grow_rings, anisotropy, memo, cancel),
        || predicted_positions(surface, region, patch, 2 * grow_rings, anisotropy, memo, cancel),
    );
    let (Some(near), Some(far)) = (near?, far?) else { return Ok(None) };
    if cancel.load(std::sync::atomic::Ordering::Relaxed) {
        return Err(FairingError::Cancelled);
    }
    // The vertices whose u the fairing can change: two or more edges inside (method.md §2).
    let vertices: Vec<u32> = (0..depth.len() as u32).filter(|&v| (2..u32::MAX).contains(&depth[v as usize])).collect();
    let triangles = patch.surface.mesh().triangles();
    let near_normals = vertex_normals_of(&near, triangles);
    let far_normals = vertex_normals_of(&far, triangles);
    // A fill also slides vertices along the surface, which moves the highlight distance along the lines
    // without changing the shape. Each prediction is read where the vertex would go moving along its
    // normal, as the fairing moves it, with the predicted normal there.
    let positions = patch.surface.mesh().positions();
    let normals = patch.surface.normals();
    let along_normal = |predicted: &[DVec3]| -> Vec<DVec3> {
        positions.iter().zip(normals).zip(predicted).map(|((&p, &n), &q)| p + n * (q - p).dot(n)).collect()
    };
    let (near, far) = (along_normal(&near), along_normal(&far));
    let areas = barycentric_areas(positions, triangles);
    let (mut sum_sq, mut weight) = (0.0, 0.0);
    let mut fields = Vec::with_capacity(lights.len());
    for (k, light) in lights.iter().enumerate() {
        if !with_runs.get(k).copied().unwrap_or(false) {
            continue;
        }
        let now = HighlightField::new(positions, normals, light);
        let near_field = HighlightField::new(&near, &near_normals, light);
        let far_field = HighlightField::new(&far, &far_normals, light);
        let side = region_side(&now.side, &depth);
        if side.is_none()
            || region_side(&near_field.side, &depth) != side
            || region_side(&far_field.side, &depth) != side
        {
            return Ok(None);
        }
        for &v in &vertices {
            let d = near_field.u[v as usize] - far_field.u[v as usize];
            sum_sq += areas[v as usize] * d * d;
            weight += areas[v as usize];
        }
        let target = vertices.iter().map(|&v| near_field.u[v as usize]).collect();
        fields.push(FieldTarget { light: k, vertices: vertices.clone(), target });
    }
    if fields.is_empty() || weight <= 0.0 {
        return Ok(None);
    }
    let spread = (sum_sq / weight).sqrt();
    if !spread.is_finite() {
        return Ok(None);
    }
    Ok(Some(Prediction { fields, grow_rings, anisotropy, spread }))
}

/// The fill's stiffness tensor for the region of `patch` whose deepest vertex is `depth` rings from the
/// outside, estimated from the patch's rings around the region ([`PATCH_RINGS`] of them), where the
/// surface is the design's but for the defect's faint tail. (Bands reaching out to the far fill's data,
/// twice the margin, gave the same results on the benchmark to ±0.0001 s, at the cost of a search over the
/// whole mesh.)
pub fn band_anisotropy(patch: &Patch, depth: u32) -> Anisotropy {
    let positions = patch.surface.mesh().positions();
    let normals = patch.surface.normals();
    let (p, n): (Vec<DVec3>, Vec<DVec3>) =
        (0..positions.len()).filter(|&v| patch.rings_out[v] >= 1).map(|v| (positions[v], normals[v])).unzip();
    Anisotropy::estimate(&p, &n, f64::from(depth.max(1)) * patch.surface.mean_edge_length())
}

/// The highlight field of the predicted surface `predicted` (positions of `patch`'s vertices) read where
/// each vertex would go moving along its normal, as the fairing moves it, with the predicted normal there:
/// a fill also slides vertices along the surface, which moves the highlight distance along the lines
/// without changing the shape.
pub fn read_predicted_field(patch: &Patch, predicted: &[DVec3], light: &LightArray) -> HighlightField {
    let positions = patch.surface.mesh().positions();
    let normals = patch.surface.normals();
    let predicted_normals = vertex_normals_of(predicted, patch.surface.mesh().triangles());
    let along: Vec<DVec3> =
        positions.iter().zip(normals).zip(predicted).map(|((&p, &n), &q)| p + n * (q - p).dot(n)).collect();
    HighlightField::new(&along, &predicted_normals, light)
}

/// The field targets of one fill (margin `grow_rings`, Laplacian `anisotropy`) for the arrays with runs
/// through the region: the predicted u at the region's vertices two or more edges inside, wherever the
/// predicted and the present normals face the same side of the light plane (elsewhere, near a silhouette,
/// there is no target; the rest of the region keeps its), with the fill's positions of `patch`'s vertices.
/// `Ok(None)` where the fill cannot be made or no vertex gets a target.
#[allow(clippy::too_many_arguments)]
pub fn fill_targets(
    surface: &Surface,
    region: &Region,
    patch: &Patch,
    lights: &[LightArray],
    with_runs: &[bool],
    grow_rings: u32,
    anisotropy: Anisotropy,
    memo: &FillMemo,
    cancel: &AtomicBool,
) -> Result<Option<(Vec<FieldTarget>, Vec<DVec3>)>, FairingError> {
    let Some(predicted) = predicted_positions(surface, region, patch, grow_rings, anisotropy, memo, cancel)? else {
        return Ok(None);
    };
    let fields = fields_of_predicted(patch, lights, with_runs, &predicted);
    Ok((!fields.is_empty()).then_some((fields, predicted)))
}

/// The field targets of [`fill_targets`] from a fill already made (`predicted`, the patch's positions on
/// it): the predicted highlight distance at the region's movable vertices where it keeps their side of the
/// light plane, for each array in `with_runs`; arrays with no such vertex get none.
pub fn fields_of_predicted(
    patch: &Patch,
    lights: &[LightArray],
    with_runs: &[bool],
    predicted: &[DVec3],
) -> Vec<FieldTarget> {
    let depth = distance_to_outside(&patch.region, patch.surface.topology());
    let positions = patch.surface.mesh().positions();
    let normals = patch.surface.normals();
    let mut fields = Vec::new();
    for (k, light) in lights.iter().enumerate() {
        if !with_runs.get(k).copied().unwrap_or(false) {
            continue;
        }
        let now = HighlightField::new(positions, normals, light);
        let field = read_predicted_field(patch, predicted, light);
        let vertices: Vec<u32> = (0..depth.len() as u32)
            .filter(|&v| {
                let v = v as usize;
                (2..u32::MAX).contains(&depth[v]) && now.side[v] != 0 && field.side[v] == now.side[v]
            })
            .collect();
        if vertices.is_empty() {
            continue;
        }
        let target = vertices.iter().map(|&v| field.u[v as usize]).collect();
        fields.push(FieldTarget { light: k, vertices, target });
    }
    fields
}

/// The positions of the vertices of `patch` (the fairing's patch around `region`) on the predicted
/// surface: the bi-Laplacian fill, with the Laplacian of `anisotropy`, of the region grown by `grow_rings`
/// (but not closer than [`BORDER_RINGS`] to the mesh's border), with the Laplacians of interior vertices
/// only ([`Rows::Interior`]); every vertex outside that as it is. Like any fill of this crate it keeps the
/// grown region's outer two rings fixed ([`movable_vertices`]), so the data it rests on lie
/// `grow_rings − 2` to `grow_rings` rings past the region. `Ok(None)` where the grown region cannot be
/// filled. A fill `memo` already holds is not made again.
pub fn predicted_positions(
    surface: &Surface,
    region: &Region,
    patch: &Patch,
    grow_rings: u32,
    anisotropy: Anisotropy,
    memo: &FillMemo,
    cancel: &AtomicBool,
) -> Result<Option<Vec<DVec3>>, FairingError> {
    let topology = surface.topology();
    let mesh = surface.mesh();
    // The margin does not grow across a design crease, and crease vertices do not move.
    let sharp = crate::core::features::design_creases_of(surface, region);
    let ring_of = rings_from_blocked(topology, region.vertices(), grow_rings, &sharp);
    // The margin stays off the mesh's border (the region itself may reach it).
    let border: Vec<u32> = (0..mesh.vertex_count() as u32)
        .filter(|&v| ring_of[v as usize] <= grow_rings && topology.is_boundary_vertex(v as usize))
        .collect();
    let from_border = rings_from(topology, border, BORDER_RINGS);
    let grown_vertices: Vec<u32> = (0..ring_of.len() as u32)
        .filter(|&v| {
            let ring = ring_of[v as usize];
            ring == 0 || (ring <= grow_rings && from_border[v as usize] >= BORDER_RINGS)
        })
        .collect();
    let usable = |e: FairingError| match e {
        FairingError::Cancelled => Err(FairingError::Cancelled),
        _ => Ok(None),
    };
    let grown = match Region::from_vertices(mesh.vertex_count(), &grown_vertices) {
        Ok(r) => r,
        Err(e) => return usable(e.into()),
    };
    let movable = match movable_off_features(&grown, topology, &sharp) {
        Ok(m) => m,
        Err(e) => return usable(e.into()),
    };
    let made =
        memo.grown(grown_vertices, movable.clone(), || Patch::new(mesh, topology, &grown, &movable, PATCH_RINGS).ok());
    let Some(wide) = &made.patch else { return Ok(None) };
    let filled = made.fill(anisotropy, || {
        let p = wide.surface.mesh().positions();
        let n = wide.movable.len();
        match bilaplacian::fill(wide, p, &wide.variable, n, Rows::Interior, anisotropy, &made.analysis, cancel) {
            Ok(f) if f.iter().all(|p| p.is_finite()) => Ok(Some(f)),
            Ok(_) => Ok(None),
            Err(e) => usable(e),
        }
    })?;
    let Some(filled) = filled else { return Ok(None) };
    let mut predicted = patch.surface.mesh().positions().to_vec();
    for &v in &wide.movable {
        if let Some(l) = patch.local(wide.global_of_local[v as usize]) {
            predicted[l as usize] = filled[v as usize];
        }
    }
    Ok(Some(predicted))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::fairing::region::movable_vertices;
    use crate::core::testing::shapes;

    fn plane(x: f64, y: f64) -> f64 {
        0.2 * x - 0.1 * y
    }

    /// A bump on a plane, compactly supported within radius √0.1 ≈ 0.32 of the origin.
    fn bumped(n: usize) -> Surface {
        let mesh = shapes::height_field(n, n, (-1.0, 1.0), (-1.0, 1.0), 0.3, 3, |x, y| {
            plane(x, y) + 0.05 * (1.0 - (x * x + y * y) / 0.1).max(0.0).powi(3)
        })
        .expect("mesh");
        Surface::new(mesh)
    }

    fn patch_of(surface: &Surface, region: &Region) -> Patch {
        let movable = movable_vertices(region, surface.topology()).expect("movable");
        Patch::new(surface.mesh(), surface.topology(), region, &movable, PATCH_RINGS).expect("patch")
    }

    #[test]
    fn the_margin_grows_with_the_region_within_bounds() {
        assert_eq!(grow_rings_for(0), MIN_GROW_RINGS);
        assert_eq!(grow_rings_for(15), MIN_GROW_RINGS);
        assert_eq!(grow_rings_for(40), 10);
        assert_eq!(grow_rings_for(1000), MAX_GROW_RINGS);
    }

    /// The region (radius 0.25) cuts through the bump (radius 0.32), so its own border carries the bump's
    /// tail; the margin reaches past it, and the prediction is the plane exactly (a plane is bi-harmonic,
    /// and the fill is linear in the fixed data).
    #[test]
    fn a_defect_reaching_past_the_region_is_predicted_away() {
        let surface = bumped(41);
        let region = Region::from_sphere(surface.mesh().positions(), DVec3::ZERO, 0.25).expect("region");
        let patch = patch_of(&surface, &region);
        let cancel = AtomicBool::new(false);
        let predicted =
            predicted_positions(&surface, &region, &patch, 4, Anisotropy::ISOTROPIC, &FillMemo::default(), &cancel)
                .expect("fill")
                .expect("usable");
        let input = patch.surface.mesh().positions();
        let mut moved = 0;
        for (v, (p, q)) in input.iter().zip(&predicted).enumerate() {
            if p != q {
                assert!((q.z - plane(q.x, q.y)).abs() < 1e-9, "vertex {v}: {q} is off the plane");
                moved += 1;
            }
        }
        // Every vertex the bump lifts off the plane moved.
        for (p, q) in input.iter().zip(&predicted) {
            if (p.z - plane(p.x, p.y)).abs() > 1e-12 {
                assert_ne!(p, q, "{p} kept its bump");
            }
        }
        assert!(moved > patch.movable.len());
        let light =
            LightArray::new(DVec3::new(0.0, 0.0, 1.0), DVec3::Z, DVec3::new(1.0, 0.3, 0.0), 0.04, None).expect("light");
        let prediction = predict_targets(&surface, &region, &patch, &[light], &[true], &FillMemo::default(), &cancel)
            .expect("predict")
            .expect("some");
        assert!(prediction.trusted(), "spread {}", prediction.spread);
        assert_eq!(prediction.fields.len(), 1);
        assert!(!prediction.fields[0].vertices.is_empty());
        // An array without runs through the region gets no field and does not stop the prediction.
        let both =
            predict_targets(&surface, &region, &patch, &[light, light], &[false, true], &FillMemo::default(), &cancel)
                .expect("predict")
                .expect("some");
        assert_eq!(both.fields.len(), 1);
        assert_eq!(both.fields[0].light, 1);
        assert!(predict_targets(&surface, &region, &patch, &[light], &[false], &FillMemo::default(), &cancel)
            .expect("predict")
            .is_none());
    }

    /// Next to the mesh's border the margin is given up: vertices within [`BORDER_RINGS`] of it keep their
    /// positions unless they are in the region.
    #[test]
    fn the_margin_stays_off_the_mesh_border() {
        let surface = bumped(41);
        let p = surface.mesh().positions();
        let region = Region::from_sphere(p, DVec3::new(0.62, 0.0, plane(0.62, 0.0)), 0.25).expect("region");
        let patch = patch_of(&surface, &region);
        let cancel = AtomicBool::new(false);
        let predicted =
            predicted_positions(&surface, &region, &patch, 8, Anisotropy::ISOTROPIC, &FillMemo::default(), &cancel)
                .expect("fill")
                .expect("usable");
        let topology = surface.topology();
        let border: Vec<u32> = (0..p.len() as u32).filter(|&v| topology.is_boundary_vertex(v as usize)).collect();
        let from_border = rings_from(topology, border, BORDER_RINGS);
        let mut near_border = 0;
        for (l, &g) in patch.global_of_local.iter().enumerate() {
            if from_border[g as usize] < BORDER_RINGS && !region.contains(g) {
                assert_eq!(predicted[l], p[g as usize], "vertex {g} next to the border moved");
                near_border += 1;
            }
        }
        assert!(near_border > 10, "the margin should reach the border here");
    }
}
