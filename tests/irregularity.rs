//! The irregularity finder against known ground truth: the quality benchmark's defects (whose clean surfaces
//! are known) and the clean surfaces themselves, with the benchmark's light arrays and with the app's.

use glam::DVec3;
use sheen::core::fairing::region::movable_vertices;
use sheen::core::highlight::NodeSite;
use sheen::core::irregularity::{
    default_features, find_spots, score_lines_with, suggest_region, touching, widen_with_crossing_arrays, LineScores,
    Spot, DEFAULT_THRESHOLD,
};
use sheen::core::testing::builtin_cases;
use sheen::core::{testing::shapes, LightArray, Mesh, Surface};

/// Scores every light array on `mesh`; returns the surface, the models and their scores.
fn score(
    mesh: &Mesh,
    lights: &[LightArray],
) -> (Surface, Vec<sheen::core::highlight::HighlightModel>, Vec<LineScores>) {
    let surface = Surface::new(mesh.clone());
    let models: Vec<_> = lights.iter().map(|l| surface.highlight_lines(l).expect("lines")).collect();
    let features = default_features(&surface);
    let scores = models
        .iter()
        .map(|m| score_lines_with(mesh.positions(), surface.topology(), surface.normals(), m, &features))
        .collect();
    (surface, models, scores)
}

/// The spots "Suggest region" works on: the worst above the threshold and those touching it, else the
/// worst of all.
fn worst_spots(
    surface: &Surface,
    models: &[sheen::core::highlight::HighlightModel],
    scores: &[LineScores],
) -> Vec<Spot> {
    let pairs: Vec<_> = models.iter().zip(scores).collect();
    let above = find_spots(surface.topology(), &pairs, DEFAULT_THRESHOLD, 12);
    if above.is_empty() {
        return find_spots(surface.topology(), &pairs, 0.0, 1);
    }
    let positions = surface.mesh().positions();
    touching(&above, 0, positions)
}

/// What "Suggest region" covers: [`worst_spots`] widened by the crossing arrays' spots touching them.
fn suggested_spots(
    surface: &Surface,
    lights: &[LightArray],
    models: &[sheen::core::highlight::HighlightModel],
    scores: &[LineScores],
) -> Vec<Spot> {
    let features = default_features(surface);
    widen_with_crossing_arrays(surface, lights, worst_spots(surface, models, scores), DEFAULT_THRESHOLD, &features)
}

/// The light array the app starts with on a model (plane above, 41 sources along x or y).
fn app_light(mesh: &Mesh, along_y: bool) -> LightArray {
    let (lo, hi) = mesh.bounding_box();
    let center = (lo + hi) / 2.0;
    let radius = (hi - lo).length() / 2.0;
    let h = if along_y { DVec3::Y } else { DVec3::X };
    let spacing = 0.06 * radius;
    let origin = center + DVec3::Z * radius - h.cross(DVec3::Z) * (20.0 * spacing);
    LightArray::new(origin, DVec3::Z, h, spacing, Some(41)).expect("light")
}

fn demo_clean() -> Mesh {
    shapes::height_field(181, 181 * 8 / 15, (-1.5, 1.5), (-0.8, 0.8), 0.3, 7, shapes::demo_panel_height).expect("mesh")
}

#[test]
fn clean_surfaces_report_nothing_above_the_threshold() {
    let mut checked = Vec::new();
    for case in builtin_cases().expect("cases") {
        let (_, _, scores) = score(&case.clean, &case.lights);
        checked.push((case.name.clone(), scores.iter().map(|s| s.max_score()).fold(0.0, f64::max)));
    }
    let demo = demo_clean();
    for along_y in [false, true] {
        let (_, _, scores) = score(&demo, &[app_light(&demo, along_y)]);
        checked.push((format!("demo-clean along_y={along_y}"), scores[0].max_score()));
    }
    for (name, max) in &checked {
        assert!(*max < DEFAULT_THRESHOLD, "{name}: a clean surface scores {max:.3} (threshold {DEFAULT_THRESHOLD})");
    }
    // Not vacuous: the clean surfaces do have scored lines.
    assert!(checked.iter().all(|(_, max)| *max > 0.0), "{checked:?}");
}

/// The benchmark's defects, the demo with the app's two standard arrays, and the elongated scratch with an
/// array across it: `(name, dented, clean, lights)`.
fn defect_cases() -> Vec<(String, Mesh, Mesh, Vec<LightArray>)> {
    let mut cases: Vec<(String, Mesh, Mesh, Vec<LightArray>)> =
        builtin_cases().expect("cases").into_iter().map(|c| (c.name, c.dented, c.clean, c.lights)).collect();
    // (The benchmark's own regions are drawn by hand around each defect; see `region_budget`.)
    let (demo, clean) = (shapes::demo_panel(181).expect("demo"), demo_clean());
    for along_y in [false, true] {
        cases.push((format!("demo along_y={along_y}"), demo.clone(), clean.clone(), vec![app_light(&demo, along_y)]));
    }
    let e = cases.iter().find(|c| c.0 == "elongated-scratch").expect("case").clone();
    let across =
        LightArray::new(e.3[0].origin(), DVec3::Z, DVec3::new(-0.3, 1.0, 0.0), e.3[0].spacing(), None).expect("light");
    cases.push(("elongated-scratch crossed".into(), e.1, e.2, vec![e.3[0], across]));
    cases
}

/// Three times the vertex count of the benchmark's hand-drawn region for case `name` (the base name for the
/// crossed variant), if it has one.
fn region_budget(name: &str) -> Option<usize> {
    let base = name.split(' ').next().unwrap_or(name);
    builtin_cases().expect("cases").into_iter().find(|c| c.name == base).map(|c| 3 * c.region.len())
}

#[test]
fn the_worst_spot_is_on_the_defect_and_the_suggested_region_lets_what_the_lines_show_move() {
    let mut above = 0;
    let cases = defect_cases();
    for (name, dented, clean, lights) in &cases {
        let (surface, models, scores) = score(dented, lights);
        let group = suggested_spots(&surface, lights, &models, &scores);
        let spot = &group[0];
        above += usize::from(spot.score >= DEFAULT_THRESHOLD);
        let (lo, hi) = dented.bounding_box();
        let near_spot = |v: u32| dented.positions()[v as usize].distance(spot.center_world) < 0.2 * (hi - lo).length();
        // On the defect: under the spot, the surface is displaced (the demo has two defects; either counts).
        let disp: Vec<f64> = dented.positions().iter().zip(clean.positions()).map(|(a, b)| a.distance(*b)).collect();
        let top = (0..disp.len() as u32).filter(|&v| near_spot(v)).map(|v| disp[v as usize]).fold(0.0, f64::max);
        assert!(
            spot.vertices.iter().any(|&v| disp[v as usize] > 0.25 * top),
            "{name}: the worst spot (score {:.3}, at {:?}) is not on the defect",
            spot.score,
            spot.peak_world
        );
        let suggestion = suggest_region(dented.positions(), surface.topology(), &group).expect("suggestion");
        assert_eq!(suggestion.uncovered, 0, "{name}");
        let movable = movable_vertices(&suggestion.region, surface.topology()).expect("movable");
        assert_eq!(movable.len(), suggestion.movable, "{name}");
        // The defect as the lines show it: where they moved by a quarter spacing or more.
        let visible: Vec<u32> =
            visible_defect(clean, dented, lights, 0.25).into_iter().filter(|&v| near_spot(v)).collect();
        assert!(visible.len() > 1, "{name}: the defect moves no line visibly");
        let covered = visible.iter().filter(|v| movable.binary_search(v).is_ok()).count();
        // The crossing arrays matter on two cases: the one array of the elongated scratch runs within 4°
        // of it, so on half the scratch its lines only shift sideways (35% covered without them); the broad
        // dent on the strongly curved fender scores below the threshold and its own spot held its steeper
        // side only (70%).
        assert!(
            covered == visible.len(),
            "{name}: the movable set holds {covered} of the {} vertices under visibly moved lines",
            visible.len()
        );
        // And the region stays local: at most three times the benchmark's hand-drawn region (a quarter of
        // the demo, which has none; its defect, seen by both of its arrays, takes about a fifth).
        let budget = region_budget(name).unwrap_or(dented.vertex_count() / 4);
        assert!(
            suggestion.region.len() <= budget,
            "{name}: the region has {} vertices, more than {budget}",
            suggestion.region.len(),
        );
    }
    // Most defects score above the threshold too (the broad dents on the strongly curved fender and on the
    // coarse mesh are the exceptions: their lines bend by little more than a fair line's).
    assert!(above >= cases.len() - 2, "{above} of {} above the threshold", cases.len());
}

#[test]
fn scores_do_not_change_when_the_model_is_scaled() {
    let case = builtin_cases().expect("cases").into_iter().find(|c| c.name == "panel-ripple").expect("case");
    let (_, models, scores) = score(&case.dented, &case.lights);
    let s = 1000.0;
    let big = Mesh::new(case.dented.positions().iter().map(|p| *p * s).collect(), case.dented.triangles().to_vec())
        .expect("mesh");
    let l = &case.lights[0];
    let light =
        LightArray::new(l.origin() * s, l.plane_normal(), l.direction(), l.spacing() * s, l.count()).expect("light");
    let (_, big_models, big_scores) = score(&big, &[light]);
    assert_eq!(models[0].nodes.len(), big_models[0].nodes.len());
    let worst = scores[0].max_score();
    assert!(worst > DEFAULT_THRESHOLD);
    for (a, b) in scores[0].node_score.iter().zip(&big_scores[0].node_score) {
        assert!((a - b).abs() as f64 <= 1e-4 * worst, "{a} vs {b}");
    }
    // And the score follows the defect: the spot sits where the lines of a vertex node or edge node are.
    let node = models[0].nodes.iter().zip(&scores[0].node_score).max_by(|a, b| a.1.total_cmp(b.1)).expect("node").0;
    assert!(matches!(node.site, NodeSite::Edge(_) | NodeSite::Vertex(_)));
}

/// Vertices under highlight nodes that the defect moved by at least `fraction` of the local line spacing
/// (matched by edge and source index with the clean surface's nodes; a node without a match counts): the
/// defect as the highlight lines show it.
fn visible_defect(clean: &Mesh, dented: &Mesh, lights: &[LightArray], fraction: f64) -> Vec<u32> {
    let (clean_surface, clean_models, clean_scores) = score(clean, lights);
    let dented_surface = Surface::new(dented.clone());
    let mut out = Vec::new();
    for (k, light) in lights.iter().enumerate() {
        let model = dented_surface.highlight_lines(light).expect("lines");
        let clean_model = &clean_models[k];
        // For each clean node, its neighbours along its polyline.
        let mut neighbours = vec![Vec::new(); clean_model.nodes.len()];
        for line in &clean_model.polylines {
            let n = line.nodes.len();
            for j in 0..n {
                if j + 1 < n || line.closed {
                    let (a, b) = (line.nodes[j], line.nodes[(j + 1) % n]);
                    neighbours[a as usize].push(b);
                    neighbours[b as usize].push(a);
                }
            }
        }
        for node in &model.nodes {
            let moved = match clean_model.find_node(node.site, node.m) {
                Some(c) => {
                    let d = clean_scores[k].node_spacing[c as usize] as f64;
                    let d = if d > 0.0 { d } else { light.spacing() };
                    let pc = clean_model.nodes[c as usize].position;
                    // Distance sideways: to the clean line's segments at the matching node.
                    let off = neighbours[c as usize]
                        .iter()
                        .map(|&b| point_segment(node.position, pc, clean_model.nodes[b as usize].position))
                        .fold(node.position.distance(pc), f64::min);
                    off >= fraction * d
                }
                None => false,
            };
            if moved {
                match node.site {
                    NodeSite::Vertex(v) => out.push(v),
                    NodeSite::Edge(e) => out.extend(clean_surface.topology().edges()[e as usize]),
                }
            }
        }
    }
    out.sort_unstable();
    out.dedup();
    out
}

fn point_segment(p: DVec3, a: DVec3, b: DVec3) -> f64 {
    let ab = b - a;
    let t = if ab.length_squared() > 0.0 { ((p - a).dot(ab) / ab.length_squared()).clamp(0.0, 1.0) } else { 0.0 };
    p.distance(a + ab * t)
}

#[test]
fn scores_do_not_depend_on_the_mesh_resolution_once_it_resolves_the_defect() {
    use sheen::core::testing::shapes::Defect;
    let d = Defect::Gauss { amp: 0.004, rho: 0.12 };
    let light =
        LightArray::new(DVec3::new(0.0, 0.0, 1.0), DVec3::Z, DVec3::new(1.0, 0.3, 0.0), 0.04, None).expect("light");
    let mut dented_scores = Vec::new();
    for n in [60, 120, 240] {
        let dented = shapes::height_field(n, n, (-1.0, 1.0), (-1.0, 1.0), 0.3, 7, move |x, y| {
            shapes::panel_height(x, y) + d.dz((0.1, -0.05), x, y)
        })
        .expect("mesh");
        let clean = shapes::height_field(n, n, (-1.0, 1.0), (-1.0, 1.0), 0.3, 7, shapes::panel_height).expect("mesh");
        let (_, _, dented_score) = score(&dented, std::slice::from_ref(&light));
        let (_, _, clean_score) = score(&clean, std::slice::from_ref(&light));
        assert!(clean_score[0].max_score() < 0.2 * DEFAULT_THRESHOLD, "n = {n}: clean {}", clean_score[0].max_score());
        dented_scores.push(dented_score[0].max_score());
    }
    // The dent spans 7, 14 and 29 edges across: the same score within 15 %, above the threshold.
    let reference = dented_scores[1];
    for s in &dented_scores {
        assert!(*s > DEFAULT_THRESHOLD && (s / reference - 1.0).abs() < 0.15, "{dented_scores:?}");
    }
}

/// `sheen inspect --feature-angle`: on a part with a design crease (two faces meeting at 62°) and a dent
/// on one face, the lines near the crease and the boundary are not scored, the runs on either side of the
/// crease are scored apart, and the dent is still the worst spot.
#[test]
fn with_the_crease_as_a_feature_the_runs_beside_it_are_scored_apart_and_the_dent_is_found() {
    let dent = |x: f64, y: f64| -0.03 * (-((x - 0.55).powi(2) + y * y) / (2.0 * 0.12 * 0.12)).exp();
    let mesh = shapes::height_field(61, 61, (-1.0, 1.0), (-1.0, 1.0), 0.0, 0, move |x, y| 0.6 * x.abs() + dent(x, y))
        .expect("mesh");
    let surface = Surface::new(mesh.clone());
    let light =
        LightArray::new(DVec3::new(0.0, 0.0, 3.0), DVec3::new(0.2, 0.1, 1.0), DVec3::new(0.6, 1.0, 0.0), 0.05, None)
            .expect("light");
    let model = surface.highlight_lines(&light).expect("lines");
    let features = sheen::core::irregularity::feature_mask(&mesh, surface.topology(), 45.0, 3);
    // The crease (x = 0) and the boundary with three rings around them, nothing else.
    let h = 2.0 / 60.0;
    for (v, p) in mesh.positions().iter().enumerate() {
        let from_edge = (1.0 - p.x.abs()).min(1.0 - p.y.abs());
        let expect = p.x.abs() < 3.5 * h || from_edge < 3.5 * h;
        assert_eq!(features[v], expect, "vertex at {p}");
    }
    let scores = score_lines_with(mesh.positions(), surface.topology(), surface.normals(), &model, &features);
    let mut worst = (0.0f32, DVec3::ZERO);
    for (k, node) in model.nodes.iter().enumerate() {
        if node.position.x.abs() < 2.0 * h {
            assert_eq!(scores.node_score[k], 0.0, "a node on the crease is scored");
        }
        if scores.node_score[k] > worst.0 {
            worst = (scores.node_score[k], node.position);
        }
    }
    assert!(f64::from(worst.0) > DEFAULT_THRESHOLD, "the dent scores {}", worst.0);
    assert!((worst.1 - DVec3::new(0.55, 0.0, worst.1.z)).length() < 0.3, "the worst spot is at {}", worst.1);
}

/// Issue 17 ("tessellation is not a defect"): the zigzag the triangles put into the lines is measured
/// apart from the score. The in-house surfaces, finely and evenly tessellated, stay far below the
/// threshold, so the default threshold decides alone there (every defect of
/// `the_worst_spot_is_on_the_defect...` is still listed); the same part tessellated with long thin
/// triangles, each spanning several spacings, zigzags several times more, its spots are listed from that
/// zigzag, not from the threshold, and its lines, zigzagging more than the threshold, are judged in units
/// of their own zigzag: the clean part lists no spot either way.
#[test]
fn the_tessellations_zigzag_is_measured_apart_and_raises_the_threshold_only_above_it() {
    use sheen::core::irregularity::threshold_above_zigzag;
    let mut fine = Vec::new();
    for case in builtin_cases().expect("cases") {
        let (_, _, scores) = score(&case.dented, &case.lights);
        for s in &scores {
            assert!(s.tessellation_wiggle > 0.0, "{}: no zigzag measured", case.name);
            fine.push((case.name.clone(), s.tessellation_wiggle));
        }
        assert_eq!(threshold_above_zigzag(DEFAULT_THRESHOLD, &scores), DEFAULT_THRESHOLD, "{}", case.name);
    }
    let finest = fine.iter().map(|(_, w)| *w).fold(0.0, f64::max);
    assert!(finest < 0.5 * DEFAULT_THRESHOLD, "the in-house surfaces zigzag up to {finest}: {fine:?}");
    // The demo panel's surface over a 181 × 9 grid: triangles as long as a fifth of the panel across the lines.
    let even =
        shapes::height_field(121, 65, (-1.5, 1.5), (-0.8, 0.8), 0.3, 7, shapes::demo_panel_height).expect("mesh");
    let thin = shapes::height_field(181, 9, (-1.5, 1.5), (-0.8, 0.8), 0.3, 7, shapes::demo_panel_height).expect("mesh");
    let light = app_light(&even, true);
    let (_, _, even_scores) = score(&even, &[light]);
    let (_, _, thin_scores) = score(&thin, &[light]);
    let (w_even, w_thin) = (even_scores[0].tessellation_wiggle, thin_scores[0].tessellation_wiggle);
    assert!(w_thin > 3.0 * w_even, "long thin triangles zigzag {w_thin}, even ones {w_even}");
    let raised = threshold_above_zigzag(0.0, &thin_scores);
    assert_eq!(raised, w_thin);
    // The clean part lists no spot however it is tessellated: its thin triangles' zigzag is above the
    // threshold, and its lines are judged in units of it.
    let listed_from = threshold_above_zigzag(DEFAULT_THRESHOLD, &thin_scores);
    assert!(thin_scores[0].max_score() < listed_from, "thin: {} ≥ {listed_from}", thin_scores[0].max_score());
    assert!(even_scores[0].max_score() < DEFAULT_THRESHOLD, "even: {}", even_scores[0].max_score());
    assert_eq!(threshold_above_zigzag(2.0 * w_thin, &thin_scores), 2.0 * w_thin, "a higher threshold stays");
}
