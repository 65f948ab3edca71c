//! The desktop app driven like a user, headless, with the real wgpu viewport (lavapipe in CI): start on the
//! demo, lasso the dent with pointer events, check the region and its targets, fair on the worker, undo,
//! redo, save and reload; snapshots of the viewport in its three display modes.

use std::time::{Duration, Instant};

use egui::{Modifiers, Pos2};
use egui_kittest::kittest::Queryable;
use egui_kittest::{Harness, SnapshotOptions};
use glam::DVec3;
use sheen::app::{SheenApp, ViewMode};
use sheen::core::testing::shapes;

const WINDOW: [f32; 2] = [1280.0, 800.0];
/// Where the demo panel's dent is (see `shapes::demo_panel`).
const DENT_XY: (f64, f64) = (0.35, 0.1);

fn harness() -> Harness<'static, SheenApp> {
    Harness::builder().with_size(WINDOW).wgpu().build_eframe(|cc| SheenApp::new(cc, None))
}

/// Steps the harness until `done` holds (the workers run on their own threads).
fn wait_for(h: &mut Harness<'static, SheenApp>, what: &str, done: impl Fn(&SheenApp) -> bool) {
    let start = Instant::now();
    loop {
        h.step();
        if done(h.state()) {
            return;
        }
        assert!(start.elapsed() < Duration::from_secs(120), "timed out waiting for {what}");
        std::thread::sleep(Duration::from_millis(5));
    }
}

fn ready(h: &mut Harness<'static, SheenApp>) {
    wait_for(h, "the demo and its highlight lines", |a| a.document().is_some() && a.highlights_ready());
    // One more frame so the viewport has drawn the lines.
    h.step();
}

fn dent_point() -> DVec3 {
    let (x, y) = DENT_XY;
    DVec3::new(x, y, shapes::demo_panel_height(x, y))
}

/// A freehand lasso, as pointer events, around the world-space circle of `radius` about the dent.
fn lasso_around_dent(h: &mut Harness<'static, SheenApp>, radius: f64, modifiers: Modifiers) {
    let c = dent_point();
    let points: Vec<Pos2> = (0..=32)
        .map(|i| {
            let a = i as f64 / 32.0 * std::f64::consts::TAU;
            let (x, y) = (c.x + radius * a.cos(), c.y + radius * a.sin());
            let p = DVec3::new(x, y, shapes::demo_panel_height(x, y));
            h.state().screen_point(p).expect("the dent is in view")
        })
        .collect();
    h.get_by_label("Lasso").click();
    h.step();
    drag_through(h, &points, modifiers);
}

/// A left-button drag through `points` (window points) with `modifiers` held, one frame per point.
fn drag_through(h: &mut Harness<'static, SheenApp>, points: &[Pos2], modifiers: Modifiers) {
    let (first, last) = (points[0], *points.last().expect("points"));
    h.hover_at(first);
    h.event(egui::Event::ModifiersChanged(modifiers));
    h.step();
    h.event(egui::Event::PointerButton { pos: first, button: egui::PointerButton::Primary, pressed: true, modifiers });
    h.step();
    for &p in &points[1..] {
        h.hover_at(p);
        h.step();
    }
    h.event(egui::Event::PointerButton { pos: last, button: egui::PointerButton::Primary, pressed: false, modifiers });
    h.step();
    h.event(egui::Event::ModifiersChanged(Modifiers::NONE));
    h.remove_cursor();
    h.step();
}

/// Saves the demo as `dir/name` and opens that file, so the test works on a file-backed document.
fn open_demo_as_file(h: &mut Harness<'static, SheenApp>, dir: &std::path::Path, name: &str) -> std::path::PathBuf {
    let path = dir.join(name);
    h.state_mut().save_to(&path, false).expect("save the demo as a file");
    h.state_mut().open(path.clone());
    wait_for(h, name, |a| !a.is_loading() && a.highlights_ready());
    path
}

fn positions(app: &SheenApp) -> Vec<DVec3> {
    app.document().expect("a document").surface.mesh().positions().to_vec()
}

fn wait_for_preview(h: &mut Harness<'static, SheenApp>) {
    wait_for(h, "the region preview", |a| a.preview().is_some());
}

#[test]
fn lasso_fair_undo_redo_save_and_reload_the_demo() {
    let mut h = harness();
    ready(&mut h);
    lasso_around_dent(&mut h, 0.3, Modifiers::NONE);
    wait_for_preview(&mut h);

    // The region is the visible part of the panel inside the lasso: around the dent, nothing far away.
    let app = h.state();
    let region = app.region().vertices();
    assert!(region.len() > 300, "the lasso selected only {} vertices", region.len());
    let c = dent_point();
    let before = positions(app);
    for &v in &region {
        let p = before[v as usize];
        let d = ((p.x - c.x).powi(2) + (p.y - c.y).powi(2)).sqrt();
        assert!(d < 0.36, "vertex {v} at distance {d} from the dent is outside the lasso");
    }
    let preview = app.preview().expect("preview");
    let movable = preview.movable.as_ref().expect("movable vertices").len();
    assert!(movable > 50 && movable < region.len(), "movable {movable} of {}", region.len());
    assert!(preview.crossing_runs >= 5, "crossing runs {}", preview.crossing_runs);
    assert!(preview.targets.len() >= 5, "targets {}", preview.targets.len());
    assert!(preview.untargeted.is_empty(), "runs without target: {:?}", preview.untargeted);

    // Fair on the worker; the mesh changes only inside the region.
    h.get_by_label("Fair").click();
    h.step();
    assert!(h.state().is_fairing(), "Fair did not start the worker");
    wait_for(&mut h, "the fairing", |a| !a.is_fairing());
    let app = h.state();
    let after = positions(app);
    let region_flags = app.region().flags().to_vec();
    let mut moved = 0;
    for (v, (a, b)) in before.iter().zip(&after).enumerate() {
        if a != b {
            assert!(region_flags[v], "vertex {v} outside the region moved");
            moved += 1;
        }
    }
    assert!(moved > 50, "only {moved} vertices moved");
    let summary = *app.summary().expect("a quality summary");
    assert!(
        summary.target_rms_after < summary.target_rms_before,
        "the lines did not approach their targets: {summary:?}"
    );
    assert!(app.document().expect("doc").dirty);
    assert!(summary.willmore_after < summary.willmore_before, "fairing must lower the bending: {summary:?}");

    // The quality report for a design review.
    let report_dir = tempfile::tempdir().expect("tempdir");
    let files = h.state_mut().export_report(report_dir.path()).expect("report");
    let json: serde_json::Value = serde_json::from_slice(&std::fs::read(&files[0]).expect("read")).expect("json");
    assert!(json["summary"]["willmore_after"].is_f64() && json["summary"]["kink_after_deg"].is_f64(), "{json}");
    assert!(json["iterations"].as_array().is_some_and(|i| !i.is_empty()));
    assert_eq!(files.len(), 3, "JSON, CSV and the viewport PNG: {files:?}");
    let png = image::open(&files[2]).expect("a PNG").to_rgba8();
    let viewport = h.state().viewport_rect();
    assert_eq!((png.width(), png.height()), (viewport.width() as u32, viewport.height() as u32));
    let full = egui::Rect::from_min_size(Pos2::ZERO, viewport.size());
    assert!(dark_pixels(&png, full, 40) > 3000, "the exported viewport shows no highlight lines");
    let csv = std::fs::read_to_string(&files[1]).expect("read");
    assert_eq!(csv.lines().count(), 2);
    assert!(csv.starts_with("target_rms_before_s,"), "{csv}");

    // Undo and redo, from the keyboard.
    h.key_press_modifiers(Modifiers::COMMAND, egui::Key::Z);
    h.step();
    assert_eq!(positions(h.state()), before, "undo must restore the mesh exactly");
    h.key_press_modifiers(Modifiers::COMMAND | Modifiers::SHIFT, egui::Key::Z);
    h.step();
    assert_eq!(positions(h.state()), after, "redo must restore the faired mesh exactly");

    // Save to a new file and reload it through the app.
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("demo-faired.obj");
    h.state_mut().save_to(&out, false).expect("save");
    assert!(!h.state().document().expect("doc").dirty);
    h.state_mut().open(out.clone());
    wait_for(&mut h, "the reload", |a| !a.is_loading());
    let reloaded = positions(h.state());
    assert_eq!(reloaded, after, "the saved file must reload bit-identically");
    assert_eq!(h.state().document().expect("doc").name, "demo-faired.obj");
}

#[test]
fn shift_adds_ctrl_subtracts_grow_shrink_and_cancel_keeps_the_mesh() {
    let mut h = harness();
    ready(&mut h);
    lasso_around_dent(&mut h, 0.15, Modifiers::NONE);
    wait_for_preview(&mut h);
    let small = h.state().region().len();
    assert!(small > 30, "{small}");
    lasso_around_dent(&mut h, 0.3, Modifiers::SHIFT);
    wait_for_preview(&mut h);
    let big = h.state().region().len();
    assert!(big > small, "Shift must add: {small} then {big}");
    lasso_around_dent(&mut h, 0.15, Modifiers::COMMAND);
    wait_for_preview(&mut h);
    let ring = h.state().region().len();
    assert!(ring < big && ring > 0, "Ctrl must subtract: {big} then {ring}");
    assert!(!h.state().region().contains(closest_vertex(h.state(), dent_point())), "the centre was subtracted");

    h.get_by_label("Grow").click();
    h.step();
    let grown = h.state().region().len();
    assert!(grown > ring);
    h.get_by_label("Shrink").click();
    h.step();
    assert!(h.state().region().len() < grown);
    // Region edits are undo steps too.
    h.key_press_modifiers(Modifiers::COMMAND, egui::Key::Z);
    h.step();
    assert_eq!(h.state().region().len(), grown);

    // Cancel: the mesh stays as it was and no history step is added.
    lasso_around_dent(&mut h, 0.3, Modifiers::NONE);
    wait_for_preview(&mut h);
    let before = positions(h.state());
    h.state_mut().params_mut().max_iterations = 200;
    h.state_mut().params_mut().epsilon = 1e-12;
    h.state_mut().start_fair();
    h.state_mut().cancel_fair();
    wait_for(&mut h, "the cancelled fairing", |a| !a.is_fairing());
    assert_eq!(positions(h.state()), before);
    assert!(!h.state().document().expect("doc").dirty);
    assert!(h.state().notices().iter().any(|n| n.text.contains("cancelled")), "{:?}", h.state().notices());
}

fn closest_vertex(app: &SheenApp, p: DVec3) -> u32 {
    let positions = positions(app);
    (0..positions.len() as u32)
        .min_by(|&a, &b| positions[a as usize].distance(p).total_cmp(&positions[b as usize].distance(p)))
        .expect("vertices")
}

#[test]
fn unsaved_changes_are_asked_about_before_opening_another_file() {
    let mut h = harness();
    ready(&mut h);
    lasso_around_dent(&mut h, 0.3, Modifiers::NONE);
    wait_for_preview(&mut h);
    h.state_mut().start_fair();
    wait_for(&mut h, "the fairing", |a| !a.is_fairing());
    assert!(h.state().document().expect("doc").dirty);
    h.get_by_label("File").click();
    h.step();
    h.step();
    h.get_by_label("Open demo").click();
    h.step();
    assert!(h.state().prompt().is_some(), "opening must ask about the unsaved fairing");
    h.step();
    h.get_by_label("Cancel").click();
    h.step();
    assert!(h.state().prompt().is_none());
    assert!(h.state().document().expect("doc").dirty, "cancel keeps the work");
}

/// Counts pixels of the viewport darker than `level` (highlight lines are near black on grey).
fn dark_pixels(image: &image::RgbaImage, rect: egui::Rect, level: u8) -> usize {
    count_pixels(image, rect, |p| p[0] < level && p[1] < level && p[2] < level)
}

/// Pixels in `rect` (clipped to the image) for which `keep` holds.
fn count_pixels(image: &image::RgbaImage, rect: egui::Rect, keep: impl Fn(&image::Rgba<u8>) -> bool) -> usize {
    let mut n = 0;
    for y in rect.min.y as u32..(rect.max.y as u32).min(image.height()) {
        for x in rect.min.x as u32..(rect.max.x as u32).min(image.width()) {
            if keep(image.get_pixel(x, y)) {
                n += 1;
            }
        }
    }
    n
}

#[test]
fn viewport_snapshots_in_shaded_polyline_and_per_pixel_modes() {
    let mut h = harness();
    ready(&mut h);
    let rect = h.state().viewport_rect();
    let status = egui::Rect::from_min_max(Pos2::new(0.0, WINDOW[1] - 26.0), Pos2::new(WINDOW[0], WINDOW[1]));
    let options = SnapshotOptions::new().threshold(1.0).max_failed_pixels(50);
    let mut dark = Vec::new();
    for (mode, name) in [
        (ViewMode::Shaded, "shaded"),
        (ViewMode::Polylines, "polylines"),
        (ViewMode::PerPixel, "per_pixel"),
        (ViewMode::Reflection, "reflection"),
    ] {
        h.state_mut().set_view_mode(mode);
        h.step();
        h.step();
        let image = h.render().expect("render");
        dark.push(dark_pixels(&image, rect, 40));
        h.mask(status);
        h.snapshot_options(format!("viewport_{name}"), &options);
    }
    // A region with its movable vertices and blue targets, then the faired result with the colour map.
    h.state_mut().set_view_mode(ViewMode::Polylines);
    lasso_around_dent(&mut h, 0.3, Modifiers::NONE);
    wait_for_preview(&mut h);
    h.step();
    h.mask(status);
    h.snapshot_options("viewport_region_targets", &options);
    h.get_by_label("Fair").click();
    wait_for(&mut h, "the fairing", |a| !a.is_fairing());
    wait_for(&mut h, "the new lines and preview", |a| a.highlights_ready() && a.preview().is_some());
    h.step();
    h.get_by_label("Displacement colour map").click();
    h.step();
    h.step();
    h.mask(status);
    // The fairing's wall time is the one figure that changes from run to run.
    let timing = h.get_by_label_contains("faired in").rect();
    h.mask(timing);
    h.snapshot_options("viewport_faired_colormap", &options);
    // The viewport really draws: shaded has no line pixels, both highlight modes draw many.
    assert!(dark[0] < 200, "shaded mode drew {} dark pixels", dark[0]);
    assert!(dark[1] > 3000, "polyline mode drew only {} dark pixels", dark[1]);
    assert!(dark[2] > 3000, "per-pixel mode drew only {} dark pixels", dark[2]);
    assert!(dark[3] > 3000, "reflection mode drew only {} dark pixels", dark[3]);
}

#[test]
fn a_broken_file_is_an_error_in_the_window_and_the_open_mesh_stays() {
    let mut h = harness();
    ready(&mut h);
    let dir = tempfile::tempdir().expect("tempdir");
    let broken = dir.path().join("broken.obj");
    std::fs::write(&broken, "v 0 0 0\nv 1 0 nan\nv 0 1 0\nf 1 2 3\n").expect("write");
    h.state_mut().open(broken);
    wait_for(&mut h, "the failed load", |a| !a.is_loading());
    h.step();
    let app = h.state();
    assert_eq!(app.document().expect("the demo stays open").name, "demo-panel.obj");
    let error = app.notices().iter().find(|n| n.is_error).expect("an error notice");
    assert!(error.text.contains("broken.obj") && error.text.contains("non-finite"), "{}", error.text);
    // The message is on screen.
    h.get_by_label_contains("non-finite");
}

#[test]
fn saving_over_the_opened_file_needs_a_confirmation() {
    let mut h = harness();
    ready(&mut h);
    let dir = tempfile::tempdir().expect("tempdir");
    let input = open_demo_as_file(&mut h, dir.path(), "panel.obj");
    let original = std::fs::read(&input).expect("read");
    lasso_around_dent(&mut h, 0.3, Modifiers::NONE);
    wait_for_preview(&mut h);
    h.state_mut().start_fair();
    wait_for(&mut h, "the fairing", |a| !a.is_fairing());

    // Without confirmation the core refuses, and the window asks instead of writing.
    assert!(h.state_mut().save_to(&input, false).is_err());
    assert_eq!(std::fs::read(&input).expect("read"), original);
    h.key_press_modifiers(Modifiers::COMMAND, egui::Key::S);
    h.step();
    // First save of a file-backed document: Save As is offered with NAME-faired.EXT; no dialog here, so the
    // path prompt appears. Point it at the input instead to reach the overwrite question.
    let prompt = h.state().prompt().cloned();
    match prompt {
        Some(sheen::app::Prompt::SavePath(p)) => assert!(p.ends_with("panel-faired.obj"), "{p}"),
        other => panic!("expected the save-as prompt, got {other:?}"),
    }
    h.get_by_label("Cancel").click();
    h.step();
    h.state_mut().save_checked(input.clone());
    h.step();
    assert!(matches!(h.state().prompt(), Some(sheen::app::Prompt::ConfirmOverwrite(_))));
    assert_eq!(std::fs::read(&input).expect("read"), original, "nothing is written before the answer");
    h.step();
    h.get_by_label("Replace").click();
    h.step();
    assert_ne!(std::fs::read(&input).expect("read"), original, "confirmed: the input is replaced");
    assert!(!h.state().document().expect("doc").dirty);
}

#[test]
fn unsaved_fairing_is_offered_back_after_a_crash() {
    let recovery_dir = tempfile::tempdir().expect("tempdir");
    let recovery = sheen::app::Recovery::new(recovery_dir.path().to_path_buf());
    let mut h = Harness::builder()
        .with_size(WINDOW)
        .wgpu()
        .build_eframe(|cc| SheenApp::new(cc, None).with_recovery(recovery.clone()));
    ready(&mut h);
    lasso_around_dent(&mut h, 0.3, Modifiers::NONE);
    wait_for_preview(&mut h);
    h.state_mut().start_fair();
    wait_for(&mut h, "the fairing", |a| !a.is_fairing());
    let faired = positions(h.state());
    let start = Instant::now();
    while recovery.pending().is_none() {
        assert!(start.elapsed() < Duration::from_secs(60), "no recovery copy was written");
        std::thread::sleep(Duration::from_millis(20));
    }
    // The "crash": the window goes away without saving or closing.
    drop(h);

    let mut h = Harness::builder()
        .with_size(WINDOW)
        .wgpu()
        .build_eframe(|cc| SheenApp::new(cc, None).with_recovery(recovery.clone()));
    h.step();
    assert!(matches!(h.state().prompt(), Some(sheen::app::Prompt::Recover(_))), "no recovery offered");
    h.step();
    h.get_by_label("Recover").click();
    h.step();
    wait_for(&mut h, "the recovered mesh", |a| !a.is_loading() && a.document().is_some_and(|d| d.dirty));
    assert_eq!(positions(h.state()), faired, "the recovered mesh is the faired one");
    let doc = h.state().document().expect("doc");
    assert!(doc.name.contains("recovered"), "{}", doc.name);
    assert!(doc.default_save_name().ends_with("demo-panel-faired.obj"), "{:?}", doc.default_save_name());
    // Saving the recovered work clears the copy.
    let out = tempfile::tempdir().expect("tempdir");
    h.state_mut().save_to(&out.path().join("saved.obj"), false).expect("save");
    assert!(recovery.pending().is_none());
}

#[test]
fn a_session_file_brings_back_the_region_lights_parameters_and_view() {
    let mut h = harness();
    ready(&mut h);
    let dir = tempfile::tempdir().expect("tempdir");
    open_demo_as_file(&mut h, dir.path(), "door.obj");
    lasso_around_dent(&mut h, 0.3, Modifiers::NONE);
    wait_for_preview(&mut h);
    h.state_mut().light_controls_mut().sweep = 0.37;
    h.state_mut().light_controls_mut().tilt_deg = 12.0;
    h.state_mut().params_mut().w_diff = 42.0;
    h.state_mut().set_view_mode(ViewMode::Reflection);
    h.step();
    let region = h.state().region().vertices();
    let saved = h.state().session().expect("a session");
    let path = dir.path().join("door.sheen.json");
    h.state_mut().save_session(&path).expect("save session");
    let text = std::fs::read_to_string(&path).expect("read");
    assert!(text.contains("\"mesh\": \"door.obj\""), "{text}");

    let mut h = harness();
    ready(&mut h);
    h.state_mut().open_session(&path).expect("open session");
    wait_for(&mut h, "the session's mesh", |a| !a.is_loading() && a.preview().is_some());
    let app = h.state();
    assert_eq!(app.document().expect("doc").name, "door.obj");
    assert_eq!(app.region().vertices(), region);
    let again = app.session().expect("session");
    assert_eq!(again.lights, saved.lights);
    assert_eq!(again.fairing.w_diff, 42.0);
    assert_eq!(again.display, saved.display);
}

/// A brush stroke as pointer events through world points on the panel.
fn brush_stroke(h: &mut Harness<'static, SheenApp>, from: (f64, f64), to: (f64, f64), modifiers: Modifiers) {
    let points: Vec<Pos2> = (0..=12)
        .map(|i| {
            let t = i as f64 / 12.0;
            let (x, y) = (from.0 + (to.0 - from.0) * t, from.1 + (to.1 - from.1) * t);
            h.state().screen_point(DVec3::new(x, y, shapes::demo_panel_height(x, y))).expect("in view")
        })
        .collect();
    drag_through(h, &points, modifiers);
}

#[test]
fn the_brush_paints_visible_vertices_erases_with_shift_and_each_stroke_is_one_undo_step() {
    let mut h = harness();
    ready(&mut h);
    h.get_by_label("Brush").click();
    h.step();
    *h.state_mut().brush_radius_mut() = 25.0;
    brush_stroke(&mut h, (0.0, 0.1), (0.7, 0.1), Modifiers::NONE);
    let painted = h.state().region().vertices();
    assert!(painted.len() > 200, "the stroke painted only {} vertices", painted.len());
    // Painted vertices lie along the stroke, none on the far side of the panel.
    let p = positions(h.state());
    for &v in &painted {
        let q = p[v as usize];
        assert!(q.x > -0.3 && q.x < 1.0 && (q.y - 0.1).abs() < 0.35, "vertex {v} at {q:?} is off the stroke");
    }
    brush_stroke(&mut h, (0.35, -0.2), (0.35, 0.4), Modifiers::SHIFT);
    let erased = h.state().region().vertices();
    assert!(erased.len() < painted.len() && !erased.is_empty(), "{} then {}", painted.len(), erased.len());
    assert!(!h.state().region().contains(closest_vertex(h.state(), dent_point())), "the erase stroke crossed the dent");
    h.key_press_modifiers(Modifiers::COMMAND, egui::Key::Z);
    h.step();
    assert_eq!(h.state().region().vertices(), painted, "undo takes back the whole erase stroke");
    h.key_press_modifiers(Modifiers::COMMAND, egui::Key::Z);
    h.step();
    assert!(h.state().region().is_empty(), "undo takes back the whole paint stroke");
}

/// Pixels in `rect` of the heat map's hot colours (orange to red: strong red, little green and blue).
fn hot_pixels(image: &image::RgbaImage, rect: egui::Rect) -> usize {
    count_pixels(image, rect, |p| p[0] > 180 && p[1] < 140 && p[2] < 80)
}

#[test]
fn find_irregularities_heat_map_suggest_region_and_fair_the_worst_spot() {
    let mut h = harness();
    ready(&mut h);
    let rect = h.state().viewport_rect();
    let image = h.render().expect("render");
    let hot_before = hot_pixels(&image, rect);
    h.get_by_label("Find irregularities").click();
    wait_for(&mut h, "the line scores", |a| a.irregularities().is_some());
    h.step();
    h.step();

    // The worst spot is on one of the demo's two defects, the dent or the ripple.
    let found = h.state().irregularities().expect("scores").clone();
    assert!(!found.spots.is_empty(), "the demo's defects score below the threshold");
    let worst = &found.spots[0];
    let defects = [(0.35, 0.1, "dent"), (-0.7, -0.25, "ripple")];
    let near = |p: DVec3| defects.iter().any(|&(x, y, _)| ((p.x - x).powi(2) + (p.y - y).powi(2)).sqrt() < 0.3);
    assert!(near(worst.center_world), "the worst spot at {:?} is on neither defect", worst.center_world);
    // The heat map draws: hot line pixels appear where the plain lines were all dark.
    let image = h.render().expect("render");
    let hot = hot_pixels(&image, rect);
    assert!(hot > 100 && hot_before < 10, "heat map: {hot} hot pixels (before: {hot_before})");
    assert!(h.get_by_label_contains("1. score").rect().width() > 0.0, "the spots are listed");
    let status = egui::Rect::from_min_max(Pos2::new(0.0, WINDOW[1] - 26.0), Pos2::new(WINDOW[0], WINDOW[1]));
    h.mask(status);
    h.snapshot_options("viewport_irregularities", &SnapshotOptions::new().threshold(1.0).max_failed_pixels(50));

    // Suggest region: one undo step, around the spot, and fairing can move every vertex under it.
    h.get_by_label("Suggest region").click();
    wait_for_preview(&mut h);
    let app = h.state();
    let doc = app.document().expect("document");
    let topology = doc.surface.topology();
    let region = app.region().clone();
    assert!(!region.is_empty(), "Suggest region selected nothing");
    let movable = sheen::core::fairing::region::movable_vertices(&region, topology).expect("movable");
    let positions = doc.surface.mesh().positions();
    for &v in &worst.vertices {
        if !topology.is_boundary_vertex(v as usize) {
            assert!(movable.binary_search(&v).is_ok(), "vertex {v} under the spot cannot move");
        }
    }
    // Local: around the spot, not the whole panel (the demo's crown line and its ripple stay out).
    assert!(region.len() * 4 < positions.len(), "the region has {} of {} vertices", region.len(), positions.len());
    let ripple = DVec3::new(-0.7, -0.25, 0.0);
    let dent = DVec3::new(DENT_XY.0, DENT_XY.1, 0.0);
    let flat = |p: DVec3| DVec3::new(p.x, p.y, 0.0);
    let on_dent = flat(worst.center_world).distance(dent) < flat(worst.center_world).distance(ripple);
    let other = if on_dent { ripple } else { dent };
    for v in region.vertices() {
        let d = flat(positions[v as usize]).distance(other);
        assert!(d > 0.25, "vertex {v} of the region is on the other defect ({d} from it)");
    }
    let preview = app.preview().expect("preview");
    assert!(preview.targets.len() >= 3, "only {} targets", preview.targets.len());
    assert_eq!(app.history().done_labels().last(), Some("suggest region"));
    h.state_mut().undo();
    assert!(h.state().region().is_empty(), "undo restores the empty region");
    h.state_mut().redo();
    assert_eq!(h.state().region(), &region);

    // Fair it: the spot's score drops well below what it was.
    wait_for_preview(&mut h);
    h.get_by_label("Fair").click();
    h.step();
    wait_for(&mut h, "the fairing", |a| !a.is_fairing());
    wait_for(&mut h, "the new scores", |a| a.irregularities().is_some());
    let after = h.state().irregularities().expect("scores").clone();
    let spot_after = after
        .spots
        .iter()
        .chain(after.worst.iter())
        .filter(|s| s.center_world.distance(worst.center_world) < worst.radius + worst.spacing)
        .map(|s| s.score)
        .fold(0.0, f64::max);
    assert!(spot_after < 0.5 * worst.score, "the spot scored {} and still scores {spot_after}", worst.score);
}

/// Regression for issue 15 ("near silhouettes the lines are unreadable"): on a sphere under a plane through
/// its axis, eq. 1 packs the lines into black bands along the equator; the grazing cut-off (the light
/// panel's default) leaves them out in the polyline mode, and the per-pixel mode stops there too, and fades
/// what gets denser than about 2 pixels.
#[test]
fn grazing_cut_off_clears_the_black_bands_along_a_sphere_silhouette() {
    let dir = tempfile::tempdir().expect("tempdir");
    let sphere = shapes::uv_sphere(DVec3::ZERO, 1.0, 60, 120).expect("mesh");
    let path = dir.path().join("sphere.obj");
    std::fs::write(&path, shapes::obj_text(sphere.positions(), sphere.triangles())).expect("write");
    let mut h = harness();
    ready(&mut h);
    h.state_mut().open(path);
    wait_for(&mut h, "the sphere", |a| !a.is_loading() && a.document().is_some() && a.highlights_ready());
    let default = h.state().light_controls().grazing_deg;
    assert_eq!(default, sheen::app::DEFAULT_GRAZING_DEG);
    assert!(default > 0.0, "the app opens with the cut-off on");
    // Sources enough to reach the equator, where the lines pack.
    h.state_mut().light_controls_mut().count = 400;
    h.state_mut().light_controls_mut().sweep = -0.6;
    let rect = h.state().viewport_rect();
    let status = egui::Rect::from_min_max(Pos2::new(0.0, WINDOW[1] - 26.0), Pos2::new(WINDOW[0], WINDOW[1]));
    let options = SnapshotOptions::new().threshold(1.0).max_failed_pixels(50);
    let mut dark = Vec::new();
    for (mode, name) in [(ViewMode::Polylines, "polylines"), (ViewMode::PerPixel, "per_pixel")] {
        h.state_mut().set_view_mode(mode);
        for grazing in [0.0, default] {
            h.state_mut().light_controls_mut().grazing_deg = grazing;
            wait_for(&mut h, "the lines", |a| a.highlights_ready());
            h.step();
            h.step();
            let image = h.render().expect("render");
            dark.push(dark_pixels(&image, rect, 40));
            if grazing > 0.0 {
                assert!(h.state().grazing_left_out() > 0, "the status bar says how many nodes were left out");
                h.mask(status);
                h.snapshot_options(format!("viewport_sphere_grazing_{name}"), &options);
            } else {
                assert_eq!(h.state().grazing_left_out(), 0);
            }
        }
    }
    // Without the cut-off the bands along the equator are over a third of the polylines' dark pixels.
    assert!(dark[1] * 3 < dark[0] * 2, "polylines: {} dark pixels with the cut-off, {} without", dark[1], dark[0]);
    // The per-pixel stripes fade where they pack, with or without the cut-off: no band of black.
    assert!(dark[2] * 2 < dark[0], "per-pixel without the cut-off: {} dark pixels (polylines {})", dark[2], dark[0]);
    assert!(dark[3] <= dark[2], "per-pixel: {} dark pixels with the cut-off, {} without", dark[3], dark[2]);
    assert!(dark[1] > 1000 && dark[3] > 1000, "the lines away from the equator are still drawn: {dark:?}");
}

/// Issue 15's curvature colour map: picked in the Display panel, coloured over a robust symmetric range,
/// with a legend and the value under the pointer; on the demo the dent's centre is curved the other way
/// from the panel's crown.
#[test]
fn curvature_map_shows_a_legend_and_reads_the_value_under_the_pointer() {
    use sheen::core::curvature::CurvatureKind;
    let mut h = harness();
    ready(&mut h);
    let rect = h.state().viewport_rect();
    let status = egui::Rect::from_min_max(Pos2::new(0.0, WINDOW[1] - 26.0), Pos2::new(WINDOW[0], WINDOW[1]));
    let options = SnapshotOptions::new().threshold(1.0).max_failed_pixels(50);
    h.state_mut().set_view_mode(ViewMode::Shaded);
    h.state_mut().set_curvature_map(Some(CurvatureKind::Mean));
    h.step();
    h.step();
    let ((lo, hi), _) = h.state().curvature_readout().expect("the map is on");
    assert!(lo < 0.0 && hi > 0.0 && (lo + hi).abs() < 1e-9 * hi, "symmetric about 0: {lo} {hi}");
    // The dent's centre, then a point of the crown far from it: opposite signs of mean curvature.
    let read = |h: &mut Harness<'static, SheenApp>, p: DVec3| {
        let at = h.state().screen_point(p).expect("in view");
        h.hover_at(at);
        h.step();
        h.step();
        h.state().curvature_readout().and_then(|(_, v)| v).expect("a value under the pointer")
    };
    let dent = read(&mut h, dent_point());
    let (x, y) = (-0.5, -0.4);
    let crown = read(&mut h, DVec3::new(x, y, shapes::demo_panel_height(x, y)));
    assert!(dent * crown < 0.0, "dent {dent}, crown {crown}");
    h.remove_cursor();
    h.step();
    let image = h.render().expect("render");
    // The map colours the surface: blue and red pixels both appear.
    let blue = count_pixels(&image, rect, |p| p[2] > 150 && p[0] < 120);
    let red = count_pixels(&image, rect, |p| p[0] > 150 && p[2] < 120);
    assert!(blue > 200 && red > 200, "blue {blue}, red {red}");
    h.mask(status);
    h.snapshot_options("viewport_curvature_mean", &options);
    h.state_mut().set_curvature_map(None);
    h.step();
    assert!(h.state().curvature_readout().is_none());
}

/// Issue 15's mesh health flow on a CAD-like export: two patches of one panel whose seam vertices are
/// duplicated a hair apart, the second patch wound the other way. The Mesh panel shows both; Weld closes
/// the seam, Orient turns the patch, each is one undo step, and the lines, broken at the seam before, run
/// across it after (fewer polylines, as many as on the clean panel).
#[test]
fn weld_and_orient_a_split_misoriented_panel_join_its_lines_across_the_seam() {
    let n = 21;
    let clean = shapes::height_field(n, n, (-1.0, 1.0), (-1.0, 1.0), 0.0, 0, shapes::panel_height).expect("mesh");
    let p = clean.positions();
    // Split at the middle column: the right half gets its own copy of the seam column, 1e-7 away.
    let mid = n / 2;
    let mut positions = p.to_vec();
    let mut copy = vec![u32::MAX; p.len()];
    for j in 0..n {
        let v = j * n + mid;
        copy[v] = positions.len() as u32;
        positions.push(p[v] + DVec3::new(0.0, 0.0, 1e-7));
    }
    let mut triangles = Vec::new();
    for t in clean.triangles() {
        let right = t.iter().any(|&v| (v as usize % n) > mid);
        if right {
            let u = t.map(|v| if copy[v as usize] != u32::MAX { copy[v as usize] } else { v });
            triangles.push([u[0], u[2], u[1]]);
        } else {
            triangles.push(*t);
        }
    }
    let dir = tempfile::tempdir().expect("tempdir");
    let path = dir.path().join("split.obj");
    std::fs::write(&path, shapes::obj_text(&positions, &triangles)).expect("write");
    let clean_path = dir.path().join("clean.obj");
    std::fs::write(&clean_path, shapes::obj_text(p, clean.triangles())).expect("write");

    let mut h = harness();
    ready(&mut h);
    h.state_mut().light_controls_mut().grazing_deg = 0.0;
    h.state_mut().open(clean_path);
    wait_for(&mut h, "the clean panel", |a| !a.is_loading() && a.highlights_ready());
    let clean_lines = h.state().polyline_count();
    h.state_mut().open(path);
    wait_for(&mut h, "the split panel", |a| !a.is_loading() && a.highlights_ready());
    h.step();
    let health = |h: &Harness<'static, SheenApp>| (*h.state().document().expect("doc").health).clone();
    let split = health(&h);
    assert_eq!(split.seam_vertices, n, "{split:?}");
    assert_eq!(split.components, 2, "{split:?}");
    let split_lines = h.state().polyline_count();
    assert!(split_lines > clean_lines, "the lines break at the seam: {split_lines} against {clean_lines}");
    h.get_by_label_contains("seam vertices");
    h.get_by_label("Weld seams").click();
    wait_for(&mut h, "the welded lines", |a| a.highlights_ready());
    h.step();
    let welded = health(&h);
    assert_eq!((welded.seam_vertices, welded.components), (0, 1), "{welded:?}");
    assert!(welded.misoriented_edges >= n - 1 && welded.orientation_patches == 2, "{welded:?}");
    h.get_by_label("Orient faces").click();
    wait_for(&mut h, "the oriented lines", |a| a.highlights_ready());
    h.step();
    let oriented = health(&h);
    assert!(oriented.is_clean(), "{oriented:?}");
    assert_eq!(h.state().document().expect("doc").surface.mesh().vertex_count(), n * n);
    assert_eq!(h.state().polyline_count(), clean_lines, "the lines run across the former seam");
    // Each fix is one undo step.
    h.state_mut().undo();
    wait_for(&mut h, "the lines after undo", |a| a.highlights_ready());
    assert_eq!(health(&h).orientation_patches, 2);
    h.state_mut().undo();
    wait_for(&mut h, "the lines after the second undo", |a| a.highlights_ready());
    assert_eq!(health(&h).seam_vertices, n);
    h.state_mut().redo();
    h.state_mut().redo();
    wait_for(&mut h, "the lines after redo", |a| a.highlights_ready());
    assert!(health(&h).is_clean());
    // The save writes the fixed mesh: it loads back clean with the panel's vertices.
    let out = dir.path().join("fixed.obj");
    h.state_mut().save_to(&out, false).expect("save");
    let back = sheen::core::io::load(&out, Default::default()).expect("load");
    let back_surface = sheen::core::Surface::new(back.mesh);
    let back_health = sheen::core::health::mesh_health(back_surface.mesh(), back_surface.topology());
    assert!(back_health.is_clean(), "{back_health:?}");
}

/// Issue 15 ("the dense blue target curves and orange movable marks cover the faired lines"): the targets
/// can be drawn faint, or only until the region is faired.
#[test]
fn targets_can_be_drawn_faint_or_only_before_fair() {
    use sheen::app::TargetsDisplay;
    let mut h = harness();
    ready(&mut h);
    let rect = h.state().viewport_rect();
    h.state_mut().set_view_mode(ViewMode::Polylines);
    lasso_around_dent(&mut h, 0.3, Modifiers::NONE);
    wait_for_preview(&mut h);
    let blue = |h: &mut Harness<'static, SheenApp>| {
        h.step();
        h.step();
        let image = h.render().expect("render");
        count_pixels(&image, rect, |p| p[2] > 180 && p[0] < 120 && p[1] < 170)
    };
    let full = blue(&mut h);
    h.state_mut().set_targets_display(TargetsDisplay::Faint);
    let faint = blue(&mut h);
    assert!(full > 300, "the targets are drawn: {full} blue pixels");
    assert!(faint * 10 < full, "faint targets: {faint} saturated blue pixels against {full}");
    h.state_mut().set_targets_display(TargetsDisplay::BeforeFair);
    assert!(blue(&mut h) * 2 > full, "before Fair they are drawn in full");
    h.get_by_label("Fair").click();
    wait_for(&mut h, "the fairing", |a| !a.is_fairing());
    wait_for(&mut h, "the new lines and preview", |a| a.highlights_ready() && a.preview().is_some());
    assert_eq!(blue(&mut h), 0, "after Fair they are hidden");
    // Show before: the lines before the fairing in their own colour, the faired ones (black) over them.
    let orange = |h: &mut Harness<'static, SheenApp>| {
        h.step();
        h.step();
        let image = h.render().expect("render");
        count_pixels(&image, rect, |p| p[0] > 170 && p[1] > 70 && p[1] < 150 && p[2] < 80)
    };
    assert!(orange(&mut h) < 50, "the lines before are not drawn without Show before");
    h.get_by_label("Show before").click();
    let before = orange(&mut h);
    // Outside the region the two sets coincide and the faired lines cover the others.
    assert!(before > 200, "Show before draws the lines before the fairing: {before} orange pixels");
    let image = h.render().expect("render");
    let status = egui::Rect::from_min_max(Pos2::new(0.0, WINDOW[1] - 26.0), Pos2::new(WINDOW[0], WINDOW[1]));
    h.mask(status);
    let timing = h.get_by_label_contains("faired in").rect();
    h.mask(timing);
    h.snapshot_options("viewport_show_before", &SnapshotOptions::new().threshold(1.0).max_failed_pixels(50));
    assert!(dark_pixels(&image, rect, 40) > 3000, "and the faired lines over them");
}

fn green_pixels(image: &image::RgbaImage, rect: egui::Rect) -> usize {
    count_pixels(image, rect, |p| i32::from(p[1]) > i32::from(p[0]) + 60 && i32::from(p[1]) > i32::from(p[2]) + 40)
}

/// Issue 17: the design features the finder can leave out (edges sharper than the crease angle, the
/// boundary) are drawn on request, so that the user sees what is excluded; leaving the lines near them
/// unscored still finds the demo's defects, and the features' own line count follows the angle.
#[test]
fn features_are_shown_on_request_and_the_finder_can_skip_the_lines_near_them() {
    let mut h = harness();
    ready(&mut h);
    let rect = h.state().viewport_rect();
    let lines_now = |h: &Harness<'static, SheenApp>| h.state().line_instance_count();
    let plain = lines_now(&h);
    assert_eq!(green_pixels(&h.render().expect("render"), rect), 0, "nothing green before");
    h.get_by_label("Show features").click();
    wait_for(&mut h, "the lines with the features", |a| a.highlights_ready() && a.line_instance_count() != plain);
    h.step();
    // The demo panel's features at 45°: its boundary (4 × 60 edges at the demo's resolution or more).
    let with_features = lines_now(&h);
    let boundary = {
        let doc = h.state().document().expect("document");
        let topology = doc.surface.topology();
        (0..topology.edges().len()).filter(|&e| topology.edge_triangles(e).len() == 1).count()
    };
    assert!(boundary > 100, "the demo panel has a boundary");
    assert!(
        with_features >= plain + boundary,
        "{with_features} lines, {plain} without features, {boundary} on the boundary"
    );
    let image = h.render().expect("render");
    assert!(green_pixels(&image, rect) > 500, "the features are drawn: {} green pixels", green_pixels(&image, rect));
    let status = egui::Rect::from_min_max(Pos2::new(0.0, WINDOW[1] - 26.0), Pos2::new(WINDOW[0], WINDOW[1]));
    h.mask(status);
    h.snapshot_options("viewport_features", &SnapshotOptions::new().threshold(1.0).max_failed_pixels(50));

    // The finder, skipping the lines near the features: the worst spot is still on a defect.
    h.get_by_label("Find irregularities").click();
    wait_for(&mut h, "the line scores", |a| a.irregularities().is_some());
    h.get_by_label("Skip lines near features").click();
    h.step();
    wait_for(&mut h, "the scores without the features", |a| a.highlights_ready() && a.irregularities().is_some());
    let skipped = h.state().irregularities().expect("scores").clone();
    let defects = [(0.35, 0.1), (-0.7, -0.25)];
    let near = |p: DVec3| defects.iter().any(|&(x, y)| ((p.x - x).powi(2) + (p.y - y).powi(2)).sqrt() < 0.3);
    let worst = skipped.spots.first().or(skipped.worst.as_ref()).expect("a spot");
    assert!(near(worst.center_world), "the worst spot at {:?} is on neither defect", worst.center_world);
    // No listed spot within three rings of the boundary.
    let doc = h.state().document().expect("document");
    let mask = sheen::core::irregularity::feature_mask(
        doc.surface.mesh(),
        doc.surface.topology(),
        sheen::core::irregularity::FEATURE_ANGLE_DEGREES,
        sheen::core::irregularity::FEATURE_RINGS,
    );
    for spot in &skipped.spots {
        assert!(spot.vertices.iter().any(|&v| !mask[v as usize]), "a spot lies wholly on the features");
    }
}

/// A region that reaches the demo panel's border all round leaves no band of known lines to check a target
/// source on: the region panel says so and offers the baseline and a larger region, Fair leaves the mesh as
/// it is with a notice, and "Use the baseline" then fairs it with the bi-Laplacian (session 15: Auto used
/// to run that baseline unasked, which on dents in real parts made most such regions worse).
#[test]
fn a_region_with_nothing_around_it_to_validate_on_is_left_as_it_is_until_the_baseline_is_asked_for() {
    let mut h = harness();
    ready(&mut h);
    lasso_around_dent(&mut h, 0.3, Modifiers::NONE);
    wait_for_preview(&mut h);
    // Grown until the band around it would need rings the mesh does not have.
    let vertex_count = h.state().document().expect("doc").surface.mesh().vertex_count();
    while h.state().region().len() < vertex_count * 3 / 4 {
        h.get_by_label("Grow").click();
        h.step();
    }
    loop {
        wait_for_preview(&mut h);
        if h.state().preview().is_some_and(|p| p.unvalidated) {
            break;
        }
        assert!(h.state().region().len() < vertex_count, "the whole mesh was taken before the band ran out");
        h.get_by_label("Grow").click();
        h.step();
    }
    h.step();
    h.get_by_label("Use the baseline");
    let before = positions(h.state());
    h.state_mut().start_fair();
    wait_for(&mut h, "the fairing", |a| !a.is_fairing());
    assert_eq!(positions(h.state()), before, "the region was changed");
    assert!(
        h.state().notices().iter().any(|n| n.text.contains("nothing around the region")),
        "{:?}",
        h.state().notices()
    );
    wait_for(&mut h, "the preview after Fair", |a| a.preview().is_some_and(|p| p.unvalidated));
    h.step();
    h.get_by_label("Use the baseline").click();
    h.step();
    assert_eq!(h.state_mut().params_mut().method, sheen::core::fairing::Method::Bilaplacian);
    wait_for_preview(&mut h);
    h.state_mut().start_fair();
    wait_for(&mut h, "the baseline", |a| !a.is_fairing());
    assert_ne!(positions(h.state()), before, "the baseline did not run");
}
