//! The Display and Light array panels: display modes, the curvature map and its legend, the light array
//! controls and the grazing cut-off.

use egui::{Color32, Vec2};

use crate::app::light_controls::Axis;
use crate::app::state::{Derived, Scene, View, ViewMode};
use crate::render::Shading;

/// What the View panel changed that the rest of the window must follow.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub(crate) struct ViewChanges {
    /// The light arrays moved (the region's preview depends on them).
    pub(crate) lights: bool,
}

/// The Display and Light array panels, over the view; what changes the drawn surface invalidates the scene.
pub(crate) fn view_ui(view: &mut View, scene: &mut Scene, ui: &mut egui::Ui) -> ViewChanges {
    ui.heading("Display");
    ui.horizontal(|ui| {
        ui.selectable_value(&mut view.view_mode, ViewMode::Shaded, "Shaded");
        ui.selectable_value(&mut view.view_mode, ViewMode::Polylines, "Polylines");
        ui.selectable_value(&mut view.view_mode, ViewMode::PerPixel, "Per-pixel");
        ui.selectable_value(&mut view.view_mode, ViewMode::Reflection, "Reflection");
    });
    ui.horizontal(|ui| {
        ui.selectable_value(&mut view.display.shading, Shading::Smooth, "Smooth");
        ui.selectable_value(&mut view.display.shading, Shading::Flat, "Flat");
    });
    ui.checkbox(&mut view.show_light_array, "Show light array");
    {
        use crate::app::targets_display::TargetsDisplay;
        let mut targets = view.targets_display;
        egui::ComboBox::from_label("targets and movable marks").selected_text(targets.name()).show_ui(ui, |ui| {
            for t in TargetsDisplay::ALL {
                ui.selectable_value(&mut targets, t, t.name());
            }
        });
        view.targets_display = targets;
    }
    if ui.checkbox(&mut view.show_colormap, "Displacement colour map").changed() {
        scene.invalidate(Derived::MeshData);
    }
    curvature_ui(view, scene, ui);
    if ui.checkbox(&mut view.display.tint_region, "Tint region").changed() {
        scene.invalidate(Derived::MeshData);
    }
    ui.add(egui::Slider::new(&mut view.display.line_width_px, 1.0..=6.0).text("line width"));
    ui.add(egui::Slider::new(&mut view.display.stripe_width_px, 1.0..=8.0).text("stripe width"));

    ui.separator();
    ui.heading("Light array");
    let before = (view.light, view.crossed);
    let l = &mut view.light;
    ui.add(egui::Slider::new(&mut l.sweep, -1.5..=1.5).text("sweep"));
    ui.add(egui::Slider::new(&mut l.height, 0.05..=5.0).logarithmic(true).text("height"));
    ui.add(egui::Slider::new(&mut l.rotation_deg, -180.0..=180.0).text("rotate °"));
    ui.add(egui::Slider::new(&mut l.tilt_deg, -80.0..=80.0).text("tilt °"));
    ui.add(egui::Slider::new(&mut l.spacing, 0.005..=0.5).logarithmic(true).text("spacing"));
    ui.add(egui::Slider::new(&mut l.count, 1..=400).text("sources"));
    ui.add(egui::Slider::new(&mut l.grazing_deg, 0.0..=30.0).text("grazing cut-off °")).on_hover_text(
        "No line is drawn, and nothing is scored as an irregularity, where the surface leans less than \
             this out of the light plane (near silhouettes the lines pack into black bands). 0: off.",
    );
    ui.horizontal(|ui| {
        ui.label("plane normal");
        for a in [Axis::X, Axis::Y, Axis::Z] {
            ui.selectable_value(&mut l.plane_axis, a, a.name());
        }
    });
    ui.horizontal(|ui| {
        ui.label("sources along");
        for a in [Axis::X, Axis::Y, Axis::Z] {
            ui.add_enabled_ui(a != l.plane_axis, |ui| ui.selectable_value(&mut l.source_axis, a, a.name()));
        }
    });
    ui.checkbox(&mut view.crossed, "Crossed second array");
    if let Some(e) = &scene.highlight_error {
        ui.colored_label(Color32::LIGHT_RED, e);
    }
    ViewChanges { lights: (view.light, view.crossed) != before }
}

/// The curvature map's controls in the Display panel: which curvature, its legend (the colour ramp with
/// the values at its ends) and the value under the pointer.
fn curvature_ui(view: &mut View, scene: &mut Scene, ui: &mut egui::Ui) {
    use crate::core::curvature::CurvatureKind;
    let mut kind = view.curvature.kind;
    egui::ComboBox::from_label("curvature map").selected_text(kind.map_or("off", CurvatureKind::name)).show_ui(
        ui,
        |ui| {
            ui.selectable_value(&mut kind, None, "off");
            for k in CurvatureKind::ALL {
                ui.selectable_value(&mut kind, Some(k), k.name());
            }
        },
    );
    if view.set_curvature_map(kind) {
        scene.invalidate(Derived::MeshData);
    }
    let Some(kind) = kind else { return };
    let (lo, hi) = view.curvature.range;
    let (w, h) = (ui.available_width().min(260.0), 12.0);
    let (rect, _) = ui.allocate_exact_size(Vec2::new(w, h), egui::Sense::hover());
    let painter = ui.painter_at(rect);
    let steps = 32;
    for i in 0..steps {
        let t = (i as f32 + 0.5) / steps as f32;
        let c = legend_color(view.curvature.value_map(), t);
        let x0 = rect.left() + rect.width() * i as f32 / steps as f32;
        let x1 = rect.left() + rect.width() * (i + 1) as f32 / steps as f32;
        painter.rect_filled(egui::Rect::from_x_y_ranges(x0..=x1, rect.y_range()), 0.0, c);
    }
    ui.horizontal(|ui| {
        ui.label(format!("{lo:.3e}"));
        ui.with_layout(egui::Layout::right_to_left(egui::Align::Center), |ui| {
            ui.label(format!("{hi:.3e} {}", kind.unit()));
        });
    });
    match view.curvature.hover {
        Some(v) => ui.label(format!("at pointer: {v:.4e} {}", kind.unit())),
        None => ui.label("hover the surface to read the value"),
    };
}

/// The legend's colour at `t` in 0..1, as the shader colours the curvature map.
fn legend_color(map: Option<crate::render::ValueMap>, t: f32) -> Color32 {
    let mix = |a: [f32; 3], b: [f32; 3], f: f32| {
        let c = |i: usize| ((a[i] + (b[i] - a[i]) * f).clamp(0.0, 1.0) * 255.0) as u8;
        Color32::from_rgb(c(0), c(1), c(2))
    };
    let (c0, c1, c2) = match map {
        Some(crate::render::ValueMap::Diverging) => ([0.15, 0.35, 0.85], [0.92, 0.92, 0.92], [0.85, 0.15, 0.12]),
        _ => ([0.72, 0.74, 0.78], [0.98, 0.80, 0.25], [0.80, 0.08, 0.08]),
    };
    if t < 0.5 {
        mix(c0, c1, t * 2.0)
    } else {
        mix(c1, c2, (t - 0.5) * 2.0)
    }
}
