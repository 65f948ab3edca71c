//! End-to-end fairing tests: quality on a defect with known ground truth, locality, units, baseline,
//! errors, cancellation, determinism.

use std::sync::atomic::AtomicBool;

use glam::DVec3;
use sheen::core::fairing::choice::Candidate;
use sheen::core::fairing::quality::line_deviation;
use sheen::core::fairing::{fair, FairingError, FairingParams, Method, Region, RegionError};
use sheen::core::highlight::NodeSite;
use sheen::core::testing::shapes::{self, Defect};
use sheen::core::{LightArray, Mesh, Surface, Topology};

struct Case {
    clean: Mesh,
    dented: Mesh,
    region: Region,
    light: LightArray,
}

/// The benchmark's panel with a Gaussian dent, at a test-friendly resolution, scaled by `scale`.
fn dent_case(n: usize, scale: f64) -> Case {
    let defect = Defect::Gauss { amp: 0.006, rho: 0.15 };
    let center = (0.1, -0.05);
    let make = |with: bool| {
        let m = shapes::height_field(n, n, (-1.0, 1.0), (-1.0, 1.0), 0.3, 5, move |x, y| {
            shapes::panel_height(x, y) + if with { defect.dz(center, x, y) } else { 0.0 }
        })
        .expect("mesh");
        Mesh::new(m.positions().iter().map(|p| *p * scale).collect(), m.triangles().to_vec()).expect("mesh")
    };
    let clean = make(false);
    let dented = make(true);
    let c = DVec3::new(center.0, center.1, shapes::panel_height(center.0, center.1)) * scale;
    let region = Region::from_sphere(dented.positions(), c, 0.36 * scale).expect("region");
    let light = LightArray::new(DVec3::new(0.0, 0.0, scale), DVec3::Z, DVec3::new(1.0, 0.3, 0.0), 0.04 * scale, None)
        .expect("light");
    Case { clean, dented, region, light }
}

fn inside(region: &Region) -> impl Fn(NodeSite, &Topology) -> bool + '_ {
    move |site, topo| region.contains_site(site, topo)
}

fn deviation_over_s(mesh: &Mesh, case: &Case) -> f64 {
    let surface = Surface::new(mesh.clone());
    let clean = Surface::new(case.clean.clone());
    let model = surface.highlight_lines(&case.light).expect("model");
    let reference = clean.highlight_lines(&case.light).expect("model");
    line_deviation(&model, &reference, inside(&case.region), surface.topology()).rms / case.light.spacing()
}

fn run(case: &Case, params: &FairingParams) -> Result<sheen::core::fairing::FairingOutcome, FairingError> {
    let surface = Surface::new(case.dented.clone());
    fair(&surface, &case.region, &[case.light], params, &mut |_| {}, &AtomicBool::new(false))
}

#[test]
fn highlight_fairing_removes_a_dent_and_only_moves_movable_vertices() {
    let case = dent_case(70, 1.0);
    let before = deviation_over_s(&case.dented, &case);
    let mut iterations_seen = 0;
    let surface = Surface::new(case.dented.clone());
    let outcome = fair(
        &surface,
        &case.region,
        &[case.light],
        &FairingParams::default(),
        &mut |p| {
            iterations_seen += 1;
            assert_eq!(p.vertices.len(), p.positions.len());
            assert!(p.figures.f.is_finite());
        },
        &AtomicBool::new(false),
    )
    .expect("fairing");
    let report = &outcome.report;
    assert!(report.converged, "{:?}", report.iterations.last());
    assert_eq!(iterations_seen, report.iterations.len() - 1);
    assert!(report.crossing_runs > 5 && report.runs_without_target.is_empty());
    // F decreases monotonically (the line search only accepts decreasing steps).
    for w in report.iterations.windows(2) {
        assert!(w[1].f <= w[0].f, "{} then {}", w[0].f, w[1].f);
    }
    let mut faired = case.dented.clone();
    faired.set_positions(outcome.positions.clone()).expect("positions");
    let after = deviation_over_s(&faired, &case);
    assert!(after < 0.25 * before, "deviation {before:.4} -> {after:.4} (in spacings)");
    // Bit-identical outside the movable set, and movable vertices are inside the region.
    let topo = Topology::new(&case.dented);
    let movable = sheen::core::fairing::region::movable_vertices(&case.region, &topo).expect("movable");
    let mut is_movable = vec![false; case.dented.vertex_count()];
    for &v in &movable {
        is_movable[v as usize] = true;
    }
    let mut moved = 0;
    for (v, (a, b)) in case.dented.positions().iter().zip(&outcome.positions).enumerate() {
        if is_movable[v] {
            moved += (a != b) as usize;
        } else {
            assert_eq!(a.to_array().map(f64::to_bits), b.to_array().map(f64::to_bits), "vertex {v} outside moved");
        }
    }
    assert!(moved > movable.len() / 2);
    // No triangle flipped.
    for t in case.dented.triangles() {
        let [a, b, c] = t.map(|i| i as usize);
        let p = case.dented.positions();
        let q = &outcome.positions;
        let n0 = (p[b] - p[a]).cross(p[c] - p[a]);
        let n1 = (q[b] - q[a]).cross(q[c] - q[a]);
        assert!(n0.dot(n1) > 0.0);
    }
}

#[test]
fn scaling_the_case_by_1000_scales_the_result() {
    let unit = dent_case(40, 1.0);
    let mm = dent_case(40, 1000.0);
    let a = run(&unit, &FairingParams::default()).expect("fair");
    let b = run(&mm, &FairingParams::default()).expect("fair");
    assert_eq!(a.report.movable_vertices, b.report.movable_vertices);
    assert_eq!(a.report.iterations.len(), b.report.iterations.len());
    for (p, q) in a.positions.iter().zip(&b.positions) {
        assert!((*p * 1000.0 - *q).length() < 1e-6 * 1000.0, "{p} vs {q}");
    }
    for (x, y) in a.report.iterations.iter().zip(&b.report.iterations) {
        assert!((x.f - y.f).abs() <= 1e-6 * x.f.abs().max(1e-12), "F {} vs {}", x.f, y.f);
    }
}

#[test]
fn bilaplacian_restores_a_plane_exactly() {
    // A compactly supported bump on a plane, well inside the movable set. All three coordinates solve
    // Δ²f = 0 with the same operator, and the fixed data satisfies z = 0.2x − 0.1y, so by linearity the
    // solution lies exactly on that plane.
    let bumped = shapes::height_field(30, 30, (-1.0, 1.0), (-1.0, 1.0), 0.3, 3, |x, y| {
        0.2 * x - 0.1 * y + 0.05 * (1.0 - (x * x + y * y) / 0.1).max(0.0).powi(3)
    })
    .expect("mesh");
    let region = Region::from_sphere(bumped.positions(), DVec3::ZERO, 0.6).expect("region");
    let surface = Surface::new(bumped.clone());
    let params = FairingParams { method: Method::Bilaplacian, ..FairingParams::default() };
    let out = fair(&surface, &region, &[], &params, &mut |_| {}, &AtomicBool::new(false)).expect("fair");
    let movable = out.report.movable_vertices;
    assert!(movable > 50);
    let mut checked = 0;
    for (p, q) in bumped.positions().iter().zip(&out.positions) {
        if p != q {
            assert!((q.z - (0.2 * q.x - 0.1 * q.y)).abs() < 1e-9, "{q} is off the plane");
            checked += 1;
        }
    }
    assert!(checked > movable / 2);
}

#[test]
fn crossed_light_arrays_are_faired_together() {
    let case = dent_case(50, 1.0);
    let second =
        LightArray::new(DVec3::new(0.0, 0.0, 1.0), DVec3::Z, DVec3::new(-0.3, 1.0, 0.0), 0.04, None).expect("light");
    let surface = Surface::new(case.dented.clone());
    let out = fair(
        &surface,
        &case.region,
        &[case.light, second],
        &FairingParams::default(),
        &mut |_| {},
        &AtomicBool::new(false),
    )
    .expect("fair");
    let single = run(&case, &FairingParams::default()).expect("fair");
    assert!(out.report.crossing_runs > single.report.crossing_runs);
    assert!(out.report.iterations[0].f_diff > single.report.iterations[0].f_diff);
    let last = out.report.iterations.last().expect("iterations");
    assert!(last.f_diff < 0.5 * out.report.iterations[0].f_diff);
}

#[test]
fn errors_are_clear_and_cancel_changes_nothing() {
    let case = dent_case(40, 1.0);
    let surface = Surface::new(case.dented.clone());
    let tiny = Region::from_sphere(case.dented.positions(), case.dented.positions()[820], 0.05).expect("region");
    let err = fair(&surface, &tiny, &[case.light], &FairingParams::default(), &mut |_| {}, &AtomicBool::new(false))
        .expect_err("no movable vertices");
    assert!(matches!(err, FairingError::Region(RegionError::NoMovable { .. })), "{err}");
    assert!(err.to_string().contains("enlarge the region"), "{err}");
    let empty = Region::from_vertices(case.dented.vertex_count(), &[]).expect("region");
    assert!(matches!(
        fair(&surface, &empty, &[case.light], &FairingParams::default(), &mut |_| {}, &AtomicBool::new(false)),
        Err(FairingError::Region(RegionError::Empty))
    ));
    let bad = FairingParams { w_diff: f64::NAN, ..FairingParams::default() };
    assert!(matches!(run(&case, &bad), Err(FairingError::Parameters(_))));
    assert!(matches!(
        fair(&surface, &case.region, &[], &FairingParams::default(), &mut |_| {}, &AtomicBool::new(false)),
        Err(FairingError::NoLight)
    ));
    let cancelled = AtomicBool::new(true);
    let err = fair(&surface, &case.region, &[case.light], &FairingParams::default(), &mut |_| {}, &cancelled)
        .expect_err("cancelled");
    assert_eq!(err, FairingError::Cancelled);
}

#[test]
fn region_touching_the_mesh_boundary_keeps_the_boundary_fixed() {
    let case = dent_case(40, 1.0);
    let corner = Region::from_sphere(case.dented.positions(), DVec3::new(-1.0, -1.0, 0.0), 0.7).expect("region");
    let surface = Surface::new(case.dented.clone());
    let out = fair(&surface, &corner, &[case.light], &FairingParams::default(), &mut |_| {}, &AtomicBool::new(false))
        .expect("fair");
    let topo = Topology::new(&case.dented);
    for (v, (a, b)) in case.dented.positions().iter().zip(&out.positions).enumerate() {
        if topo.is_boundary_vertex(v) {
            assert_eq!(a, b);
        }
    }
}

#[test]
fn runs_are_deterministic() {
    let case = dent_case(40, 1.0);
    let a = run(&case, &FairingParams::default()).expect("fair");
    let b = run(&case, &FairingParams::default()).expect("fair");
    let bits = |p: &[DVec3]| p.iter().flat_map(|v| v.to_array().map(f64::to_bits)).collect::<Vec<u64>>();
    assert_eq!(bits(&a.positions), bits(&b.positions));
}

#[test]
fn a_region_spanning_a_crease_is_reported() {
    // A roof: two planes meeting at x = 0 at about 44°, with a grid column exactly on the ridge.
    let roof =
        shapes::height_field(41, 41, (-1.0, 1.0), (-1.0, 1.0), 0.0, 0, |x, _| 0.3 - 0.4 * x.abs()).expect("mesh");
    let region = Region::from_sphere(roof.positions(), DVec3::new(0.05, 0.0, 0.3), 0.45).expect("region");
    let light =
        LightArray::new(DVec3::new(0.0, 0.0, 1.0), DVec3::Z, DVec3::new(0.3, 1.0, 0.0), 0.03, None).expect("light");
    let out =
        fair(&Surface::new(roof), &region, &[light], &FairingParams::default(), &mut |_| {}, &AtomicBool::new(false))
            .expect("fair");
    assert!(out.report.crease_edges >= 10, "{}", out.report.crease_edges);
    let smooth = run(&dent_case(40, 1.0), &FairingParams::default()).expect("fair");
    assert_eq!(smooth.report.crease_edges, 0);
}

#[test]
fn willmore_energy_of_a_unit_sphere_is_four_pi_and_scale_invariant() {
    use sheen::core::fairing::quality::willmore_energy;
    for r in [1.0, 1000.0] {
        let mesh = shapes::uv_sphere(DVec3::ZERO, r, 60, 120).expect("sphere");
        let surface = Surface::new(mesh);
        let all = Region::from_vertices(
            surface.mesh().vertex_count(),
            &(0..surface.mesh().vertex_count() as u32).collect::<Vec<_>>(),
        )
        .expect("region");
        let w = willmore_energy(surface.mesh(), surface.topology(), &all);
        assert!((w / (4.0 * std::f64::consts::PI) - 1.0).abs() < 0.02, "radius {r}: W = {w}");
    }
}

/// The default target mode predicts the surface without the defect and takes its lines where the two
/// predictions agree: on the benchmark's smooth panels (the round dent and the elongated scratch, which
/// the OGH curves followed badly and the bi-Laplacian baseline beat) and on the strongly curved fender,
/// whose fill runs along the ridge. It names what it chose.
///
/// Regression: with an isotropic fill the fender's prediction rounded the ridge off (its two predictions
/// spread 0.084 s), the default kept the OGH curves, and the result was twice the baseline's error
/// (0.0351 s against 0.0184 s).
#[test]
fn auto_targets_predict_on_smooth_panels_and_along_the_fender_ridge() {
    use sheen::core::fairing::TargetSource;
    use sheen::core::testing::builtin_cases;
    let cases = builtin_cases().expect("cases");
    let cancel = AtomicBool::new(false);
    let chosen = |name: &str, mode: TargetSource, method: Method| {
        let case = cases.iter().find(|c| c.name == name).expect("case");
        let surface = Surface::new(case.dented.clone());
        let params = FairingParams { target_source: mode, method, max_iterations: 20, ..FairingParams::default() };
        let out = fair(&surface, &case.region, &case.lights, &params, &mut |_| {}, &cancel).expect("fair");
        let faired = Mesh::new(out.positions.clone(), case.dented.triangles().to_vec()).expect("mesh");
        let clean = Surface::new(case.clean.clone());
        let model = Surface::new(faired).highlight_lines(&case.lights[0]).expect("lines");
        let reference = clean.highlight_lines(&case.lights[0]).expect("lines");
        let error = line_deviation(&model, &reference, inside(&case.region), surface.topology()).rms;
        (out.report.params.target_source, out.report.target_choice, error / case.lights[0].spacing())
    };
    assert_eq!(FairingParams::default().target_source, TargetSource::Auto);
    for name in ["panel-gauss", "elongated-scratch", "panel-scratch", "fender-gauss"] {
        let (mode, choice, auto_error) = chosen(name, TargetSource::Auto, Method::Highlight);
        assert_eq!(mode, TargetSource::Predicted, "{name}: {choice:?}");
        let choice = choice.expect("a validated choice");
        // Every candidate was scored on the hidden band, and the chosen one scored best, or second to the
        // baseline's fill where the defect reaches the fixed rings it rests on (validation::tail_of_baseline).
        assert!(choice.candidates.len() >= 5, "{name}: {choice:?}");
        assert!(
            !choice.do_no_harm && choice.change.is_some_and(|c| c > 3.0 * choice.validation_error),
            "{name}: {choice:?}"
        );
        let (mode, _, ogh_error) = chosen(name, TargetSource::Ogh, Method::Highlight);
        assert_eq!(mode, TargetSource::Ogh, "an explicit mode is kept");
        let (_, _, baseline_error) = chosen(name, TargetSource::Auto, Method::Bilaplacian);
        assert!(auto_error < 0.75 * ogh_error, "{name}: predicted {auto_error:.4} s vs OGH {ogh_error:.4} s");
        assert!(auto_error < 0.75 * baseline_error, "{name}: {auto_error:.4} s vs baseline {baseline_error:.4} s");
        println!("{name}: {} ({:.4} s)", choice.chosen.name(), auto_error);
    }
    // Asked for explicitly, the field targets are kept, and on the elongated region they still beat the
    // OGH curves, which two end tangents cannot steer along the long runs.
    let (mode, _, field_error) = chosen("elongated-scratch", TargetSource::Field, Method::Highlight);
    assert_eq!(mode, TargetSource::Field);
    let (_, _, ogh_error) = chosen("elongated-scratch", TargetSource::Ogh, Method::Highlight);
    assert!(field_error < 0.25 * ogh_error, "field {field_error:.4} s vs OGH {ogh_error:.4} s");
}

/// The trust test on curved shapes. Dents in cylinders of radius 2 and 0.5 take the predicted targets,
/// filled along the axis, and beat the OGH curves (with an isotropic fill the radius-0.5 cylinder's two
/// predictions spread 0.28 s and it kept the OGH curves). On a sphere of radius 0.75, which bends alike in
/// every direction, the fill cannot follow it at the region's scale: the two predictions spread, and the
/// default keeps the OGH curves, which do better there.
#[test]
fn auto_targets_on_curved_shapes_trust_the_prediction_only_where_the_fill_follows_the_shape() {
    use sheen::core::fairing::TargetSource;
    let cancel = AtomicBool::new(false);
    let dent = |q: DVec3, n: DVec3, center: DVec3| q - n * 0.004 * (-(q.distance(center) / 0.12).powi(2)).exp();
    let mut shapes_cases = Vec::new();
    for (radius, segments) in [(2.0f64, 320usize), (0.5, 240)] {
        let clean = shapes::cylinder_x(radius, (-1.5, 1.5), segments, 120).expect("mesh");
        let center = DVec3::new(0.1, 0.0, radius);
        let dented: Vec<DVec3> =
            clean.positions().iter().map(|&q| dent(q, DVec3::new(0.0, q.y, q.z).normalize(), center)).collect();
        shapes_cases.push((format!("cylinder of radius {radius}"), clean, dented, center, TargetSource::Predicted));
    }
    let clean = shapes::uv_sphere(DVec3::ZERO, 0.75, 75, 150).expect("mesh");
    let center = DVec3::new(0.3, 0.0, 1.0).normalize() * 0.75;
    let dented: Vec<DVec3> = clean.positions().iter().map(|&q| dent(q, q.normalize(), center)).collect();
    shapes_cases.push(("sphere of radius 0.75".to_string(), clean, dented, center, TargetSource::Ogh));
    for (name, clean, dented_positions, center, expected) in shapes_cases {
        let dented = Mesh::new(dented_positions, clean.triangles().to_vec()).expect("mesh");
        let region = Region::from_sphere(dented.positions(), center, 0.264).expect("region");
        let light =
            LightArray::new(DVec3::new(0.0, 0.0, 3.0), DVec3::Z, DVec3::new(1.0, 0.3, 0.0), 0.04, None).expect("light");
        let surface = Surface::new(dented.clone());
        let reference = Surface::new(clean.clone()).highlight_lines(&light).expect("lines");
        let error = |mode: TargetSource| {
            let params = FairingParams { target_source: mode, ..FairingParams::default() };
            let out = fair(&surface, &region, &[light], &params, &mut |_| {}, &cancel).expect("fair");
            let faired = Surface::new(Mesh::new(out.positions, dented.triangles().to_vec()).expect("mesh"));
            let model = faired.highlight_lines(&light).expect("lines");
            let e = line_deviation(&model, &reference, inside(&region), faired.topology()).rms / light.spacing();
            (out.report.params.target_source, out.report.target_choice, e)
        };
        let (mode, choice, auto) = error(TargetSource::Auto);
        println!("{name}: {mode:?} {auto:.4} s, {choice:?}");
        let (_, _, predicted) = error(TargetSource::Predicted);
        let (_, _, ogh) = error(TargetSource::Ogh);
        match expected {
            TargetSource::Predicted => {
                assert!(predicted < 0.75 * ogh, "{name}: {predicted:.4} s vs OGH {ogh:.4} s")
            }
            _ => assert!(ogh < predicted, "{name}: OGH {ogh:.4} s vs predicted {predicted:.4} s"),
        }
        println!("{name}: predicted {predicted:.4} s, OGH {ogh:.4} s");
        // The validation takes the surface's fill along the cylinders, where it follows the shape.
        if expected == TargetSource::Predicted {
            assert_eq!(mode, TargetSource::Predicted, "{name}: {choice:?}");
        }
        // Whatever it takes, it stays close to the better of the two.
        assert!(auto <= 1.3 * ogh.min(predicted), "{name}: auto {auto:.4} s");
    }
}

/// A dent on the fender's flank, where the cross-section's curvature changes sign: the fill still runs
/// along the ridge and beats the baseline.
///
/// Regression: the stiffness tensor came from a quadratic fitted to the band around the region, whose
/// curvature across averaged out over the flank (ratio 0.36): the two predictions spread 0.09 s, and the
/// default kept the OGH curves at twice the baseline's error (0.0532 s against 0.0263 s).
#[test]
fn a_dent_on_the_fender_flank_is_predicted_along_the_ridge() {
    use sheen::core::fairing::TargetSource;
    use sheen::core::testing::shapes::Defect;
    fn fender(x: f64, y: f64) -> f64 {
        0.45 * (-(x * x) / 0.35).exp() * (1.0 - 0.15 * y * y) + 0.05 * y
    }
    let (cx, cy) = (0.42, -0.2);
    let defect = Defect::Gauss { amp: 0.004, rho: 0.12 };
    let grid = |f: &dyn Fn(f64, f64) -> f64| shapes::height_field(140, 140, (-1.0, 1.0), (-1.0, 1.0), 0.3, 11, f);
    let clean = grid(&fender).expect("mesh");
    let dented = grid(&|x, y| fender(x, y) + defect.dz((cx, cy), x, y)).expect("mesh");
    let region = Region::from_sphere(dented.positions(), DVec3::new(cx, cy, fender(cx, cy)), 0.264).expect("region");
    let light =
        LightArray::new(DVec3::new(0.0, 0.0, 1.0), DVec3::Z, DVec3::new(1.0, 0.3, 0.0), 0.04, None).expect("light");
    let surface = Surface::new(dented.clone());
    let reference = Surface::new(clean).highlight_lines(&light).expect("lines");
    let cancel = AtomicBool::new(false);
    let run = |method: Method| {
        let params = FairingParams { method, ..FairingParams::default() };
        let out = fair(&surface, &region, &[light], &params, &mut |_| {}, &cancel).expect("fair");
        let faired = Surface::new(Mesh::new(out.positions, dented.triangles().to_vec()).expect("mesh"));
        let model = faired.highlight_lines(&light).expect("lines");
        let e = line_deviation(&model, &reference, inside(&region), faired.topology()).rms / light.spacing();
        (out.report, e)
    };
    let (report, auto) = run(Method::Highlight);
    let (_, baseline) = run(Method::Bilaplacian);
    let choice = report.target_choice.expect("a validated choice");
    println!("flank: {:?} {auto:.4} s vs baseline {baseline:.4} s: {choice:?}", report.params.target_source);
    assert_eq!(report.params.target_source, TargetSource::Predicted, "{choice:?}");
    assert!(auto < 0.75 * baseline, "{auto:.4} s vs baseline {baseline:.4} s");
}

/// Predicted targets asked for where no prediction can be made (a light array whose plane stands almost
/// upright on the panel, so that the normals turn from one side of it to the other inside the region and
/// the highlight distance jumps through infinity): the fairing falls back to the OGH curves and says so
/// in the report, instead of failing.
#[test]
fn predicted_targets_without_a_prediction_fall_back_to_the_ogh_curves() {
    use sheen::core::fairing::TargetSource;
    let case = dent_case(40, 1.0);
    let grazing = LightArray::new(DVec3::new(0.0, 0.0, 1.0), DVec3::X, DVec3::Y, 0.04, None).expect("light");
    let params =
        FairingParams { target_source: TargetSource::Predicted, max_iterations: 5, ..FairingParams::default() };
    let surface = Surface::new(case.dented.clone());
    let out = fair(&surface, &case.region, &[grazing], &params, &mut |_| {}, &AtomicBool::new(false)).expect("fair");
    assert_eq!(out.report.params.target_source, TargetSource::Ogh);
    assert!(out.report.prediction.is_none());
}

/// A defect that folds triangles over (a vertex pushed past its neighbours): the result unfolds them, as
/// CGAL's fair does, and no other triangle turns against the input's orientation.
#[test]
fn a_folded_input_is_unfolded_and_nothing_else_flips() {
    use sheen::core::fairing::TargetSource;
    let case = dent_case(40, 1.0);
    let mut p = case.dented.positions().to_vec();
    // The vertex nearest the region's centroid, pushed sideways by 1.6 edge lengths: its star folds.
    let inside: Vec<usize> = (0..p.len()).filter(|&v| case.region.contains(v as u32)).collect();
    let mid = inside.iter().map(|&v| p[v]).sum::<DVec3>() / inside.len() as f64;
    let centre = inside
        .iter()
        .copied()
        .min_by(|&a, &b| p[a].distance(mid).total_cmp(&p[b].distance(mid)))
        .expect("a region vertex");
    let edge = 2.0 / 39.0;
    p[centre].x += 1.6 * edge;
    let folded = Mesh::new(p, case.dented.triangles().to_vec()).expect("mesh");
    let surface = Surface::new(folded.clone());
    let facing_up = |positions: &[DVec3]| {
        folded
            .triangles()
            .iter()
            .filter(|t| {
                let [a, b, c] = t.map(|i| positions[i as usize]);
                (b - a).cross(c - a).z <= 0.0
            })
            .count()
    };
    assert!(facing_up(folded.positions()) > 0, "the input is folded");
    for mode in [TargetSource::Auto, TargetSource::Ogh] {
        let params = FairingParams { target_source: mode, ..FairingParams::default() };
        let out =
            fair(&surface, &case.region, &[case.light], &params, &mut |_| {}, &AtomicBool::new(false)).expect("fair");
        assert!(out.report.folded_input_faces > 0, "{mode:?}: the fold was not seen");
        assert_eq!(
            facing_up(&out.positions),
            0,
            "{mode:?}: a triangle still faces down: {:?} folded {} reversed {} movable {}",
            out.report.params.target_source,
            out.report.folded_input_faces,
            out.report.reversed_faces,
            out.report.movable_vertices
        );
        assert_eq!(out.report.reversed_faces, 0, "{mode:?}");
        assert!(!out.report.target_choice.is_some_and(|c| c.do_no_harm), "{mode:?}: a fold is always undone");
    }
}

/// With a free border every region vertex off the mesh boundary moves (as CGAL frees them) and nothing
/// outside the region does; with the default border only the vertices three rings in move.
#[test]
fn a_free_border_moves_the_whole_region_and_nothing_outside() {
    use sheen::core::fairing::Border;
    let case = dent_case(40, 1.0);
    let surface = Surface::new(case.dented.clone());
    for method in [Method::Highlight, Method::Bilaplacian] {
        let free = FairingParams { method, border: Border::Free, ..FairingParams::default() };
        let fixed = FairingParams { method, ..FairingParams::default() };
        let cancel = AtomicBool::new(false);
        let a = fair(&surface, &case.region, &[case.light], &free, &mut |_| {}, &cancel).expect("fair");
        let b = fair(&surface, &case.region, &[case.light], &fixed, &mut |_| {}, &cancel).expect("fair");
        assert_eq!(a.report.movable_vertices, case.region.len(), "{method:?}");
        assert!(b.report.movable_vertices < a.report.movable_vertices);
        for (v, (q, p)) in a.positions.iter().zip(case.dented.positions()).enumerate() {
            if !case.region.contains(v as u32) {
                assert!(q == p, "{method:?}: vertex {v} outside the region moved");
            }
        }
    }
}

/// A free border's check on the band next to the region reads the fixed rings' validation alone
/// (`fairing::validate_candidates`), not their whole run: it must score every candidate exactly as the
/// fixed rings' run does, or the free border's verdict would change with the shortcut.
#[test]
fn the_validation_alone_scores_the_candidates_as_the_whole_run_does() {
    use sheen::core::fairing::{prepare, validate_candidates, Border, TargetSource};
    let case = dent_case(40, 1.0);
    let surface = Surface::new(case.dented.clone());
    let cancel = AtomicBool::new(false);
    let params = FairingParams { target_source: TargetSource::Auto, ..FairingParams::default() };
    let run = fair(&surface, &case.region, &[case.light], &params, &mut |_| {}, &cancel).expect("fair");
    let reported = run.report.target_choice.expect("the run validated its candidates");
    let prepared = prepare(&surface, &case.region, &[case.light], Border::Fixed).expect("prepare");
    let alone = validate_candidates(&surface, &prepared, &[case.light], &cancel).expect("validate").expect("scores");
    assert!(!reported.candidates.is_empty());
    assert_eq!(alone.candidates.len(), reported.candidates.len());
    for (a, r) in alone.candidates.iter().zip(&reported.candidates) {
        assert_eq!(a.candidate, r.candidate);
        // Bit for bit: the same fills, the same lines, the same sums.
        assert_eq!(a.validation_error.map(f64::to_bits), r.validation_error.map(f64::to_bits), "{:?}", a.candidate);
        assert_eq!(a.samples, r.samples, "{:?}", a.candidate);
    }
}

/// A crease of the part that runs through the region (a roof ridge, 90°) is the design: its vertices stay
/// where they are while the dent beside it is faired.
#[test]
fn a_design_crease_through_the_region_is_kept() {
    let roof = |x: f64, _y: f64| 1.0 - x.abs();
    let dent = |x: f64, y: f64| roof(x, y) - 0.01 * (-((x - 0.12).powi(2) + y * y) / 0.08f64.powi(2)).exp();
    let dented = shapes::height_field(61, 61, (-1.0, 1.0), (-1.0, 1.0), 0.0, 1, dent).expect("mesh");
    let region = Region::from_sphere(dented.positions(), DVec3::new(0.1, 0.0, roof(0.1, 0.0)), 0.3).expect("region");
    let light =
        LightArray::new(DVec3::new(0.0, 0.0, 2.0), DVec3::Z, DVec3::new(0.3, 1.0, 0.0), 0.03, None).expect("light");
    let surface = Surface::new(dented.clone());
    for method in [Method::Highlight, Method::Bilaplacian] {
        let params = FairingParams { method, ..FairingParams::default() };
        let out = fair(&surface, &region, &[light], &params, &mut |_| {}, &AtomicBool::new(false)).expect("fair");
        let mut moved = 0;
        for (v, (q, p)) in out.positions.iter().zip(dented.positions()).enumerate() {
            if p.x.abs() < 1e-9 {
                assert!(q == p, "{method:?}: ridge vertex {v} moved");
            } else if q != p {
                moved += 1;
            }
        }
        assert!(moved > 10, "{method:?}: the dent beside the ridge was not faired");
    }
}

/// A free border beside a design crease (session 33): on a roof of two planar faces meeting at 62°, a
/// shallow dent whose region ends three rings from the ridge is faired onto its face's plane, as CGAL's
/// free fill does, and the free border is not refused. Its band, two rings further out than the fixed
/// border's, reaches the ridge; the band is counted without crossing the crease (`validation::band_filter`,
/// whose unit test pins that).
#[test]
fn a_free_border_beside_a_crease_ends_on_its_face_plane() {
    use sheen::core::fairing::Border;
    let roof = |x: f64, _y: f64| 0.6 * (1.0 - x.abs());
    let centre = (0.32, 0.05);
    let dent = move |x: f64, y: f64| {
        roof(x, y) - 0.0015 * (-((x - centre.0).powi(2) + (y - centre.1).powi(2)) / 0.07f64.powi(2)).exp()
    };
    let dented = shapes::height_field(61, 61, (-1.0, 1.0), (-1.0, 1.0), 0.0, 1, dent).expect("mesh");
    let c = DVec3::new(centre.0, centre.1, roof(centre.0, centre.1));
    let region = Region::from_sphere(dented.positions(), c, 0.265).expect("region");
    // The region ends three rings (of 1/30) short of the ridge at x = 0.
    let nearest = region.vertices().into_iter().map(|v| dented.positions()[v as usize].x).fold(f64::MAX, f64::min);
    assert!((nearest - 0.1).abs() < 0.02, "the region's nearest vertex to the ridge is at x = {nearest}");
    let light =
        LightArray::new(DVec3::new(0.3, 0.0, 2.0), DVec3::Z, DVec3::new(0.3, 1.0, 0.0), 0.03, None).expect("light");
    let surface = Surface::new(dented.clone());
    let params = FairingParams { border: Border::Free, ..FairingParams::default() };
    let out = fair(&surface, &region, &[light], &params, &mut |_| {}, &AtomicBool::new(false)).expect("fair");
    assert!(
        out.report.free_border_refused.is_none(),
        "the free border was refused: {:?}",
        out.report.free_border_refused
    );
    let choice = out.report.target_choice.as_ref().expect("validated");
    assert!(!choice.do_no_harm, "the region was left as it is: {choice:?}");
    let mut worst: f64 = 0.0;
    for v in region.vertices() {
        let p = out.positions[v as usize];
        worst = worst.max((p.z - roof(p.x, p.y)).abs());
    }
    assert!(worst < 1e-6, "the region ends {worst} off its face's plane (the dent is 1.5e-3 deep)");
}

/// A dent far smaller than the surface's own roughness: no source can tell it from its surroundings (its
/// change stays within √2 times its validation error), so the region is left exactly as it is, and the
/// report says so.
#[test]
fn a_dent_within_the_surface_roughness_is_left_as_it_is() {
    let defect = Defect::Gauss { amp: 0.00002, rho: 0.15 };
    // Roughness: a deterministic bump per vertex, ten times the dent's depth.
    let rough = |x: f64, y: f64| 0.0002 * ((x * 131.0).sin() * (y * 173.0).cos());
    let mesh = shapes::height_field(40, 40, (-1.0, 1.0), (-1.0, 1.0), 0.3, 5, move |x, y| {
        shapes::panel_height(x, y) + rough(x, y) + defect.dz((0.1, -0.05), x, y)
    })
    .expect("mesh");
    let c = DVec3::new(0.1, -0.05, shapes::panel_height(0.1, -0.05));
    let region = Region::from_sphere(mesh.positions(), c, 0.36).expect("region");
    let light =
        LightArray::new(DVec3::new(0.0, 0.0, 1.0), DVec3::Z, DVec3::new(1.0, 0.3, 0.0), 0.04, None).expect("light");
    let surface = Surface::new(mesh.clone());
    let out = fair(&surface, &region, &[light], &FairingParams::default(), &mut |_| {}, &AtomicBool::new(false))
        .expect("fair");
    let choice = out.report.target_choice.expect("validated");
    let change = choice.change.expect("change");
    assert!(
        change * change <= 2.0 * choice.validation_error * choice.validation_error,
        "change {change} against validation {}",
        choice.validation_error
    );
    assert!(choice.do_no_harm);
    assert!(out.positions == mesh.positions(), "the region was changed");
}

/// A region that reaches to two rings of the mesh's border all round leaves no band to validate on: the
/// automatic choice then leaves the region as it is and says so (`unvalidated`); the baseline still runs
/// where asked for (`--method bilaplacian`, the app's "Use the baseline"). Until session 15 Auto ran the
/// baseline here; on dents made in real parts (`tests/real_meshes.rs`) that unchecked baseline made 7 of
/// the 14 regions without a band worse than the input, as it happens not on this panel.
#[test]
fn auto_without_a_band_to_validate_on_leaves_the_region_as_it_is() {
    let case = dent_case(30, 1.0);
    let surface = Surface::new(case.dented.clone());
    // Everything but the mesh's outer two rings: the held band would need rings the mesh does not have.
    let topology = surface.topology();
    let border: Vec<u32> =
        (0..topology.vertex_count() as u32).filter(|&v| topology.is_boundary_vertex(v as usize)).collect();
    let rings = sheen::core::fairing::region::rings_from(topology, border, 2);
    let inner: Vec<u32> = (0..rings.len() as u32).filter(|&v| rings[v as usize] >= 2).collect();
    let region = Region::from_vertices(case.dented.vertex_count(), &inner).expect("region");
    let cancel = AtomicBool::new(false);
    let auto = fair(&surface, &region, &[case.light], &FairingParams::default(), &mut |_| {}, &cancel).expect("fair");
    assert!(auto.report.target_choice.is_none());
    assert!(auto.report.unvalidated);
    assert!(auto.positions == case.dented.positions(), "the region was changed");
    let baseline = FairingParams { method: Method::Bilaplacian, ..FairingParams::default() };
    let base = fair(&surface, &region, &[case.light], &baseline, &mut |_| {}, &cancel).expect("fair");
    assert!(!base.report.unvalidated);
    let faired = Mesh::new(base.positions.clone(), case.dented.triangles().to_vec()).expect("mesh");
    assert!(deviation_over_s(&faired, &case) < deviation_over_s(&case.dented, &case));
}

/// Lines far denser than the mesh (a grazing light, or a spacing far below the triangles) cannot be drawn
/// around the region within the node budget: the automatic choice then has nothing to validate on and
/// leaves the region as it is, saying why; the baseline, which needs no lines, runs; an explicit source
/// fails as before.
#[test]
fn lines_too_dense_to_draw_leave_the_region_to_auto_and_run_the_baseline() {
    let case = dent_case(40, 1.0);
    let light =
        LightArray::new(DVec3::new(0.0, 0.0, 1.0), DVec3::Z, DVec3::new(1.0, 0.3, 0.0), 1e-5, None).expect("light");
    let surface = Surface::new(case.dented.clone());
    let cancel = AtomicBool::new(false);
    let auto =
        fair(&surface, &case.region, &[light], &FairingParams::default(), &mut |_| {}, &cancel).expect("auto runs");
    assert!(auto.report.lines_unavailable.as_deref().is_some_and(|r| r.contains("nodes")), "{:?}", auto.report);
    assert!(auto.positions == case.dented.positions(), "the region was changed");
    let baseline = FairingParams { method: Method::Bilaplacian, ..FairingParams::default() };
    let base = fair(&surface, &case.region, &[light], &baseline, &mut |_| {}, &cancel).expect("baseline");
    assert!(base.report.lines_unavailable.is_some());
    let faired = Mesh::new(base.positions.clone(), case.dented.triangles().to_vec()).expect("mesh");
    assert!(deviation_over_s(&faired, &case) < deviation_over_s(&case.dented, &case));
    let ogh = FairingParams { target_source: sheen::core::fairing::TargetSource::Ogh, ..FairingParams::default() };
    assert!(matches!(
        fair(&surface, &case.region, &[light], &ogh, &mut |_| {}, &cancel),
        Err(FairingError::Highlight(sheen::core::highlight::HighlightError::TooManyNodes { .. }))
    ));
}

/// The built-in case `name`, faired with `params`: its RMS line deviation inside the region over the
/// defective input's (the quality table's ratio), and the run's report.
fn builtin_ratio(name: &str, params: &FairingParams) -> (f64, sheen::core::fairing::FairingReport) {
    let case = sheen::core::testing::quality_cases::builtin_cases()
        .expect("cases")
        .into_iter()
        .find(|c| c.name == name)
        .expect("the case");
    let clean = Surface::new(case.clean.clone());
    let score = |mesh: &Mesh| {
        let surface = Surface::new(mesh.clone());
        case.lights
            .iter()
            .map(|light| {
                let model = surface.highlight_lines(light).expect("model");
                let reference = clean.highlight_lines(light).expect("model");
                let inside = |site: NodeSite, topo: &Topology| case.region.contains_site(site, topo);
                line_deviation(&model, &reference, inside, surface.topology()).rms / light.spacing()
            })
            .sum::<f64>()
    };
    let surface = Surface::new(case.dented.clone());
    let out = fair(&surface, &case.region, &case.lights, params, &mut |_| {}, &AtomicBool::new(false)).expect("fair");
    let faired = Mesh::new(out.positions.clone(), case.dented.triangles().to_vec()).expect("mesh");
    (score(&faired) / score(&case.dented), out.report)
}

/// Regression (session 13): with a free border the highlight iterations stopped 0.027 spacings short of
/// the validated source on the elongated scratch (6.3% of the input, 15 times CGAL's 0.4%) while the
/// baseline's own fill came within 0.007 of it; the guard kept the result because it passed its test
/// alone. The closer of the two to the source is kept now. And the input's one folded face no longer
/// forces the non-negative weights on the baseline (and on the iterations' start) where the plain fill,
/// CGAL's, leaves no fold: from there the iterations meet the source.
#[test]
fn a_free_border_keeps_the_fill_that_lands_closer_to_the_source() {
    use sheen::core::fairing::Border;
    let params = FairingParams { border: Border::Free, ..FairingParams::default() };
    let (ratio, report) = builtin_ratio("elongated-scratch", &params);
    let choice = report.target_choice.expect("validated");
    let (result, baseline) = (choice.result_error.expect("measured"), choice.baseline_error.expect("measured"));
    assert_eq!(choice.fell_back_to_baseline, baseline < result, "result {result}, baseline {baseline}");
    assert!(result.min(baseline) < 0.005, "result {result}, baseline {baseline}");
    assert!(ratio < 0.006, "ratio {ratio} (CGAL: 0.004)");
    assert_eq!(report.reversed_faces, 0);
}

/// Regression (session 13): the coarse folded panel's baseline took the non-negative weights although the
/// plain bi-Laplacian leaves no fold there; the plain one is 0.25 of the input with fixed rings, not 0.33.
#[test]
fn a_fold_the_plain_fill_undoes_keeps_the_plain_fill() {
    let params = FairingParams { method: Method::Bilaplacian, ..FairingParams::default() };
    let (ratio, report) = builtin_ratio("coarse-gauss", &params);
    assert!(ratio < 0.3, "ratio {ratio}");
    assert_eq!(report.reversed_faces, 0);
}

/// Regression (session 13): three edges at one near-grazing vertex of bunny-large carried 58,000 of the
/// region's 77,000 nodes, and the score counted them, where the independent scorer
/// (`../shared/tools/hleval.py`) leaves out edges spanning more than 10⁴ levels: the table said 1.17 of the
/// input where it says 2.71. Every line measure now leaves out the nodes of an edge carrying more than
/// `MAX_MEASURED_NODES_PER_EDGE`, and nothing else.
#[test]
fn a_grazing_bunch_is_left_out_of_the_line_measures() {
    use sheen::core::fairing::line_distance::MAX_MEASURED_NODES_PER_EDGE;
    use sheen::core::highlight::{extract_field, HighlightField};
    let mesh = shapes::height_field(12, 12, (-1.0, 1.0), (-1.0, 1.0), 0.2, 3, |x, y| 0.1 * x * y).expect("mesh");
    let topology = Topology::new(&mesh);
    let light = LightArray::new(DVec3::new(0.0, 0.0, 2.0), DVec3::Z, DVec3::X, 0.1, None).expect("light");
    let plain: Vec<f64> = mesh.positions().iter().map(|p| 3.0 * p.x + 0.25).collect();
    let field = |u: Vec<f64>| HighlightField { side: vec![1; u.len()], u, normals: Vec::new(), grazing: None };
    let centre = (0..mesh.vertex_count())
        .min_by(|&a, &b| mesh.positions()[a].length().total_cmp(&mesh.positions()[b].length()))
        .expect("a vertex");
    let mut bunched = plain.clone();
    bunched[centre] = 2.0 * MAX_MEASURED_NODES_PER_EDGE as f64 + 0.5;
    let lines =
        |u: Vec<f64>| extract_field(mesh.positions(), mesh.triangles(), &topology, field(u), &light).expect("lines");
    let (reference, grazing) = (lines(plain), lines(bunched));
    let on_centre = |site: NodeSite| match site {
        NodeSite::Edge(e) => topology.edges()[e as usize].contains(&(centre as u32)),
        NodeSite::Vertex(v) => v as usize == centre,
    };
    let everywhere = |_: NodeSite, _: &Topology| true;
    let d = line_deviation(&grazing, &reference, everywhere, &topology);
    let elsewhere = grazing.nodes.iter().filter(|n| !on_centre(n.site)).count();
    assert!(grazing.nodes.len() > elsewhere + MAX_MEASURED_NODES_PER_EDGE, "the bunch is there");
    assert_eq!(d.count, elsewhere, "only the nodes off the bunched edges are measured");
    assert!(d.rms < 1e-12, "they are where the reference's lines are: {}", d.rms);
    // And a reference with the bunch draws no lines through it.
    let back = line_deviation(&reference, &grazing, everywhere, &topology);
    assert_eq!(back.count, reference.nodes.len(), "every reference node has a line of its index");
}

/// Regression (session 14): on the real hull-large case with a free border the OGH curves predicted the
/// hidden band best (0.0008 spacings), but only 15 of the region's 453 runs had a curve: the others end
/// inside the region, where the hull turns away from the light. The run followed the curves, left the
/// other lines to the fairness term and gave 1.01 of the input, where CGAL's fill gives 0.11. The OGH
/// curves are now followed only where they reach at least `MIN_COVERAGE` of the region's nodes; below
/// that the next candidate is chosen, as if the curves had not validated.
#[test]
fn ogh_curves_that_reach_few_of_the_regions_lines_are_not_followed() {
    use sheen::core::fairing::choice::{Candidate, CandidateScore, TargetChoice, MIN_COVERAGE};
    use sheen::core::fairing::line_change::ogh_coverage;
    use sheen::core::fairing::{prepare, Border};
    let case = dent_case(50, 1.0);
    let surface = Surface::new(case.dented.clone());
    let prepared = prepare(&surface, &case.region, &[case.light], Border::Fixed).expect("prepared");
    assert!(prepared.targets.len() > 5 && prepared.untargeted.is_empty());
    let models = vec![prepared.patch.surface.highlight_lines(&case.light).expect("lines")];
    let all = ogh_coverage(&prepared.patch, &models, &prepared.targets, &[true]).expect("nodes");
    assert!(all > 0.95, "every run has a curve: {all}");
    let every_other: Vec<_> = prepared.targets.iter().step_by(2).cloned().collect();
    let some = ogh_coverage(&prepared.patch, &models, &every_other, &[true]).expect("nodes");
    assert!((0.3..0.7).contains(&some), "every other run: {some}");
    let none = ogh_coverage(&prepared.patch, &models, &[], &[true]).expect("nodes");
    assert_eq!(none, 0.0);
    assert_eq!(ogh_coverage(&prepared.patch, &models, &prepared.targets, &[false]), None, "no array with runs");
    assert!(some < all && MIN_COVERAGE > 0.0);

    // Struck out, the OGH curves give way to the best other candidate.
    let scored = |candidate: Candidate, error: f64| CandidateScore {
        candidate,
        name: candidate.name(),
        validation_error: Some(error),
        samples: 100,
    };
    let fill = |margin: u32| Candidate::Fill { margin, anisotropic: false };
    let candidates = vec![scored(fill(0), 0.03), scored(fill(4), 0.05), scored(Candidate::Ogh, 0.001)];
    let mut choice =
        TargetChoice { ogh_coverage: Some(0.03), ..TargetChoice::validated(candidates, Candidate::Ogh, 0.001, 100) };
    assert!(choice.choose_excluding(&[Candidate::Ogh]));
    assert_eq!((choice.chosen, choice.validation_error), (fill(0), 0.03));
    // The source's unconfirmed claims add to its validation error in squares (session 21).
    assert_eq!(choice.expected_error(), 0.03);
    choice.unconfirmed = Some(0.04);
    assert!((choice.expected_error() - 0.05).abs() < 1e-15, "{}", choice.expected_error());
    choice.unconfirmed = None;
    assert_eq!(choice.candidates[2].validation_error, Some(0.001), "the curves' score stays in the report");
    assert!(choice.choose_excluding(&[Candidate::Ogh, fill(0)]));
    assert_eq!(choice.chosen, fill(4));
    assert!(!choice.choose_excluding(&[Candidate::Ogh, fill(0), fill(4)]), "nothing left to choose");

    // Regression (session 17): on a small part no margin can be grown, the fills from a margin are the
    // baseline's own fill and validate to the same bit; the first listed, the baseline's, is named (the
    // factor the baseline had to win by gave such ties to the margin fill: on the real
    // anchor-thin-triangles case with a free border that run ended at 2.3 of the input, where the
    // baseline's change is within its error and the region is left as it is).
    choice.candidates = vec![scored(fill(0), 0.27), scored(fill(4), 0.27), scored(Candidate::Ogh, 0.5)];
    assert!(choice.choose_excluding(&[]));
    assert_eq!(choice.chosen, fill(0), "an exact tie goes to the first listed");
}

/// Regression (session 17): with the region's outer rings fixed, the baseline's fill rests on them, and
/// where the defect reaches into them the validation cannot tell: every candidate predicts the hidden band
/// from clean rings. On the built-in panel the baseline's fill validates best and fills the region at 0.25
/// of the input, three times the margin fill's error; a factor of 2 the baseline had to win by (set on
/// these panels) kept it out. Now the best fill from a margin is measured on the fixed rings: it moves their
/// lines by more than its error explains, so the dent reaches them, and the baseline is not chosen. On
/// fresh coarse panels that no constant was set on (BENCHMARKS.md, session 17) the factor had let the
/// baseline through at 0.19–0.22 of the input, where the margin fill gives 0.08.
#[test]
fn the_baseline_is_not_chosen_where_the_defect_reaches_the_fixed_rings_it_rests_on() {
    use sheen::core::fairing::choice::Candidate;
    let (ratio, report) = builtin_ratio("panel-gauss", &FairingParams::default());
    let choice = report.target_choice.expect("validated");
    let best = choice
        .candidates
        .iter()
        .filter_map(|s| s.validation_error.map(|e| (e, s.candidate)))
        .min_by(|a, b| a.0.total_cmp(&b.0))
        .expect("scores");
    assert!(best.1.is_baseline(), "the baseline's fill validated best: {choice:?}");
    let (tail, error) = choice.tail.expect("the fixed rings were measured");
    assert!(tail * tail > 2.0 * error * error, "tail {tail} against error {error}");
    assert!(matches!(choice.chosen, Candidate::Fill { margin, .. } if margin > 0), "{choice:?}");
    let baseline = FairingParams { method: Method::Bilaplacian, ..FairingParams::default() };
    let (baseline_ratio, _) = builtin_ratio("panel-gauss", &baseline);
    assert!(ratio < 0.5 * baseline_ratio, "{ratio} against the baseline's {baseline_ratio}");
}

/// Regression (session 24): a scratch near the panel's corner, as the quality sweep's e2 makes it
/// (`make_dent.py --mode scratch --center -0.7 0.6 --scratch-angle 60`), here on the built-in generator's
/// grid (jitter 0.45, seed 4). Every fill's band error sits on a common floor (0.024–0.030 spacings) that
/// the OGH curves undercut (0.023), and followed they ended at 0.25 of the input, nine times the
/// baseline's own 0.026. On the sweep's e2 itself: OGH 0.014 against the fills' 0.020, the result 0.072
/// where every fill scores 0.002–0.011. A line source is now followed over a fill only where it validates
/// better by the do-no-harm test's margin (`choice::line_source_beats_fill`): here the fill is, and the
/// result is no worse than the baseline's.
#[test]
fn a_line_source_that_barely_undercuts_the_fills_is_not_followed() {
    let (center, rho) = ((-0.7, 0.6), 0.12);
    let defect = Defect::Scratch { amp: 0.004, rho, width: 0.2, angle: 60f64.to_radians() };
    let grid = |dent: bool| {
        shapes::height_field(120, 120, (-1.0, 1.0), (-1.0, 1.0), 0.45, 4, move |x, y| {
            shapes::panel_height(x, y) + if dent { defect.dz(center, x, y) } else { 0.0 }
        })
        .expect("grid")
    };
    let (clean, dented) = (grid(false), grid(true));
    let inside: Vec<u32> = dented
        .positions()
        .iter()
        .enumerate()
        .filter(|(_, p)| (p.x - center.0).hypot(p.y - center.1) < 2.2 * rho)
        .map(|(v, _)| v as u32)
        .collect();
    let region = Region::from_vertices(dented.vertex_count(), &inside).expect("region");
    let light =
        LightArray::new(DVec3::new(0.0, 0.0, 1.0), DVec3::Z, DVec3::new(1.0, 0.3, 0.0), 0.04, None).expect("light");
    let reference = Surface::new(clean).highlight_lines(&light).expect("lines");
    let score = |positions: &[DVec3]| {
        let surface = Surface::new(Mesh::new(positions.to_vec(), dented.triangles().to_vec()).expect("mesh"));
        let model = surface.highlight_lines(&light).expect("lines");
        let inside = |site: NodeSite, topo: &Topology| region.contains_site(site, topo);
        line_deviation(&model, &reference, inside, surface.topology()).rms / light.spacing()
    };
    let input = score(dented.positions());
    let surface = Surface::new(dented.clone());
    let run = |params: &FairingParams| {
        fair(&surface, &region, &[light], params, &mut |_| {}, &AtomicBool::new(false)).expect("fair")
    };
    let default = run(&FairingParams::default());
    let baseline = run(&FairingParams { method: Method::Bilaplacian, ..FairingParams::default() });
    let choice = default.report.target_choice.as_ref().expect("validated");
    let ogh = choice
        .candidates
        .iter()
        .find(|c| c.candidate == Candidate::Ogh)
        .and_then(|c| c.validation_error)
        .expect("the OGH curves validated");
    assert!(
        ogh < choice.validation_error,
        "the OGH curves undercut the fill: {ogh} against {}",
        choice.validation_error
    );
    assert!(matches!(choice.chosen, Candidate::Fill { .. }), "{:?}", choice.chosen);
    let (ratio, baseline_ratio) = (score(&default.positions) / input, score(&baseline.positions) / input);
    assert!(ratio <= baseline_ratio * (1.0 + 1e-9), "default {ratio:.4} against the baseline's {baseline_ratio:.4}");
}
