//! Highlight line model on a generated mesh of about one million triangles: the full model (topology,
//! normals, extraction), the re-extraction after the light array moves (what sweeping costs per frame), and
//! the irregularity finder's line scores and spots; and the re-extraction on a real 332k-triangle model
//! with its duplicated faces and non-manifold edges, alone and as the app's line worker runs it.

use std::path::PathBuf;
use std::sync::Arc;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use glam::DVec3;
use sheen::app::{extract_highlights, Axis, FeatureOptions, HighlightJob, HighlightScratch, LightControls};
use sheen::core::highlight::{extract, extract_into, HighlightModel};
use sheen::core::io::{load, LoadOptions};
use sheen::core::irregularity::{find_spots, score_lines, DEFAULT_THRESHOLD};
use sheen::core::light::LightArray;
use sheen::core::mesh::normals::vertex_normals;
use sheen::core::testing::shapes;
use sheen::core::{Surface, Topology};

fn bench(c: &mut Criterion) {
    // 709 × 709 samples: 1 002 528 triangles of a jittered car-panel surface.
    let mesh =
        shapes::height_field(709, 709, (-1.0, 1.0), (-1.0, 1.0), 0.3, 7, shapes::panel_height).expect("generated mesh");
    let tris = mesh.triangle_count() as u64;
    let light =
        LightArray::new(DVec3::new(0.0, 0.0, 1.0), DVec3::Z, DVec3::new(1.0, 0.3, 0.0), 0.01, None).expect("light");
    let mut group = c.benchmark_group("highlight_1M");
    group.sample_size(10);
    group.throughput(Throughput::Elements(tris));
    group.bench_function(BenchmarkId::new("topology", tris), |b| b.iter(|| Topology::new(&mesh)));
    group.bench_function(BenchmarkId::new("normals", tris), |b| b.iter(|| vertex_normals(&mesh)));
    group.bench_function(BenchmarkId::new("full_model", tris), |b| {
        b.iter(|| {
            let topo = Topology::new(&mesh);
            let normals = vertex_normals(&mesh);
            extract(mesh.positions(), mesh.triangles(), &topo, &normals, &light).map(|m| m.nodes.len())
        })
    });
    let topo = Topology::new(&mesh);
    let normals = vertex_normals(&mesh);
    let mut step = 0u32;
    let mut swept = HighlightModel::default();
    group.bench_function(BenchmarkId::new("re_extraction", tris), |b| {
        b.iter(|| {
            // Sweep: move the origin a little each time, as dragging the light does, into the same model.
            step = step.wrapping_add(1);
            let moved = light.with_origin(DVec3::new(0.0, 0.001 * f64::from(step % 100), 1.0));
            extract_into(&mut swept, mesh.positions(), mesh.triangles(), &topo, &normals, &moved)
                .map(|()| swept.nodes.len())
        })
    });
    // The irregularity finder on the same model: scores of every line, then the spots.
    let model = extract(mesh.positions(), mesh.triangles(), &topo, &normals, &light).expect("model");
    group.bench_function(BenchmarkId::new("irregularity_scores", tris), |b| {
        b.iter(|| score_lines(mesh.positions(), &topo, &normals, &model).max_score())
    });
    let scores = score_lines(mesh.positions(), &topo, &normals, &model);
    group.bench_function(BenchmarkId::new("irregularity_spots", tris), |b| {
        b.iter(|| find_spots(&topo, &[(&model, &scores)], DEFAULT_THRESHOLD, 12).len())
    });
    group.finish();
}

/// A real model with inconsistent orientation and non-manifold edges (issue 15): the motorbike with rider of
/// openfoam-examples (331,653 triangles, 67k duplicated faces, 100k non-manifold edges), under the app's
/// starting array with its 15° grazing cut-off. The mesh comes from `scripts/fetch_real_meshes.sh DIR`, read
/// from `$SHEEN_REAL_MESHES/motorbike.obj` (default `target/realmeshes`); without it the case is skipped.
fn bench_real(c: &mut Criterion) {
    let dir = std::env::var_os("SHEEN_REAL_MESHES").map_or_else(|| "target/realmeshes".into(), PathBuf::from);
    let path = dir.join("motorbike.obj");
    let Ok(loaded) = load(&path, LoadOptions::default()) else {
        eprintln!(
            "highlight_real: {} not found (run scripts/fetch_real_meshes.sh {}): skipped",
            path.display(),
            dir.display()
        );
        return;
    };
    let surface = Arc::new(Surface::new(loaded.into_mesh()));
    let (min, max) = surface.mesh().bounding_box();
    let (center, radius) = ((min + max) * 0.5, 0.5 * (max - min).length());
    let controls = LightControls::preset(Axis::Z, Axis::X);
    let tris = surface.mesh().triangle_count() as u64;
    let mut group = c.benchmark_group("highlight_real_motorbike");
    group.sample_size(10);
    group.throughput(Throughput::Elements(tris));
    let mut step = 0u32;
    let mut swept = HighlightModel::default();
    let mut light_at = move || {
        // Sweep the array across the model, as dragging its handle does.
        step = step.wrapping_add(1);
        let sweep = 0.002 * f64::from(step % 100);
        LightControls { sweep, ..controls }.to_light(center, radius).expect("light")
    };
    group.bench_function(BenchmarkId::new("re_extraction", tris), |b| {
        b.iter(|| {
            let light = light_at();
            surface.highlight_lines_into(&light, &mut swept).map(|()| swept.nodes.len())
        })
    });
    // What the app's line worker does per light move: extraction, the line-density figure and the
    // segments handed to the renderer.
    let mut scratch = HighlightScratch::default();
    group.bench_function(BenchmarkId::new("app_line_job", tris), |b| {
        b.iter(|| {
            let job = HighlightJob {
                surface: Arc::clone(&surface),
                lights: vec![light_at()],
                origin_world: center,
                generation: 1,
                irregularity_threshold: None,
                above_zigzag: true,
                features: FeatureOptions::default(),
            };
            extract_highlights(job, &mut scratch).lines.instances.len()
        })
    });
    group.finish();
}

criterion_group!(benches, bench, bench_real);
criterion_main!(benches);
