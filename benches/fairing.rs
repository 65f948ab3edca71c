//! Fairing speed: a whole highlight fairing and one iteration for regions of about 1k, 10k and 50k movable
//! vertices, and the bi-Laplacian baseline on about 20k; the per-phase split is printed once per size.

use std::sync::atomic::AtomicBool;

use criterion::{criterion_group, criterion_main, Criterion};
use glam::DVec3;
use sheen::core::fairing::{fair, FairingParams, Method, Region};
use sheen::core::testing::shapes::{self, Defect};
use sheen::core::{LightArray, Surface};

/// A dented panel of `n × n` vertices and a round region holding about `movable` movable vertices.
fn case(n: usize, movable: usize) -> (Surface, Region, LightArray) {
    let defect = Defect::Ripple { amp: 0.003, rho: 0.25, k: 30.0 };
    let mesh = shapes::height_field(n, n, (-1.0, 1.0), (-1.0, 1.0), 0.3, 3, move |x, y| {
        shapes::panel_height(x, y) + defect.dz((0.0, 0.0), x, y)
    })
    .expect("mesh");
    let h = 2.0 / (n - 1) as f64;
    // Area per vertex h²; movable ≈ region minus ~2 rings: solve π r² / h² − 2·2πr/h ≈ movable.
    let r = ((movable as f64 / std::f64::consts::PI).sqrt() + 2.5) * h;
    let center = DVec3::new(0.0, 0.0, shapes::panel_height(0.0, 0.0));
    let region = Region::from_sphere(mesh.positions(), center, r.min(0.95) * 1.0).expect("region");
    // Keep the line spacing at a few edges so the number of lines grows with the region, as on a car.
    let light =
        LightArray::new(DVec3::new(0.0, 0.0, 1.0), DVec3::Z, DVec3::new(1.0, 0.3, 0.0), 6.0 * h, None).expect("light");
    (Surface::new(mesh), region, light)
}

fn bench(c: &mut Criterion) {
    let cancel = AtomicBool::new(false);
    let mut group = c.benchmark_group("fairing");
    group.sample_size(10);
    for (n, movable) in [(120usize, 1_000usize), (300, 10_000), (600, 50_000)] {
        let (surface, region, light) = case(n, movable);
        let params = FairingParams::default();
        let once = fair(&surface, &region, &[light], &params, &mut |_| {}, &cancel).expect("fair");
        let r = &once.report;
        // The source the run followed (and whether the guard kept the region as it is): a size whose run
        // ends on the baseline or leaves the region measures the validation, not the iterations.
        let left = r.target_choice.as_ref().is_some_and(|c| c.do_no_harm) || r.unvalidated;
        eprintln!(
            "fairing {} movable: {} iterations, source {:?}{}, total {:.3} s = setup {:.3} + extraction {:.3} + targets {:.3} + assembly {:.3} + solve {:.3}",
            r.movable_vertices,
            r.iterations.len().saturating_sub(1),
            r.params.target_source,
            if left { " (region left as it is)" } else { "" },
            r.times.total,
            r.times.setup,
            r.times.extraction,
            r.times.targets,
            r.times.assembly,
            r.times.solve
        );
        let label = format!("{}k", r.movable_vertices / 1000);
        if movable <= 10_000 {
            group.bench_function(format!("whole_{label}"), |b| {
                b.iter(|| fair(&surface, &region, &[light], &params, &mut |_| {}, &cancel).map(|o| o.report.converged))
            });
        }
        let one = FairingParams { max_iterations: 1, ..params };
        group.bench_function(format!("one_iteration_{label}"), |b| {
            b.iter(|| fair(&surface, &region, &[light], &one, &mut |_| {}, &cancel).map(|o| o.report.converged))
        });
    }
    let (surface, region, light) = case(300, 20_000);
    let baseline = FairingParams { method: Method::Bilaplacian, ..FairingParams::default() };
    let r = fair(&surface, &region, &[light], &baseline, &mut |_| {}, &cancel).expect("fair").report;
    eprintln!("bilaplacian {} movable: {:.3} s", r.movable_vertices, r.times.total);
    group.bench_function(format!("bilaplacian_{}k", r.movable_vertices / 1000), |b| {
        b.iter(|| fair(&surface, &region, &[light], &baseline, &mut |_| {}, &cancel).map(|o| o.report.converged))
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
