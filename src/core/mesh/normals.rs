//! Area-weighted vertex normals and triangle normals.

use glam::DVec3;

use super::Mesh;

/// Un-normalized triangle normal `(b - a) × (c - a)`: its length is twice the area, so summing these weights
/// each triangle by its area.
pub fn triangle_cross(a: DVec3, b: DVec3, c: DVec3) -> DVec3 {
    (b - a).cross(c - a)
}

/// Unit vertex normals: the normalized sum of the adjacent triangles' unit normals weighted by their areas
/// (method.md §1). A vertex with no adjacent triangle of non-zero area, or whose sum cancels, gets the zero
/// vector: callers treat it as "normal undefined" instead of propagating NaN.
pub fn vertex_normals(mesh: &Mesh) -> Vec<DVec3> {
    vertex_normals_of(mesh.positions(), mesh.triangles())
}

/// [`vertex_normals`] for positions that differ from a mesh's own (fairing evaluates trial positions).
pub fn vertex_normals_of(positions: &[DVec3], triangles: &[[u32; 3]]) -> Vec<DVec3> {
    let mut sums = vec![DVec3::ZERO; positions.len()];
    for &[a, b, c] in triangles {
        let n = triangle_cross(positions[a as usize], positions[b as usize], positions[c as usize]);
        sums[a as usize] += n;
        sums[b as usize] += n;
        sums[c as usize] += n;
    }
    for n in &mut sums {
        *n = normalize_or_zero(*n);
    }
    sums
}

/// Unit vector along `v`, or zero when `v` is too short (or non-finite) to have a direction.
pub fn normalize_or_zero(v: DVec3) -> DVec3 {
    let len = v.length();
    if len > f64::MIN_POSITIVE && len.is_finite() {
        v / len
    } else {
        DVec3::ZERO
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn degenerate_and_isolated_vertices_get_zero_not_nan() {
        let p = vec![DVec3::ZERO, DVec3::X, DVec3::new(2.0, 0.0, 0.0), DVec3::new(5.0, 5.0, 5.0)];
        let mesh = Mesh::new(p, vec![[0, 1, 2]]).expect("mesh");
        let n = vertex_normals(&mesh);
        assert!(n.iter().all(|n| *n == DVec3::ZERO));
    }

    #[test]
    fn area_weighting() {
        // Two triangles sharing vertex 0: a big one in the xy plane and a small one in the xz plane.
        let p = vec![DVec3::ZERO, DVec3::new(2.0, 0.0, 0.0), DVec3::new(0.0, 2.0, 0.0), DVec3::new(0.0, 0.0, -1.0)];
        let mesh = Mesh::new(p, vec![[0, 1, 2], [0, 3, 1]]).expect("mesh");
        let n = vertex_normals(&mesh)[0];
        // Big triangle cross = (0,0,4), small = (0,-1*... ) computed directly:
        let expect =
            (DVec3::new(0.0, 0.0, 4.0) + (DVec3::new(0.0, 0.0, -1.0)).cross(DVec3::new(2.0, 0.0, 0.0))).normalize();
        assert!((n - expect).length() < 1e-15);
    }
}
