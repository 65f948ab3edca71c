//! The Mesh panel (issue 15): what is wrong with the open mesh for judging highlight lines, and the
//! one-click fixes (weld seams, drop duplicated faces, orient faces), each one undo step.

use crate::app::SheenApp;
use crate::core::health::MeshHealth;
use crate::core::io::FileFormat;

/// Above this many lines per edge length the triangles are too coarse to judge the lines
/// ([`crate::core::highlight::HighlightField::lines_per_edge`]).
pub const COARSE_LINES_PER_EDGE: f64 = 0.5;

/// The Mesh panel.
pub(crate) fn mesh_ui(app: &mut SheenApp, ui: &mut egui::Ui) {
    ui.heading("Mesh");
    let Some(doc) = app.document() else {
        ui.label("no mesh");
        return;
    };
    let health: MeshHealth = (*doc.health).clone();
    let rewrites_faces = !matches!(doc.loaded.format, FileFormat::Gltf | FileFormat::Glb);
    let lines_per_edge = app.scene.highlight_stats.lines_per_edge;
    let warn = egui::Color32::from_rgb(255, 190, 90);
    if health.is_clean() {
        ui.label("no open seams, duplicated, flipped or degenerate faces");
    }
    ui.label(format!("{} boundary edges, {} connected pieces", health.boundary_edges, health.components));
    if health.seam_vertices > 0 {
        ui.colored_label(warn, format!("{} seam vertices: the lines break at open seams", health.seam_vertices));
    }
    let proposed = health.proposed_weld_tolerance;
    let tolerance = app.weld_tolerance.get_or_insert(proposed);
    ui.horizontal(|ui| {
        ui.add(egui::DragValue::new(tolerance).speed(proposed * 0.05).range(0.0..=f64::MAX).max_decimals(9))
            .on_hover_text(format!("Weld tolerance; proposed {proposed:.3e}, a hundredth of the short edges"));
        ui.label("weld tolerance");
    });
    let tolerance = *tolerance;
    let weld = ui
        .add_enabled(health.seam_vertices > 0 || tolerance != proposed, egui::Button::new("Weld seams"))
        .on_hover_text("Merge vertices closer than the tolerance; the save keeps the file's other bytes");
    if health.duplicate_faces > 0 {
        ui.colored_label(warn, format!("{} duplicated faces", health.duplicate_faces));
    }
    let faces_hint = if rewrites_faces {
        "Rewrites the file's faces: its normals, texture coordinates and materials are not kept"
    } else {
        "glTF files keep their own buffers: export as OBJ or PLY to change the faces"
    };
    let drop = ui
        .add_enabled(health.duplicate_faces > 0 && rewrites_faces, egui::Button::new("Drop duplicated faces"))
        .on_hover_text(faces_hint)
        .on_disabled_hover_text(faces_hint);
    let misoriented = health.orientation_patches > health.components || health.misoriented_edges > 0;
    if misoriented {
        ui.colored_label(
            warn,
            format!(
                "{} misoriented edges: {} orientation patches in {} pieces (some faces are seen from behind)",
                health.misoriented_edges, health.orientation_patches, health.components
            ),
        );
    }
    let orient = ui
        .add_enabled(misoriented && rewrites_faces, egui::Button::new("Orient faces"))
        .on_hover_text(faces_hint)
        .on_disabled_hover_text(faces_hint);
    if health.non_manifold_edges > 0 {
        ui.colored_label(
            warn,
            format!("{} non-manifold edges (the lines may branch or stop there)", health.non_manifold_edges),
        );
    }
    if health.degenerate_triangles > 0 {
        ui.colored_label(warn, format!("{} degenerate triangles", health.degenerate_triangles));
    }
    if let Some(ratio) = lines_per_edge {
        if ratio > COARSE_LINES_PER_EDGE {
            ui.colored_label(
                warn,
                format!(
                    "triangles too coarse for this spacing: {ratio:.2} lines per edge length (want at most \
                     {COARSE_LINES_PER_EDGE}); refine the mesh or widen the spacing"
                ),
            );
        } else {
            ui.label(format!("{ratio:.2} lines per edge length"));
        }
    }
    if weld.clicked() {
        app.weld_seams(tolerance);
    }
    if drop.clicked() {
        app.drop_duplicate_faces();
    }
    if orient.clicked() {
        app.orient_faces();
    }
}
