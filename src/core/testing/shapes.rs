//! Generated meshes with known geometry: for tests with exact answers, benchmarks of any size and the demo.
//! Each fails only if the parameters produce non-finite coordinates.

use glam::DVec3;

use crate::core::mesh::{Mesh, MeshError};

/// A height field `z = f(x, y)` sampled on an `nx × ny` grid over `[x0, x1] × [y0, y1]`, each grid cell split
/// into two triangles, counter-clockwise seen from +z. `jitter` (0 … 0.45) moves interior samples by up to
/// that fraction of a cell in x and y, pseudo-randomly from `seed`, for irregular triangulations.
#[allow(clippy::too_many_arguments)]
pub fn height_field(
    nx: usize,
    ny: usize,
    (x0, x1): (f64, f64),
    (y0, y1): (f64, f64),
    jitter: f64,
    seed: u64,
    f: impl Fn(f64, f64) -> f64,
) -> Result<Mesh, MeshError> {
    let nx = nx.max(2);
    let ny = ny.max(2);
    let (hx, hy) = ((x1 - x0) / (nx - 1) as f64, (y1 - y0) / (ny - 1) as f64);
    let mut rng = SplitMix(seed);
    let mut positions = Vec::with_capacity(nx * ny);
    for j in 0..ny {
        for i in 0..nx {
            let (mut x, mut y) = (x0 + i as f64 * hx, y0 + j as f64 * hy);
            let interior = i > 0 && j > 0 && i + 1 < nx && j + 1 < ny;
            if interior && jitter > 0.0 {
                x += (rng.next_f64() * 2.0 - 1.0) * jitter * hx;
                y += (rng.next_f64() * 2.0 - 1.0) * jitter * hy;
            }
            positions.push(DVec3::new(x, y, f(x, y)));
        }
    }
    let mut triangles = Vec::with_capacity((nx - 1) * (ny - 1) * 2);
    for j in 0..ny - 1 {
        for i in 0..nx - 1 {
            let a = (j * nx + i) as u32;
            let b = a + 1;
            let c = a + nx as u32;
            let d = c + 1;
            // Alternate the diagonal so the triangulation has no preferred direction.
            if (i + j) % 2 == 0 {
                triangles.push([a, b, d]);
                triangles.push([a, d, c]);
            } else {
                triangles.push([a, b, c]);
                triangles.push([b, d, c]);
            }
        }
    }
    Mesh::new(positions, triangles)
}

/// An open cylinder of radius `r` around the x axis from `x0` to `x1`, `segments` around and `rings` along,
/// outward normals.
pub fn cylinder_x(r: f64, (x0, x1): (f64, f64), segments: usize, rings: usize) -> Result<Mesh, MeshError> {
    let segments = segments.max(3);
    let rings = rings.max(2);
    let mut positions = Vec::with_capacity(segments * rings);
    for j in 0..rings {
        let x = x0 + (x1 - x0) * j as f64 / (rings - 1) as f64;
        for i in 0..segments {
            let t = std::f64::consts::TAU * i as f64 / segments as f64;
            positions.push(DVec3::new(x, r * t.cos(), r * t.sin()));
        }
    }
    let mut triangles = Vec::new();
    for j in 0..rings - 1 {
        for i in 0..segments {
            let a = (j * segments + i) as u32;
            let b = (j * segments + (i + 1) % segments) as u32;
            let c = a + segments as u32;
            let d = b + segments as u32;
            triangles.push([a, c, b]);
            triangles.push([b, c, d]);
        }
    }
    Mesh::new(positions, triangles)
}

/// A UV sphere of radius `r` around `center`, `stacks` from pole to pole and `slices` around, outward normals.
pub fn uv_sphere(center: DVec3, r: f64, stacks: usize, slices: usize) -> Result<Mesh, MeshError> {
    let stacks = stacks.max(2);
    let slices = slices.max(3);
    let mut positions = vec![center + DVec3::Z * r];
    for j in 1..stacks {
        let phi = std::f64::consts::PI * j as f64 / stacks as f64;
        for i in 0..slices {
            let t = std::f64::consts::TAU * i as f64 / slices as f64;
            positions.push(center + r * DVec3::new(phi.sin() * t.cos(), phi.sin() * t.sin(), phi.cos()));
        }
    }
    positions.push(center - DVec3::Z * r);
    let south = (positions.len() - 1) as u32;
    let ring = |j: usize, i: usize| (1 + (j - 1) * slices + i % slices) as u32;
    let mut triangles = Vec::new();
    for i in 0..slices {
        triangles.push([0, ring(1, i), ring(1, i + 1)]);
        triangles.push([south, ring(stacks - 1, i + 1), ring(stacks - 1, i)]);
    }
    for j in 1..stacks - 1 {
        for i in 0..slices {
            let (a, b, c, d) = (ring(j, i), ring(j, i + 1), ring(j + 1, i), ring(j + 1, i + 1));
            triangles.push([a, c, d]);
            triangles.push([a, d, b]);
        }
    }
    Mesh::new(positions, triangles)
}

/// A car-panel-like height field: gently curved in both directions with a slight twist, the smooth surface of
/// the quality benchmark (`shared/bench/make_dent.py`'s `height`).
pub fn panel_height(x: f64, y: f64) -> f64 {
    0.25 * (1.0 - 0.3 * x * x - 0.2 * y * y) + 0.05 * x * y + 0.03 * (1.3 * x + 0.4).sin()
}

/// A tiny deterministic generator (SplitMix64), so generated meshes are identical on every machine.
#[derive(Debug, Clone)]
pub struct SplitMix(pub u64);

impl SplitMix {
    /// Next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in `[0, 1)`.
    pub fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// A local defect added to a smooth height field, as in the quality benchmark (`make_dent.py`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Defect {
    /// `−A·exp(−(r/ρ)²)`: a dent.
    Gauss {
        /// Depth A.
        amp: f64,
        /// Radius ρ.
        rho: f64,
    },
    /// `A·sin(k r)·exp(−(r/ρ)²)`: concentric ripples.
    Ripple {
        /// Amplitude A.
        amp: f64,
        /// Radius ρ.
        rho: f64,
        /// Wave number k.
        k: f64,
    },
    /// `−A·exp(−(u/ρ)² − (v/(wρ))²)`: an anisotropic groove along `angle` (radians).
    Scratch {
        /// Depth A.
        amp: f64,
        /// Length scale ρ along the scratch.
        rho: f64,
        /// Width ratio w.
        width: f64,
        /// Direction in the xy plane, radians from x.
        angle: f64,
    },
}

impl Defect {
    /// Height change at `(x, y)` for a defect centred at `(cx, cy)`.
    pub fn dz(&self, (cx, cy): (f64, f64), x: f64, y: f64) -> f64 {
        let (dx, dy) = (x - cx, y - cy);
        match *self {
            Defect::Gauss { amp, rho } => -amp * (-(dx * dx + dy * dy) / (rho * rho)).exp(),
            Defect::Ripple { amp, rho, k } => {
                let r = (dx * dx + dy * dy).sqrt();
                amp * (k * r).sin() * (-(r / rho).powi(2)).exp()
            }
            Defect::Scratch { amp, rho, width, angle } => {
                let (s, c) = angle.sin_cos();
                let u = c * dx + s * dy;
                let v = -s * dx + c * dy;
                -amp * (-(u / rho).powi(2) - (v / (width * rho)).powi(2)).exp()
            }
        }
    }
}

/// The embedded demo: a car-door-like panel, 3 × 1.6 units, curved in both directions with a crown line,
/// triangulated irregularly, with a shallow dent and a faint ripple that the highlight lines reveal at once
/// (and a flat shading barely shows), so a new user can sweep, lasso and fair in the first minute.
///
/// `resolution` is the number of samples along the long side (the short side gets 8/15 of it).
pub fn demo_panel(resolution: usize) -> Result<Mesh, MeshError> {
    let nx = resolution.max(8);
    let ny = (nx * 8 / 15).max(5);
    let dent = Defect::Gauss { amp: 0.012, rho: 0.16 };
    let ripple = Defect::Ripple { amp: 0.0015, rho: 0.22, k: 28.0 };
    height_field(nx, ny, (-1.5, 1.5), (-0.8, 0.8), 0.3, 7, move |x, y| {
        demo_panel_height(x, y) + dent.dz((0.35, 0.1), x, y) + ripple.dz((-0.7, -0.25), x, y)
    })
}

/// The smooth surface of [`demo_panel`], without its defects.
pub fn demo_panel_height(x: f64, y: f64) -> f64 {
    // A door skin: a gentle barrel across y, a crown line (feature curve) softened into the surface, and
    // a slight twist along x.
    let barrel = 0.18 * (1.0 - (y / 0.8).powi(2));
    let crown = 0.008 * (-((y - 0.3) / 0.15).powi(2)).exp();
    let sweep = -0.04 * (x / 1.5).powi(2) + 0.015 * x * y;
    barrel + crown + sweep
}

/// `positions` and `triangles` as OBJ text (`v` with shortest round-trip coordinates, then `f`, 1-based):
/// how the tests write the meshes they hand to the CLI and the app.
pub fn obj_text(positions: &[DVec3], triangles: &[[u32; 3]]) -> String {
    let mut text = String::with_capacity(48 * positions.len() + 24 * triangles.len());
    for p in positions {
        text.push_str(&format!("v {:?} {:?} {:?}\n", p.x, p.y, p.z));
    }
    for t in triangles {
        text.push_str(&format!("f {} {} {}\n", t[0] + 1, t[1] + 1, t[2] + 1));
    }
    text
}
