//! What the region tools do: lasso, polygon and brush selection through the depth buffer of the view,
//! grow, shrink and clear; every edit is one undo step.

use crate::app::history::Change;
use crate::app::sheen_app::SheenApp;
use crate::app::state::{BrushStroke, Derived};
use crate::app::tools::SelectMode;
use crate::core::fairing::Region;

impl SheenApp {
    /// The current region.
    pub fn region(&self) -> &Region {
        &self.region_edit.region
    }

    /// Replaces the region as one undo step.
    pub(crate) fn set_region(&mut self, region: Region, label: &str) {
        if region == self.region_edit.region {
            return;
        }
        let before = std::mem::replace(&mut self.region_edit.region, region);
        self.region_edit.history.push(Change::Region {
            label: label.into(),
            before,
            after: self.region_edit.region.clone(),
        });
        self.request_preview();
    }

    /// Selects the visible vertices inside `polygon_px` (viewport pixels) with `mode`.
    pub fn apply_lasso(&mut self, polygon_px: &[egui::Pos2], mode: SelectMode) {
        let Some(depth) = self.depth_buffer() else { return };
        let picked = match self.pick(polygon_px, &depth) {
            Ok(r) => r,
            Err(e) => {
                self.notify(e, true);
                return;
            }
        };
        let mut region = self.region_edit.region.clone();
        let label = match mode {
            SelectMode::Replace => {
                region = picked;
                "lasso"
            }
            SelectMode::Add => {
                region.combine(&picked, true);
                "lasso add"
            }
            SelectMode::Subtract => {
                region.combine(&picked, false);
                "lasso subtract"
            }
        };
        self.set_region(region, label);
    }

    /// The software depth buffer of the current view (what the lasso and the brush test visibility with).
    pub(crate) fn depth_buffer(&self) -> Option<crate::core::mesh::visibility::DepthBuffer> {
        let doc = self.doc.as_ref()?;
        let [w, h] = self.viewport_size_px;
        let aspect = f64::from(w.max(1)) / f64::from(h.max(1));
        let mesh = doc.surface.mesh();
        Some(crate::core::mesh::visibility::DepthBuffer::render(
            mesh.positions(),
            mesh.triangles(),
            self.view.camera.clip_from_world(aspect),
            w as usize,
            h as usize,
        ))
    }

    /// The visible vertices inside `polygon_px` (viewport points).
    pub(crate) fn pick(
        &self,
        polygon_px: &[egui::Pos2],
        depth: &crate::core::mesh::visibility::DepthBuffer,
    ) -> Result<Region, String> {
        let doc = self.doc.as_ref().ok_or("no mesh")?;
        let [w, h] = self.viewport_size_px;
        let (wf, hf) = (f64::from(w.max(1)), f64::from(h.max(1)));
        let polygon_ndc: Vec<glam::DVec2> = polygon_px
            .iter()
            .map(|p| glam::DVec2::new(f64::from(p.x) / wf * 2.0 - 1.0, 1.0 - f64::from(p.y) / hf * 2.0))
            .collect();
        let positions = doc.surface.mesh().positions();
        Region::from_lasso(positions, self.view.camera.clip_from_world(wf / hf), &polygon_ndc, |v| {
            depth.is_visible(positions[v as usize], 2e-4)
        })
        .map_err(|e| e.to_string())
    }

    /// Starts a brush stroke (painting, or erasing with `erase`) at `center_px` (viewport points).
    pub fn brush_start(&mut self, center_px: egui::Pos2, erase: bool) {
        let Some(depth) = self.depth_buffer() else { return };
        self.region_edit.brush_stroke = Some(BrushStroke { before: self.region_edit.region.clone(), depth, erase });
        self.brush_dab(center_px);
    }

    /// Paints (or erases) the visible vertices under the brush at `center_px`.
    pub fn brush_dab(&mut self, center_px: egui::Pos2) {
        let Some(stroke) = self.region_edit.brush_stroke.take() else { return };
        let r = self.region_edit.brush_radius_px;
        let circle: Vec<egui::Pos2> = (0..24)
            .map(|i| {
                let a = i as f32 / 24.0 * std::f32::consts::TAU;
                center_px + egui::vec2(r * a.cos(), r * a.sin())
            })
            .collect();
        if let Ok(dab) = self.pick(&circle, &stroke.depth) {
            self.region_edit.region.combine(&dab, !stroke.erase);
            self.scene.invalidate(Derived::MeshData);
        }
        self.region_edit.brush_stroke = Some(stroke);
    }

    /// Ends the stroke: one undo step for the whole stroke.
    pub fn brush_end(&mut self) {
        let Some(stroke) = self.region_edit.brush_stroke.take() else { return };
        if stroke.before != self.region_edit.region {
            let label = if stroke.erase { "brush erase" } else { "brush" };
            self.region_edit.history.push(Change::Region {
                label: label.into(),
                before: stroke.before,
                after: self.region_edit.region.clone(),
            });
            self.request_preview();
        }
    }

    /// The brush radius in points.
    pub fn brush_radius_mut(&mut self) -> &mut f32 {
        &mut self.region_edit.brush_radius_px
    }

    /// Grows the region by one ring.
    pub fn grow_region(&mut self) {
        if let Some(doc) = &self.doc {
            let mut r = self.region_edit.region.clone();
            r.grow(doc.surface.topology());
            self.set_region(r, "grow");
        }
    }

    /// Shrinks the region by one ring.
    pub fn shrink_region(&mut self) {
        if let Some(doc) = &self.doc {
            let mut r = self.region_edit.region.clone();
            r.shrink(doc.surface.topology());
            self.set_region(r, "shrink");
        }
    }

    /// Clears the region.
    pub fn clear_region(&mut self) {
        if let Some(doc) = &self.doc {
            let empty = Region::empty(doc.surface.mesh().vertex_count());
            self.set_region(empty, "clear region");
        }
    }
}
