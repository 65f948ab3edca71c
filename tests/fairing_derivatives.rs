//! Finite-difference checks of every analytic derivative of the fairing energies.

use glam::DVec3;
use sheen::core::fairing::derivatives::Linearization;
use sheen::core::highlight::{extract, NodeSite};
use sheen::core::light::LightArray;
use sheen::core::mesh::areas::{barycentric_areas, cotan_weights};
use sheen::core::mesh::normals::vertex_normals_of;
use sheen::core::testing::shapes;
use sheen::core::Topology;

fn bumpy() -> sheen::core::Mesh {
    shapes::height_field(14, 12, (-1.0, 1.0), (-0.9, 0.8), 0.35, 21, |x, y| {
        0.3 * (1.7 * x).sin() * (1.3 * y + 0.2).cos() + 0.1 * x * y
    })
    .expect("mesh")
}

/// Every vertex is a variable: the strictest test of the chain rule (own position, own normal, neighbours).
fn all_variables(n: usize) -> Vec<u32> {
    (0..n as u32).collect()
}

/// The bumpy mesh with every vertex a variable, and what a [`Linearization`] borrows.
struct Fixture {
    mesh: sheen::core::Mesh,
    topo: Topology,
    normals: Vec<DVec3>,
    variable: Vec<u32>,
}

impl Fixture {
    fn new() -> Self {
        let mesh = bumpy();
        let topo = Topology::new(&mesh);
        let normals = vertex_normals_of(mesh.positions(), mesh.triangles());
        let variable = all_variables(mesh.vertex_count());
        Self { mesh, topo, normals, variable }
    }

    fn linearization(&self) -> Linearization<'_> {
        Linearization {
            positions: self.mesh.positions(),
            triangles: self.mesh.triangles(),
            topology: &self.topo,
            normals: &self.normals,
            variable: &self.variable,
        }
    }
}

fn displaced(p: &[DVec3], normals: &[DVec3], k: usize, h: f64) -> Vec<DVec3> {
    let mut q = p.to_vec();
    q[k] += normals[k] * h;
    q
}

#[test]
fn highlight_distance_derivatives_match_finite_differences() {
    let fixture = Fixture::new();
    let (mesh, topo, normals) = (&fixture.mesh, &fixture.topo, &fixture.normals);
    let p = mesh.positions();
    let lin = fixture.linearization();
    let light =
        LightArray::new(DVec3::new(0.2, -0.1, 2.0), DVec3::new(0.1, 0.2, 1.0), DVec3::new(1.0, 0.4, 0.0), 0.07, None)
            .expect("light");
    let u = |q: &[DVec3], v: usize| {
        let n = vertex_normals_of(q, mesh.triangles());
        light.highlight_distance(q[v], n[v]).expect("defined") / light.spacing()
    };
    let mut checked = 0;
    for v in [15usize, 40, 77, 100, 130] {
        let analytic = lin.du_dx(v as u32, &light);
        // Every vertex of the closed star, and a far vertex (derivative zero).
        let mut ks: Vec<usize> = topo.neighbors(v).iter().map(|&w| w as usize).collect();
        ks.push(v);
        ks.push((v + 60) % p.len());
        for k in ks {
            let h = 1e-6;
            let fd = (u(&displaced(p, normals, k, h), v) - u(&displaced(p, normals, k, -h), v)) / (2.0 * h);
            let a = analytic.iter().find(|(j, _)| *j as usize == k).map(|(_, d)| *d).unwrap_or(0.0);
            let scale = 1.0 + fd.abs();
            assert!((a - fd).abs() < 1e-6 * scale, "vertex {v}, variable {k}: analytic {a}, finite difference {fd}");
            checked += 1;
        }
    }
    assert!(checked > 30);
}

#[test]
fn node_jacobians_match_finite_differences() {
    let fixture = Fixture::new();
    let (mesh, topo, normals) = (&fixture.mesh, &fixture.topo, &fixture.normals);
    let p = mesh.positions();
    let lin = fixture.linearization();
    let light =
        LightArray::new(DVec3::new(0.0, 0.0, 1.5), DVec3::Z, DVec3::new(1.0, 0.3, 0.0), 0.05, None).expect("light");
    let model = extract(p, mesh.triangles(), topo, normals, &light).expect("model");
    // The node of index m on edge (a, b) at perturbed positions, by eq. 1 and eq. 4 from scratch.
    let node_at = |q: &[DVec3], a: usize, b: usize, m: i64| {
        let n = vertex_normals_of(q, mesh.triangles());
        let ua = light.highlight_distance(q[a], n[a]).expect("defined") / light.spacing();
        let ub = light.highlight_distance(q[b], n[b]).expect("defined") / light.spacing();
        let mf = m as f64;
        (q[a] * (mf - ub) + q[b] * (ua - mf)) / (ua - ub)
    };
    let mut checked = 0;
    for node in model.nodes.iter().step_by(7).take(25) {
        let NodeSite::Edge(e) = node.site else { continue };
        let [a, b] = topo.edges()[e as usize];
        let (a, b) = (a as usize, b as usize);
        let g = lin.node(a as u32, b as u32, model.field.u[a], model.field.u[b], node.m, &light);
        assert!((g.value - node.position).length() < 1e-12);
        for &(k, d) in &g.jac {
            let k = k as usize;
            let h = 1e-6;
            let fd = (node_at(&displaced(p, normals, k, h), a, b, node.m)
                - node_at(&displaced(p, normals, k, -h), a, b, node.m))
                / (2.0 * h);
            assert!((d - fd).length() < 1e-5 * (1.0 + fd.length()), "variable {k}: analytic {d}, fd {fd}");
            checked += 1;
        }
        // Variables outside the support have no effect.
        let far = (a + 50) % p.len();
        if !g.jac.iter().any(|(k, _)| *k as usize == far) {
            let h = 1e-6;
            let fd = (node_at(&displaced(p, normals, far, h), a, b, node.m) - node.position) / h;
            assert!(fd.length() < 1e-9, "far variable {far} moves the node: {fd}");
        }
    }
    assert!(checked > 100, "only {checked} derivatives checked");
}

#[test]
fn curvature_linearization_is_exact_with_frozen_weights() {
    let fixture = Fixture::new();
    let (mesh, topo, normals) = (&fixture.mesh, &fixture.topo, &fixture.normals);
    let p = mesh.positions();
    let lin = fixture.linearization();
    let w = cotan_weights(p, mesh.triangles(), topo);
    let areas = barycentric_areas(p, mesh.triangles());
    let curvature = |q: &[DVec3], i: usize| {
        let mut k = DVec3::ZERO;
        for (&j, &e) in topo.neighbors(i).iter().zip(topo.neighbor_edges(i)) {
            k += (q[i] - q[j as usize]) * w[e as usize];
        }
        k / areas[i]
    };
    for i in [30usize, 55, 90] {
        let lk = lin.curvature(i as u32, &w, areas[i]);
        assert!((lk.value - curvature(p, i)).length() < 1e-10);
        // Linear in x with frozen weights: a finite step reproduces it exactly.
        for &(k, d) in &lk.jac {
            let h = 0.01;
            let fd = (curvature(&displaced(p, normals, k as usize, h), i) - lk.value) / h;
            assert!((d - fd).length() < 1e-9 * (1.0 + d.length()), "{d} vs {fd}");
        }
    }
}
