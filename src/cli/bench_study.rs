//! Two companions of `sheen bench quality` for judging the fairing against ground truth by hand:
//! `sheen bench score` scores a mesh faired by any tool as the table scores Sheen's own results, and
//! `--study-candidates` asks whether the target choice's validation ranks the candidate fills as the truth
//! does (issue 13: the band of known rings around the region is the only data a run has to choose by).

use std::sync::atomic::AtomicBool;

use glam::DVec3;

use super::bench::{case_from_dir, deviation, ScoreArgs};
use super::{load_mesh, CliError};
use crate::core::fairing::anisotropy::Anisotropy;
use crate::core::fairing::choice::Candidate;
use crate::core::fairing::fill_memo::FillMemo;
use crate::core::fairing::line_change::{source_change, surface_lines};
use crate::core::fairing::line_distance::MeshLines;
use crate::core::fairing::patch::{Patch, PATCH_RINGS};
use crate::core::fairing::predict::{band_anisotropy, predicted_positions};
use crate::core::fairing::region::{distance_to_outside, movable_off_features};
use crate::core::fairing::validation::{HIDDEN_RINGS, KEPT_RINGS};
use crate::core::fairing::{fair, prepare, FairingError, FairingParams, Region};
use crate::core::highlight::HighlightModel;
use crate::core::mesh::surface::Surface;
use crate::core::mesh::Mesh;
use crate::core::testing::quality_cases::QualityCase;

/// Scores one faired mesh against its case: prints the defective and faired RMS deviations inside the
/// region (spacings) and their ratio, the figure the quality table reports.
pub fn score(args: &ScoreArgs) -> Result<(), CliError> {
    let case = case_from_dir(&args.case_dir)?;
    let faired = load_mesh(&args.faired, None)?.mesh;
    if faired.vertex_count() != case.dented.vertex_count() || faired.triangles() != case.dented.triangles() {
        return Err(CliError(format!(
            "{}: not the case's mesh: {} vertices and {} triangles against the dented mesh's {} and {}",
            args.faired.display(),
            faired.vertex_count(),
            faired.triangles().len(),
            case.dented.vertex_count(),
            case.dented.triangles().len()
        )));
    }
    let clean = Surface::new(case.clean.clone());
    let scored = |mesh: &Mesh| deviation(&Surface::new(mesh.clone()), &clean, &case.region, &case.lights, None);
    let defective = scored(&case.dented)?;
    let result = scored(&faired)?;
    let ratio = if defective.rms > 0.0 { result.rms / defective.rms } else { 0.0 };
    println!(
        "{}: defective {:.4}, faired {:.4} spacings RMS ({} nodes): ratio {ratio:.4}",
        case.name, defective.rms, result.rms, result.count
    );
    Ok(())
}

/// The dented surface with the vertices of `inside` moved to `local` (positions of `patch`'s vertices).
fn with_positions(dented: &Surface, patch: &Patch, local: &[DVec3], inside: &Region) -> Result<Surface, CliError> {
    let mut full = dented.mesh().positions().to_vec();
    for (l, &g) in patch.global_of_local.iter().enumerate() {
        if inside.contains(g) {
            full[g as usize] = local[l];
        }
    }
    let mut s = dented.clone();
    s.set_positions(full).map_err(|e| CliError(e.to_string()))?;
    Ok(s)
}

/// Prints, for one case, every candidate's validation error (spacings, on the hidden band) and, for the
/// fills, how far their own prediction lies from the ground truth: filling the region itself (the
/// deviation inside it, and its ratio to the input's), and filling the validation's hole (the region and
/// the band, the kept rings as data), inside the region and on the band. The validation is sound where
/// it ranks the candidates as the truth does. Beside each fill's truth, the change it would make to the
/// region's lines as the run measures it ([`source_change`]) and as the score would (the input scored
/// against the fill as if the fill were the truth), and its unconfirmed claims: whether the do-no-harm
/// test (the change against twice the fill's expected error, `choice::shown_to_improve`) holds.
pub fn study_candidates(case: &QualityCase, params: &FairingParams) -> Result<(), CliError> {
    let dented = Surface::new(case.dented.clone());
    let clean = Surface::new(case.clean.clone());
    let cancel = AtomicBool::new(false);
    let err = |e: FairingError| CliError(e.to_string());
    let out = fair(&dented, &case.region, &case.lights, params, &mut |_| {}, &cancel).map_err(err)?;
    let Some(choice) = out.report.target_choice else {
        println!("{}: no validation", case.name);
        return Ok(());
    };
    let prepared = prepare(&dented, &case.region, &case.lights, params.border).map_err(err)?;
    let score = |s: &Surface, inside: &Region| deviation(s, &clean, inside, &case.lights, None);
    let input = score(&dented, &case.region)?;
    let topology = dented.topology();
    let depth = distance_to_outside(&prepared.patch.region, prepared.patch.surface.topology());
    let anisotropy =
        band_anisotropy(&prepared.patch, depth.iter().copied().filter(|&d| d != u32::MAX).max().unwrap_or(0));
    // The validation's hole and its band, as `validation::validate` makes them.
    let (mut held, mut band) = (prepared.region.clone(), prepared.region.clone());
    for k in 0..HIDDEN_RINGS + KEPT_RINGS {
        held.grow(topology);
        if k < HIDDEN_RINGS {
            band.grow(topology);
        }
    }
    band.combine(&prepared.region, false);
    let sharp = crate::core::features::design_creases_of(&dented, &held);
    let movable = movable_off_features(&held, topology, &sharp).map_err(|e| CliError(e.to_string()))?;
    let vpatch =
        Patch::new(dented.mesh(), topology, &held, &movable, PATCH_RINGS).map_err(|e| CliError(e.to_string()))?;
    println!(
        "{} ({}): input {:.4}; chosen {}, change {}",
        case.name,
        case.split,
        input.rms,
        choice.chosen.name(),
        choice.change.map_or("—".into(), |c| format!("{c:.4}"))
    );
    let opt = |x: Option<f64>| x.map_or("—".to_string(), |e| format!("{e:.4}"));
    let present: Vec<HighlightModel> =
        case.lights.iter().map(|l| prepared.patch.surface.highlight_lines(l).unwrap_or_default()).collect();
    let mesh_lines: Vec<Option<MeshLines>> = case.lights.iter().map(|l| Some(MeshLines::lazy(&dented, l))).collect();
    for c in &choice.candidates {
        let Candidate::Fill { margin, anisotropic } = c.candidate else {
            println!("  {:34} validation {:>8}", c.name, opt(c.validation_error));
            continue;
        };
        let a = if anisotropic { anisotropy } else { Anisotropy::ISOTROPIC };
        let fill =
            predicted_positions(&dented, &prepared.region, &prepared.patch, margin, a, &FillMemo::default(), &cancel)
                .map_err(err)?;
        let truth = match fill {
            Some(local) => {
                let filled = with_positions(&dented, &prepared.patch, &local, &prepared.region)?;
                let d = score(&filled, &case.region)?;
                // The input scored against the fill as if the fill were the truth: the change as the score
                // would measure it.
                let scored_change = deviation(&dented, &filled, &case.region, &case.lights, None)?.rms;
                let lines = surface_lines(&prepared.patch, &local, &case.lights, |_| true);
                let change = source_change(
                    &prepared.patch,
                    &present,
                    &lines,
                    &case.lights,
                    &mesh_lines,
                    dented.mesh().triangles(),
                );
                format!(
                    "{:.4} (ratio {:.3}) change {} scored {scored_change:.4} unconfirmed {}",
                    d.rms,
                    d.rms / input.rms.max(f64::MIN_POSITIVE),
                    opt(change.change),
                    opt(change.unconfirmed)
                )
            }
            None => "—".into(),
        };
        let held_truth = match predicted_positions(&dented, &held, &vpatch, margin, a, &FillMemo::default(), &cancel)
            .map_err(err)?
        {
            Some(local) => {
                let s = with_positions(&dented, &vpatch, &local, &held)?;
                format!("region {:.4}, band {:.4}", score(&s, &case.region)?.rms, score(&s, &band)?.rms)
            }
            None => "—".into(),
        };
        println!(
            "  {:34} validation {:>8}   truth {truth}   validation's hole: {held_truth}",
            c.name,
            opt(c.validation_error)
        );
    }
    Ok(())
}
