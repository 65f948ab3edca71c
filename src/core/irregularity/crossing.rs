//! A second look across the lines for "Suggest region": the crossed light arrays.
//!
//! A scratch or a long dent that runs along the user's highlight lines hardly bends them: the lines only
//! shift sideways, and the score (the variation of their curvature) sees the defect only where it ends or
//! turns. The same defect bends the lines of an array turned by 90°. "Suggest region" therefore also scores
//! the crossing arrays and takes in their spots that touch the chosen one, so the region covers the whole
//! defect. The crossing arrays do not add spots of their own to the list or the heat map: across a strongly
//! curved design (a fender's crown) they score what the user's lines, set up for that surface, do not.

use super::score::score_lines_with;
use super::spot::{find_spots, touching, Spot};
use crate::core::highlight::HighlightModel;
use crate::core::light::LightArray;
use crate::core::mesh::surface::Surface;

/// Most crossing spots looked at, per crossing array that gives lines (one budget for all, worst first).
const MAX_CROSSING_SPOTS: usize = 64;

/// The light array turned by 90° about its plane normal: its sources run along the original's
/// [`LightArray::across`]. A bounded array keeps its number of sources and its centre (the middle source's
/// point level with the origin), so the turned one spans as wide a band through the same centre; an
/// unbounded one keeps its origin.
pub fn crossing_array(light: &LightArray) -> LightArray {
    let (z, h, s) = (light.plane_normal(), light.direction(), light.spacing());
    let turned = light.across();
    let origin = match light.count() {
        Some(n) => {
            let half = s * (f64::from(n) - 1.0) / 2.0;
            let centre = light.origin() + turned * half;
            // The turned array's sources step along turned × Z = −H: start half a band along +H.
            centre + h * half
        }
        None => light.origin(),
    };
    // Same plane, a unit direction inside it, the same spacing and count: `new` accepts what `light` did.
    // The grazing cut-off is the user's, so that the crossing lines end where the user's do.
    LightArray::new(origin, z, turned, s, light.count()).map_or(*light, |l| l.with_grazing_of(light))
}

/// `group` (one spot and those touching it, see [`touching`]) plus the spots that the arrays crossing
/// `lights` see at `threshold` or above and that touch the group, directly or through each other. Their
/// lines are scored away from the features in `near_feature` ([`super::feature_mask`]), as the user's.
///
/// Crossing arrays that give no lines on this surface (parallel to it, or out of reach) add nothing.
/// Added spots carry, as their `light`, `lights.len()` plus the index of their crossing array among those
/// that gave lines.
pub fn widen_with_crossing_arrays(
    surface: &Surface,
    lights: &[LightArray],
    group: Vec<Spot>,
    threshold: f64,
    near_feature: &[bool],
) -> Vec<Spot> {
    if group.is_empty() {
        return group;
    }
    let mesh = surface.mesh();
    let mut crossing: Vec<(HighlightModel, super::LineScores)> = Vec::new();
    for light in lights {
        let Ok(model) = surface.highlight_lines(&crossing_array(light)) else { continue };
        let scores = score_lines_with(mesh.positions(), surface.topology(), surface.normals(), &model, near_feature);
        crossing.push((model, scores));
    }
    let pairs: Vec<_> = crossing.iter().map(|(m, s)| (m, s)).collect();
    let mut found = find_spots(surface.topology(), &pairs, threshold, MAX_CROSSING_SPOTS * pairs.len().max(1));
    for spot in &mut found {
        spot.light += lights.len();
    }
    let mut all = group;
    all.extend(found);
    // Everything reachable from the chosen spot (the group's own spots already touch each other), in the
    // order of `all`: the group first, then the crossing spots it reached.
    touching(&all, 0, mesh.positions())
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec3;

    #[test]
    fn the_crossing_array_is_turned_by_a_right_angle_over_the_same_square() {
        // Sources along x, stepping along H × Z = −y from y = 1 to y = −1.
        let light = LightArray::new(DVec3::new(-2.0, 1.0, 3.0), DVec3::Z, DVec3::X, 0.1, Some(21)).expect("light");
        let turned = crossing_array(&light);
        assert!(turned.direction().dot(light.direction()).abs() < 1e-15);
        assert_eq!(turned.plane_normal(), light.plane_normal());
        assert_eq!((turned.spacing(), turned.count()), (light.spacing(), light.count()));
        // Both middle sources run through the centre (−2, 0, 3): the arrays cross there.
        let off_line = |p: DVec3, l: &LightArray, m: i64| {
            let r = p - l.source_point(m);
            (r - l.direction() * r.dot(l.direction())).length()
        };
        let centre = DVec3::new(-2.0, 0.0, 3.0);
        assert!(off_line(centre, &light, 10) < 1e-12);
        assert!(off_line(centre, &turned, 10) < 1e-12);
        // The turned band is as wide: its end sources pass one unit either side of the centre, along x.
        let ends = [turned.source_point(0), turned.source_point(20)].map(|p| (p - centre).dot(DVec3::X));
        assert!((ends[0].abs() - 1.0).abs() < 1e-12 && (ends[0] + ends[1]).abs() < 1e-12, "{ends:?}");
        // Unbounded arrays keep their origin.
        let free = LightArray::new(DVec3::ONE, DVec3::Y, DVec3::Z, 0.5, None).expect("light");
        assert_eq!(crossing_array(&free).origin(), free.origin());
        assert!(crossing_array(&free).direction().dot(free.direction()).abs() < 1e-15);
    }
}
