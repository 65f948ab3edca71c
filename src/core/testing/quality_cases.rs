//! The quality benchmark's generated cases with known ground truth (`sheen bench quality`): defects on
//! the panel of `../shared/bench/make_dent.py` and on harder surfaces. The CLI runs them, the tests and
//! the app's tests check against them; they live in the core so that none of those depends on another.

use glam::DVec3;

use crate::core::fairing::Region;
use crate::core::light::LightArray;
use crate::core::mesh::Mesh;
use crate::core::testing::shapes::{self, Defect};

/// Why a case could not be made (a mesh or light the generator built was refused).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct CaseError(pub String);

/// One benchmark case: the clean and defective surfaces on the same triangulation, a region and lights.
pub struct QualityCase {
    /// Name in the table.
    pub name: String,
    /// The true surface.
    pub clean: Mesh,
    /// The same vertices with the defect.
    pub dented: Mesh,
    /// The region to fair.
    pub region: Region,
    /// The light arrays.
    pub lights: Vec<LightArray>,
    /// Which half of the benchmark the case belongs to: "tune" (constants may be calibrated on it) or
    /// "check" (reported apart, never tuned on). The built-in cases are "tune": they were.
    pub split: String,
}

/// The panel light of `make_dent.py`, scaled.
fn panel_light(scale: f64) -> Result<LightArray, CaseError> {
    LightArray::new(DVec3::new(0.0, 0.0, scale), DVec3::Z, DVec3::new(1.0, 0.3, 0.0), 0.04 * scale, None)
        .map_err(|e| CaseError(e.to_string()))
}

/// Description of a generated case.
struct Spec {
    name: &'static str,
    n: usize,
    jitter: f64,
    surface: fn(f64, f64) -> f64,
    defect: Defect,
    center: (f64, f64),
    /// Region: ellipse semi-axes (a along `angle`, b across) in the xy plane.
    region: (f64, f64, f64),
    crossed: bool,
    scale: f64,
}

/// A strongly curved, fender-like surface: a ridge of radius ~0.4 along y with a bulge.
fn fender(x: f64, y: f64) -> f64 {
    0.45 * (-(x * x) / 0.35).exp() * (1.0 - 0.15 * y * y) + 0.05 * y
}

/// The built-in cases: `make_dent.py`'s three defects on its panel, and harder ones.
pub fn builtin_cases() -> Result<Vec<QualityCase>, CaseError> {
    let rho = 0.12;
    let r = 2.2 * rho;
    let specs = [
        Spec {
            name: "panel-gauss",
            n: 120,
            jitter: 0.3,
            surface: shapes::panel_height,
            defect: Defect::Gauss { amp: 0.004, rho },
            center: (0.1, -0.05),
            region: (r, r, 0.0),
            crossed: false,
            scale: 1.0,
        },
        Spec {
            name: "panel-ripple",
            n: 120,
            jitter: 0.3,
            surface: shapes::panel_height,
            defect: Defect::Ripple { amp: 0.004, rho, k: 3.0 * std::f64::consts::PI / rho },
            center: (0.1, -0.05),
            region: (r, r, 0.0),
            crossed: false,
            scale: 1.0,
        },
        Spec {
            name: "panel-scratch",
            n: 120,
            jitter: 0.3,
            surface: shapes::panel_height,
            defect: Defect::Scratch { amp: 0.004, rho, width: 0.2, angle: 30f64.to_radians() },
            center: (0.1, -0.05),
            region: (r, r, 0.0),
            crossed: false,
            scale: 1.0,
        },
        Spec {
            name: "panel-gauss-mm",
            n: 120,
            jitter: 0.3,
            surface: shapes::panel_height,
            defect: Defect::Gauss { amp: 0.004, rho },
            center: (0.1, -0.05),
            region: (r, r, 0.0),
            crossed: false,
            scale: 1000.0,
        },
        Spec {
            name: "fender-gauss",
            n: 140,
            jitter: 0.3,
            surface: fender,
            defect: Defect::Gauss { amp: 0.004, rho },
            center: (0.25, 0.1),
            region: (r, r, 0.0),
            crossed: false,
            scale: 1.0,
        },
        Spec {
            name: "fender-ripple-crossed",
            n: 140,
            jitter: 0.3,
            surface: fender,
            defect: Defect::Ripple { amp: 0.003, rho, k: 3.0 * std::f64::consts::PI / rho },
            center: (0.25, 0.1),
            region: (r, r, 0.0),
            crossed: true,
            scale: 1.0,
        },
        Spec {
            name: "elongated-scratch",
            n: 140,
            jitter: 0.3,
            surface: shapes::panel_height,
            defect: Defect::Scratch { amp: 0.004, rho: 0.25, width: 0.12, angle: 20f64.to_radians() },
            center: (0.0, 0.0),
            region: (0.55, 0.16, 20f64.to_radians()),
            crossed: false,
            scale: 1.0,
        },
        Spec {
            name: "coarse-gauss",
            n: 45,
            jitter: 0.45,
            surface: shapes::panel_height,
            defect: Defect::Gauss { amp: 0.006, rho: 0.2 },
            center: (0.1, -0.05),
            region: (0.45, 0.45, 0.0),
            crossed: false,
            scale: 1.0,
        },
    ];
    let mut cases = Vec::new();
    for (i, s) in specs.iter().enumerate() {
        let seed = 7 + i as u64;
        let scale = s.scale;
        let surface = s.surface;
        let defect = s.defect;
        let center = s.center;
        let grid = |with_defect: bool| {
            shapes::height_field(s.n, s.n, (-1.0, 1.0), (-1.0, 1.0), s.jitter, seed, move |x, y| {
                surface(x, y) + if with_defect { defect.dz(center, x, y) } else { 0.0 }
            })
            .map_err(|e| CaseError(e.to_string()))
        };
        let scaled = |m: Mesh| {
            let p: Vec<DVec3> = m.positions().iter().map(|p| *p * scale).collect();
            Mesh::new(p, m.triangles().to_vec()).map_err(|e| CaseError(e.to_string()))
        };
        let clean = scaled(grid(false)?)?;
        let dented = scaled(grid(true)?)?;
        let (a, b, angle) = s.region;
        let (sn, cs) = angle.sin_cos();
        let verts: Vec<u32> = dented
            .positions()
            .iter()
            .enumerate()
            .filter(|(_, p)| {
                let (dx, dy) = (p.x / scale - center.0, p.y / scale - center.1);
                let (u, v) = (cs * dx + sn * dy, -sn * dx + cs * dy);
                (u / a).powi(2) + (v / b).powi(2) < 1.0
            })
            .map(|(i, _)| i as u32)
            .collect();
        let region = Region::from_vertices(dented.vertex_count(), &verts).map_err(|e| CaseError(e.to_string()))?;
        let mut lights = vec![panel_light(scale)?];
        if s.crossed {
            lights.push(
                LightArray::new(DVec3::new(0.0, 0.0, scale), DVec3::Z, DVec3::new(-0.3, 1.0, 0.0), 0.04 * scale, None)
                    .map_err(|e| CaseError(e.to_string()))?,
            );
        }
        cases.push(QualityCase { name: s.name.into(), clean, dented, region, lights, split: "tune".into() });
    }
    Ok(cases)
}
