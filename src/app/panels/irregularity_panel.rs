//! The Irregularities panel: the finder, its threshold, the worst spots and Suggest region.

use crate::app::state::Inspection;

/// What the Irregularities panel asks the window to do.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum InspectionAction {
    /// Select spot `0` of the list and centre the view on it.
    Focus(usize),
    /// Suggest a region around the selected (or worst) spot.
    SuggestRegion,
}

/// The Irregularities panel over the finder's part, showing its result for the lines of
/// `highlight_generation`; what the user asked for that needs the rest of the window.
pub(crate) fn irregularity_ui(
    inspection: &mut Inspection,
    highlight_generation: u64,
    ui: &mut egui::Ui,
) -> Option<InspectionAction> {
    ui.heading("Irregularities");
    ui.checkbox(&mut inspection.find_irregularities, "Find irregularities")
        .on_hover_text("Score every highlight line by how its curvature varies along it; heat map on the lines");
    let features = &mut inspection.features;
    ui.checkbox(&mut features.show, "Show features").on_hover_text(
        "Draw the design features in green: edges sharper than the crease angle, the mesh boundary and \
         non-manifold edges",
    );
    if features.show || (inspection.find_irregularities && features.exclude) {
        ui.add(egui::Slider::new(&mut features.angle_degrees, 10.0..=90.0).suffix("°").text("crease angle"));
    }
    if !inspection.find_irregularities {
        return None;
    }
    ui.checkbox(&mut inspection.features.exclude, "Skip lines near features").on_hover_text(
        "Leave the lines within three rings of a feature unscored, so that a line turning at a crease or \
         ending at the boundary is not taken for a wobble (off by default: real dents often lie near features)",
    );
    ui.add(egui::Slider::new(&mut inspection.irregularity_threshold, 0.01..=2.0).logarithmic(true).text("threshold"));
    ui.checkbox(&mut inspection.above_zigzag, "Not below the mesh's zigzag").on_hover_text(
        "List spots only from the zigzag the triangles themselves put into the lines (the tessellation wiggle), \
         where that is above the threshold: a wobble smaller than it cannot be told from the tessellation",
    );
    let selected = inspection.selected_spot;
    let Some(found) = inspection.current(highlight_generation) else {
        ui.horizontal(|ui| {
            ui.spinner();
            ui.label("scoring the lines…");
        });
        return None;
    };
    let wiggle = found.tessellation_wiggle;
    let zigzag = format!("tessellation wiggle {wiggle:.3} (smoothed away before scoring)");
    if wiggle > inspection.irregularity_threshold {
        ui.colored_label(ui.visuals().warn_fg_color, zigzag).on_hover_text(
            "The triangles put a zigzag into every line larger than the threshold: a finer mesh would show wobble \
             below it",
        );
        if (found.threshold - inspection.irregularity_threshold).abs() > f64::EPSILON {
            ui.label(format!("spots are listed from {:.3}", found.threshold));
        }
    } else {
        ui.small(zigzag);
    }
    let rows: Vec<String> = found
        .spots
        .iter()
        .enumerate()
        .take(6)
        .map(|(i, s)| {
            let p = s.center_world;
            format!("{}. score {:.2} at ({:.3}, {:.3}, {:.3})", i + 1, s.score, p.x, p.y, p.z)
        })
        .collect();
    let worst = found.worst.as_ref().map(|s| s.score);
    let more = found.spots.len().saturating_sub(rows.len());
    if rows.is_empty() {
        match worst {
            Some(w) => ui.label(format!("Nothing above the threshold (worst score {w:.3}).")),
            None => ui.label("No line long enough to judge."),
        };
    }
    let mut focus = None;
    for (i, row) in rows.iter().enumerate() {
        if ui.selectable_label(selected == Some(i), row).clicked() {
            focus = Some(i);
        }
    }
    if more > 0 {
        ui.small(format!("and {more} more"));
    }
    let mut action = focus.map(InspectionAction::Focus);
    if ui
        .add_enabled(worst.is_some(), egui::Button::new("Suggest region"))
        .on_hover_text("A region around the selected (or worst) spot, large enough that fairing can move all of it")
        .clicked()
    {
        action = Some(InspectionAction::SuggestRegion);
    }
    action
}
