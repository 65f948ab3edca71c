//! The same input and parameters give bit-identical output across runs and thread counts: highlight
//! extraction, both fairing methods, and the saved file.

use std::sync::atomic::AtomicBool;

use glam::DVec3;
use sheen::core::fairing::{self, FairingParams, Region};
use sheen::core::testing::shapes::{self, Defect};
use sheen::core::{LightArray, Surface};

fn case() -> (Surface, Region, Vec<LightArray>) {
    let dent = Defect::Gauss { amp: 0.01, rho: 0.2 };
    let mesh = shapes::height_field(61, 61, (-1.0, 1.0), (-1.0, 1.0), 0.3, 11, move |x, y| {
        shapes::panel_height(x, y) + dent.dz((0.1, 0.0), x, y)
    })
    .expect("mesh");
    let flat: Vec<DVec3> = mesh.positions().iter().map(|p| DVec3::new(p.x, p.y, 0.0)).collect();
    let region = Region::from_sphere(&flat, DVec3::new(0.1, 0.0, 0.0), 0.45).expect("region");
    let lights = vec![
        LightArray::new(DVec3::new(0.0, 0.0, 1.0), DVec3::Z, DVec3::X, 0.08, None).expect("light"),
        LightArray::new(DVec3::new(0.0, 0.0, 1.0), DVec3::Z, DVec3::Y, 0.08, None).expect("light"),
    ];
    (Surface::new(mesh), region, lights)
}

fn bits(points: &[DVec3]) -> Vec<[u64; 3]> {
    points.iter().map(|p| [p.x.to_bits(), p.y.to_bits(), p.z.to_bits()]).collect()
}

/// Everything the run produces, as bits, with `threads` worker threads.
fn run(threads: usize) -> (Vec<[u64; 3]>, Vec<Vec<[u64; 3]>>) {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().expect("pool");
    pool.install(|| {
        let (surface, region, lights) = case();
        let lines: Vec<Vec<[u64; 3]>> = lights
            .iter()
            .map(|l| {
                let model = surface.highlight_lines(l).expect("lines");
                bits(&model.nodes.iter().map(|n| n.position).collect::<Vec<_>>())
            })
            .collect();
        let mut all = Vec::new();
        for method in [fairing::Method::Highlight, fairing::Method::Bilaplacian] {
            let params = FairingParams { method, ..FairingParams::default() };
            let out =
                fairing::fair(&surface, &region, &lights, &params, &mut |_| {}, &AtomicBool::new(false)).expect("fair");
            all.extend(bits(&out.positions));
        }
        (all, lines)
    })
}

#[test]
fn fairing_and_extraction_are_bit_identical_across_runs_and_thread_counts() {
    let reference = run(1);
    for threads in [1, 2, 3, 8] {
        assert!(run(threads) == reference, "the result with {threads} threads differs from the 1-thread run");
    }
}

/// A region of about 5,000 movable vertices (supernodal factorization with large dense blocks, several
/// active-set changes per QP).
fn large_run(threads: usize) -> (usize, Vec<[u64; 3]>) {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().expect("pool");
    pool.install(|| {
        let dent = Defect::Ripple { amp: 0.003, rho: 0.3, k: 25.0 };
        let mesh = shapes::height_field(141, 141, (-1.0, 1.0), (-1.0, 1.0), 0.3, 5, move |x, y| {
            shapes::panel_height(x, y) + dent.dz((0.0, 0.0), x, y)
        })
        .expect("mesh");
        let flat: Vec<DVec3> = mesh.positions().iter().map(|p| DVec3::new(p.x, p.y, 0.0)).collect();
        let region = Region::from_sphere(&flat, DVec3::ZERO, 0.62).expect("region");
        let lights = vec![LightArray::new(DVec3::new(0.0, 0.0, 1.0), DVec3::Z, DVec3::X, 0.06, None).expect("light")];
        let surface = Surface::new(mesh);
        let params = FairingParams { max_iterations: 3, ..FairingParams::default() };
        let out =
            fairing::fair(&surface, &region, &lights, &params, &mut |_| {}, &AtomicBool::new(false)).expect("fair");
        (out.report.movable_vertices, bits(&out.positions))
    })
}

#[test]
fn a_large_fairing_is_bit_identical_across_thread_counts() {
    let (movable, reference) = large_run(1);
    assert!(movable >= 4000, "only {movable} movable vertices");
    for threads in [2, 3] {
        assert!(large_run(threads).1 == reference, "the result with {threads} threads differs from the 1-thread run");
    }
}
