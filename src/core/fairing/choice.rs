//! Choosing the targets by validation on the data a run has ([`TargetSource::Auto`]), instead of by constants
//! calibrated on generated surfaces.
//!
//! Every candidate target source predicts the surface (or its lines) inside a hole from what lies around it:
//! the paper's OGH curves from the lines' ends and tangents, the bi-harmonic fill of the highlight distance
//! field, and fills of the surface itself from margins of several widths, isotropic and soft across the
//! part's bend ([`super::anisotropy`]); the narrowest of them, with no margin, is the bi-Laplacian
//! baseline's own fill. Which one predicts best depends on the part, and the run can measure it: a band of
//! [`HIDDEN_RINGS`] rings just outside the region is known (it is not defective) but is hidden, together
//! with the region and the [`KEPT_RINGS`] rings beyond the band that any fill keeps fixed, and every
//! candidate predicts the band from further out. The candidate whose lines in the band land closest to the
//! known lines (RMS distance across the lines, in spacings) gives the targets; when it is the baseline's
//! fill, the run is the baseline.
//!
//! The same candidate, applied to the region, moves the region's lines by some amount (its change c). Where
//! c does not exceed twice the candidate's own validation error e ([`shown_to_improve`]: even a result on
//! the source's lines could then be no closer to the true lines than the present ones), the defect is within
//! what any prediction can tell from its surroundings, and fairing towards it may make the region worse:
//! the run says so ([`TargetChoice::do_no_harm`]) and leaves the region as it is, and the app proposes the
//! baseline or a larger region.
//!
//! The validation itself is [`super::validation`]; the measures of how far a source's lines lie from the
//! region's present lines (its change c, the coverage) are [`super::line_change`].

use serde::Serialize;

pub use super::probe::ProbeCheck;

#[cfg(doc)]
use super::energy::TargetSource;
#[cfg(doc)]
use super::line_change::{lines_compared, ogh_coverage, source_change};
#[cfg(doc)]
use super::line_distance::Beyond;
#[cfg(doc)]
use super::probe::probe_baseline;
#[cfg(doc)]
use super::validation::{tail_of_baseline, validate, HIDDEN_RINGS, KEPT_RINGS};

/// A candidate must predict at least this fraction of the band's nodes to be compared (a fill whose normals
/// turn to the other side of the light plane there has no lines to compare), the OGH curves must reach
/// this fraction of the region's nodes to be followed ([`ogh_coverage`]), and a source's lines and the
/// region's present lines must have a line of their index in the other at this fraction of their nodes
/// ([`lines_compared`]).
pub const MIN_COVERAGE: f64 = 0.5;

/// A source of targets.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase", tag = "kind")]
pub enum Candidate {
    /// The paper's OGH curves, one per run between its ends outside the region.
    Ogh,
    /// The bi-harmonic fill of the highlight distance field.
    Field,
    /// A bi-Laplacian fill of the surface from `margin` rings past the region (0: the baseline's own fill),
    /// soft across the part's bend where `anisotropic`.
    Fill {
        /// Rings the region is grown by.
        margin: u32,
        /// Whether the Laplacian is the anisotropic one.
        anisotropic: bool,
    },
}

impl Candidate {
    /// A short name for reports and the app.
    pub fn name(&self) -> String {
        match *self {
            Candidate::Ogh => "OGH curves".into(),
            Candidate::Field => "field fill".into(),
            Candidate::Fill { margin: 0, .. } => "baseline fill".into(),
            Candidate::Fill { margin, anisotropic: false } => format!("fill, {margin}-ring margin"),
            Candidate::Fill { margin, anisotropic: true } => format!("anisotropic fill, {margin}-ring margin"),
        }
    }

    /// Whether this is the bi-Laplacian baseline's own fill.
    pub fn is_baseline(&self) -> bool {
        matches!(self, Candidate::Fill { margin: 0, .. })
    }
}

/// How well one candidate predicted the hidden band.
#[derive(Debug, Clone, Serialize)]
pub struct CandidateScore {
    /// The candidate.
    pub candidate: Candidate,
    /// Its name.
    pub name: String,
    /// RMS distance, across the lines, of its predicted band lines from the known ones, in spacings;
    /// `None` where it could not predict the band.
    pub validation_error: Option<f64>,
    /// Band nodes it predicted.
    pub samples: usize,
}

/// The outcome of the validation: every candidate's score and the one chosen.
#[derive(Debug, Clone, Serialize)]
pub struct TargetChoice {
    /// Every candidate, in the order tried.
    pub candidates: Vec<CandidateScore>,
    /// The candidate with the smallest validation error; of candidates that tie exactly, the first listed
    /// (the baseline's fill comes first: where no margin can be grown around the region, as on a small part,
    /// the fills from a margin are the baseline's own fill, and the simplest source is the one named).
    pub chosen: Candidate,
    /// Its validation error (spacings).
    pub validation_error: f64,
    /// The share of the region's nodes, the present lines' and the chosen source's, that have a line of
    /// their index in the other ([`lines_compared`]), where measured.
    pub change_coverage: Option<f64>,
    /// RMS distance, across the lines, by which the chosen candidate would move the region's lines
    /// (spacings; every present node counted, [`source_change`]); `None` where it could not be measured.
    pub change: Option<f64>,
    /// The region was left as it is: the chosen source cannot tell the defect from its surroundings
    /// ([`improves`] fails for its change and its expected error, [`TargetChoice::expected_error`]), or
    /// neither the result nor the baseline came close enough to it.
    pub do_no_harm: bool,
    /// Nodes of the hidden band.
    pub band_nodes: usize,
    /// RMS distance, across the lines, by which the result moved the region's lines (spacings), where
    /// measured.
    pub result_change: Option<f64>,
    /// RMS distance of the result's lines from the chosen source's (spacings), where measured.
    pub result_error: Option<f64>,
    /// The same for the baseline's fill, measured beside every result of a source other than the baseline.
    pub baseline_error: Option<f64>,
    /// The share of the result's and the source's nodes in the region that have a line of their index in
    /// the other ([`lines_compared`]), where measured: below [`MIN_COVERAGE`] the result draws lines the
    /// source does not, and is not kept.
    pub result_coverage: Option<f64>,
    /// The same for the baseline's fill, where it was measured beside the result.
    pub baseline_coverage: Option<f64>,
    /// The baseline's fill was kept instead of the result: its lines came closer to the chosen source's and
    /// close enough ([`shown_to_improve`]), or the result's did not come close enough and the baseline's did.
    pub fell_back_to_baseline: bool,
    /// The share of the region's nodes on runs with an OGH curve ([`ogh_coverage`]), where the OGH curves
    /// validated best: below [`MIN_COVERAGE`] the next candidate was chosen instead
    /// ([`TargetChoice::choose_excluding`]).
    pub ogh_coverage: Option<f64>,
    /// With fixed rings, where the baseline's fill validated best: how far the best fill from a margin
    /// moves the lines of the region's fixed outer rings, the baseline's own data ([`tail_of_baseline`]),
    /// and that fill's validation error, in spacings. Where the change exceeds √2 times the error
    /// ([`improves`]), the defect reaches into those rings, and the baseline was not chosen.
    pub tail: Option<(f64, f64)>,
    /// The sources struck out, in the order tried, because the region's lines cannot be compared with
    /// theirs: the share of the nodes with a line of their index in the other ([`lines_compared`]) was
    /// below [`MIN_COVERAGE`]. Where every candidate was, the region is left as it is.
    pub uncomparable: Vec<(Candidate, f64)>,
    /// With a folded input, where neither the result nor the baseline's fill passed on its lines: the
    /// fewest faces either would have left wrong (still folded, or turned against the input), no fewer
    /// than the input has folded, so the region was left as it is (undoing the fold would have cost more
    /// faces than it mends).
    pub unfold_refused: Option<usize>,
    /// With a folded input where the defect reaches the region's fixed outer rings
    /// ([`TargetChoice::baseline_struck_by_tail`]) and the result did not pass on its lines: the fold was
    /// left, since every surface the fixed rings allow carries the defect's tail (a fill from them, and a
    /// result that misses its source); a larger region, or a free border, moves what the fold needs.
    pub fold_needs_larger_region: bool,
    /// The chosen source's claims the region cannot confirm, in spacings: RMS over its nodes in the region
    /// of what a node whose index the region's present lines do not have in the patch adds, at its distance
    /// to that line on the rest of the mesh ([`Beyond`], [`TargetChoice::expected_error`]); `None` where not
    /// measured.
    pub unconfirmed: Option<f64>,
    /// Where the band's validation left the region as it is: the baseline's fill measured on holes like
    /// the region near it ([`probe_baseline`]); where it is followed on that measure, the chosen source is
    /// the baseline's fill and its expected error the worst hole's ([`TargetChoice::expected_error`]).
    pub probes: Option<ProbeCheck>,
}

impl TargetChoice {
    /// What the validation alone found: every candidate's score, the one chosen and its error, over
    /// `band_nodes` band nodes; what the run measures later (the change, the result's distances, the
    /// tail) is not measured yet.
    pub fn validated(
        candidates: Vec<CandidateScore>,
        chosen: Candidate,
        validation_error: f64,
        band_nodes: usize,
    ) -> Self {
        Self {
            candidates,
            chosen,
            validation_error,
            change_coverage: None,
            change: None,
            do_no_harm: false,
            band_nodes,
            result_change: None,
            result_error: None,
            baseline_error: None,
            result_coverage: None,
            baseline_coverage: None,
            fell_back_to_baseline: false,
            ogh_coverage: None,
            tail: None,
            uncomparable: Vec::new(),
            unfold_refused: None,
            fold_needs_larger_region: false,
            unconfirmed: None,
            probes: None,
        }
    }

    /// The chosen source's expected distance from the true lines in the region, in spacings, as the
    /// do-no-harm test and the result guard take it ([`shown_to_improve`]): its validation error and its
    /// unconfirmed claims, their squares added. The band shows how well the source predicts lines the
    /// surface has; lines it draws in the region where the region has no line of their index are, until
    /// the region is shown defective, its error: the test asks whether the present lines are farther from
    /// the source than the source's own error explains, and under that question the present lines' index
    /// set stands.
    ///
    /// Where the baseline's fill was followed on holes like the region ([`TargetChoice::probes`]), the worst
    /// hole's error stands for the validation error: those holes have the region's size, the band's does
    /// not.
    pub fn expected_error(&self) -> f64 {
        let u = self.unconfirmed.unwrap_or(0.0);
        let e = self.followed_probes().and_then(ProbeCheck::worst).unwrap_or(self.validation_error);
        (e * e + u * u).sqrt()
    }

    /// The holes like the region the baseline's fill was followed on, where it was
    /// ([`TargetChoice::probes`]).
    pub fn followed_probes(&self) -> Option<&ProbeCheck> {
        self.probes.as_ref().filter(|p| p.followed)
    }

    /// Whether the surface the run kept was shown to improve the region by its lines' distance to the
    /// source's `d` (the result's, or the baseline's fill where the guard fell back to it), the source's
    /// expected error and its change ([`shown_to_improve`]). `false` where the region was left as it is or
    /// `d` was not measured, and where the surface was kept only because it undoes a fold of the input. The
    /// free border's fallback to fixed rings asks this of the fixed rings' run ([`super::fair`]).
    pub fn surely_improves(&self) -> bool {
        self.surely_improves_with(0.0)
    }

    /// [`TargetChoice::surely_improves`], and the worst case holding with `error` as the source's error
    /// too (`d + 2·error < c`): the free border asks it with the same source's error on the band next to
    /// the region, as the fixed rings' validation measured it ([`super::fair`]). The second error enters
    /// the worst case only; the caps of [`improves`] stay on the source's own validation.
    pub fn surely_improves_with(&self, error: f64) -> bool {
        let distance = if self.fell_back_to_baseline { self.baseline_error } else { self.result_error };
        let (Some(d), Some(c)) = (distance, self.change) else { return false };
        !self.do_no_harm && shown_to_improve(c, self.expected_error(), d) && d + 2.0 * error < c
    }

    /// The validation error of `candidate` in this choice, where it could predict the band.
    pub fn error_of(&self, candidate: Candidate) -> Option<f64> {
        self.candidates.iter().find(|s| s.candidate == candidate).and_then(|s| s.validation_error)
    }

    /// The best-validated line source (OGH curves, field fill) where it validated below the fill that was
    /// chosen but not by the margin [`line_source_beats_fill`] asks: the CLI and the region panel say why
    /// it was not followed.
    pub fn undercut_line_source(&self) -> Option<&CandidateScore> {
        if !matches!(self.chosen, Candidate::Fill { .. }) {
            return None;
        }
        self.candidates
            .iter()
            .filter(|c| !matches!(c.candidate, Candidate::Fill { .. }))
            .filter(|c| c.validation_error.is_some_and(|e| e < self.validation_error))
            .min_by(|a, b| {
                a.validation_error.unwrap_or(f64::INFINITY).total_cmp(&b.validation_error.unwrap_or(f64::INFINITY))
            })
    }

    /// The baseline's fill was struck out because the defect reaches into its data, the region's fixed
    /// outer rings ([`TargetChoice::tail`]): the best fill from a margin moves those rings' lines by more
    /// than √2 times its own error ([`improves`]). A fill of the region from those rings carries the
    /// defect's tail into it, so it is no fallback for a result that missed its source either.
    pub fn baseline_struck_by_tail(&self) -> bool {
        self.tail.is_some_and(|(tail, error)| improves(tail, error, 0.0))
    }

    /// Every candidate was struck out as [`TargetChoice::uncomparable`]: the one still named is the last
    /// struck out, and the region is left as it is (unless folded).
    pub fn nothing_comparable(&self) -> bool {
        self.uncomparable.last().is_some_and(|&(c, _)| c == self.chosen)
    }

    /// The result's lines and the source's could not be compared ([`TargetChoice::result_coverage`] below
    /// [`MIN_COVERAGE`]), so the result was not kept by its distance.
    pub fn result_uncomparable(&self) -> bool {
        self.result_coverage.is_some_and(|c| c < MIN_COVERAGE)
    }

    /// Chooses again among the candidates other than `excluded`, as [`validate`] would have chosen without
    /// them (their scores stay in the report); `false` where no other candidate is left.
    pub fn choose_excluding(&mut self, excluded: &[Candidate]) -> bool {
        let others: Vec<CandidateScore> =
            self.candidates.iter().filter(|s| !excluded.contains(&s.candidate)).cloned().collect();
        match pick(&others) {
            Some((error, chosen)) => {
                self.chosen = chosen;
                self.validation_error = error;
                true
            }
            None => false,
        }
    }
}

/// Whether a result whose lines lie `distance` from the chosen source's lines is expected to be closer to
/// the true lines than the region as it is, given how far the source's lines lie from the present ones
/// (`change`) and the source's validation error (`validation_error`, its expected distance from the true
/// lines). The three deviations are taken as independent, so their squares add: the present lines are
/// expected `√(change² − error²)` from the truth, the result `√(distance² + error²)`. So a source is
/// worth following only where its change exceeds √2 times its error, and a result is kept only where
/// `distance² + 2·error² < change²`: no threshold to calibrate, only the run's own measurements. A source
/// whose error reaches [`MAX_SOURCE_ERROR`] shows nothing, however large the change, and for the same
/// reason neither does a result whose lines lie a spacing or more from the source's: it no longer follows
/// the source's lines but runs where their neighbours do (on a fresh draw's bunny-large, a result 1.41
/// spacings from its source passed against a change of 1.97 and ended at 7.5 of the input).
///
/// This is the expected case, and the tests of the data a source rests on use it (the tail,
/// [`TargetChoice::baseline_struck_by_tail`]); whether a source is followed and a result kept asks for the
/// worst case, [`shown_to_improve`].
pub fn improves(change: f64, validation_error: f64, distance: f64) -> bool {
    validation_error < MAX_SOURCE_ERROR
        && distance < MAX_SOURCE_ERROR
        && distance * distance + 2.0 * validation_error * validation_error < change * change
}

/// Whether a result whose lines lie `distance` from the chosen source's lines is shown to be closer to the
/// true lines than the region as it is even in the worst case, given the source's `change` (how far its
/// lines lie from the present ones) and its `validation_error` (its distance from the true lines): by the
/// triangle inequality the result lies within `distance + error` of the true lines and the present lines
/// at least `change − error` from them, so `distance + 2·error < change` (which implies [`improves`]; its
/// caps hold too). A source is followed only where its change exceeds twice its error (`distance` 0):
/// short of that no result can pass. Why the worst case and not the expected one: the independence that
/// lets [`improves`] add squares fails where the region's lines respond to the source differently from the
/// band's, and there the results the sum of squares let through ended far above the input (2.8 times on a
/// CAD part's shallow dent, 254 times on a thin blade; BENCHMARKS.md, Real meshes, Session 25).
pub fn shown_to_improve(change: f64, validation_error: f64, distance: f64) -> bool {
    improves(change, validation_error, distance) && distance + 2.0 * validation_error < change
}

/// The validation error (spacings) from which a source cannot show that it improves a region: one
/// spacing, the period of the lines. A source that misplaces the band's lines by a spacing or more draws
/// each line where its neighbour runs, so its lines cannot be told from the true ones shifted by an index,
/// and distances measured across lines that far apart no longer add as independent deviations. Not set on
/// any case: it is the lines' own scale. On a fresh draw of the real cases (`make_real_cases.py --fresh
/// 1000`) the only sources followed with errors above it (9.2 and 2.4 spacings, near-grazing lines on the
/// helmet) ended at 17.9 and 3.6 of the input (BENCHMARKS.md, Real meshes, Session 19).
pub const MAX_SOURCE_ERROR: f64 = 1.0;

/// The candidate with the smallest validation error, except that a line source (the OGH curves or the
/// field fill) is taken over the best fill of the surface only where it validates better by the margin
/// [`improves`] asks of any source against the present lines: `2·e_line² < e_fill²`
/// ([`line_source_beats_fill`]).
pub(super) fn pick(scores: &[CandidateScore]) -> Option<(f64, Candidate)> {
    let validated = |fill: bool| {
        scores
            .iter()
            .filter(move |s| matches!(s.candidate, Candidate::Fill { .. }) == fill)
            .filter_map(|s| s.validation_error.map(|e| (e, s.candidate)))
            .min_by(|a, b| a.0.total_cmp(&b.0))
    };
    match (validated(true), validated(false)) {
        (Some(fill), Some(line)) if line_source_beats_fill(line.0, fill.0) => Some(line),
        (Some(fill), _) => Some(fill),
        (None, line) => line,
    }
}

/// Whether a line source (OGH curves, field fill) validated at `line_error` shows that it predicts the
/// surroundings better than the best fill of the surface, validated at `fill_error` (spacings): by the
/// margin the expected case asks of a source against the present lines ([`improves`]: the squares
/// differ by the smaller one's again; the do-no-harm test itself asks for the worst case). Why: a fill is
/// a whole surface, one consistent set of lines inside the region, and its own fill is what the result
/// guard measures beside the result; the OGH curves and the field are lines alone, which the highlight
/// iterations must then realize. Where every fill's band error sits on a common floor that the region does
/// not share (each fill's own error next to the data it rests on), a line source can undercut it and still
/// end far from the truth: on the generated e2 the OGH curves validated at 0.014 against the fills' 0.020,
/// and ended at 0.072 of the input where every fill scores 0.002–0.011 (BENCHMARKS.md, Real meshes,
/// Session 24).
pub fn line_source_beats_fill(line_error: f64, fill_error: f64) -> bool {
    2.0 * line_error * line_error < fill_error * fill_error
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The deviations' squares add: a source is worth following only where its change exceeds √2 times
    /// its error, and a result only where its distance from the source leaves room for the error twice.
    #[test]
    fn improves_follows_the_sum_of_squares() {
        assert!(improves(0.75, 0.5, 0.0));
        assert!(!improves(0.7, 0.5, 0.0));
        assert!(improves(1.0, 0.5, 0.7));
        assert!(!improves(1.0, 0.5, 0.75));
        // A source that misplaces the lines by a spacing or more shows nothing.
        assert!(!improves(100.0, MAX_SOURCE_ERROR, 0.0));
        assert!(improves(100.0, 0.99 * MAX_SOURCE_ERROR, 0.0));
        // No error: any result closer to the source than the present lines improves.
        assert!(improves(1.0, 0.0, 0.99));
        assert!(!improves(1.0, 0.0, 1.0));
        // Nor does a result a spacing or more from the source, however large the change.
        assert!(improves(100.0, 0.1, 0.99 * MAX_SOURCE_ERROR));
        assert!(!improves(100.0, 0.1, MAX_SOURCE_ERROR));
    }

    /// The free border's second opinion (the same source's error on the band next to the region) enters
    /// the worst case only: the fresh-10000 fandisk's free border (its own band 0.176, the nearer 0.402,
    /// change 0.436) is refused, and a nearer error of a spacing or more does not refuse what the worst case
    /// still shows (wigley-side of the tune half: 0.102 and 1.757, change 6.495, result 0.029 from its
    /// lines).
    #[test]
    fn a_second_error_enters_the_worst_case_only() {
        let fill = Candidate::Fill { margin: 0, anisotropic: false };
        let choice = |e: f64, c: f64, d: f64| {
            let score = CandidateScore { candidate: fill, name: fill.name(), validation_error: Some(e), samples: 100 };
            let validated = TargetChoice::validated(vec![score], fill, e, 100);
            TargetChoice { change: Some(c), result_error: Some(d), result_coverage: Some(1.0), ..validated }
        };
        let fandisk = choice(0.176, 0.436, 0.0);
        assert!(fandisk.surely_improves() && !fandisk.surely_improves_with(0.402));
        assert_eq!(fandisk.error_of(fill), Some(0.176));
        assert_eq!(fandisk.error_of(Candidate::Ogh), None);
        let wigley = choice(0.102, 6.495, 0.029);
        assert!(wigley.surely_improves_with(1.757));
        // A smaller second error changes nothing.
        assert!(wigley.surely_improves_with(0.01));
        let refused = TargetChoice { do_no_harm: true, ..choice(0.1, 1.0, 0.0) };
        assert!(!refused.surely_improves_with(0.0));
    }

    /// The worst case: a source is followed only where its change exceeds twice its error, and a result
    /// kept only where its distance from the source plus twice the error stays below the change, which
    /// the sum of squares lets through short of that (the real anchor-crease case of session 24: d 0.205,
    /// e 0.058, c 0.225, 2.8 times the input's deviation).
    #[test]
    fn shown_to_improve_asks_for_the_worst_case() {
        assert!(shown_to_improve(1.01, 0.5, 0.0));
        assert!(!shown_to_improve(1.0, 0.5, 0.0));
        assert!(improves(0.9, 0.5, 0.0) && !shown_to_improve(0.9, 0.5, 0.0));
        assert!(improves(0.225, 0.058, 0.205) && !shown_to_improve(0.225, 0.058, 0.205));
        assert!(shown_to_improve(1.0, 0.2, 0.59));
        assert!(!shown_to_improve(1.0, 0.2, 0.6));
        // The caps of the sum of squares hold too.
        assert!(!shown_to_improve(100.0, MAX_SOURCE_ERROR, 0.0));
        assert!(!shown_to_improve(100.0, 0.1, MAX_SOURCE_ERROR));
        // Wherever the worst case holds, so does the expected one.
        for c in [0.1, 0.5, 1.0, 3.0] {
            for e in [0.0, 0.01, 0.1, 0.4] {
                for d in [0.0, 0.05, 0.2, 0.9] {
                    assert!(!shown_to_improve(c, e, d) || improves(c, e, d), "{c} {e} {d}");
                }
            }
        }
    }
}
