//! The target lines of a field target ([`super::TargetSource::Field`], [`super::TargetSource::Predicted`]) as
//! curves, for the app to draw in blue and to measure the faired lines against.

use glam::DVec3;

use super::energy::FieldTarget;
use super::patch::Patch;
use crate::core::highlight::HighlightField;
use crate::core::light::LightArray;

/// Most levels one triangle may span to be contoured.
const MAX_LEVELS_PER_TRIANGLE: f64 = 64.0;

/// A piece of the target line of source `m` of array `light`: where the fairing wants the line to run.
#[derive(Debug, Clone, PartialEq)]
pub struct TargetCurve {
    /// Which light array.
    pub light: usize,
    /// The source index.
    pub m: i64,
    /// The points along it.
    pub points: Vec<DVec3>,
}

/// The level sets `ũ = m` of each field target over the region's triangles, on the patch's current
/// surface: the target u where the field sets one, the current u elsewhere, linear along the edges like the
/// highlight lines themselves. One two-point curve per triangle crossed.
pub fn field_contours(patch: &Patch, fields: &[FieldTarget], lights: &[LightArray]) -> Vec<TargetCurve> {
    let mesh = patch.surface.mesh();
    let p = mesh.positions();
    let mut curves = Vec::new();
    for field in fields {
        let Some(light) = lights.get(field.light) else { continue };
        let current = HighlightField::new(p, patch.surface.normals(), light);
        let mut u = current.u.clone();
        for (&v, &t) in field.vertices.iter().zip(&field.target) {
            u[v as usize] = t;
        }
        for tri in mesh.triangles() {
            if !tri.iter().all(|&v| patch.region.contains(v) && current.side[v as usize] != 0) {
                continue;
            }
            let values = tri.map(|v| u[v as usize]);
            let lo = values.iter().copied().fold(f64::INFINITY, f64::min);
            let hi = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            // A triangle spanning very many levels lies where the normal grazes the light plane: nothing
            // to draw there, and no bound on the work otherwise.
            if !(lo.is_finite() && hi.is_finite()) || hi - lo > MAX_LEVELS_PER_TRIANGLE {
                continue;
            }
            for m in lo.ceil() as i64..=hi.floor() as i64 {
                let level = m as f64;
                // An edge is crossed where its ends lie on different sides of the level (ties count as
                // above): exactly two edges of a crossed triangle are.
                let mut points = Vec::with_capacity(2);
                for k in 0..3 {
                    let (a, b) = (tri[k] as usize, tri[(k + 1) % 3] as usize);
                    if (u[a] >= level) != (u[b] >= level) {
                        let t = (level - u[a]) / (u[b] - u[a]);
                        points.push(p[a] + (p[b] - p[a]) * t);
                    }
                }
                if points.len() == 2 && points[0] != points[1] {
                    curves.push(TargetCurve { light: field.light, m, points });
                }
            }
        }
    }
    curves
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::fairing::patch::PATCH_RINGS;
    use crate::core::fairing::region::{movable_vertices, Region};
    use crate::core::mesh::surface::Surface;
    use crate::core::testing::shapes;

    /// With the target set to the current u plus one, listed in reverse vertex order (so that a mix-up of
    /// list positions and vertices shows), the contour of level m is the highlight line of index m − 1.
    #[test]
    fn contours_of_a_shifted_field_lie_on_the_neighbouring_highlight_lines() {
        let mesh = shapes::height_field(31, 31, (-1.0, 1.0), (-1.0, 1.0), 0.3, 2, |x, y| 0.1 * x * x + 0.05 * y)
            .expect("mesh");
        let surface = Surface::new(mesh);
        let region = Region::from_sphere(surface.mesh().positions(), DVec3::ZERO, 0.5).expect("region");
        let movable = movable_vertices(&region, surface.topology()).expect("movable");
        let patch = Patch::new(surface.mesh(), surface.topology(), &region, &movable, PATCH_RINGS).expect("patch");
        let light =
            LightArray::new(DVec3::new(0.0, 0.0, 1.0), DVec3::Z, DVec3::new(1.0, 0.3, 0.0), 0.05, None).expect("light");
        let model = patch.surface.highlight_lines(&light).expect("lines");
        let vertices: Vec<u32> = (0..patch.surface.mesh().vertex_count() as u32).rev().collect();
        let target = vertices.iter().map(|&v| model.field.u[v as usize] + 1.0).collect();
        let fields = [FieldTarget { light: 0, vertices, target }];
        let curves = field_contours(&patch, &fields, &[light]);
        assert!(curves.len() > 50);
        for c in &curves {
            for &q in &c.points {
                // Each contour point is a node of the line one index below.
                let nearest = model
                    .nodes
                    .iter()
                    .filter(|n| n.m == c.m - 1)
                    .map(|n| n.position.distance(q))
                    .fold(f64::INFINITY, f64::min);
                assert!(nearest < 1e-9, "line {}: {q} is {nearest} from its nodes", c.m);
            }
        }
    }
}
