//! The irregularity finder's actions: turn it on, focus the camera on a spot, suggest a region around it.

use crate::app::sheen_app::SheenApp;
use crate::app::workers::scene_jobs::Irregularities;
use crate::core::irregularity::{touching, widen_with_crossing_arrays, Spot};

impl SheenApp {
    /// The score above which a spot is listed.
    pub fn irregularity_threshold_mut(&mut self) -> &mut f64 {
        &mut self.inspection.irregularity_threshold
    }

    /// The finder's results for the lines on screen, once they are computed.
    pub fn irregularities(&self) -> Option<&Irregularities> {
        self.inspection.current(self.scene.highlight_generation)
    }

    /// Selects spot `index` of the list and centres the view on it.
    pub fn focus_spot(&mut self, index: usize) {
        let Some(spot) = self.irregularities().and_then(|i| i.spots.get(index)).cloned() else { return };
        self.inspection.selected_spot = Some(index);
        self.view.camera.target_world = spot.center_world;
    }

    /// Proposes a region around the selected spot (the worst one if none is selected) and the spots touching
    /// it, as one undo step: grown until fairing can move every vertex under them.
    pub fn suggest_region(&mut self) {
        let Some(found) = self.irregularities() else {
            self.notify("turn on Find irregularities and wait for the scores first", true);
            return;
        };
        let threshold = found.threshold;
        let chosen =
            self.inspection.selected_spot.filter(|&i| i < found.spots.len()).or((!found.spots.is_empty()).then_some(0));
        let group: Vec<Spot> = match chosen {
            Some(i) => {
                let positions = self.doc.as_ref().map_or(&[][..], |d| d.surface.mesh().positions());
                touching(&found.spots, i, positions)
            }
            None => found.worst.iter().cloned().collect(),
        };
        let Some(spot) = group.first().cloned() else {
            self.notify("no highlight line is long enough to judge: nothing to suggest", true);
            return;
        };
        let lights = self.lights();
        let Some(doc) = &self.doc else { return };
        let mesh = doc.surface.mesh();
        // The crossing arrays see the parts of the defect that run along the lines (module docs of
        // `core::irregularity::crossing`); scoring them here costs about one extraction and scoring pass.
        let features = self.inspection.features.mask(&doc.surface);
        let group = widen_with_crossing_arrays(&doc.surface, &lights, group, threshold, &features);
        match crate::core::irregularity::suggest_region(mesh.positions(), doc.surface.topology(), &group) {
            Ok(suggestion) => {
                if spot.score < threshold {
                    self.notify(
                        format!(
                            "no spot reaches the threshold {threshold:.3}: suggested a region around the worst one \
                             (score {:.3})",
                            spot.score
                        ),
                        false,
                    );
                }
                if suggestion.uncovered > 0 {
                    self.notify(
                        format!(
                            "{} vertices under the spot lie on the mesh boundary or too close to it and stay fixed",
                            suggestion.uncovered
                        ),
                        false,
                    );
                }
                self.set_region(suggestion.region, "suggest region");
            }
            Err(e) => self.notify(format!("could not suggest a region: {e}"), true),
        }
    }
}
