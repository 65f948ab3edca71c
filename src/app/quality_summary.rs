//! The figures shown after a fairing: how close the lines came to their targets, how sharp the region's
//! border is, and how far the surface moved.

use crate::core::fairing::quality::{boundary_kink_degrees, target_deviation, willmore_energy};
use crate::core::fairing::Region;
use crate::core::{LightArray, Surface};

use super::workers::preview::SampledTarget;

/// Quality figures of one fairing.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize)]
pub struct QualitySummary {
    /// RMS distance of the region's highlight nodes to their targets before, in spacings (s).
    pub target_rms_before: f64,
    /// The same after.
    pub target_rms_after: f64,
    /// Maximum distance to the targets after, in spacings.
    pub target_max_after: f64,
    /// Largest dihedral angle at the region's border before, degrees.
    pub kink_before_deg: f64,
    /// The same after.
    pub kink_after_deg: f64,
    /// Largest vertex displacement, in mean edge lengths of the region.
    pub max_displacement_edges: f64,
    /// Willmore energy (∑ H²·A) of the region before.
    pub willmore_before: f64,
    /// The same after.
    pub willmore_after: f64,
}

impl QualitySummary {
    /// Measures `after` against `before` for the region and target curves of the fairing.
    pub fn measure(
        before: &Surface,
        after: &Surface,
        region: &Region,
        lights: &[LightArray],
        targets: &[SampledTarget],
        max_displacement_edges: f64,
    ) -> Self {
        let deviation = |surface: &Surface| {
            let mut sum_sq = 0.0;
            let mut count = 0usize;
            let mut max: f64 = 0.0;
            for (k, light) in lights.iter().enumerate() {
                let Ok(model) = surface.highlight_lines(light) else { continue };
                let curves: Vec<(i64, Vec<glam::DVec3>)> =
                    targets.iter().filter(|t| t.light == k).map(|t| (t.m, t.points.clone())).collect();
                let d = target_deviation(&model, surface.topology(), region, &curves).scaled(light.spacing());
                sum_sq += d.rms * d.rms * d.count as f64;
                count += d.count;
                max = max.max(d.max);
            }
            ((sum_sq / count.max(1) as f64).sqrt(), max)
        };
        let (rms_before, _) = deviation(before);
        let (rms_after, max_after) = deviation(after);
        Self {
            target_rms_before: rms_before,
            target_rms_after: rms_after,
            target_max_after: max_after,
            kink_before_deg: boundary_kink_degrees(before.mesh(), before.topology(), region),
            kink_after_deg: boundary_kink_degrees(after.mesh(), after.topology(), region),
            max_displacement_edges,
            willmore_before: willmore_energy(before.mesh(), before.topology(), region),
            willmore_after: willmore_energy(after.mesh(), after.topology(), region),
        }
    }

    /// The figures as CSV (one header line, one value line), for a design review's spreadsheet.
    pub fn to_csv(&self) -> String {
        format!(
            "target_rms_before_s,target_rms_after_s,target_max_after_s,kink_before_deg,kink_after_deg,\
             willmore_before,willmore_after,max_displacement_edges\n{},{},{},{},{},{},{},{}\n",
            self.target_rms_before,
            self.target_rms_after,
            self.target_max_after,
            self.kink_before_deg,
            self.kink_after_deg,
            self.willmore_before,
            self.willmore_after,
            self.max_displacement_edges
        )
    }
}
