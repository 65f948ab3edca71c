//! The triangle mesh every part of Sheen works on.

use glam::DVec3;

/// Why a set of positions and triangles is not a usable mesh.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MeshError {
    /// The mesh has no triangles at all, so there is no surface to inspect.
    #[error("the mesh has no triangles")]
    NoTriangles,
    /// A coordinate is NaN or infinite; every later computation would be poisoned by it.
    #[error("vertex {vertex} has a non-finite coordinate ({x}, {y}, {z})")]
    NonFinite {
        /// Index of the offending vertex in the mesh.
        vertex: usize,
        /// Its x coordinate.
        x: f64,
        /// Its y coordinate.
        y: f64,
        /// Its z coordinate.
        z: f64,
    },
    /// A triangle refers to a vertex that does not exist.
    #[error("triangle {triangle} refers to vertex {index}, but there are only {vertex_count} vertices")]
    IndexOutOfRange {
        /// Index of the offending triangle.
        triangle: usize,
        /// The out-of-range vertex index.
        index: u32,
        /// Number of vertices in the mesh.
        vertex_count: usize,
    },
    /// A triangle uses the same vertex twice; it has no edges of its own and breaks the topology.
    #[error("triangle {triangle} uses vertex {index} more than once")]
    RepeatedVertex {
        /// Index of the offending triangle.
        triangle: usize,
        /// The repeated vertex.
        index: u32,
    },
    /// New positions were given for a different number of vertices than the mesh has.
    #[error("expected {expected} positions, got {got}")]
    PositionCount {
        /// The mesh's vertex count.
        expected: usize,
        /// The number of positions supplied.
        got: usize,
    },
    /// More vertices than a `u32` index can address.
    #[error("the mesh has {0} vertices, more than Sheen's 32-bit indices can address")]
    TooManyVertices(usize),
}

/// A triangle mesh: vertex positions in f64 and triangles as vertex index triples.
///
/// Positions are f64 because fairing moves vertices by tiny amounts that f32 would round away on models
/// measured in millimetres. A `Mesh` is always valid (finite coordinates, in-range indices, no triangle with a
/// repeated vertex, at least one triangle): the constructor checks, so nothing downstream has to.
///
/// Clones share the triangle list (it never changes once built): the CLI and the app keep the loaded mesh
/// beside the one being faired, and on a large model a second triangle list is 12 bytes per triangle.
#[derive(Debug, Clone, PartialEq)]
pub struct Mesh {
    positions: Vec<DVec3>,
    triangles: std::sync::Arc<Vec<[u32; 3]>>,
}

impl Mesh {
    /// Builds a mesh, checking that it is valid (see [`MeshError`]).
    pub fn new(positions: Vec<DVec3>, triangles: Vec<[u32; 3]>) -> Result<Self, MeshError> {
        if positions.len() > u32::MAX as usize {
            return Err(MeshError::TooManyVertices(positions.len()));
        }
        if triangles.is_empty() {
            return Err(MeshError::NoTriangles);
        }
        if let Some((vertex, p)) = positions.iter().enumerate().find(|(_, p)| !p.is_finite()) {
            return Err(MeshError::NonFinite { vertex, x: p.x, y: p.y, z: p.z });
        }
        let vertex_count = positions.len();
        for (triangle, tri) in triangles.iter().enumerate() {
            for &index in tri {
                if index as usize >= vertex_count {
                    return Err(MeshError::IndexOutOfRange { triangle, index, vertex_count });
                }
            }
            if tri[0] == tri[1] || tri[0] == tri[2] {
                return Err(MeshError::RepeatedVertex { triangle, index: tri[0] });
            }
            if tri[1] == tri[2] {
                return Err(MeshError::RepeatedVertex { triangle, index: tri[1] });
            }
        }
        Ok(Self { positions, triangles: std::sync::Arc::new(triangles) })
    }

    /// Vertex positions, in the model's world space.
    pub fn positions(&self) -> &[DVec3] {
        &self.positions
    }

    /// Triangles as indices into [`Mesh::positions`], counter-clockwise seen from the front.
    pub fn triangles(&self) -> &[[u32; 3]] {
        &self.triangles
    }

    /// Number of vertices (isolated ones included).
    pub fn vertex_count(&self) -> usize {
        self.positions.len()
    }

    /// Number of triangles.
    pub fn triangle_count(&self) -> usize {
        self.triangles.len()
    }

    /// Replaces the positions, keeping the triangles; used by fairing, which only moves vertices.
    ///
    /// Fails when the count differs or a coordinate is not finite, leaving the mesh unchanged.
    pub fn set_positions(&mut self, positions: Vec<DVec3>) -> Result<(), MeshError> {
        if positions.len() != self.positions.len() {
            return Err(MeshError::PositionCount { expected: self.positions.len(), got: positions.len() });
        }
        if let Some((vertex, p)) = positions.iter().enumerate().find(|(_, p)| !p.is_finite()) {
            return Err(MeshError::NonFinite { vertex, x: p.x, y: p.y, z: p.z });
        }
        self.positions = positions;
        Ok(())
    }

    /// The three corner positions of triangle `t`.
    pub fn corners(&self, t: usize) -> [DVec3; 3] {
        let [a, b, c] = self.triangles[t];
        [self.positions[a as usize], self.positions[b as usize], self.positions[c as usize]]
    }

    /// Axis-aligned bounding box `(min, max)` of all vertices.
    pub fn bounding_box(&self) -> (DVec3, DVec3) {
        let mut lo = DVec3::splat(f64::INFINITY);
        let mut hi = DVec3::splat(f64::NEG_INFINITY);
        for p in &self.positions {
            lo = lo.min(*p);
            hi = hi.max(*p);
        }
        (lo, hi)
    }
}

/// The distance between two points, without the overflow or underflow of squaring (a model at 1e160 or at
/// 1e-200 has representable edge lengths whose squares are not): the difference is scaled by its largest
/// component first where the plain formula would leave the range.
pub fn robust_distance(a: DVec3, b: DVec3) -> f64 {
    let d = b - a;
    let l2 = d.length_squared();
    if l2 > 1e-280 && l2 < 1e280 {
        return l2.sqrt();
    }
    if !d.is_finite() {
        // The difference itself overflowed: halve first (the result may still be +inf, correctly).
        let h = b * 0.5 - a * 0.5;
        let m = h.abs().max_element();
        return if m == 0.0 { 0.0 } else { 2.0 * m * (h / m).length() };
    }
    let m = d.abs().max_element();
    if m == 0.0 {
        0.0
    } else {
        m * (d / m).length()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rejects_invalid_meshes() {
        let p = vec![DVec3::ZERO, DVec3::X, DVec3::Y];
        assert_eq!(Mesh::new(p.clone(), vec![]), Err(MeshError::NoTriangles));
        assert!(matches!(Mesh::new(p.clone(), vec![[0, 1, 3]]), Err(MeshError::IndexOutOfRange { .. })));
        assert!(matches!(Mesh::new(p.clone(), vec![[0, 1, 1]]), Err(MeshError::RepeatedVertex { .. })));
        let mut bad = p.clone();
        bad[1].y = f64::NAN;
        assert!(matches!(Mesh::new(bad, vec![[0, 1, 2]]), Err(MeshError::NonFinite { vertex: 1, .. })));
        assert!(Mesh::new(p, vec![[0, 1, 2]]).is_ok());
    }

    /// `sheen info` printed `inf` for an edge near 1e160 and 0 near 1e-200.
    #[test]
    fn distances_at_extreme_scales_neither_overflow_nor_underflow() {
        let d = robust_distance(DVec3::splat(1e160), DVec3::new(1e160 + 3e157, 1e160 + 4e157, 1e160));
        assert!((d / 5e157 - 1.0).abs() < 1e-12, "{d}");
        let d = robust_distance(DVec3::ZERO, DVec3::new(3e-200, 4e-200, 0.0));
        assert!((d / 5e-200 - 1.0).abs() < 1e-12, "{d}");
        assert_eq!(robust_distance(DVec3::ONE, DVec3::ONE), 0.0);
        let far = robust_distance(DVec3::splat(-1.5e308), DVec3::splat(1.5e308));
        assert!(far.is_infinite(), "{far}");
        assert!((robust_distance(DVec3::ZERO, DVec3::new(0.0, 3.0, 4.0)) - 5.0).abs() < 1e-15);
    }
}
