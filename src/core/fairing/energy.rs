//! The fairing objective `F = w1·f_fair + w2·f_diff` at a mesh state, its Gauss–Newton quadratic model,
//! and the assembly of the box-constrained QP (method.md §4–5).

use glam::DVec3;
use rayon::prelude::*;

use super::derivatives::{LinearVec, Linearization};
use super::patch::Patch;
use super::targets::{match_run, node_places, RunTarget};
use crate::core::highlight::{extract, HighlightError, HighlightModel, NodeSite};
use crate::core::light::LightArray;
use crate::core::mesh::areas::{barycentric_areas, cotan_weights};
use crate::core::mesh::normals::vertex_normals_of;

/// One least-squares term `weight · |value + Σ x_k jac_k|²` of the quadratic model.
#[derive(Debug, Clone)]
pub struct Term {
    /// Its weight, already including w1 or w2 and the normalization.
    pub weight: f64,
    /// The linearized residual.
    pub residual: LinearVec,
}

/// The objective evaluated at one mesh state, with the highlight models it was computed from.
#[derive(Debug, Clone)]
pub struct Evaluation {
    /// Patch vertex positions of this state.
    pub positions: Vec<DVec3>,
    /// Unit vertex normals of this state.
    pub normals: Vec<DVec3>,
    /// One highlight model per light array.
    pub models: Vec<HighlightModel>,
    /// For each target, the matched node sequence `Q0 … Q1`, or `None` when the line lost its way.
    pub runs: Vec<Option<Vec<u32>>>,
    /// Σ A_i |K_i|² over the region (dimensionless).
    pub f_fair: f64,
    /// Σ l_i |G_i − G̃_i|² / (s² L_R), summed over the light arrays (dimensionless).
    pub f_diff: f64,
    /// w1·f_fair + w2·f_diff.
    pub total: f64,
}

/// The fixed data the objective needs besides the mesh state.
pub struct Objective<'a> {
    /// The region's neighbourhood.
    pub patch: &'a Patch,
    /// The light arrays.
    pub lights: &'a [LightArray],
    /// The run targets (computed once, before the first iteration).
    pub targets: &'a [RunTarget],
    /// Weight of the fairness term.
    pub w_fair: f64,
    /// Weight of the highlight term.
    pub w_diff: f64,
    /// The region's length scale L_R (square root of its area), normalizing f_diff.
    pub length_scale: f64,
    /// Vertices whose curvature enters f_fair: region vertices off the mesh boundary.
    pub fair_vertices: &'a [u32],
    /// Where the targets come from: curves per line, or a field ([`TargetSource::is_field`]).
    pub source: TargetSource,
    /// How a node's deviation from its target curve is measured.
    pub residual: Residual,
    /// Which part of the curvature vector f_fair measures.
    pub fair_mode: FairMode,
    /// Field targets, used in [`TargetSource::Field`].
    pub fields: &'a [FieldTarget],
    /// Area of the region, normalizing the field term.
    pub region_area: f64,
}

/// Which part of the discrete curvature vector `K_i` the fairness energy measures.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum FairMode {
    /// The paper's `|K_i|²`.
    Vector,
    /// `(K_i · N_i)²`, the squared mean curvature normal's length along the vertex normal. On irregular
    /// triangulations the cotangent Laplacian of the positions has a large tangential part that is a
    /// discretization artefact, not curvature (f_fair of a coarse jittered panel was 2000× that of a fine
    /// one); normal displacements cannot remove it, but its Hessian drowns the highlight term. Sheen's default.
    #[default]
    Normal,
}

impl FairMode {
    /// Applies the measure to a curvature residual (or derivative) at a vertex with unit normal `n`.
    #[inline]
    pub fn project(self, k: DVec3, n: DVec3) -> DVec3 {
        match self {
            FairMode::Vector => k,
            FairMode::Normal => n * k.dot(n),
        }
    }
}

/// Where the highlight lines' targets come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum TargetSource {
    /// The paper's targets: one OGH curve per line between its ends outside the region, the node's
    /// deviation measured as [`Residual`] says.
    Ogh,
    /// Beyond the paper: instead of one OGH curve per line, the highlight distance field `u = d/s` itself
    /// is the target inside the region: its bi-harmonic fill from the values outside, whose level sets are
    /// all target lines at once (they cannot cross, and long or strongly bent runs follow the surface's
    /// two-dimensional data instead of two end tangents). Residual `u_v − ũ_v` at the region's vertices.
    Field,
    /// Beyond the paper: the target field is the highlight distance of the surface predicted without the
    /// defect, the bi-Laplacian fill of the region grown by a few rings, soft across the part's bend
    /// where it bends much more one way than the other (`fairing::predict`, `fairing::anisotropy`). Residual
    /// `u_v − ũ_v` at the region's vertices, as in [`TargetSource::Field`].
    Predicted,
    /// The default: the source that predicts a hidden band of known rings around the region best
    /// (`fairing::choice`); the fairing report names the source it resolved to.
    #[default]
    Auto,
    /// Resolved only, by [`TargetSource::Auto`]: the validation chose the bi-Laplacian baseline's own fill
    /// (or found that no candidate can tell the defect from its surroundings), so the run is the baseline.
    Baseline,
}

impl TargetSource {
    /// Whether the targets are a field over the region's vertices rather than one curve per line.
    pub fn is_field(self) -> bool {
        matches!(self, TargetSource::Field | TargetSource::Predicted)
    }
}

/// How the deviation of a node from its target point on an OGH curve is measured.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Residual {
    /// The paper's `|G − G̃|`: the full distance to the target point.
    Point,
    /// Only the part across the target curve, `|(I − T Tᵀ)(G − G̃)|` with T the curve's tangent: a
    /// first-order distance to the curve. A node cannot slide along the line independently (it is tied to
    /// its edge), so the along-line part of the point residual only fights the fairness term and bends the
    /// line; dropping it is Sheen's improvement (docs/decisions.md, "Residual across the target curve only").
    #[default]
    Normal,
}

/// The target highlight distance field of one light array over the region (for [`TargetSource::Field`]).
#[derive(Debug, Clone)]
pub struct FieldTarget {
    /// Which light array.
    pub light: usize,
    /// Patch vertices whose u is driven to the target (the region's vertices two or more edges inside).
    pub vertices: Vec<u32>,
    /// The target u at each of them.
    pub target: Vec<f64>,
}

impl Residual {
    /// Applies the measure to a residual (or a derivative) at a target with unit tangent `t`.
    #[inline]
    pub fn project(self, r: DVec3, t: DVec3) -> DVec3 {
        match self {
            Residual::Point => r,
            Residual::Normal => r - t * r.dot(t),
        }
    }
}

impl Objective<'_> {
    /// Evaluates F at `positions` (patch vertices): extracts the highlight lines and matches the runs.
    pub fn evaluate(&self, positions: Vec<DVec3>) -> Result<Evaluation, HighlightError> {
        let patch_mesh = self.patch.surface.mesh();
        let topology = self.patch.surface.topology();
        let normals = vertex_normals_of(&positions, patch_mesh.triangles());
        let mut models = Vec::with_capacity(self.lights.len());
        for light in self.lights {
            models.push(extract(&positions, patch_mesh.triangles(), topology, &normals, light)?);
        }
        let places: Vec<_> = models.iter().map(node_places).collect();
        let runs: Vec<Option<Vec<u32>>> =
            self.targets.iter().map(|t| match_run(self.patch, &models[t.light], &places[t.light], t)).collect();
        let f_fair = self.fair_value(&positions, &normals);
        let mut f_diff = 0.0;
        for (t, run) in self.targets.iter().zip(&runs) {
            if let Some(run) = run {
                let light = &self.lights[t.light];
                let scale = 1.0 / (light.spacing() * light.spacing() * self.length_scale);
                let points: Vec<DVec3> = run.iter().map(|&k| models[t.light].nodes[k as usize].position).collect();
                for (i, (target, tangent)) in targets_along(&points, t).into_iter().enumerate() {
                    let r = self.residual.project(points[i + 1] - target, tangent);
                    f_diff += scale * weight_along(&points, i + 1) * r.length_squared();
                }
            }
        }
        if self.source.is_field() {
            f_diff = 0.0;
            let areas = barycentric_areas(&positions, patch_mesh.triangles());
            for f in self.fields {
                let u = &models[f.light].field.u;
                for (&v, &target) in f.vertices.iter().zip(&f.target) {
                    let r = u[v as usize] - target;
                    f_diff += self.field_scale(f.light) * areas[v as usize] * r * r;
                }
            }
        }
        let total = self.w_fair * f_fair + self.w_diff * f_diff;
        Ok(Evaluation { positions, normals, models, runs, f_fair, f_diff, total })
    }

    /// The factor of `A_v·(u_v − ũ_v)²` in the field term of light `light`: `1/A_R` makes it a mean over
    /// the region, and `L_R/s` (with `L_R = √A_R`) is what the per-line term `Σ l_i|r_i|²/(s²·L_R)` comes
    /// to for a deviation δ spread evenly: lines of spacing s carry a length `A_R/s`, so that term is about
    /// `(A_R/s)·δ²/(s²·L_R) = (L_R/s)·(δ/s)²`. With the factor, `w_diff` weighs both terms alike.
    fn field_scale(&self, light: usize) -> f64 {
        self.length_scale / (self.lights[light].spacing() * self.region_area)
    }

    /// Σ A_i |K_i|² with the cotangent weights and areas of `positions`.
    fn fair_value(&self, positions: &[DVec3], normals: &[DVec3]) -> f64 {
        let mesh = self.patch.surface.mesh();
        let topology = self.patch.surface.topology();
        let weights = cotan_weights(positions, mesh.triangles(), topology);
        let areas = barycentric_areas(positions, mesh.triangles());
        let mut sum = 0.0;
        for &i in self.fair_vertices {
            let area = areas[i as usize];
            if area <= 0.0 {
                continue;
            }
            let mut k = DVec3::ZERO;
            for (&j, &e) in topology.neighbors(i as usize).iter().zip(topology.neighbor_edges(i as usize)) {
                k += (positions[i as usize] - positions[j as usize]) * weights[e as usize];
            }
            sum += self.fair_mode.project(k / area, normals[i as usize]).length_squared() * area;
        }
        sum
    }

    /// The Gauss–Newton terms of the quadratic model at `eval`: curvature vectors with frozen weights and
    /// areas, and node residuals with their Jacobians.
    pub fn terms(&self, eval: &Evaluation) -> Vec<Term> {
        let mesh = self.patch.surface.mesh();
        let topology = self.patch.surface.topology();
        let lin = Linearization {
            positions: &eval.positions,
            triangles: mesh.triangles(),
            topology,
            normals: &eval.normals,
            variable: &self.patch.variable,
        };
        let weights = cotan_weights(&eval.positions, mesh.triangles(), topology);
        let areas = barycentric_areas(&eval.positions, mesh.triangles());
        // Both kinds of terms are independent per vertex / per run: computed in parallel, collected in order
        // (deterministic).
        let mut terms: Vec<Term> = self
            .fair_vertices
            .par_iter()
            .filter_map(|&i| {
                let area = areas[i as usize];
                if area <= 0.0 {
                    return None;
                }
                let mut k = lin.curvature(i, &weights, area);
                let n = eval.normals[i as usize];
                k.value = self.fair_mode.project(k.value, n);
                for (_, d) in &mut k.jac {
                    *d = self.fair_mode.project(*d, n);
                }
                (!k.jac.is_empty()).then_some(Term { weight: self.w_fair * area, residual: k })
            })
            .collect();
        if self.source.is_field() {
            let fields: Vec<Vec<Term>> = self
                .fields
                .par_iter()
                .map(|f| {
                    let light = &self.lights[f.light];
                    let u = &eval.models[f.light].field.u;
                    f.vertices
                        .iter()
                        .zip(&f.target)
                        .filter_map(|(&v, &target)| {
                            let jac: Vec<(u32, DVec3)> =
                                lin.du_dx(v, light).into_iter().map(|(k, d)| (k, DVec3::X * d)).collect();
                            (!jac.is_empty()).then(|| Term {
                                weight: self.w_diff * self.field_scale(f.light) * areas[v as usize],
                                residual: LinearVec { value: DVec3::X * (u[v as usize] - target), jac },
                            })
                        })
                        .collect()
                })
                .collect();
            terms.extend(fields.into_iter().flatten());
            return terms;
        }
        let diff: Vec<Vec<Term>> = self
            .targets
            .par_iter()
            .zip(eval.runs.par_iter())
            .map(|(t, run)| {
                let mut out = Vec::new();
                let Some(run) = run else { return out };
                let light = &self.lights[t.light];
                let model = &eval.models[t.light];
                let scale = self.w_diff / (light.spacing() * light.spacing() * self.length_scale);
                let points: Vec<DVec3> = run.iter().map(|&k| model.nodes[k as usize].position).collect();
                for (i, (target, tangent)) in targets_along(&points, t).into_iter().enumerate() {
                    let node = &model.nodes[run[i + 1] as usize];
                    let Some(mut g) = node_linearization(&lin, model, node.site, node.m, light, run, i + 1) else {
                        continue;
                    };
                    if g.jac.is_empty() {
                        continue;
                    }
                    g.value -= target;
                    g.value = self.residual.project(g.value, tangent);
                    for (_, d) in &mut g.jac {
                        *d = self.residual.project(*d, tangent);
                    }
                    out.push(Term { weight: scale * weight_along(&points, i + 1), residual: g });
                }
                out
            })
            .collect();
        terms.extend(diff.into_iter().flatten());
        terms
    }
}

/// The target of each inside node of a run `G_0 = Q0, G_1 … G_n, G_{n+1} = Q1`: the OGH curve at the node's
/// normalized chord-length parameter, the curve re-parameterized by arc length; with the curve's unit
/// tangent there.
pub fn targets_along(points: &[DVec3], target: &RunTarget) -> Vec<(DVec3, DVec3)> {
    let n = points.len();
    if n < 3 {
        return Vec::new();
    }
    let mut cumulative = Vec::with_capacity(n);
    let mut total = 0.0;
    cumulative.push(0.0);
    for w in points.windows(2) {
        total += w[0].distance(w[1]);
        cumulative.push(total);
    }
    if total <= 0.0 {
        return Vec::new();
    }
    (1..n - 1)
        .map(|i| {
            let t = target.curve.t_at_arc_fraction(cumulative[i] / total);
            (target.curve.point(t), target.curve.derivative(t).normalize_or_zero())
        })
        .collect()
}

/// The length weight `l_i = ½(|G_i − G_{i−1}| + |G_i − G_{i+1}|)` of node i of a run.
pub fn weight_along(points: &[DVec3], i: usize) -> f64 {
    0.5 * (points[i].distance(points[i - 1]) + points[i].distance(points[i + 1]))
}

/// The linearization of a node. A node exactly at a vertex is linearized as a node on the edge from that
/// vertex towards the next node of the run, so it can leave the vertex as the surface moves.
fn node_linearization(
    lin: &Linearization,
    model: &HighlightModel,
    site: NodeSite,
    m: i64,
    light: &LightArray,
    run: &[u32],
    i: usize,
) -> Option<LinearVec> {
    let u = &model.field.u;
    match site {
        NodeSite::Edge(e) => {
            let [a, b] = lin.topology.edges()[e as usize];
            Some(lin.node(a, b, u[a as usize], u[b as usize], m, light))
        }
        NodeSite::Vertex(v) => {
            let next = model.nodes[run[i + 1] as usize].position;
            let p = lin.positions[v as usize];
            let b = lin
                .topology
                .neighbors(v as usize)
                .iter()
                .copied()
                .filter(|&w| u[w as usize] != u[v as usize] && model.field.side[w as usize] != 0)
                .min_by(|&x, &y| {
                    let dx = lin.positions[x as usize] - p;
                    let dy = lin.positions[y as usize] - p;
                    let cx = -dx.normalize_or_zero().dot((next - p).normalize_or_zero());
                    let cy = -dy.normalize_or_zero().dot((next - p).normalize_or_zero());
                    cx.total_cmp(&cy)
                })?;
            Some(lin.node(v, b, u[v as usize], u[b as usize], m, light))
        }
    }
}

/// Upper-triangle triplets of `Q` and the vector `c` of `½xᵀQx + cᵀx = Σ w |r + Jx|² + const`.
pub fn assemble(terms: &[Term], n: usize) -> (Vec<(u32, u32, f64)>, Vec<f64>) {
    let mut triplets =
        Vec::with_capacity(terms.iter().map(|t| t.residual.jac.len() * (t.residual.jac.len() + 1) / 2).sum());
    let mut c = vec![0.0; n];
    for term in terms {
        let jac = &term.residual.jac;
        let w2 = 2.0 * term.weight;
        for (a, &(k, gk)) in jac.iter().enumerate() {
            c[k as usize] += w2 * gk.dot(term.residual.value);
            for &(l, gl) in &jac[a..] {
                let (i, j) = if k <= l { (k, l) } else { (l, k) };
                triplets.push((i, j, w2 * gk.dot(gl)));
            }
        }
    }
    (triplets, c)
}
