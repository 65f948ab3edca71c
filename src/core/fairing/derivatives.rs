//! Analytic first derivatives of the energies with respect to the normal displacements `x` (method.md §4–5):
//! the discrete curvature vectors `K_i` of q_fair, and the highlight node positions `G` of q_diff through
//! positions, normals and highlight distances.

use glam::DVec3;

use crate::core::light::LightArray;
use crate::core::mesh::normals::triangle_cross;
use crate::core::mesh::topology::Topology;

/// A vector quantity's linearization: value at `x = 0` plus `Σ_k x_k · jac[k]`, over few variables.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct LinearVec {
    /// The value at `x = 0`.
    pub value: DVec3,
    /// `(variable, ∂value/∂x_variable)`, each variable at most once.
    pub jac: Vec<(u32, DVec3)>,
}

impl LinearVec {
    /// Adds `d` to the derivative of variable `k`.
    pub fn add(&mut self, k: u32, d: DVec3) {
        match self.jac.iter_mut().find(|(j, _)| *j == k) {
            Some((_, v)) => *v += d,
            None => self.jac.push((k, d)),
        }
    }
}

/// What the derivatives need to know about the current mesh state.
pub struct Linearization<'a> {
    /// Current positions.
    pub positions: &'a [DVec3],
    /// Triangles.
    pub triangles: &'a [[u32; 3]],
    /// Connectivity.
    pub topology: &'a Topology,
    /// Current unit vertex normals; also the directions the movable vertices move along.
    pub normals: &'a [DVec3],
    /// Variable index of each vertex, `u32::MAX` for fixed ones.
    pub variable: &'a [u32],
}

impl Linearization<'_> {
    /// Derivatives of the highlight distance u_v = d_v / s of vertex `v` (eq. 1), `(variable, ∂u/∂x)`.
    ///
    /// d depends on the vertex's own position (moving along its normal) and on its normal, which is the
    /// normalized sum of the cross products of its triangles, each depending on its three corners.
    pub fn du_dx(&self, v: u32, light: &LightArray) -> Vec<(u32, f64)> {
        let mut out: Vec<(u32, f64)> = Vec::new();
        let mut add = |k: u32, d: f64| match out.iter_mut().find(|(j, _)| *j == k) {
            Some((_, x)) => *x += d,
            None => out.push((k, d)),
        };
        let p = self.positions[v as usize];
        let z = light.plane_normal();
        let h = light.direction();
        let inv_s = 1.0 / light.spacing();
        // Raw normal (sum of cross products) and its length.
        let mut raw = DVec3::ZERO;
        for &t in self.topology.vertex_triangles(v as usize) {
            let [a, b, c] = self.triangles[t as usize];
            raw += triangle_cross(self.positions[a as usize], self.positions[b as usize], self.positions[c as usize]);
        }
        let len = raw.length();
        if len <= 0.0 {
            return out;
        }
        let n = raw / len;
        let zn = z.dot(n);
        if zn == 0.0 {
            return out;
        }
        let w = (p - light.origin()).cross(h);
        let d = w.dot(n) / zn;
        // ∂d/∂N for a unit N, then through the normalization: ∂d/∂raw = (I − N Nᵀ) ∂d/∂N / |raw|.
        let dd_dn = (w - z * d) / zn;
        let dd_draw = (dd_dn - n * dd_dn.dot(n)) / len;
        for &t in self.topology.vertex_triangles(v as usize) {
            let tri = self.triangles[t as usize];
            for j in 0..3 {
                let k = tri[j];
                let var = self.variable[k as usize];
                if var == u32::MAX {
                    continue;
                }
                // ∂cross/∂p_j · δ = (p_{j+2} − p_{j+1}) × δ, with δ the corner's normal direction.
                let e = self.positions[tri[(j + 2) % 3] as usize] - self.positions[tri[(j + 1) % 3] as usize];
                let dcross = e.cross(self.normals[k as usize]);
                add(var, dd_draw.dot(dcross) * inv_s);
            }
        }
        let own = self.variable[v as usize];
        if own != u32::MAX {
            // ∂d/∂P = (H × N)/(Z·N), moving along the vertex's normal.
            add(own, (h.cross(n) / zn).dot(self.normals[v as usize]) * inv_s);
        }
        out
    }

    /// Linearization of the node of index m on the edge from `a` to `b` (eq. 4), whose end values are
    /// `ua`, `ub` (u = d/s, `ua ≠ ub`).
    pub fn node(&self, a: u32, b: u32, ua: f64, ub: f64, m: i64, light: &LightArray) -> LinearVec {
        let (pa, pb) = (self.positions[a as usize], self.positions[b as usize]);
        let delta = ua - ub;
        let mf = m as f64;
        let lambda = (mf - ub) / delta;
        let mu = (ua - mf) / delta;
        let mut out = LinearVec { value: pa * lambda + pb * mu, jac: Vec::new() };
        for (v, weight) in [(a, lambda), (b, mu)] {
            let var = self.variable[v as usize];
            if var != u32::MAX {
                out.add(var, self.normals[v as usize] * weight);
            }
        }
        // ∂G/∂u_a = λ (V_b − V_a)/Δ, ∂G/∂u_b = μ (V_b − V_a)/Δ.
        let e = (pb - pa) / delta;
        for (v, weight) in [(a, lambda), (b, mu)] {
            for (k, du) in self.du_dx(v, light) {
                out.add(k, e * (weight * du));
            }
        }
        out
    }

    /// Linearization of the discrete curvature vector `K_i = (1/A_i) Σ_j w_ij (V_i − V_j)` with frozen
    /// cotangent weights `w` (per edge) and area `area`.
    pub fn curvature(&self, i: u32, cot_weights: &[f64], area: f64) -> LinearVec {
        let vi = self.positions[i as usize];
        let mut out = LinearVec::default();
        let mut total = 0.0;
        let inv = 1.0 / area;
        for (&j, &e) in self.topology.neighbors(i as usize).iter().zip(self.topology.neighbor_edges(i as usize)) {
            let w = cot_weights[e as usize];
            total += w;
            out.value += (vi - self.positions[j as usize]) * (w * inv);
            let var = self.variable[j as usize];
            if var != u32::MAX {
                out.add(var, self.normals[j as usize] * (-w * inv));
            }
        }
        let own = self.variable[i as usize];
        if own != u32::MAX {
            out.add(own, self.normals[i as usize] * (total * inv));
        }
        out
    }
}
