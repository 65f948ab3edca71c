//! Frame time of the viewport, offscreen (lavapipe on machines without a GPU): the demo panel and a
//! generated 1M-triangle panel, 1280 × 800, in the shaded, exact-polyline and per-pixel modes. What is timed
//! is one frame with nothing to upload (the steady state while orbiting) and, separately, one frame that
//! re-uploads the vertices (the state while a fairing streams its iterations).

use std::sync::Arc;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use sheen::app::{
    extract_highlights, Axis, Camera, FeatureOptions, HighlightJob, HighlightScratch, LightControls, UpAxis,
};
use sheen::core::{testing::shapes, Surface};
use sheen::render::{DisplaySettings, LineData, MeshData, OffscreenRenderer, SceneFrame, Stripes};

const SIZE: [u32; 2] = [1280, 800];

struct Scene {
    name: &'static str,
    mesh: Arc<MeshData>,
    lines: Arc<LineData>,
    camera: Camera,
    light: sheen::core::LightArray,
}

fn scene(name: &'static str, resolution: usize) -> Scene {
    let mesh = shapes::demo_panel(resolution).expect("demo mesh");
    let surface = Arc::new(Surface::new(mesh));
    let (min, max) = surface.mesh().bounding_box();
    let center = 0.5 * (min + max);
    let radius = 0.5 * (max - min).length();
    let light = LightControls::preset(Axis::Z, Axis::X).to_light(center, radius).expect("light");
    let vertices = MeshData::vertices_of(surface.mesh().positions(), surface.normals(), &[], &[], center);
    let mesh = Arc::new(MeshData {
        generation: 1,
        topology_generation: 1,
        origin_world: center,
        vertices,
        indices: MeshData::indices_of(surface.mesh().triangles()),
    });
    let lines = extract_highlights(
        HighlightJob {
            surface,
            lights: vec![light],
            origin_world: center,
            generation: 1,
            irregularity_threshold: None,
            above_zigzag: true,
            features: FeatureOptions::default(),
        },
        &mut HighlightScratch::default(),
    )
    .lines;
    Scene { name, mesh, lines, camera: Camera::fitted(min, max, UpAxis::Z, 1280.0 / 800.0), light }
}

fn frame(s: &Scene, polylines: bool, stripes: bool) -> SceneFrame {
    let aspect = f64::from(SIZE[0]) / f64::from(SIZE[1]);
    SceneFrame {
        clip_from_world: s.camera.clip_from_world(aspect),
        eye_world: s.camera.eye_world(),
        light: Some(s.light),
        display: DisplaySettings {
            stripes: if stripes { Stripes::Highlight } else { Stripes::Off },
            ..DisplaySettings::default()
        },
        mesh: Some(Arc::clone(&s.mesh)),
        layers: if polylines { vec![Arc::clone(&s.lines)] } else { Vec::new() },
    }
}

fn bench(c: &mut Criterion) {
    let mut renderer = match OffscreenRenderer::new() {
        Ok(r) => r,
        Err(e) => {
            eprintln!("render benchmark skipped: {e}");
            return;
        }
    };
    eprintln!("render benchmark on {}", renderer.adapter_name());
    // 181 samples: the app's demo (34k triangles); 1001 samples: 1.07M triangles.
    for s in [scene("demo", 181), scene("panel_1M", 1001)] {
        let tris = s.mesh.indices.len() / 3;
        let mut group = c.benchmark_group(format!("frame_{}_{}k_tris", s.name, tris / 1000));
        group.sample_size(10);
        for (mode, polylines, stripes) in
            [("shaded", false, false), ("polylines", true, false), ("per_pixel", false, true)]
        {
            let f = frame(&s, polylines, stripes);
            renderer.render(SIZE, &f).expect("first frame");
            group.bench_function(BenchmarkId::new(mode, "still"), |b| b.iter(|| renderer.render(SIZE, &f)));
        }
        // Streaming: alternating between two vertex generations forces the vertex upload every frame.
        let mut f = frame(&s, true, false);
        let alternate: Vec<Arc<MeshData>> =
            (0..2).map(|g| Arc::new(MeshData { generation: 10 + g, ..(*s.mesh).clone() })).collect();
        let mut k = 0;
        group.bench_function(BenchmarkId::new("polylines", "vertex_upload"), |b| {
            b.iter(|| {
                k ^= 1;
                f.mesh = Some(Arc::clone(&alternate[k]));
                renderer.render(SIZE, &f)
            })
        });
        group.finish();
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
