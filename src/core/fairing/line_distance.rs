//! How far one set of highlight lines lies from another, measured the way the lines are judged: each node
//! of one set, at its distance to the nearest segment of the same index in the other, RMS, in spacings.
//!
//! The target choice ([`super::choice`]) asks two questions with it: how close a candidate's lines come to
//! the known lines of the hidden band (its validation error), and how far its lines lie from the region's
//! present lines (how large the defect looks to it). Measuring both as the result is scored, rather than by
//! a linearised change of the highlight distance, keeps them honest where lines turn, end or close into
//! small loops inside the region: there a small change of the distance moves or removes a whole line.

use std::collections::HashMap;

use glam::DVec3;

use super::quality::point_segment_distance;
use crate::core::highlight::{HighlightModel, NodeSite};

/// Most nodes an edge may carry for them to count as lines in a measure. An edge crossed by more lines
/// than this lies where the normal all but lies in the light plane: its ends' distances differ by that
/// many spacings, and its nodes are one grazing bunch, not lines anyone can judge (on bunny-large, three
/// edges at one vertex carried 58,000 of the region's 77,000 nodes). They are left out of every
/// measure, as the independent scorer `../shared/tools/hleval.py` leaves out edges spanning more than 10⁴
/// levels, so that the run's own measures and the benchmark's score judge what it judges.
pub const MAX_MEASURED_NODES_PER_EDGE: usize = 10_000;

/// Whether node `k` of `model` counts in a measure ([`MAX_MEASURED_NODES_PER_EDGE`]).
#[inline]
pub fn is_measured(model: &HighlightModel, k: usize) -> bool {
    model.nodes.get(k).is_some_and(|node| model.nodes_at(node.site) <= MAX_MEASURED_NODES_PER_EDGE)
}

/// The segments of one set of lines, by index, for nearest-segment queries.
#[derive(Debug, Clone, Default)]
pub struct LinesByIndex {
    by_m: HashMap<i64, Vec<(DVec3, DVec3)>>,
}

impl LinesByIndex {
    /// The segments of `model`.
    pub fn new(model: &HighlightModel) -> Self {
        let mut by_m: HashMap<i64, Vec<(DVec3, DVec3)>> = HashMap::new();
        for s in &model.segments {
            if !(is_measured(model, s.nodes[0] as usize) && is_measured(model, s.nodes[1] as usize)) {
                continue;
            }
            let a = model.nodes[s.nodes[0] as usize].position;
            let b = model.nodes[s.nodes[1] as usize].position;
            by_m.entry(s.m).or_default().push((a, b));
        }
        Self { by_m }
    }

    /// Distance from `p` to the nearest segment of line `m`; `None` where there is no line `m`.
    pub fn distance(&self, p: DVec3, m: i64) -> Option<f64> {
        let segments = self.by_m.get(&m)?;
        let d = segments.iter().map(|&(a, b)| point_segment_distance(p, a, b)).fold(f64::INFINITY, f64::min);
        d.is_finite().then_some(d)
    }
}

/// Running sum of squared distances, in spacings.
#[derive(Debug, Clone, Copy, Default)]
pub struct Rms {
    sum: f64,
    count: usize,
}

impl Rms {
    /// Adds one distance (non-finite ones are left out).
    pub fn add(&mut self, d: f64) {
        if d.is_finite() {
            self.sum += d * d;
            self.count += 1;
        }
    }

    /// Adds the distances of another sum.
    pub fn merge(&mut self, other: Rms) {
        self.sum += other.sum;
        self.count += other.count;
    }

    /// How many distances were added.
    pub fn count(&self) -> usize {
        self.count
    }

    /// The RMS and how many distances it is over; `None` where there were none.
    pub fn value(&self) -> Option<(f64, usize)> {
        (self.count > 0).then(|| ((self.sum / self.count as f64).sqrt(), self.count))
    }
}

/// Adds, for every node of `from` whose site `select` keeps (and that [`is_measured`]), its distance to the
/// line of the same index in `to`, over `spacing`. Nodes whose line `to` does not have are left out, as
/// the score leaves them out (a penalty at their distance to the patch's border was tried and lost on the
/// tune half of the real-mesh benchmark: BENCHMARKS.md, "Real meshes").
pub fn add_distances(
    rms: &mut Rms,
    from: &HighlightModel,
    to: &LinesByIndex,
    spacing: f64,
    mut select: impl FnMut(NodeSite) -> bool,
) {
    for (k, node) in from.nodes.iter().enumerate() {
        if !select(node.site) || !is_measured(from, k) {
            continue;
        }
        if let Some(d) = to.distance(node.position, node.m) {
            rms.add(d / spacing);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::light::LightArray;
    use crate::core::mesh::surface::Surface;
    use crate::core::testing::shapes;

    /// The same lines are at distance zero; a surface tilted a little moves every line, and the distance
    /// grows with the tilt.
    #[test]
    fn distance_is_zero_for_the_same_lines_and_grows_with_the_change() {
        let light = LightArray::new(DVec3::new(0.0, 0.0, 2.0), DVec3::Z, DVec3::X, 0.05, None).expect("light");
        let lines_of = |tilt: f64| {
            let mesh = shapes::height_field(21, 21, (-1.0, 1.0), (-1.0, 1.0), 0.0, 0, |x, y| {
                0.3 * x * x + 0.2 * y * y + tilt * x
            })
            .expect("mesh");
            Surface::new(mesh).highlight_lines(&light).expect("lines")
        };
        let base = lines_of(0.0);
        let index = LinesByIndex::new(&base);
        let rms_to = |model: &HighlightModel| {
            let mut rms = Rms::default();
            add_distances(&mut rms, model, &index, light.spacing(), |_| true);
            rms.value().expect("nodes").0
        };
        assert!(rms_to(&base) < 1e-12);
        let small = rms_to(&lines_of(0.01));
        let large = rms_to(&lines_of(0.03));
        assert!(small > 1e-4, "{small}");
        assert!(large > 2.0 * small, "{large} against {small}");
        assert_eq!(index.distance(DVec3::ZERO, i64::MAX), None);
    }
}
