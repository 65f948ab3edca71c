//! The fairing's guarantees on real tessellated and scanned meshes (issue 13), not only on generated ones:
//! with the defaults and with a free border, nothing outside the region moves (bit for bit), the region's
//! lines end no farther from the clean mesh's than the defect left them ("never above 1.0 of the input"),
//! and no face folds that the defect had not folded.
//!
//! The meshes are those `scripts/fetch_real_meshes.sh` takes out of Debian packages (libcgal-demo,
//! openfoam-examples, gmsh-doc), read from `$SHEEN_REAL_MESHES` or else `target/realmeshes`; `.ci/run`
//! fetches them. Where they are absent (a machine without the packages' archive) the tests say so and pass: they cannot
//! be generated here. The dents are made here, from the clean mesh: a smooth bump along the vertex normals
//! over a ring-distance ball around a site, under a light array above it, its plane tilted off the normal.

use std::path::PathBuf;
use std::sync::atomic::AtomicBool;

use sheen::core::fairing::choice::{improves, shown_to_improve, Candidate, TargetChoice};
use sheen::core::fairing::quality::line_deviation;
use sheen::core::fairing::region::rings_from;
use sheen::core::fairing::{fair, Border, FairingParams, Region};
use sheen::core::highlight::NodeSite;
use sheen::core::io::{load, LoadOptions};
use sheen::core::mesh::normals::triangle_cross;
use sheen::core::{LightArray, Mesh, Surface, Topology};

/// Where the fetched meshes are, if they are there.
fn mesh_dir() -> Option<PathBuf> {
    let dir = std::env::var_os("SHEEN_REAL_MESHES")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("target/realmeshes"));
    if dir.join("fandisk.off").is_file() {
        Some(dir)
    } else {
        eprintln!("real_meshes: no meshes in {} (scripts/fetch_real_meshes.sh writes them): skipped", dir.display());
        None
    }
}

/// A dented case made from a real mesh.
struct Case {
    clean: Mesh,
    dented: Mesh,
    region: Region,
    light: LightArray,
}

/// The mesh `name` with a bump of `amplitude` mean edge lengths pushed along the normals (positive: out of
/// the surface) over the vertices within `rings` rings of vertex `site`, profile `(1 − (r/(rings+1))²)³`
/// in ring distance r; the light above the site, its plane tilted 20° off the site's normal, with eight
/// spacings across the region.
fn dented(dir: &std::path::Path, name: &str, site: usize, rings: u32, amplitude: f64) -> Case {
    let clean = load(&dir.join(name), LoadOptions::default()).expect("the mesh loads").into_mesh();
    let surface = Surface::new(clean.clone());
    let topology = surface.topology();
    let normals = surface.normals();
    let p = clean.positions();
    let site = site % p.len();
    let ring = rings_from(topology, vec![site as u32], rings);
    let inside: Vec<u32> = (0..p.len() as u32).filter(|&v| ring[v as usize] != u32::MAX).collect();
    let edges = topology.edges();
    let mean_edge = edges.iter().map(|&[a, b]| p[a as usize].distance(p[b as usize])).sum::<f64>() / edges.len() as f64;
    let mut q = p.to_vec();
    for &v in &inside {
        let t = f64::from(ring[v as usize]) / f64::from(rings + 1);
        q[v as usize] += normals[v as usize] * (amplitude * mean_edge * (1.0 - t * t).powi(3));
    }
    let dented = Mesh::new(q, clean.triangles().to_vec()).expect("mesh");
    let region = Region::from_vertices(p.len(), &inside).expect("region");
    let radius = inside.iter().map(|&v| p[v as usize].distance(p[site])).fold(0.0, f64::max);
    let n = normals[site];
    let side = n.any_orthonormal_vector();
    let tilt = 20f64.to_radians();
    let z = (n * tilt.cos() + side * tilt.sin()).normalize();
    let direction = z.any_orthonormal_vector();
    // 64 sources centred on the site, so that the lines stay within the node budget on the whole mesh.
    let light = LightArray::new(p[site] + n * (10.0 * radius), z, direction, radius / 4.0, Some(64)).expect("light");
    Case { clean, dented, region, light }
}

/// RMS distance, in spacings, of the region's lines on `mesh` from the clean mesh's lines of the same index.
fn deviation(mesh: &Mesh, case: &Case) -> f64 {
    let surface = Surface::new(mesh.clone());
    let clean = Surface::new(case.clean.clone());
    let model = surface.highlight_lines(&case.light).expect("lines");
    let reference = clean.highlight_lines(&case.light).expect("lines");
    let inside = |site: NodeSite, topo: &Topology| case.region.contains_site(site, topo);
    line_deviation(&model, &reference, inside, surface.topology()).rms / case.light.spacing()
}

/// The deviation of the case's mesh with its vertices at `positions`, as a ratio to the dented input's.
fn ratio_to_input(positions: &[glam::DVec3], case: &Case) -> f64 {
    let faired = Mesh::new(positions.to_vec(), case.dented.triangles().to_vec()).expect("mesh");
    deviation(&faired, case) / deviation(&case.dented, case)
}

/// Faces of `mesh` facing against the clean mesh's where the dented input's did not.
fn new_folds(mesh: &Mesh, case: &Case) -> usize {
    let normal = |m: &Mesh, t: &[u32; 3]| {
        let [a, b, c] = t.map(|i| m.positions()[i as usize]);
        triangle_cross(a, b, c)
    };
    case.clean
        .triangles()
        .iter()
        .filter(|t| {
            let truth = normal(&case.clean, t);
            normal(&case.dented, t).dot(truth) >= 0.0 && normal(mesh, t).dot(truth) < 0.0
        })
        .count()
}

/// What one run broke of the three guarantees, if anything: `Err` with why.
type Verdict = Result<(), String>;

/// Fairs `case` with the defaults and with a free border and judges each run by the three guarantees.
/// Panics where the dent does not move the lines or the fairing fails with an error.
fn judge(label: &str, case: &Case) -> Vec<(Border, Verdict)> {
    let before = deviation(&case.dented, case);
    assert!(before > 0.01, "{label}: the dent moves the lines ({before:.4} spacings)");
    let surface = Surface::new(case.dented.clone());
    let mut verdicts = Vec::new();
    for border in [Border::Fixed, Border::Free] {
        let params = FairingParams { border, ..FairingParams::default() };
        let out = fair(&surface, &case.region, &[case.light], &params, &mut |_| {}, &AtomicBool::new(false))
            .unwrap_or_else(|e| panic!("{label} {border:?}: {e}"));
        let faired = Mesh::new(out.positions.clone(), case.dented.triangles().to_vec()).expect("mesh");
        let ratio = deviation(&faired, case) / before;
        let folds = new_folds(&faired, case);
        println!(
            "{label} {border:?}: {:?}, ratio {ratio:.4} of {before:.4} spacings, new folds {folds}, reversed {}, \
             movable {}, validated {}",
            out.report.params.target_source,
            out.report.reversed_faces,
            out.report.movable_vertices,
            out.report.target_choice.is_some()
        );
        let moved = out
            .positions
            .iter()
            .zip(case.dented.positions())
            .enumerate()
            .find(|(v, (q, p))| !case.region.contains(*v as u32) && q != p);
        let verdict = if let Some((v, _)) = moved {
            Err(format!("{label} {border:?}: vertex {v} outside the region moved"))
        } else if ratio > 1.0 + 1e-9 {
            Err(format!("{label} {border:?}: the lines end {ratio:.4} of the input's deviation"))
        } else if folds > 0 {
            Err(format!("{label} {border:?}: {folds} faces folded that the input had not"))
        } else {
            Ok(())
        };
        verdicts.push((border, verdict));
    }
    verdicts
}

/// [`judge`], failing on any broken guarantee.
fn check(label: &str, case: &Case) {
    for (_, verdict) in judge(label, case) {
        if let Err(why) = verdict {
            panic!("{why}");
        }
    }
}

/// A CAD part with sharp creases (fandisk): a shallow bump and a deep one on its faces.
#[test]
fn a_cad_part_with_creases_is_never_made_worse() {
    let Some(dir) = mesh_dir() else { return };
    check("fandisk, shallow", &dented(&dir, "fandisk.off", 1234, 6, 0.15));
    check("fandisk, deep", &dented(&dir, "fandisk.off", 4321, 8, 0.6));
}

/// A smooth, open part: the motorbike rider's helmet.
#[test]
fn a_smooth_open_part_is_never_made_worse() {
    let Some(dir) = mesh_dir() else { return };
    check("helmet", &dented(&dir, "helmet.obj", 2500, 7, 0.4));
}

/// Regression (known failure from session 15 to 19): on the thin turbine blade with slivers, the 4-ring fill
/// validated at 0.137 spacings on the band and would move the region's lines by 0.808; the highlight
/// iterations ended 0.790 from it and the baseline's fill 0.746, which the result guard took as closer to
/// the truth than the input (0.746² + 2·0.137² < 0.808²), where the baseline left the lines 1.153 of the
/// input's deviation from the clean blade's. A worst-case guard (d + 2e < c) was tried then and not kept
/// (docs/experiments.md, session 15; kept in session 25). It passes since session 20, where the validation
/// and the change count every judged node, one whose line the other set lacks in the patch at its distance
/// to the patch's border (`line_distance::add_judged_distances`).
#[test]
fn a_thin_blade_is_never_made_worse() {
    let Some(dir) = mesh_dir() else { return };
    check("blade", &dented(&dir, "blade.off", 3000, 6, 0.3));
}

/// A CAD part with long thin triangles and sharp edges (the anchor): a dent in it.
#[test]
fn a_part_with_long_thin_triangles_is_never_made_worse() {
    let Some(dir) = mesh_dir() else { return };
    check("anchor", &dented(&dir, "anchor.off", 100, 4, 0.3));
}

/// One dent on each other kind of real part: a projectile, a CAD flange, a mechanical part with holes, a
/// thin propeller tip, a container ship's hull (58k vertices), the Wigley hull, and three scans (a blood
/// vessel with cut ends, the bunny, the armadillo). Regression (session 15): with a free border the Wigley
/// site's working region grew onto one of the hull's four non-manifold edges, two rings past the user's
/// region, and the fairing refused it; the border rings now stop short of non-manifold edges.
#[test]
fn real_parts_of_every_kind_are_never_made_worse() {
    let Some(dir) = mesh_dir() else { return };
    for (name, site, rings, amplitude) in [
        ("bullet.stl", 5000, 6, 0.5),
        ("flange.stl", 700, 5, 0.3),
        ("mech-holes-shark.off", 2000, 5, 0.3),
        ("propeller-tip.obj", 6000, 6, 0.3),
        ("dtc-hull.stl", 20000, 6, 0.3),
        ("wigley-hull.stl", 3000, 6, 0.3),
        ("aneurysm.stl", 4000, 6, 0.3),
        ("bunny.off", 9000, 7, 0.3),
        ("armadillo.off", 12000, 6, 0.3),
    ] {
        check(name, &dented(&dir, name, site, rings, amplitude));
    }
}

/// A real-mesh case of `scripts/make_real_cases.py` kept in `tests/regressions/NAME.json`: the region's
/// vertices on the clean mesh and on the dented one, matched by position to the fetched mesh (every other
/// vertex is the clean mesh's), and the light.
fn kept_case(dir: &std::path::Path, name: &str) -> Case {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(format!("tests/regressions/{name}.json"));
    let kept: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(path).expect("the kept case")).expect("json");
    let v3 = |value: &serde_json::Value| {
        let c: Vec<f64> = value.as_array().expect("xyz").iter().map(|c| c.as_f64().expect("number")).collect();
        glam::DVec3::new(c[0], c[1], c[2])
    };
    let points = |key: &str| -> Vec<glam::DVec3> { kept[key].as_array().expect("points").iter().map(v3).collect() };
    let mesh = kept["mesh"].as_str().expect("mesh name");
    let clean = load(&dir.join(mesh), LoadOptions::default()).expect("the mesh loads").into_mesh();
    let by_position: std::collections::HashMap<[u64; 3], u32> = clean
        .positions()
        .iter()
        .enumerate()
        .map(|(v, p)| ([p.x.to_bits(), p.y.to_bits(), p.z.to_bits()], v as u32))
        .collect();
    let region_vertices: Vec<u32> =
        points("region_clean").iter().map(|p| by_position[&[p.x.to_bits(), p.y.to_bits(), p.z.to_bits()]]).collect();
    let mut q = clean.positions().to_vec();
    for (&v, p) in region_vertices.iter().zip(points("region_dented")) {
        q[v as usize] = p;
    }
    let l = &kept["light"];
    let light = LightArray::new(
        v3(&l["origin"]),
        v3(&l["plane_normal"]),
        v3(&l["direction"]),
        l["spacing"].as_f64().expect("spacing"),
        None,
    )
    .expect("light");
    Case {
        dented: Mesh::new(q, clean.triangles().to_vec()).expect("mesh"),
        region: Region::from_vertices(clean.vertex_count(), &region_vertices).expect("region"),
        clean,
        light,
    }
}

/// `case` faired with the default parameters (the kept cases' regression tests look at its report).
fn fair_with_defaults(case: &Case) -> sheen::core::fairing::FairingOutcome {
    let surface = Surface::new(case.dented.clone());
    fair(&surface, &case.region, &[case.light], &FairingParams::default(), &mut |_| {}, &AtomicBool::new(false))
        .expect("fairs")
}

/// `case` faired with the defaults but a free border.
fn fair_with_free_border(case: &Case) -> sheen::core::fairing::FairingOutcome {
    let surface = Surface::new(case.dented.clone());
    let params = FairingParams { border: Border::Free, ..FairingParams::default() };
    fair(&surface, &case.region, &[case.light], &params, &mut |_| {}, &AtomicBool::new(false)).expect("fairs")
}

/// The app's preview of `case` with a free border and the automatic choice: what Fair will do.
#[cfg(feature = "app")]
fn free_border_preview(case: &Case) -> sheen::app::PreviewResult {
    preview(case, Border::Free)
}

/// The app's preview of `case` with `border` and the automatic choice.
#[cfg(feature = "app")]
fn preview(case: &Case, border: Border) -> sheen::app::PreviewResult {
    let job = sheen::app::PreviewJob {
        surface: std::sync::Arc::new(Surface::new(case.dented.clone())),
        region: case.region.clone(),
        lights: vec![case.light],
        target_source: sheen::core::fairing::TargetSource::Auto,
        border,
        origin_world: glam::DVec3::ZERO,
        generation: 1,
    };
    sheen::app::preview_region(job, &AtomicBool::new(false))
}

/// Regression (session 18): on the real flange-face case (`scripts/make_real_cases.py`, tune half) the
/// default followed a 4-ring fill whose lines inside the region ran to indices up to 1,574 where the
/// region's own run from −119 to 99: 4,425 of its 5,996 nodes there had no line of their index among the
/// present ones, so the change by which it was judged skipped them, and the result ended at 4.07 of the
/// input's deviation (CGAL 0.49). Such a source is no longer followed (`TargetChoice::uncomparable`); here
/// the region is left as it is. Since session 20 the validation already counts the fill's band nodes
/// without a known line of their index (at their distance to the patch's border; since session 22 where
/// that line runs on the rest of the mesh), so it no longer
/// validates best: whichever stage stops it, the source followed must have its lines' indices in the
/// region at half its nodes or more.
#[test]
fn a_fill_that_draws_lines_the_region_does_not_have_is_not_followed() {
    let Some(dir) = mesh_dir() else { return };
    let case = kept_case(&dir, "flange-face");
    let out = fair_with_defaults(&case);
    let choice = out.report.target_choice.as_ref().expect("validated");
    let four_ring = Candidate::Fill { margin: 4, anisotropic: false };
    assert!(
        choice.chosen != four_ring || choice.uncomparable.iter().any(|&(c, coverage)| c == four_ring && coverage < 0.5),
        "the 4-ring fill is followed: {:?}, struck out {:?}",
        choice.chosen,
        choice.uncomparable
    );
    assert!(choice.change_coverage.is_none_or(|c| c >= 0.5), "{:?}", choice.change_coverage);
    check("flange-face", &case);
}

/// Regression (sessions 18 and 23): on the real shark-face case (check half) the ripple folds faces and
/// reaches into the region's fixed outer rings: the best fill from a margin moves their lines by 0.67
/// spacings against its error of 0.30, so the baseline's fill, which rests on them, is struck out. The
/// guard first kept the highlight iterations' result for the fold, though its lines could not be compared
/// with the source's (a share of 0.41 with a line of their index in the other): 1.93 of the input's
/// deviation. Session 18 kept the baseline's fill instead, which also undoes the fold: 1.76, the defect's
/// tail carried in from the rings it rests on. Every surface the fixed rings allow carries that tail, so
/// neither is kept for a fold alone: the region is left as it is, folds included, and the report says
/// that a larger region (or a free border) can undo them (`TargetChoice::fold_needs_larger_region`).
#[test]
fn a_fold_the_fixed_rings_cannot_undo_is_left_for_a_larger_region() {
    let Some(dir) = mesh_dir() else { return };
    let case = kept_case(&dir, "shark-face");
    let default = fair_with_defaults(&case);
    assert!(default.report.folded_input_faces > 0, "the input is folded");
    let choice = default.report.target_choice.as_ref().expect("validated");
    assert!(choice.baseline_struck_by_tail(), "tail {:?}", choice.tail);
    assert!(choice.result_coverage.is_some_and(|c| c < 0.5), "{:?}", choice.result_coverage);
    assert!(!choice.fell_back_to_baseline);
    assert!(choice.do_no_harm && choice.fold_needs_larger_region);
    assert_eq!(default.positions, case.dented.positions());
    // A free border frees the rings the fold needs: it is faired, and no worse than the input.
    check("shark-face", &case);
}

/// Regression (session 23): on bunny-large drawn at a new site (`scripts/make_real_cases.py --fresh 6000`,
/// measured before any choice of the session; kept in `tests/regressions/bunny-large-far-result.json`) a
/// 5-ring fill validated at 0.39 spacings and would move the region's lines by 1.97; the highlight
/// iterations ended 1.41 spacings from its lines, which the sum of squares accepted (1.41² + 2·0.39² <
/// 1.97²), and the result scored 7.5 of the input's deviation (the baseline's fill, 1.06 from the source,
/// 1.21). A result a spacing or more from its source's lines runs where their neighbours do: it shows
/// nothing (`choice::improves`), and the region is left as it is.
#[test]
fn a_result_a_spacing_from_its_source_is_not_kept() {
    let Some(dir) = mesh_dir() else { return };
    let case = kept_case(&dir, "bunny-large-far-result");
    let out = fair_with_defaults(&case);
    let choice = out.report.target_choice.as_ref().expect("validated");
    assert!(
        choice.result_error.is_some_and(|d| d >= sheen::core::fairing::choice::MAX_SOURCE_ERROR),
        "{:?}",
        choice.result_error
    );
    assert!(choice.do_no_harm);
    let ratio = ratio_to_input(&out.positions, &case);
    assert!(ratio <= 1.0 + 1e-9, "{ratio}");
}

/// Regression (session 24): on flange-crease drawn at a new site (`scripts/make_real_cases.py --fresh
/// 8000`) the free border's own validation, on a band two rings past the rings it frees, found no source
/// that could be shown to improve the region and left it as it is, while the fixed rings' run, validated on
/// the band next to the region, reached 0.39 of the input's deviation (CGAL's fair 3.9). A free border
/// allows every surface a fixed one does: where its own run leaves the region as it is and the fixed
/// rings' result improves it even in the worst case (`TargetChoice::surely_improves`), that result is
/// written (`FairingReport::free_border_refused`). (First pinned on bunny-back of `--fresh 7000`, whose
/// fixed rings' result passes only the sum of squares.)
#[test]
fn a_free_border_that_validates_nothing_falls_back_to_the_fixed_rings() {
    let Some(dir) = mesh_dir() else { return };
    let case = kept_case(&dir, "flange-crease-free-border-refused");
    let out = fair_with_free_border(&case);
    let refusal = out.report.free_border_refused.as_ref().expect("the free border's own run left the region");
    assert!(refusal.choice.as_ref().is_some_and(|c| c.do_no_harm), "{:?}", refusal.choice);
    assert!(refusal.movable_vertices > out.report.movable_vertices);
    assert!(!out.report.left_as_is());
    assert_eq!(out.report.params.border, Border::Free);
    assert!(out.report.target_choice.as_ref().is_some_and(|c| c.surely_improves()));
    let ratio = ratio_to_input(&out.positions, &case);
    assert!(ratio < 0.5, "{ratio}");
    let fixed = fair_with_defaults(&case);
    assert_eq!(fixed.positions, out.positions, "the fixed rings' own result");
    // The app's preview shows what Fair will do: the fixed rings' targets and movable vertices.
    #[cfg(feature = "app")]
    {
        let preview = free_border_preview(&case);
        assert!(preview.fixed_border_fallback);
        assert_eq!(preview.movable.as_ref().map(|m| m.len()).ok(), Some(out.report.movable_vertices));
        assert!(preview.choice.is_some_and(|c| !c.do_no_harm));
    }
    check("flange-crease-free-border-refused", &case);
}

/// Regression (session 24): on anchor-crease drawn at a new site (`scripts/make_real_cases.py --fresh
/// 8000`; a shallow dent, 0.03 spacings) the free border's own run left the region as it is; the fixed
/// rings' run followed the 4-ring fill (validated at 0.058, change 0.225) and kept a result 0.205 from its
/// lines, which the sum of squares passes (0.205² + 2·0.058² < 0.225²) and which scores 2.8 of the input.
/// Taken by the free border's fallback it broke "never above the input" there too. The fallback asked for
/// the worst case (0.205 + 2·0.058 > 0.225) and the free border left the region as it is; since session 25
/// the result guard itself asks for it (`choice::shown_to_improve`), so the default leaves it too.
#[test]
fn a_free_border_does_not_take_a_fixed_rings_result_that_may_not_improve() {
    let Some(dir) = mesh_dir() else { return };
    let case = kept_case(&dir, "anchor-crease-fixed-rings-unsure");
    let out = fair_with_free_border(&case);
    assert!(out.report.free_border_refused.is_none());
    assert!(out.report.left_as_is());
    let ratio = ratio_to_input(&out.positions, &case);
    assert!(ratio <= 1.0 + 1e-9, "{ratio}");
    let fixed = fair_with_defaults(&case);
    assert!(fixed.report.left_as_is());
    let choice = fixed.report.target_choice.as_ref().expect("validated");
    assert!(passes_only_the_expected_case(choice), "{choice:?}");
    assert!(!choice.surely_improves());
    let ratio = ratio_to_input(&fixed.positions, &case);
    assert!(ratio <= 1.0 + 1e-9, "{ratio}");
}

/// Regression (session 25): on blade-face drawn at a new site (`scripts/make_real_cases.py --fresh 8000`)
/// the free border followed the OGH curves (validated at 0.290 spacings on its band, change 0.686) and
/// kept a result 0.349 from their lines, which the sum of squares passes (0.349² + 2·0.290² < 0.686²): it
/// bent the thin blade, and its lines scored 254 times the input's deviation (CGAL's fair 277). The result
/// guard asks for the worst case (0.349 + 2·0.290 > 0.686, `choice::shown_to_improve`): the region is left
/// as it is, with the free border and (by the fallback) with fixed rings.
#[test]
fn a_result_the_worst_case_cannot_show_is_not_kept_on_a_thin_blade() {
    let Some(dir) = mesh_dir() else { return };
    let case = kept_case(&dir, "blade-face-free-border-ogh");
    let out = fair_with_free_border(&case);
    let ratio = ratio_to_input(&out.positions, &case);
    assert!(ratio <= 1.0 + 1e-9, "{ratio}");
    assert!(out.report.left_as_is());
    assert!(out.report.free_border_refused.is_none());
    let choice = out.report.target_choice.as_ref().expect("validated");
    assert_eq!(choice.chosen, Candidate::Ogh, "{choice:?}");
    assert!(passes_only_the_expected_case(choice), "{choice:?}");
    assert_eq!(out.report.reversed_faces, 0);
}

/// Regression (session 26): on the real fandisk-shallow case (`scripts/make_real_cases.py`, tune half) the
/// light grazes the part beside the region, so the lines of the fairing's target patch would need more
/// than the node budget (2.88 million nodes, edges spanning thousands of levels next to the silhouette):
/// the run left the region as it is ("lines unavailable"), 1.0 of the input where CGAL's fair, scored by
/// `hleval.py`, reaches 0.0. The run now draws every line with the least fallback cut-off that fits
/// (`fairing::GRAZING_FALLBACK_DEGREES`, here 1°), says so, and fairs the dent; scored here with the
/// same cut-off (the whole mesh's lines need it too), hleval.py gives 0.085 without one.
#[test]
fn lines_grazing_the_part_are_drawn_with_the_least_cut_off_that_fits() {
    let Some(dir) = mesh_dir() else { return };
    let case = kept_case(&dir, "fandisk-shallow-grazing");
    let plain = Surface::new(case.dented.clone()).highlight_lines(&case.light);
    assert!(
        matches!(plain, Err(sheen::core::highlight::HighlightError::TooManyNodes { .. })),
        "the case's lines must exceed the node budget without a cut-off"
    );
    // What `sheen inspect` draws without --grazing: the same least cut-off.
    let (model, drawn) = Surface::new(case.dented.clone())
        .highlight_lines_within_budget(&case.light, &sheen::core::fairing::GRAZING_FALLBACK_DEGREES)
        .expect("drawn with a cut-off");
    assert!((drawn.grazing_degrees() - 1.0).abs() < 1e-9 && !model.polylines.is_empty());
    for out in [fair_with_defaults(&case), fair_with_free_border(&case)] {
        let report = &out.report;
        assert_eq!(report.grazing_cut_off, Some(1.0), "{report:?}");
        assert!(report.lines_unavailable.is_none() && !report.left_as_is(), "{report:?}");
        let cut = Case {
            light: case.light.with_grazing(1.0).expect("cut-off"),
            ..kept_case(&dir, "fandisk-shallow-grazing")
        };
        let ratio = ratio_to_input(&out.positions, &cut);
        assert!(ratio < 0.5, "{ratio}");
        assert_eq!(report.reversed_faces, 0);
        // The app's preview draws the region's lines as Fair does (session 29: it had prepared them without
        // the cut-off, and showed the node budget's error where Fair fairs): the same cut-off, the same
        // choice, the same movable vertices.
        #[cfg(feature = "app")]
        {
            let shown = preview(&case, report.params.border);
            assert_eq!(shown.error, None);
            assert_eq!(shown.grazing_cut_off, Some(1.0));
            assert!(!shown.unvalidated);
            assert_eq!(shown.target_source, Some(report.params.target_source));
            let (shown_choice, choice) =
                (shown.choice.expect("validated"), report.target_choice.as_ref().expect("validated"));
            assert_eq!(shown_choice.chosen, choice.chosen);
            assert_eq!(shown_choice.validation_error, choice.validation_error);
            assert_eq!(shown.movable.expect("movable").len(), report.movable_vertices);
        }
    }
}

/// Regression (session 27): on fandisk-shallow drawn at a new site (`scripts/make_real_cases.py --fresh
/// 10000`, unseen by every rule; a shallow dent, the input 0.060 spacings from the truth) the free border's
/// baseline fill validated at 0.176 spacings on its band, past the rings the free border moves, against a
/// change of 0.436: it passed the worst case and ended at 8.7 times the input's deviation (CGAL's fair the
/// same). The same fill predicts the band next to the region, the fixed rings' band, to 0.402; with the
/// larger error its result cannot be shown to improve the region (`TargetChoice::surely_improves_with`,
/// whose unit test keeps these figures), and from session 27 to 32 that refused it. Since session 33 the
/// free border's own band is counted without crossing the design crease beside the region: the nodes on
/// the thin strip past the crease, which every fill predicted almost exactly (it is held between the
/// crease and the kept rings), no longer dilute the error, the baseline's fill validates at 1.43 against
/// the same change, and the free border's own run leaves the region as it is. Either way the region is
/// left as it is.
#[test]
fn free_border_result_must_hold_on_the_band_next_to_the_region() {
    let Some(dir) = mesh_dir() else { return };
    let case = kept_case(&dir, "fandisk-shallow-free-border-near-band");
    let out = fair_with_free_border(&case);
    assert!(out.report.left_as_is(), "{:?}", out.report.target_choice);
    assert_eq!(out.report.params.border, Border::Free);
    match out.report.free_border_refused.as_ref() {
        // Refused by the nearer band: the free border's result was kept by its worst case alone.
        Some(refusal) => {
            let free = refusal.choice.as_ref().expect("the free border validated a source");
            let next = refusal.next_band_error.expect("refused by the nearer band");
            assert!(!free.surely_improves_with(next), "{next} {free:?}");
        }
        // Left as it is by its own band.
        None => {
            let choice = out.report.target_choice.as_ref().expect("validated");
            assert!(choice.do_no_harm, "{choice:?}");
            assert!(choice.validation_error > 0.402, "the band off the crease: {choice:?}");
        }
    }
    let ratio = ratio_to_input(&out.positions, &case);
    assert!(ratio <= 1.0 + 1e-9, "{ratio}");
    // The app's preview says so before Fair: a choice that leaves the region as it is.
    #[cfg(feature = "app")]
    {
        let preview = free_border_preview(&case);
        assert!(!preview.fixed_border_fallback);
        assert!(preview.choice.is_some_and(|c| c.do_no_harm));
    }
    check("fandisk-shallow-free-border-near-band", &case);
}

/// Whether the run's result passes the sum of squares ([`improves`]) but not the worst case
/// ([`shown_to_improve`]): the results the guard kept until session 25 and leaves now.
fn passes_only_the_expected_case(choice: &TargetChoice) -> bool {
    let (Some(change), Some(distance)) = (choice.change, choice.result_error) else { return false };
    let error = choice.expected_error();
    improves(change, error, distance) && !shown_to_improve(change, error, distance)
}

/// Regression (session 19): on blade-scratch drawn at a new site (`scripts/make_real_cases.py --fresh
/// 1000`, no choice calibrated on it) the scratch folds two faces of the thin blade, so the guard kept the
/// closer of result and baseline although neither came close enough to the source (validated at 3.05
/// spacings, change 2.17): the baseline's fill turned 66 faces against the input, 58 of them folds against
/// the clean blade, and ended at 2.5 of the input's deviation (free border: 116 faces, 2.9). A candidate
/// kept for the fold alone must now leave fewer faces folded or turned than the input has folded
/// (`TargetChoice::unfold_refused`); here neither does, and the region is left as it is.
#[test]
fn undoing_two_folded_faces_does_not_turn_a_thin_part_inside_out() {
    let Some(dir) = mesh_dir() else { return };
    let case = kept_case(&dir, "blade-scratch-fold");
    let out = fair_with_defaults(&case);
    assert!(out.report.folded_input_faces > 0, "the input is folded");
    let choice = out.report.target_choice.as_ref().expect("validated");
    assert!(
        choice.unfold_refused.is_some_and(|wrong| wrong >= out.report.folded_input_faces),
        "{:?}",
        choice.unfold_refused
    );
    assert_eq!(out.report.reversed_faces, 0);
    check("blade-scratch-fold", &case);
}

/// Regression (session 19): on helmet-cap drawn at a new site (`scripts/make_real_cases.py --fresh 1000`)
/// the lines lie so densely over the cap that every candidate misplaced the band's lines by 9 to 31
/// spacings; the OGH curves (9.2) moved the region's lines by 18.7, which the sum of squares took for a
/// defect it could tell, and the baseline's fill kept by the guard ended at 17.9 of the input's deviation.
/// A source whose validation error reaches a spacing (`choice::MAX_SOURCE_ERROR`) is not followed.
#[test]
fn a_source_that_misplaces_the_lines_by_a_spacing_is_not_followed() {
    let Some(dir) = mesh_dir() else { return };
    let case = kept_case(&dir, "helmet-cap-grazing");
    let out = fair_with_defaults(&case);
    let choice = out.report.target_choice.as_ref().expect("validated");
    assert!(choice.validation_error >= sheen::core::fairing::choice::MAX_SOURCE_ERROR, "{}", choice.validation_error);
    assert!(choice.do_no_harm);
    check("helmet-cap-grazing", &case);
}

/// Regression (session 21): on propeller-shallow drawn at a new site (`scripts/make_real_cases.py --fresh
/// 4000`) a shallow dent moves the thin tip's lines by 0.09 spacings. The baseline's fill validated at 0.21
/// on the band and measured a change of 0.41, past √2 times its error, and was followed: 13.2 times the
/// input's deviation. Two measures missed it. The patch's own lines next to its border, where the cut
/// stars turn the normals, gave many of the fill's nodes a piece of their line that the full mesh does
/// not draw (`LinesByIndex::on_patch` leaves those pieces out); and the nodes of lines that the fill draws
/// where the region has no line of their index were left out of every measure. They are now the
/// source's unconfirmed claims (`TargetChoice::unconfirmed`), part of its expected error: 0.26 here, so
/// that the change no longer shows a defect and the region is left as it is.
#[test]
fn a_fill_that_draws_lines_the_region_lacks_leaves_a_shallow_dent_as_it_is() {
    let Some(dir) = mesh_dir() else { return };
    let case = kept_case(&dir, "propeller-shallow-lines");
    let out = fair_with_defaults(&case);
    let choice = out.report.target_choice.as_ref().expect("validated");
    assert!(choice.unconfirmed.is_some_and(|u| u > 0.1), "{:?}", choice.unconfirmed);
    assert!(choice.do_no_harm, "change {:?}, expected error {}", choice.change, choice.expected_error());
    let ratio = ratio_to_input(&out.positions, &case);
    assert!(ratio <= 1.0 + 1e-9, "{ratio}");
    check("propeller-shallow-lines", &case);
}

/// Regression (session 22): on flange-crease drawn at a new site (`scripts/make_real_cases.py --fresh
/// 5000`, made before any choice; kept in `tests/regressions/flange-crease-beyond.json`) a Gaussian dent
/// of 0.3 spacings lies beside the flange's crease. The 4-ring fill draws lines in the validation band
/// whose indices the known lines there have only beyond the validation patch; counted at the patch's
/// border it validated at 0.40, the default followed it, and the result ended at 6.43 of the input's
/// deviation. Found where they run on the rest of the mesh, those nodes put it at 1.96: the baseline's fill
/// validated best, its change did not pass √2 times its error, and the region was left as it is. Since
/// session 33 the band stops at the crease: those nodes lay past it, the baseline's fill and the 4-ring
/// fill validate at 0.30 and 0.31, the tail test strikes the baseline, and the 4-ring fill's change (0.79)
/// does not pass the worst case against its error: the region is still left as it is.
#[test]
fn a_band_node_without_its_line_in_the_patch_is_measured_where_that_line_runs() {
    let Some(dir) = mesh_dir() else { return };
    let case = kept_case(&dir, "flange-crease-beyond");
    let out = fair_with_defaults(&case);
    let choice = out.report.target_choice.as_ref().expect("validated");
    let four_ring = Candidate::Fill { margin: 4, anisotropic: false };
    // The 4-ring fill is never followed here: not chosen, or chosen and shown not to improve the region.
    assert!(choice.chosen != four_ring || choice.do_no_harm, "{choice:?}");
    assert!(out.report.left_as_is(), "{choice:?}");
    let ratio = ratio_to_input(&out.positions, &case);
    assert!(ratio <= 1.0 + 1e-9, "{ratio}");
    check("flange-crease-beyond", &case);
}

/// Regression (session 20): on shark-face drawn at a new site (`scripts/make_real_cases.py --fresh 3000`,
/// no choice calibrated on it) a deep ripple moves the lines by 3 spacings as scored, most of it in closed
/// loops and extra lines whose indices the fair surface has only outside the region. The change a source
/// makes left those present nodes out (no line of their index in the source): it measured 0.52 against the
/// baseline fill's validation error of 0.40, and the region was left as it is, where the baseline ends at
/// 0.05 of the input's deviation (CGAL 0.09). Every present node now counts, one without its line at its
/// distance to the patch's border (`line_change::source_change`; since session 22 where that line runs on the
/// rest of the mesh): the change was 1.6 in session 20, and the region is faired.
#[test]
fn a_deep_ripple_whose_loops_the_source_removes_is_faired() {
    let Some(dir) = mesh_dir() else { return };
    let case = kept_case(&dir, "shark-face-ripple");
    let out = fair_with_defaults(&case);
    let choice = out.report.target_choice.as_ref().expect("validated");
    assert!(!choice.do_no_harm, "change {:?}, error {}", choice.change, choice.validation_error);
    let ratio = ratio_to_input(&out.positions, &case);
    assert!(ratio < 0.2, "{ratio}");
    check("shark-face-ripple", &case);
}

/// Regression (session 30): on a fresh draw's shark-hole case (`make_real_cases.py --fresh 13000`, a
/// tune-half kind; kept in `tests/regressions/shark-hole-probes.json`) the band's validation left a small
/// region (23 movable vertices) as it is: hiding the region with two rings more, it charged the baseline's
/// fill with 0.38 spacings of error against a change of 0.23, while the fill improves the region to 0.36
/// of the input (CGAL 0.43). Seven holes of the region's own depth cut out around it measure the fill's
/// error at 0.025 spacings at worst, under half its change: the baseline's fill is followed on them
/// (`TargetChoice::probes`), with either border, and the preview shows the same.
#[test]
fn a_region_the_band_misjudges_is_faired_where_holes_like_it_vouch_for_the_baseline() {
    let Some(dir) = mesh_dir() else { return };
    let case = kept_case(&dir, "shark-hole-probes");
    let out = fair_with_defaults(&case);
    let choice = out.report.target_choice.as_ref().expect("validated");
    let probes =
        choice.followed_probes().unwrap_or_else(|| panic!("not followed on holes like the region: {choice:?}"));
    assert!(probes.errors.len() >= sheen::core::fairing::probe::MIN_PROBES, "{probes:?}");
    let worst = probes.worst().expect("measured");
    let change = choice.change.expect("the fill's change");
    assert!(2.0 * worst < change, "worst hole {worst}, change {change}");
    assert!(choice.chosen.is_baseline() && !choice.do_no_harm, "{:?}", choice.chosen);
    let ratio = ratio_to_input(&out.positions, &case);
    assert!(ratio < 0.5, "{ratio}");
    // With a free border, Fair falls back to the fixed rings' run where its own leaves the region.
    let free = fair_with_free_border(&case);
    let free_ratio = ratio_to_input(&free.positions, &case);
    assert!(free_ratio < 0.5, "{free_ratio}");
    #[cfg(feature = "app")]
    {
        let p = preview(&case, Border::Fixed);
        let shown = p.choice.as_ref().expect("the preview's choice");
        assert!(shown.followed_probes().is_some() && !shown.do_no_harm, "{:?}", shown.probes);
    }
    check("shark-hole-probes", &case);
}

/// Regression (session 34): on fresh 19000's bullet-scratch (kept in
/// `tests/regressions/bullet-scratch-grazing-band.json`) the validation band crosses grazing bunches,
/// edges carrying more than 10,000 lines, whose nodes no measure counts
/// (`line_distance::MAX_MEASURED_NODES_PER_EDGE`). The band's total counted them all the same, so no
/// candidate reached half of it, and the region was left as it is, unvalidated, although the scratch had
/// folded a face. The total now counts what the measures count: the baseline's fill validates, and the
/// fold is undone.
#[test]
fn a_grazing_bunch_in_the_band_does_not_leave_the_region_unvalidated() {
    let Some(dir) = mesh_dir() else { return };
    let case = kept_case(&dir, "bullet-scratch-grazing-band");
    let out = fair_with_defaults(&case);
    assert!(!out.report.unvalidated, "left unvalidated");
    let choice = out.report.target_choice.as_ref().expect("validated");
    let best = choice.candidates.iter().map(|c| c.samples).max().unwrap_or(0);
    assert!(2 * best >= choice.band_nodes, "{} band nodes, {best} at most predicted", choice.band_nodes);
    assert!(choice.validation_error.is_finite() && !choice.do_no_harm, "{choice:?}");
    assert!(out.positions != case.dented.positions(), "left as it is");
    let ratio = ratio_to_input(&out.positions, &case);
    assert!(ratio < 1.0, "{ratio}");
    check("bullet-scratch-grazing-band", &case);
}

/// Regression (session 34): on fresh 20000's blade-face (kept in
/// `tests/regressions/blade-face-fold-nothing-comparable.json`) a deep dent on the thin blade folds six
/// faces, and no candidate's lines can be compared with the region's. A folded input is not left as it is
/// for that alone, but the result guard then kept the baseline's fill without asking what undoing the fold
/// cost: it turned 100 faces against the input and ended at 2.8 of it. A surface kept for a fold alone
/// must leave fewer faces wrong than the input has folded, whichever way it got there.
#[test]
fn a_fold_kept_with_nothing_comparable_must_mend_more_than_it_turns() {
    let Some(dir) = mesh_dir() else { return };
    let case = kept_case(&dir, "blade-face-fold-nothing-comparable");
    let out = fair_with_defaults(&case);
    let choice = out.report.target_choice.as_ref().expect("validated");
    assert!(choice.nothing_comparable(), "{:?}", choice.uncomparable);
    assert!(out.report.folded_input_faces > 0, "the input is folded");
    let wrong = choice.unfold_refused.expect("the fold's price was asked");
    assert!(wrong >= out.report.folded_input_faces && choice.do_no_harm, "{wrong}");
    assert_eq!(out.report.reversed_faces, 0);
    assert!(out.positions == case.dented.positions(), "the region was not left as it is");
    check("blade-face-fold-nothing-comparable", &case);
}

/// Regression (session 34): on fresh 20000's anchor-thin-triangles (kept in
/// `tests/regressions/anchor-thin-triangles-band.json`) the validation band, stopped at the design
/// creases (session 33), held a single node of one line for the free border and none for the fixed
/// rings: an RMS across lines on one line. A band the creases leave fewer than two lines is counted over
/// them.
#[test]
fn a_band_the_creases_leave_one_line_is_counted_over_them() {
    let Some(dir) = mesh_dir() else { return };
    let case = kept_case(&dir, "anchor-thin-triangles-band");
    for out in [fair_with_defaults(&case), fair_with_free_border(&case)] {
        let choice = out.report.target_choice.as_ref().expect("validated");
        assert!(choice.band_nodes > 100, "{} band nodes", choice.band_nodes);
    }
}

/// Regression (session 30): on fresh 15000's wigley-side (a check-half kind; kept in
/// `tests/regressions/wigley-side-probes-boundary.json`) the region reaches the hull's upper edge. Only
/// two holes like it fitted off the boundary, they measured the baseline's fill at 0.13 spacings where the
/// band put it at 4.8, and following them ended at 1.23 of the input. A region on the mesh's boundary is
/// not like holes off it: the holes are not asked, and the region is left as it is.
#[test]
fn holes_off_the_boundary_do_not_vouch_for_a_region_on_it() {
    let Some(dir) = mesh_dir() else { return };
    let case = kept_case(&dir, "wigley-side-probes-boundary");
    let out = fair_with_defaults(&case);
    let choice = out.report.target_choice.as_ref().expect("validated");
    assert!(choice.probes.is_none(), "{:?}", choice.probes);
    let ratio = ratio_to_input(&out.positions, &case);
    assert!(ratio <= 1.0 + 1e-9, "{ratio}");
    check("wigley-side-probes-boundary", &case);
}

/// The sweep that decided session 15's rule for regions with nothing to validate on (BENCHMARKS.md, Real
/// meshes, "Session 15"): 100 dents, 10 meshes × 5 seeded sites × 2 sizes, both borders (196 runs where the
/// dent moves the lines). It is a study, run
/// on request (`cargo test --release --test real_meshes -- --ignored --nocapture sweep`, a few minutes),
/// and it holds the known failures to their count at the last change that lowered it (session 17's choice
/// of the baseline by its fixed rings: 23 → 20; session 19's price on undoing a fold: 19; session 25's
/// worst-case guard: 18 → 14): a change that breaks a guarantee on more of these runs fails it.
#[test]
#[ignore = "a study of 200 fairing runs on real parts; run on request"]
fn sweep_of_dents_in_real_parts_breaks_no_more_guarantees_than_known() {
    let Some(dir) = mesh_dir() else { return };
    let meshes = [
        "fandisk.off",
        "anchor.off",
        "blade.off",
        "mech-holes-shark.off",
        "bullet.stl",
        "flange.stl",
        "helmet.obj",
        "propeller-tip.obj",
        "wigley-hull.stl",
        "aneurysm.stl",
    ];
    let (mut runs, mut broken) = (0, Vec::new());
    for name in meshes {
        for k in 0..5usize {
            let site = 7919 * 13 * (k + 1);
            for (rings, amplitude) in [(5, 0.4), (9, 0.8)] {
                let label = format!("{name} site {site}, {rings} rings, amplitude {amplitude}");
                let verdicts = std::panic::catch_unwind(|| judge(&label, &dented(&dir, name, site, rings, amplitude)));
                let Ok(verdicts) = verdicts else {
                    // A dent too shallow to move the lines, or a fairing error (reported above).
                    continue;
                };
                runs += verdicts.len();
                broken.extend(verdicts.into_iter().filter_map(|(_, v)| v.err()));
            }
        }
    }
    println!("{runs} runs, {} broke a guarantee:", broken.len());
    for why in &broken {
        println!("  {why}");
    }
    assert!(runs >= 180, "only {runs} runs ran");
    assert!(
        broken.len() <= 14,
        "{} runs broke a guarantee (23 at session 15, 20 at session 17, 19 at session 19, 14 at session 25)",
        broken.len()
    );
}

/// A region of the scanned `man.off` (libcgal-demo) under a light array whose lines lie densely over the
/// figure, as `sheen inspect --suggest` proposed one there (session 32, a sweep of every mesh the fetched
/// packages ship). The input is folded in the region, so the highlight iterations start from the
/// baseline's fill; that fill turns the surface towards grazing the light plane and its lines need more
/// nodes than the budget allows, where the input's fit. `sheen fair` stopped with the node budget's error
/// (and the same held for a line-search step over budget). Now the iterations take no step from there, the
/// report says why, and the result guard judges the fill as any result: here it leaves the region as it
/// is. A fill whose lines cannot be drawn is no source either: every candidate's coverage is 0.
#[test]
fn a_start_whose_lines_exceed_the_node_budget_is_judged_not_an_error() {
    let Some(dir) = mesh_dir() else { return };
    let Ok(loaded) = load(&dir.join("man.off"), LoadOptions::default()) else {
        eprintln!("real_meshes: man.off not fetched: skipped");
        return;
    };
    let mesh = loaded.into_mesh();
    let light = LightArray::new(
        glam::DVec3::new(0.3381828724147028, 0.5636381206911714, 0.9130937555196976),
        glam::DVec3::new(0.30058671670520054, 0.5009778611753343, 0.8115841351040415),
        glam::DVec3::new(0.7573409120934996, -0.6426031543669964, 0.11617197969808442),
        0.0375025301762724,
        None,
    )
    .expect("light");
    let surface = Surface::new(mesh.clone());
    let cancel = AtomicBool::new(false);
    let over_budget = Region::from_sphere(
        mesh.positions(),
        glam::DVec3::new(0.13322733333333334, -0.11601299999999999, 0.0171596),
        0.10050171024869015,
    )
    .expect("region");
    let out = fair(&surface, &over_budget, &[light], &FairingParams::default(), &mut |_| {}, &cancel)
        .expect("a start over the node budget is no error");
    let report = &out.report;
    assert!(report.folded_input_faces > 0, "{report:?}");
    let reason = report.start_over_budget.as_deref().expect("the report says why no step was taken");
    assert!(reason.contains("nodes"), "{reason}");
    assert!(report.iterations.len() <= 1 && !report.converged, "{report:?}");
    assert!(out.positions == mesh.positions(), "the fill cannot be shown to improve the region: left as it is");
    // A neighbouring region where the same holds for every fill: none is followed.
    let undrawn = Region::from_sphere(
        mesh.positions(),
        glam::DVec3::new(0.13258033333333333, -0.09169603333333333, -0.020283466666666666),
        0.10050171024869015,
    )
    .expect("region");
    let out = fair(&surface, &undrawn, &[light], &FairingParams::default(), &mut |_| {}, &cancel).expect("fairs");
    let choice = out.report.target_choice.as_ref().expect("validated");
    assert!(!choice.uncomparable.is_empty(), "{choice:?}");
    for (source, coverage) in &choice.uncomparable {
        assert!(matches!(source, Candidate::Fill { .. }) && *coverage == 0.0, "{choice:?}");
    }
    assert!(choice.change.is_none() || choice.do_no_harm, "no fill followed on an unmeasured change: {choice:?}");
    // Outside the region nothing moved, bit for bit.
    for v in (0..mesh.vertex_count() as u32).filter(|&v| !undrawn.contains(v)) {
        assert_eq!(out.positions[v as usize], mesh.positions()[v as usize]);
    }
}
