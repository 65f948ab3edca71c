//! The baseline: bi-Laplacian fairing of the movable vertices, `Δ²p = 0` with the cotangent Laplacian
//! normalized by mixed Voronoi areas (CGAL's `Polygon_mesh_processing::fair` with its default
//! `Cotangent_weight_with_voronoi_area_fairing`), everything else fixed.

use std::sync::atomic::AtomicBool;

use glam::DVec3;

use super::anisotropy::Anisotropy;
use super::patch::Patch;
use super::FairingError;
use crate::core::mesh::areas::mixed_areas;
use crate::core::qp::{
    solve_positive_definite_shared, BoxQp, BoxQpSolver, QpError, QpOptions, SharedAnalysis, SparseSymmetric,
};

/// Solves for the movable vertices' positions; returns all patch positions.
///
/// With `L_i p = (1/(2A_i)) Σ_j w_ij (p_j − p_i)`, the area-weighted least-squares problem
/// `min Σ_i A_i |L_i p|²` over the movable positions has the normal equations `(Lᵀ A L p)_k = (A L² p)_k = 0`
/// (A·L is symmetric), i.e. exactly `(Δ²p)_k = 0` at every movable vertex: a symmetric positive definite
/// system solved by sparse Cholesky, once per coordinate with one factorization.
pub fn solve(patch: &Patch, cancel: &AtomicBool) -> Result<Vec<DVec3>, FairingError> {
    let p = patch.surface.mesh().positions();
    let analysis = SharedAnalysis::default();
    fill(patch, p, &patch.variable, patch.movable.len(), Rows::All, Anisotropy::ISOTROPIC, &analysis, cancel)
}

/// Which vertices' Laplacians the fill's energy sums.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Rows {
    /// Every vertex whose Laplacian involves a variable (CGAL's choice, the baseline's).
    All,
    /// The same without mesh-boundary vertices: their one-sided Laplacian is not a curvature, and driving
    /// it to zero bends a smooth surface where a region reaches the mesh's border.
    Interior,
}

/// Bi-harmonic fill of a vector field `values` (per patch vertex): the vertices with a `variable` index
/// (`0..n`) get the values minimizing `Σ_i A_i |L_i f|²` (`Δ²f = 0` there), the others keep theirs. The
/// operator is built on the patch's current geometry, with the Laplacian `L = div(D ∇)` of `anisotropy`
/// (the cotangent Laplacian where it is isotropic; the energy stays a sum of squares, so the system stays
/// positive definite either way). The system's symbolic analysis goes through `analysis`, which keeps it
/// for the next fill of the same pattern.
#[allow(clippy::too_many_arguments)]
pub fn fill(
    patch: &Patch,
    values: &[DVec3],
    variable: &[u32],
    n: usize,
    rows: Rows,
    anisotropy: Anisotropy,
    analysis: &SharedAnalysis,
    cancel: &AtomicBool,
) -> Result<Vec<DVec3>, FairingError> {
    if cancel.load(std::sync::atomic::Ordering::Relaxed) {
        return Err(FairingError::Cancelled);
    }
    let mesh = patch.surface.mesh();
    let topo = patch.surface.topology();
    let geometry = mesh.positions();
    let weights = anisotropy.edge_weights(geometry, mesh.triangles(), topo);
    let areas = mixed_areas(geometry, mesh.triangles());
    fill_with(patch, values, variable, n, rows, &weights, &areas, analysis, cancel)
}

/// The baseline's fill on a folded patch: the cotangent weights of folded triangles are meaningless (they
/// turn negative and pull the fold in), so every weight is kept non-negative and every area positive, as
/// CGAL's "secure" cotangent weights do. The result has no fold; it starts the highlight iterations.
pub fn solve_unfolding(patch: &Patch, cancel: &AtomicBool) -> Result<Vec<DVec3>, FairingError> {
    let mesh = patch.surface.mesh();
    let topo = patch.surface.topology();
    let geometry = mesh.positions();
    let weights: Vec<f64> = Anisotropy::ISOTROPIC
        .edge_weights(geometry, mesh.triangles(), topo)
        .into_iter()
        .map(|w| if w.is_finite() { w.max(0.0) } else { 0.0 } + 1e-3)
        .collect();
    let mut areas = mixed_areas(geometry, mesh.triangles());
    let mean = areas.iter().map(|a| a.abs()).sum::<f64>() / areas.len().max(1) as f64;
    for a in &mut areas {
        *a = a.abs().max(1e-3 * mean);
    }
    let p = mesh.positions();
    let analysis = SharedAnalysis::default();
    fill_with(patch, p, &patch.variable, patch.movable.len(), Rows::All, &weights, &areas, &analysis, cancel)
}

/// [`fill`] with the operator's edge weights and vertex areas given.
#[allow(clippy::too_many_arguments)]
fn fill_with(
    patch: &Patch,
    values: &[DVec3],
    variable: &[u32],
    n: usize,
    rows: Rows,
    weights: &[f64],
    areas: &[f64],
    analysis: &SharedAnalysis,
    cancel: &AtomicBool,
) -> Result<Vec<DVec3>, FairingError> {
    let mesh = patch.surface.mesh();
    let topo = patch.surface.topology();
    let p = values;
    let mut triplets: Vec<(u32, u32, f64)> = Vec::new();
    let mut c = [vec![0.0; n], vec![0.0; n], vec![0.0; n]];
    // Rows i: every vertex whose Laplacian involves a movable vertex (the movable ones and their neighbours).
    let mut involved = vec![false; mesh.vertex_count()];
    for v in (0..mesh.vertex_count()).filter(|&v| variable[v] != u32::MAX) {
        involved[v] = true;
        for &w in topo.neighbors(v) {
            involved[w as usize] = true;
        }
    }
    let mut coeffs: Vec<(u32, f64)> = Vec::new();
    // A fixed vertex on a design crease: its one-sided Laplacian is no curvature, and its row would couple
    // the two sides of the crease.
    let sharp = crate::core::features::design_creases_of(&patch.surface, &patch.region);
    for i in 0..mesh.vertex_count() {
        if !involved[i]
            || areas[i] <= 0.0
            || (rows == Rows::Interior && topo.is_boundary_vertex(i))
            || (sharp[i] && variable[i] == u32::MAX)
        {
            continue;
        }
        let scale = 1.0 / (2.0 * areas[i]);
        coeffs.clear();
        let mut fixed = DVec3::ZERO;
        let mut diag = 0.0;
        for (&j, &e) in topo.neighbors(i).iter().zip(topo.neighbor_edges(i)) {
            let w = weights[e as usize] * scale;
            diag -= w;
            match variable[j as usize] {
                u32::MAX => fixed += p[j as usize] * w,
                k => coeffs.push((k, w)),
            }
        }
        match variable[i] {
            u32::MAX => fixed += p[i] * diag,
            k => coeffs.push((k, diag)),
        }
        let a2 = 2.0 * areas[i];
        for (x, &(k, bk)) in coeffs.iter().enumerate() {
            for axis in 0..3 {
                c[axis][k as usize] += a2 * bk * fixed[axis];
            }
            for &(l, bl) in &coeffs[x..] {
                let (r, s) = if k <= l { (k, l) } else { (l, k) };
                triplets.push((r, s, a2 * bk * bl));
            }
        }
    }
    triplets.extend((0..n as u32).map(|k| (k, k, 0.0)));
    let q = SparseSymmetric::from_triplets(n, &triplets)?;
    let mut out = p.to_vec();
    if n == 0 {
        return Ok(out);
    }
    // Minimizing ½xᵀQx + cᵀx: Q·x = −c for the three coordinates at once.
    let mut rhs: Vec<f64> = c.iter().flat_map(|column| column.iter().map(|&v| -v)).collect();
    match solve_positive_definite_shared(&q, &mut rhs, 3, analysis) {
        Ok(()) => {
            for (v, &k) in variable.iter().enumerate() {
                if k != u32::MAX {
                    out[v] = DVec3::new(rhs[k as usize], rhs[n + k as usize], rhs[2 * n + k as usize]);
                }
            }
        }
        // A singular operator (a movable vertex whose Laplacians all vanish): the box QP solver copes.
        Err(QpError::NotConvex(_)) => {
            let mut solver = BoxQpSolver::new(&q)?;
            let lo = vec![f64::NEG_INFINITY; n];
            let hi = vec![f64::INFINITY; n];
            for axis in 0..3 {
                let options = QpOptions::default();
                let sol = solver.solve(&BoxQp { q: &q, c: &c[axis], lo: &lo, hi: &hi }, &options, cancel)?;
                for (v, &k) in variable.iter().enumerate() {
                    if k != u32::MAX {
                        out[v][axis] = sol.x[k as usize];
                    }
                }
            }
        }
        Err(e) => return Err(e.into()),
    }
    Ok(out)
}
