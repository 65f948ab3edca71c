//! A run's preparation within the node budget ([`prepare_within_budget`]): where the lines around a region
//! graze the surface too much to be drawn, the least grazing cut-off that fits is used. [`super::fair`] and
//! the app's region preview prepare alike through it, so that the preview shows the targets Fair follows.

use super::energy::TargetSource;
use super::params::{FairingParams, Method};
use super::prepare::{prepare, Prepared};
use super::region::Region;
use super::FairingError;
use crate::core::highlight::HighlightError;
use crate::core::light::LightArray;
use crate::core::mesh::surface::Surface;

/// The grazing cut-offs (degrees) tried, least first, where the lines around a region cannot be drawn
/// without one within the node budget; the least that fits is used. Not tuned on any case: a ladder from
/// the least a near-silhouette needs up to the app's default view (15°, chosen by looking at real models:
/// README), above which whole flanks of a part lose their lines.
pub const GRAZING_FALLBACK_DEGREES: [f64; 5] = [1.0, 2.0, 5.0, 10.0, 15.0];

/// A run's preparation with its lines drawn within the node budget ([`prepare_within_budget`]).
pub struct BudgetedPreparation {
    /// The preparation (without lines where [`BudgetedPreparation::lines_unavailable`] says so).
    pub prepared: Prepared,
    /// The arrays with the grazing cut-off the lines were drawn with, where one was needed (empty
    /// otherwise: the run's own arrays were used).
    pub cut_lights: Vec<LightArray>,
    /// That cut-off (degrees), where one was needed.
    pub grazing_cut_off: Option<f64>,
    /// Why no lines could be drawn at all (the run then has none), where so.
    pub lines_unavailable: Option<String>,
}

impl BudgetedPreparation {
    /// The arrays the preparation's lines were drawn with: the cut ones where a cut-off was needed, else
    /// `lights` (the run's own).
    pub fn lights<'a>(&'a self, lights: &'a [LightArray]) -> &'a [LightArray] {
        if self.grazing_cut_off.is_some() {
            &self.cut_lights
        } else {
            lights
        }
    }
}

/// [`prepare`] for `params`' border. Lines that graze the surface around the region cannot be drawn
/// within the node budget: near a silhouette an edge can span millions of levels. They are then drawn with
/// the least grazing cut-off ([`GRAZING_FALLBACK_DEGREES`]) that fits the budget, for every line of the
/// run alike; such lines cross few triangles each and carry nothing a fairing could follow. Where none
/// fits, the baseline (which needs no lines) still runs, and the automatic choice, with nothing to
/// validate a source on, leaves the region as it is and says why; an explicit source fails.
pub fn prepare_within_budget(
    surface: &Surface,
    region: &Region,
    lights: &[LightArray],
    params: &FairingParams,
) -> Result<BudgetedPreparation, FairingError> {
    let (prepared, cut_lights, grazing_cut_off, lines_unavailable) =
        match prepare(surface, region, lights, params.border) {
            Ok(prepared) => (prepared, Vec::new(), None, None),
            Err(FairingError::Highlight(e @ HighlightError::TooManyNodes { .. })) => {
                let mut fitted = None;
                for &degrees in
                    GRAZING_FALLBACK_DEGREES.iter().filter(|&&d| lights.iter().all(|l| l.grazing_degrees() < d))
                {
                    let cut: Vec<LightArray> = lights.iter().filter_map(|l| l.with_grazing(degrees).ok()).collect();
                    match prepare(surface, region, &cut, params.border) {
                        Ok(prepared) => {
                            fitted = Some((degrees, cut, prepared));
                            break;
                        }
                        Err(FairingError::Highlight(HighlightError::TooManyNodes { .. })) => {}
                        Err(other) => return Err(other),
                    }
                }
                match fitted {
                    Some((degrees, cut, prepared)) => (prepared, cut, Some(degrees), None),
                    None if params.method == Method::Bilaplacian || params.target_source == TargetSource::Auto => {
                        (prepare(surface, region, &[], params.border)?, Vec::new(), None, Some(e.to_string()))
                    }
                    None => return Err(e.into()),
                }
            }
            Err(e) => return Err(e),
        };
    Ok(BudgetedPreparation { prepared, cut_lights, grazing_cut_off, lines_unavailable })
}
