//! Highlight line model tests with exact answers (method.md §1).

use std::collections::{HashMap, HashSet};

use glam::DVec3;
use proptest::prelude::*;
use sheen::core::highlight::{extract, extract_into, HighlightModel, NodeSite};
use sheen::core::light::LightArray;
use sheen::core::mesh::normals::vertex_normals;
use sheen::core::mesh::surface::Surface;
use sheen::core::testing::shapes::{self, SplitMix};
use sheen::core::{Mesh, Topology};

fn light(origin: DVec3, z: DVec3, h: DVec3, s: f64) -> LightArray {
    LightArray::new(origin, z, h, s, None).expect("valid light")
}

/// Structural invariants every model must satisfy.
fn check_invariants(mesh: &Mesh, topo: &Topology, model: &HighlightModel) {
    // Every segment's nodes lie on edges (or corners) of its triangle and have the segment's index.
    for s in &model.segments {
        let tri = mesh.triangles()[s.triangle as usize];
        let tri_edges = topo.triangle_edges(s.triangle as usize);
        for &n in &s.nodes {
            let node = &model.nodes[n as usize];
            assert_eq!(node.m, s.m);
            match node.site {
                NodeSite::Edge(e) => assert!(tri_edges.contains(&e), "node on an edge outside its triangle"),
                NodeSite::Vertex(v) => assert!(tri.contains(&v), "node on a vertex outside its triangle"),
            }
        }
        assert_ne!(s.nodes[0], s.nodes[1]);
    }
    // Polylines partition the segments: each (unordered node pair, m) is used exactly once.
    let mut segs: HashMap<(u32, u32, i64), usize> = HashMap::new();
    for s in &model.segments {
        let key = (s.nodes[0].min(s.nodes[1]), s.nodes[0].max(s.nodes[1]), s.m);
        *segs.entry(key).or_default() += 1;
    }
    assert!(segs.values().all(|&c| c == 1), "a segment appears twice");
    let mut used: HashMap<(u32, u32, i64), usize> = HashMap::new();
    for p in &model.polylines {
        assert!(p.nodes.len() >= 2);
        let mut pairs: Vec<(u32, u32)> = p.nodes.windows(2).map(|w| (w[0], w[1])).collect();
        if p.closed {
            pairs.push((p.nodes[p.nodes.len() - 1], p.nodes[0]));
        }
        for (a, b) in pairs {
            assert_eq!(model.nodes[a as usize].m, p.m);
            *used.entry((a.min(b), a.max(b), p.m)).or_default() += 1;
        }
    }
    assert_eq!(used.len(), segs.len(), "polylines do not cover the segments");
    for (k, c) in &used {
        assert_eq!(*c, 1, "segment {k:?} used {c} times");
        assert!(segs.contains_key(k), "polyline step {k:?} is not a segment");
    }
    // Every node's position satisfies eq. 4: it lies on its edge where the interpolated u equals m.
    let p = mesh.positions();
    for node in &model.nodes {
        match node.site {
            NodeSite::Vertex(v) => {
                assert_eq!(node.position, p[v as usize]);
                assert_eq!(model.field.u[v as usize], node.m as f64);
            }
            NodeSite::Edge(e) => {
                let [a, b] = topo.edges()[e as usize];
                let side = model.field.side[a as usize];
                assert!(side != 0 && side == model.field.side[b as usize], "node on an edge across the silhouette");
                let (ua, ub) = (model.field.u[a as usize], model.field.u[b as usize]);
                let t = (node.m as f64 - ua) / (ub - ua);
                // Strictly between the ends' levels (t itself may round to 0 or 1 next to a level).
                let mf = node.m as f64;
                assert!(mf > ua.min(ub) && mf < ua.max(ub), "level {mf} not inside ({ua}, {ub})");
                let expect = p[a as usize].lerp(p[b as usize], t);
                assert!((node.position - expect).length() < 1e-12 * (1.0 + expect.length()));
            }
        }
    }
}

/// Nodes by brute force: scan every integer level of every valid edge, closed interval, identifying nodes
/// at vertices by the vertex.
fn brute_force_nodes(mesh: &Mesh, topo: &Topology, model: &HighlightModel) -> HashSet<(NodeSite, i64)> {
    let f = &model.field;
    let mut set = HashSet::new();
    for (e, &[a, b]) in topo.edges().iter().enumerate() {
        let (a, b) = (a as usize, b as usize);
        if f.side[a] == 0 || f.side[a] != f.side[b] {
            continue;
        }
        let (lo, hi) = (f.u[a].min(f.u[b]), f.u[a].max(f.u[b]));
        let mut m = lo.floor() as i64 - 1;
        while (m as f64) <= hi + 1.0 {
            let mf = m as f64;
            if mf >= lo && mf <= hi {
                if mf == f.u[a] {
                    set.insert((NodeSite::Vertex(a as u32), m));
                } else if mf == f.u[b] {
                    set.insert((NodeSite::Vertex(b as u32), m));
                } else {
                    set.insert((NodeSite::Edge(e as u32), m));
                }
            }
            m += 1;
        }
    }
    let _ = mesh;
    set
}

#[test]
fn tilted_plane_gives_straight_parallel_evenly_spaced_lines() {
    // A plane through the origin with normal n, meshed irregularly; lines are the level sets of the linear
    // function d, spaced s·|Z·N| / |H×N| apart.
    let n = DVec3::new(0.3, -0.2, 1.0).normalize();
    let flat = shapes::height_field(40, 30, (-1.0, 1.0), (-0.8, 0.7), 0.3, 11, |x, y| -(n.x * x + n.y * y) / n.z)
        .expect("mesh");
    let surface = Surface::new(flat.clone());
    for normal in surface.normals() {
        assert!((*normal - n).length() < 1e-12);
    }
    let h = DVec3::new(1.0, 0.4, 0.0).normalize();
    let z = DVec3::new(0.1, 0.0, 1.0).normalize();
    let h = (h - z * h.dot(z)).normalize();
    let s = 0.05;
    let l = light(DVec3::new(0.1, 0.2, 2.0), z, h, s);
    let model = surface.highlight_lines(&l).expect("model");
    check_invariants(surface.mesh(), surface.topology(), &model);
    let expected_spacing = s * z.dot(n).abs() / h.cross(n).length();
    // One open polyline per level; every node of a level lies on one straight line.
    let mut per_m: HashMap<i64, Vec<DVec3>> = HashMap::new();
    for p in &model.polylines {
        assert!(!p.closed);
        per_m.entry(p.m).or_default().extend(p.nodes.iter().map(|&k| model.nodes[k as usize].position));
    }
    let mut levels: Vec<i64> = per_m.keys().copied().collect();
    levels.sort();
    assert!(levels.len() > 20, "only {} lines", levels.len());
    assert_eq!(levels.len() as i64, levels[levels.len() - 1] - levels[0] + 1, "levels are contiguous");
    assert_eq!(model.polylines.len(), levels.len(), "one polyline per level on a convex planar patch");
    // Direction of the lines: perpendicular to n and to the gradient of d, which is along H×N.
    let grad = h.cross(n).normalize();
    let along = n.cross(grad);
    let base = per_m[&levels[0]][0];
    for &m in &levels {
        for p in &per_m[&m] {
            let offset = (*p - base).dot(grad);
            let expect = (m - levels[0]) as f64 * expected_spacing;
            // The sign of the offset depends on eq. 1's orientation; compare magnitudes per level.
            assert!((offset.abs() - expect).abs() < 1e-10, "m {m}: offset {offset}, expected ±{expect}");
            assert!((*p - base).dot(n).abs() < 1e-12, "node off the plane");
        }
        let pts = &per_m[&m];
        let dir = (pts[pts.len() - 1] - pts[0]).normalize();
        assert!(dir.cross(along).length() < 1e-9, "line m={m} is not straight along the expected direction");
    }
}

#[test]
fn cylinder_along_h_gives_lines_parallel_to_the_axis() {
    let cyl = shapes::cylinder_x(1.0, (-2.0, 2.0), 64, 21).expect("mesh");
    let surface = Surface::new(cyl);
    let l = light(DVec3::new(0.0, 0.0, 3.0), DVec3::Z, DVec3::X, 0.2);
    let model = surface.highlight_lines(&l).expect("model");
    check_invariants(surface.mesh(), surface.topology(), &model);
    assert!(model.polylines.len() >= 10);
    // The rings' normals all share one small rotation from the triangulation, except on the two boundary
    // rings (one-sided stars): away from them every line is exactly parallel to the axis.
    // Near the silhouette (z ≈ 0) d grows without bound and the one-sided boundary normals add short extra
    // pieces; the check covers the lines over the top and bottom, |z| > 0.2.
    let ring_gap = 4.0 / 20.0;
    let mut checked = 0;
    for p in model.polylines.iter().filter(|p| model.nodes[p.nodes[0] as usize].position.z.abs() > 0.2) {
        checked += 1;
        let interior: Vec<DVec3> = p
            .nodes
            .iter()
            .map(|&k| model.nodes[k as usize].position)
            .filter(|q| q.x.abs() < 2.0 - ring_gap - 1e-9)
            .collect();
        assert!(interior.len() > 20, "line m={} has only {} interior nodes", p.m, interior.len());
        for q in &interior {
            let first = interior[0];
            assert!((q.y - first.y).abs() < 1e-12 && (q.z - first.z).abs() < 1e-12, "line not parallel to x");
        }
        let first = model.nodes[p.nodes[0] as usize].position;
        let last = model.nodes[p.nodes[p.nodes.len() - 1] as usize].position;
        assert!((last.x - first.x).abs() > 3.99, "line does not span the cylinder: {} .. {}", first.x, last.x);
    }
    assert!(checked >= 10, "only {checked} lines over the top");
}

#[test]
fn sphere_lines_are_great_half_circles() {
    // On a sphere N = (P − c)/r, so d depends on N only and each level set is a great circle cut by the plane
    // Z·N = 0: the lines are open half circles in planes through the centre (normal k − m s Z with
    // k = (c − A0)×H).
    let c = DVec3::new(0.3, -0.1, 0.2);
    let r = 1.5;
    let sphere = shapes::uv_sphere(c, r, 80, 160).expect("mesh");
    let surface = Surface::new(sphere);
    let l = light(DVec3::new(0.0, 0.0, 4.0), DVec3::Z, DVec3::new(1.0, 1.0, 0.0).normalize(), 0.3);
    let model = surface.highlight_lines(&l).expect("model");
    check_invariants(surface.mesh(), surface.topology(), &model);
    let k = (c - l.origin()).cross(l.direction());
    let mut worst = 0.0f64;
    for p in &model.polylines {
        assert!(!p.closed, "lines end where the normal turns parallel to the light plane");
        let plane = (k - l.spacing() * p.m as f64 * l.plane_normal()).normalize();
        for &i in &p.nodes {
            let q = model.nodes[i as usize].position;
            worst = worst.max((q - c).dot(plane).abs());
        }
    }
    // Discretization error of normals and linear interpolation: O(h²) on a mesh with h ≈ 0.06.
    assert!(worst < 0.02 * r, "nodes up to {worst} away from their great circle");
    assert!(model.polylines.len() >= 10);
}

/// A mesh whose normals are all +Z under a light with H = x: u = −(y − y0)/s exactly, so vertices on a
/// 1/8 grid land exactly on levels, producing vertex nodes and highlight edges.
#[test]
fn exact_levels_make_vertex_nodes_and_highlight_edges_once() {
    let mesh = shapes::height_field(9, 9, (0.0, 1.0), (0.0, 1.0), 0.0, 0, |_, _| 0.0).expect("mesh");
    let topo = Topology::new(&mesh);
    let normals = vec![DVec3::Z; mesh.vertex_count()];
    let l = light(DVec3::ZERO, DVec3::Z, DVec3::X, 0.25);
    let model = extract(mesh.positions(), mesh.triangles(), &topo, &normals, &l).expect("model");
    check_invariants(&mesh, &topo, &model);
    let fast: HashSet<(NodeSite, i64)> = model.nodes.iter().map(|n| (n.site, n.m)).collect();
    assert_eq!(fast.len(), model.nodes.len(), "duplicate node identities");
    assert_eq!(fast, brute_force_nodes(&mesh, &topo, &model));
    // Levels at y = 0, .25, .5, .75, 1: each a row of 9 vertex nodes joined by 8 highlight edges.
    assert_eq!(model.nodes.len(), 5 * 9);
    assert_eq!(model.segments.len(), 5 * 8);
    assert_eq!(model.polylines.len(), 5);
    for p in &model.polylines {
        assert_eq!(p.nodes.len(), 9);
    }
}

#[test]
fn re_extraction_with_a_moved_light_matches_a_fresh_model() {
    let mesh = shapes::height_field(30, 30, (-1.0, 1.0), (-1.0, 1.0), 0.3, 3, shapes::panel_height).expect("mesh");
    let surface = Surface::new(mesh.clone());
    let l0 = light(DVec3::new(0.0, 0.0, 1.0), DVec3::Z, DVec3::X, 0.04);
    let _ = surface.highlight_lines(&l0).expect("model");
    let l1 = l0.with_origin(DVec3::new(0.013, 0.02, 1.0));
    let swept = surface.highlight_lines(&l1).expect("model");
    let fresh = Surface::new(mesh).highlight_lines(&l1).expect("model");
    assert_eq!(swept.nodes, fresh.nodes);
    assert_eq!(swept.polylines, fresh.polylines);
}

#[test]
fn count_limits_the_sources() {
    let mesh = shapes::height_field(30, 30, (-1.0, 1.0), (-1.0, 1.0), 0.2, 5, shapes::panel_height).expect("mesh");
    let surface = Surface::new(mesh);
    let unlimited = light(DVec3::new(0.0, 0.0, 1.0), DVec3::Z, DVec3::X, 0.04);
    let limited = LightArray::new(unlimited.origin(), DVec3::Z, DVec3::X, 0.04, Some(5)).expect("light");
    let all = surface.highlight_lines(&unlimited).expect("model");
    let some = surface.highlight_lines(&limited).expect("model");
    assert!(all.nodes.iter().any(|n| n.m < 0 || n.m > 4));
    assert!(some.nodes.iter().all(|n| (0..5).contains(&n.m)));
    let expect = all.nodes.iter().filter(|n| (0..5).contains(&n.m)).count();
    assert_eq!(some.nodes.len(), expect);
}

#[test]
fn light_parallel_to_the_surface_gives_no_lines_and_no_nan() {
    // A flat patch with normals +Z and a light plane whose normal is x: Z·N = 0 everywhere.
    let mesh = shapes::height_field(10, 10, (0.0, 1.0), (0.0, 1.0), 0.2, 1, |_, _| 0.0).expect("mesh");
    let surface = Surface::new(mesh);
    let l = light(DVec3::new(2.0, 0.0, 0.0), DVec3::X, DVec3::Y, 0.1);
    let model = surface.highlight_lines(&l).expect("model");
    assert!(model.nodes.is_empty() && model.segments.is_empty());
}

#[test]
fn an_edge_spanning_billions_of_levels_is_refused_not_allocated() {
    // One vertex whose normal almost lies in the light plane (Z·N = 2e-6): its highlight distance is about
    // 5e5, i.e. 5e11 levels of spacing 1e-6 between it and its neighbours.
    let mesh = shapes::height_field(3, 3, (0.0, 1.0), (0.0, 1.0), 0.0, 0, |_, _| 0.0).expect("mesh");
    let topo = Topology::new(&mesh);
    let mut normals = vec![DVec3::Z; mesh.vertex_count()];
    normals[4] = DVec3::new(0.0, 1.0, 2e-6).normalize();
    let l = light(DVec3::new(0.0, 0.0, 1.0), DVec3::Z, DVec3::X, 1e-6);
    let err = extract(mesh.positions(), mesh.triangles(), &topo, &normals, &l).expect_err("must refuse");
    assert!(err.to_string().contains("nearly perpendicular"), "{err}");
    // With a count the same configuration is fine: only 10 sources exist.
    let limited = LightArray::new(l.origin(), DVec3::Z, DVec3::X, 1e-6, Some(10)).expect("light");
    let model = extract(mesh.positions(), mesh.triangles(), &topo, &normals, &limited).expect("model");
    check_invariants(&mesh, &topo, &model);
}

fn random_bumpy(seed: u64, n: usize) -> Mesh {
    let mut rng = SplitMix(seed);
    let (a, b, c) = (rng.next_f64() * 3.0, rng.next_f64() * 3.0, rng.next_f64() * 0.3);
    shapes::height_field(n, n, (-1.0, 1.0), (-1.0, 1.0), 0.4, seed, move |x, y| {
        c * (a * x).sin() * (b * y).cos() + 0.2 * x * y
    })
    .expect("mesh")
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn fast_node_set_equals_brute_force_on_random_meshes(
        seed in 0u64..10_000,
        n in 4usize..24,
        spacing in 0.01f64..0.3,
        hx in -1.0f64..1.0, hy in -1.0f64..1.0,
        zx in -0.5f64..0.5, zy in -0.5f64..0.5,
    ) {
        let mesh = random_bumpy(seed, n);
        let topo = Topology::new(&mesh);
        let normals = vertex_normals(&mesh);
        let z = DVec3::new(zx, zy, 1.0).normalize();
        let h = DVec3::new(hx, hy, 0.3);
        prop_assume!((h - z * h.dot(z)).length() > 1e-3);
        let l = light(DVec3::new(0.1, -0.3, 1.5), z, h, spacing);
        let model = extract(mesh.positions(), mesh.triangles(), &topo, &normals, &l).expect("model");
        check_invariants(&mesh, &topo, &model);
        let fast: HashSet<(NodeSite, i64)> = model.nodes.iter().map(|n| (n.site, n.m)).collect();
        prop_assert_eq!(fast.len(), model.nodes.len());
        prop_assert_eq!(fast, brute_force_nodes(&mesh, &topo, &model));
    }

    #[test]
    fn quantized_inputs_with_many_exact_hits_keep_invariants(seed in 0u64..10_000, k in 1u32..4) {
        // Dyadic positions, heights and normals make many vertices land exactly on levels: with H = x and
        // N = (0, q, 1), d = q·z − y, all exact in binary.
        let n = (1usize << k) + 1;
        let mut rng = SplitMix(seed);
        let mesh = shapes::height_field(n, n, (0.0, 1.0), (0.0, 1.0), 0.0, 0, |x, y| {
            (((x * 8.0).round() + (y * 8.0).round()) % 3.0) * 0.125
        })
        .expect("mesh");
        let topo = Topology::new(&mesh);
        let normals: Vec<DVec3> = (0..mesh.vertex_count())
            .map(|_| DVec3::new(0.0, ((rng.next_u64() % 5) as f64 - 2.0) * 0.125, 1.0))
            .collect();
        let l = light(DVec3::ZERO, DVec3::Z, DVec3::X, 0.125);
        let model = extract(mesh.positions(), mesh.triangles(), &topo, &normals, &l).expect("model");
        check_invariants(&mesh, &topo, &model);
        let fast: HashSet<(NodeSite, i64)> = model.nodes.iter().map(|n| (n.site, n.m)).collect();
        prop_assert_eq!(fast, brute_force_nodes(&mesh, &topo, &model));
    }
}

/// The nodes of `full` (a model without cut-off) whose interpolated unit normal has `|N·Z| ≥ sin`, and those
/// within `1e-9` of the threshold (either answer is right for them), by brute force per node.
/// A spacing at which an 81×80 unit sphere under a plane through its axis exceeds the node budget.
const SPACING_TOO_FINE: f64 = 1e-2;

fn lit_nodes_by_brute_force(
    topo: &Topology,
    normals: &[DVec3],
    full: &HighlightModel,
    z: DVec3,
    sin: f64,
) -> (HashSet<(NodeSite, i64)>, HashSet<(NodeSite, i64)>) {
    let (mut lit, mut borderline) = (HashSet::new(), HashSet::new());
    for node in &full.nodes {
        let n = match node.site {
            NodeSite::Vertex(v) => normals[v as usize],
            NodeSite::Edge(e) => {
                let [a, b] = topo.edges()[e as usize];
                let (ua, ub) = (full.field.u[a as usize], full.field.u[b as usize]);
                let t = (ua - node.m as f64) / (ua - ub);
                normals[a as usize] * (1.0 - t) + normals[b as usize] * t
            }
        };
        let margin = n.dot(z).abs() / n.length() - sin;
        if margin.abs() < 1e-9 {
            borderline.insert((node.site, node.m));
        } else if margin > 0.0 {
            lit.insert((node.site, node.m));
        }
    }
    (lit, borderline)
}

#[test]
fn grazing_cut_off_leaves_out_nodes_near_the_silhouette_of_a_sphere() {
    // On a sphere N·Z = (P − c)·Z / r: with a 15° cut-off no node may lie within 15° of the equator
    // (up to the interpolation of the normals), the lines stop there instead of packing towards it, and the
    // count of nodes left out is what the full model has beyond the cut.
    let c = DVec3::new(0.3, -0.1, 0.2);
    let r = 1.5;
    let surface = Surface::new(shapes::uv_sphere(c, r, 80, 160).expect("mesh"));
    let l = light(DVec3::new(0.0, 0.0, 4.0), DVec3::Z, DVec3::new(1.0, 1.0, 0.0).normalize(), 0.3);
    let full = surface.highlight_lines(&l).expect("model");
    let cut_light = l.with_grazing(15.0).expect("cut-off");
    assert!((cut_light.grazing_degrees() - 15.0).abs() < 1e-9);
    let cut = surface.highlight_lines(&cut_light).expect("model");
    check_invariants(surface.mesh(), surface.topology(), &cut);
    let sin = 15f64.to_radians().sin();
    for node in &cut.nodes {
        let height = (node.position - c).dot(DVec3::Z).abs() / r;
        assert!(height > sin - 0.01, "node at {height} of the radius from the equator plane");
    }
    assert!(cut.nodes.len() < full.nodes.len());
    assert_eq!(cut.grazing_left_out, (full.nodes.len() - cut.nodes.len()) as u64);
    assert_eq!(full.grazing_left_out, 0);
    // The lines are cut, not thinned: every open line ends near the cut-off circle.
    for p in cut.polylines.iter().filter(|p| !p.closed) {
        for end in [p.nodes[0], p.nodes[p.nodes.len() - 1]] {
            let height = (cut.nodes[end as usize].position - c).dot(DVec3::Z).abs() / r;
            assert!(height < sin + 0.05, "a line ends at {height} of the radius, far inside the cut-off");
        }
    }
}

#[test]
fn grazing_cut_off_lets_lines_near_a_silhouette_fit_the_node_budget() {
    // A fine spacing on a sphere seen edge-on: towards the equator eq. 1 packs the levels without bound and
    // the full model exceeds the node budget; with the cut-off the same array draws its lines.
    let surface = Surface::new(shapes::uv_sphere(DVec3::ZERO, 1.0, 81, 80).expect("mesh"));
    let l = light(DVec3::new(0.0, 0.0, 3.0), DVec3::Z, DVec3::X, SPACING_TOO_FINE);
    let err = surface.highlight_lines(&l).expect_err("too many nodes without a cut-off");
    assert!(err.to_string().contains("nearly perpendicular"), "{err}");
    let model = surface.highlight_lines(&l.with_grazing(10.0).expect("cut-off")).expect("model");
    check_invariants(surface.mesh(), surface.topology(), &model);
    assert!(model.grazing_left_out > model.nodes.len() as u64);
    assert!(!model.polylines.is_empty());
}

#[test]
fn grazing_cut_off_rejects_angles_outside_a_quarter_turn() {
    let l = light(DVec3::ZERO, DVec3::Z, DVec3::X, 0.1);
    for bad in [-1.0, 90.0, 120.0, f64::NAN] {
        let err = l.with_grazing(bad).expect_err("must refuse");
        assert!(err.to_string().contains("between 0 and 90"), "{err}");
    }
    assert_eq!(l.with_grazing(0.0).expect("off").grazing_sin(), 0.0);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn grazing_cut_off_keeps_exactly_the_nodes_whose_interpolated_normal_passes(
        seed in 0u64..10_000,
        n in 4usize..20,
        spacing in 0.01f64..0.3,
        zx in -1.5f64..1.5, zy in -1.5f64..1.5,
        degrees in 1.0f64..60.0,
        jitter in 0.0f64..0.8,
    ) {
        // Steep light planes over a bumpy panel, with the normals jittered so that they swing along the
        // edges: the cut model's nodes are the full model's nodes that pass, one by one.
        let mesh = random_bumpy(seed, n);
        let topo = Topology::new(&mesh);
        let mut rng = SplitMix(seed ^ 0x5eed);
        let normals: Vec<DVec3> = vertex_normals(&mesh)
            .into_iter()
            .map(|v| {
                let d = DVec3::new(rng.next_f64() - 0.5, rng.next_f64() - 0.5, rng.next_f64() - 0.5) * jitter;
                (v + d).normalize()
            })
            .collect();
        let z = DVec3::new(zx, zy, 1.0).normalize();
        let h = z.any_orthonormal_vector();
        let l = light(DVec3::new(0.1, -0.3, 1.5), z, h, spacing);
        let full = extract(mesh.positions(), mesh.triangles(), &topo, &normals, &l);
        // Jittered normals all but in a steep plane can span more levels than the node budget holds (seed 982,
        // n 13, spacing 0.01 found it on a clean clone): a refusal, not this property's case.
        prop_assume!(!matches!(full, Err(sheen::core::highlight::HighlightError::TooManyNodes { .. })));
        let full = full.expect("model");
        let cut_light = l.with_grazing(degrees).expect("cut-off");
        let cut = extract(mesh.positions(), mesh.triangles(), &topo, &normals, &cut_light).expect("model");
        check_invariants(&mesh, &topo, &cut);
        let (lit, borderline) = lit_nodes_by_brute_force(&topo, &normals, &full, z, cut_light.grazing_sin());
        let kept: HashSet<(NodeSite, i64)> = cut.nodes.iter().map(|n| (n.site, n.m)).collect();
        prop_assert_eq!(kept.len(), cut.nodes.len());
        let kept_clear: HashSet<_> = kept.difference(&borderline).copied().collect();
        prop_assert_eq!(kept_clear, lit);
        prop_assert_eq!(cut.grazing_left_out, (full.nodes.len() - cut.nodes.len()) as u64);
    }
}

#[test]
fn lines_per_edge_of_a_flat_grid_is_its_edge_length_over_the_spacing() {
    // A flat grid under a plane parallel to it with H = x: u = −(y − y0)/s, so |∇u| = 1/s everywhere and the
    // ratio is the triangles' mean edge length over s.
    let n = 11;
    let mesh = shapes::height_field(n, n, (0.0, 1.0), (0.0, 1.0), 0.0, 0, |_, _| 0.0).expect("mesh");
    let surface = Surface::new(mesh);
    let s = 0.05;
    let model = surface.highlight_lines(&light(DVec3::new(0.0, 0.0, 1.0), DVec3::Z, DVec3::X, s)).expect("model");
    let ratio = model.field.lines_per_edge(surface.mesh().positions(), surface.mesh().triangles()).expect("ratio");
    // Right triangles of legs h = 0.1 and hypotenuse h√2: mean edge h(2 + √2)/3.
    let h = 0.1;
    let expect = h * (2.0 + 2f64.sqrt()) / 3.0 / s;
    assert!((ratio - expect).abs() < 1e-9 * expect, "{ratio} against {expect}");
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(32))]

    /// Sweeping reuses one model's buffers (`extract_into`); whatever the model held before (another mesh,
    /// another spacing, a cut-off, a failed extraction), the result is the fresh model's, node for node.
    #[test]
    fn extraction_into_a_used_model_equals_a_fresh_one(
        seeds in proptest::collection::vec((0u64..10_000, 4usize..24, 0.005f64..0.3, 0.0f64..40.0), 2..5),
    ) {
        let mut reused = HighlightModel::default();
        for (seed, n, spacing, degrees) in seeds {
            let mesh = random_bumpy(seed, n);
            let topo = Topology::new(&mesh);
            let normals = vertex_normals(&mesh);
            let l = light(DVec3::new(0.1, -0.3, 1.5), DVec3::new(0.2, 0.1, 1.0).normalize(), DVec3::X, spacing)
                .with_grazing(degrees)
                .expect("cut-off");
            let fresh = extract(mesh.positions(), mesh.triangles(), &topo, &normals, &l);
            let into = extract_into(&mut reused, mesh.positions(), mesh.triangles(), &topo, &normals, &l);
            match fresh {
                Ok(fresh) => {
                    prop_assert!(into.is_ok());
                    prop_assert_eq!(&reused.nodes, &fresh.nodes);
                    prop_assert_eq!(&reused.segments, &fresh.segments);
                    prop_assert_eq!(&reused.polylines, &fresh.polylines);
                    prop_assert_eq!(reused.grazing_left_out, fresh.grazing_left_out);
                    for (k, node) in fresh.nodes.iter().enumerate() {
                        prop_assert_eq!(reused.find_node(node.site, node.m), Some(k as u32));
                    }
                    check_invariants(&mesh, &topo, &reused);
                }
                Err(e) => {
                    prop_assert_eq!(into, Err(e));
                    prop_assert!(reused.nodes.is_empty() && reused.polylines.is_empty());
                }
            }
        }
    }
    /// The segment pass has a fast path for the plain case (no cut-off, no vertex exactly at a level); a
    /// cut-off too small to leave anything out takes the general path everywhere: the two agree, segment
    /// for segment, and so do the lines.
    #[test]
    fn the_plain_segment_path_equals_the_general_one(seed in 0u64..10_000, n in 4usize..24, spacing in 0.005f64..0.3) {
        let mesh = random_bumpy(seed, n);
        let topo = Topology::new(&mesh);
        let normals = vertex_normals(&mesh);
        let plain = light(DVec3::new(0.1, -0.3, 1.5), DVec3::new(0.2, 0.1, 1.0).normalize(), DVec3::X, spacing);
        let general = plain.with_grazing(1e-9).expect("cut-off");
        match (extract(mesh.positions(), mesh.triangles(), &topo, &normals, &plain),
               extract(mesh.positions(), mesh.triangles(), &topo, &normals, &general)) {
            (Ok(a), Ok(b)) => {
                prop_assert_eq!(b.grazing_left_out, 0);
                prop_assert_eq!(&a.nodes, &b.nodes);
                prop_assert_eq!(&a.segments, &b.segments);
                prop_assert_eq!(&a.polylines, &b.polylines);
            }
            (a, b) => prop_assert_eq!(a.is_err(), b.is_err()),
        }
    }
}

#[test]
fn a_duplicated_patch_draws_the_lines_of_its_original_unbroken() {
    // The motorbike of issue 15 repeats 67k faces: each repeat made every line crossing it end at the
    // patch's edges (its nodes had four segments). Repeating a patch, in either orientation, now changes
    // nothing: same nodes, same segments, same polylines.
    let mesh = random_bumpy(7, 16);
    let mut triangles = mesh.triangles().to_vec();
    let patch: Vec<[u32; 3]> = triangles[40..120].to_vec();
    triangles.extend(patch.iter().map(|t| [t[0], t[2], t[1]]));
    triangles.extend(patch.iter().take(30).copied());
    let doubled = Mesh::new(mesh.positions().to_vec(), triangles).expect("mesh");
    let l = light(DVec3::new(0.1, -0.3, 1.5), DVec3::new(0.2, 0.1, 1.0).normalize(), DVec3::X, 0.02);
    // The same normals for both (a reversed repeat would cancel its original's area in the vertex
    // normals): what is compared is how the lines run, not where.
    let normals = vertex_normals(&mesh);
    let model_of = |m: &Mesh| {
        let topo = Topology::new(m);
        extract(m.positions(), m.triangles(), &topo, &normals, &l).expect("model")
    };
    let (plain, repeated) = (model_of(&mesh), model_of(&doubled));
    assert!(plain.polylines.len() > 3);
    assert_eq!(repeated.nodes, plain.nodes);
    assert_eq!(repeated.segments, plain.segments);
    assert_eq!(repeated.polylines, plain.polylines);
    check_invariants(&doubled, &Topology::new(&doubled), &repeated);
}
