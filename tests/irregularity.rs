//! The irregularity finder against known ground truth: the quality benchmark's defects (whose clean surfaces
//! are known) and the clean surfaces themselves, with the benchmark's light arrays and with the app's.

use glam::DVec3;
use sheen::cli::builtin_cases;
use sheen::core::fairing::region::movable_vertices;
use sheen::core::highlight::NodeSite;
use sheen::core::irregularity::{find_spots, score_lines, suggest_region, LineScores, Spot, DEFAULT_THRESHOLD};
use sheen::core::{shapes, LightArray, Mesh, Surface};

/// Scores every light array on `mesh`; returns the surface, the models and their scores.
fn score(mesh: &Mesh, lights: &[LightArray]) -> (Surface, Vec<sheen::core::highlight::HighlightModel>, Vec<LineScores>) {
    let surface = Surface::new(mesh.clone());
    let models: Vec<_> = lights.iter().map(|l| surface.highlight_lines(l).expect("lines")).collect();
    let scores =
        models.iter().map(|m| score_lines(mesh.positions(), surface.topology(), surface.normals(), m)).collect();
    (surface, models, scores)
}

/// The spot "Suggest region" works on: the worst above the threshold, else the worst of all.
fn worst_spot(surface: &Surface, models: &[sheen::core::highlight::HighlightModel], scores: &[LineScores]) -> Spot {
    let pairs: Vec<_> = models.iter().zip(scores).collect();
    let above = find_spots(surface.topology(), &pairs, DEFAULT_THRESHOLD, 1);
    above.into_iter().next().or_else(|| find_spots(surface.topology(), &pairs, 0.0, 1).into_iter().next()).expect("a spot")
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

#[test]
fn the_worst_spot_is_on_the_defect_and_the_suggested_region_lets_all_of_it_move() {
    let mut cases: Vec<(String, Mesh, Mesh, Vec<LightArray>)> =
        builtin_cases().expect("cases").into_iter().map(|c| (c.name, c.dented, c.clean, c.lights)).collect();
    let (demo, clean) = (shapes::demo_panel(181).expect("demo"), demo_clean());
    for along_y in [false, true] {
        cases.push((format!("demo along_y={along_y}"), demo.clone(), clean.clone(), vec![app_light(&demo, along_y)]));
    }
    let mut above = 0;
    for (name, dented, clean, lights) in &cases {
        let (surface, models, scores) = score(dented, lights);
        let spot = worst_spot(&surface, &models, &scores);
        above += usize::from(spot.score >= DEFAULT_THRESHOLD);
        let disp: Vec<f64> = dented.positions().iter().zip(clean.positions()).map(|(a, b)| a.distance(*b)).collect();
        // The demo has two defects (a dent and a ripple): the spot must cover the one it is on.
        let on_defect = |v: u32, fraction: f64| {
            let p = dented.positions()[v as usize];
            let top = disp
                .iter()
                .zip(dented.positions())
                .filter(|(_, q)| q.distance(p) < 0.5)
                .map(|(d, _)| *d)
                .fold(0.0, f64::max);
            disp[v as usize] > fraction * top
        };
        let peak_vertex = spot.vertices[0];
        assert!(
            spot.vertices.iter().any(|&v| on_defect(v, 0.05)),
            "{name}: the worst spot (score {:.3}, at {:?}) is not on the defect (vertex {peak_vertex})",
            spot.score,
            spot.peak_world
        );
        let suggestion = suggest_region(dented.positions(), surface.topology(), &spot).expect("suggestion");
        assert_eq!(suggestion.uncovered, 0, "{name}");
        let movable = movable_vertices(&suggestion.region, surface.topology()).expect("movable");
        assert_eq!(movable.len(), suggestion.movable, "{name}");
        let near_spot = |v: u32| dented.positions()[v as usize].distance(spot.center_world) < 0.5;
        for (fraction, share) in [(0.25, 1.0), (0.10, 0.9)] {
            let defect: Vec<u32> =
                (0..disp.len() as u32).filter(|&v| near_spot(v) && on_defect(v, fraction)).collect();
            let covered = defect.iter().filter(|v| movable.binary_search(v).is_ok()).count();
            assert!(
                covered as f64 >= share * defect.len() as f64,
                "{name}: the movable set covers {covered} of the {} vertices displaced by {}% or more",
                defect.len(),
                fraction * 100.0
            );
        }
    }
    // Most benchmark defects score above the threshold too (the broad dents on the strongly curved fender
    // and on the coarse mesh are the exceptions: their lines bend by little more than a fair line's).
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
    let light = LightArray::new(l.origin() * s, l.plane_normal(), l.direction(), l.spacing() * s, l.count())
        .expect("light");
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
