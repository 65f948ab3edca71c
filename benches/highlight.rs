//! Highlight line model on a generated mesh of about one million triangles: the full model (topology,
//! normals, extraction), the re-extraction after the light array moves (what sweeping costs per frame), and
//! the irregularity finder's line scores and spots.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use glam::DVec3;
use sheen::core::highlight::extract;
use sheen::core::irregularity::{find_spots, score_lines, DEFAULT_THRESHOLD};
use sheen::core::light::LightArray;
use sheen::core::mesh::normals::vertex_normals;
use sheen::core::testing::shapes;
use sheen::core::Topology;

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
    group.bench_function(BenchmarkId::new("re_extraction", tris), |b| {
        b.iter(|| {
            // Sweep: move the origin a little each time, as dragging the light does.
            step = step.wrapping_add(1);
            let moved = light.with_origin(DVec3::new(0.0, 0.001 * f64::from(step % 100), 1.0));
            extract(mesh.positions(), mesh.triangles(), &topo, &normals, &moved).map(|m| m.nodes.len())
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

criterion_group!(benches, bench);
criterion_main!(benches);
