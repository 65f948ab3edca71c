//! The light array: a plane of parallel, evenly spaced linear light sources (method.md §1).

use glam::DVec3;
use serde::{Deserialize, Serialize};

/// Why a light array description is unusable.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LightError {
    /// A coordinate, the spacing or the count is NaN or infinite.
    #[error("{0} is not a finite number")]
    NotFinite(&'static str),
    /// The plane normal has zero length, so there is no plane.
    #[error("plane_normal must not be the zero vector")]
    ZeroNormal,
    /// The direction is parallel to the plane normal, so it has no component in the plane.
    #[error("direction is parallel to plane_normal: the light sources must run inside the plane")]
    DirectionParallel,
    /// Spacing zero or negative.
    #[error("spacing must be positive, got {0}")]
    Spacing(f64),
    /// A count of zero sources.
    #[error("count must be at least 1")]
    Count,
    /// A grazing cut-off outside 0°..90°.
    #[error("the grazing cut-off must be between 0 and 90 degrees, got {0}")]
    Grazing(f64),
    /// The JSON text does not describe a light array.
    #[error("{0}")]
    Json(String),
}

/// A plane S through `origin` with unit normal `plane_normal` (Z), holding light sources parallel to the unit
/// `direction` (H, in the plane), `spacing` (s) apart. Source `m` is the line `origin + m·s·(H×Z) + t·H`.
///
/// With a `count` of n, only sources `m = 0 … n−1` exist (the origin lies on the first); without one the
/// array is unbounded.
///
/// It also carries the grazing cut-off of its lines ([`LightArray::with_grazing`]): a viewing choice, not
/// part of the physical array, so it is not written to `LIGHT.json`, but every consumer of the lines (the
/// viewport, `sheen lines`, the irregularity finder) must see the same one.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LightArray {
    origin: DVec3,
    plane_normal: DVec3,
    direction: DVec3,
    spacing: f64,
    count: Option<u32>,
    grazing_sin: f64,
}

/// The on-disk form of a light array (`LIGHT.json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LightArrayJson {
    /// A point on source 0.
    pub origin: [f64; 3],
    /// Normal of the light plane.
    pub plane_normal: [f64; 3],
    /// Direction of the sources; projected onto the plane.
    pub direction: [f64; 3],
    /// Distance between adjacent sources.
    pub spacing: f64,
    /// Number of sources; unlimited when absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub count: Option<u32>,
}

/// Below this `|Z·N|` a normal counts as lying in the light plane: the highlight distance is undefined there.
pub const MIN_NORMAL_DOT: f64 = 1e-6;

impl LightArray {
    /// Builds a light array, normalizing the normal and projecting `direction` onto the plane.
    pub fn new(
        origin: DVec3,
        plane_normal: DVec3,
        direction: DVec3,
        spacing: f64,
        count: Option<u32>,
    ) -> Result<Self, LightError> {
        if !origin.is_finite() {
            return Err(LightError::NotFinite("origin"));
        }
        if !plane_normal.is_finite() {
            return Err(LightError::NotFinite("plane_normal"));
        }
        if !direction.is_finite() {
            return Err(LightError::NotFinite("direction"));
        }
        if !spacing.is_finite() {
            return Err(LightError::NotFinite("spacing"));
        }
        let z = plane_normal.try_normalize().ok_or(LightError::ZeroNormal)?;
        let dir_len = direction.length();
        let in_plane = direction - z * direction.dot(z);
        if dir_len == 0.0 || in_plane.length() <= 1e-9 * dir_len {
            return Err(LightError::DirectionParallel);
        }
        let h = in_plane.try_normalize().ok_or(LightError::DirectionParallel)?;
        if spacing <= 0.0 {
            return Err(LightError::Spacing(spacing));
        }
        if count == Some(0) {
            return Err(LightError::Count);
        }
        Ok(Self { origin, plane_normal: z, direction: h, spacing, count, grazing_sin: 0.0 })
    }

    /// Parses and validates `LIGHT.json` text.
    pub fn from_json(text: &str) -> Result<Self, LightError> {
        let j: LightArrayJson = serde_json::from_str(text).map_err(|e| LightError::Json(e.to_string()))?;
        Self::new(
            DVec3::from_array(j.origin),
            DVec3::from_array(j.plane_normal),
            DVec3::from_array(j.direction),
            j.spacing,
            j.count,
        )
    }

    /// The on-disk form.
    pub fn to_json(&self) -> LightArrayJson {
        LightArrayJson {
            origin: self.origin.to_array(),
            plane_normal: self.plane_normal.to_array(),
            direction: self.direction.to_array(),
            spacing: self.spacing,
            count: self.count,
        }
    }

    /// A point on source 0 (A0).
    pub fn origin(&self) -> DVec3 {
        self.origin
    }

    /// Unit normal of the light plane (Z).
    pub fn plane_normal(&self) -> DVec3 {
        self.plane_normal
    }

    /// Unit direction of the sources (H), perpendicular to Z.
    pub fn direction(&self) -> DVec3 {
        self.direction
    }

    /// Unit vector in the plane across the sources (H×Z): source m sits at `origin + m·s·across`.
    pub fn across(&self) -> DVec3 {
        self.direction.cross(self.plane_normal)
    }

    /// A point on source `m`.
    pub fn source_point(&self, m: i64) -> DVec3 {
        self.origin + self.across() * (m as f64 * self.spacing)
    }

    /// Distance between adjacent sources (s).
    pub fn spacing(&self) -> f64 {
        self.spacing
    }

    /// Number of sources, if limited.
    pub fn count(&self) -> Option<u32> {
        self.count
    }

    /// The source indices that exist, as an inclusive range (`i64::MIN..=i64::MAX` when unlimited).
    pub fn index_range(&self) -> (i64, i64) {
        match self.count {
            Some(n) => (0, i64::from(n) - 1),
            None => (i64::MIN, i64::MAX),
        }
    }

    /// The same array with its lines cut off where the surface grazes the light plane: no highlight node
    /// is made where the unit normal interpolated at it has `|N·Z| < sin(degrees)` (issue 15). Near a
    /// silhouette eq. 1 packs the lines ever closer until they merge into black bands that read as
    /// defects; Alias and NX fade or bound them too. 0 turns the cut-off off (the default).
    pub fn with_grazing(mut self, degrees: f64) -> Result<Self, LightError> {
        if !(0.0..90.0).contains(&degrees) {
            return Err(LightError::Grazing(degrees));
        }
        self.grazing_sin = degrees.to_radians().sin();
        Ok(self)
    }

    /// What `draw` gives with this array, or, where its lines exceed the node budget (the light grazes the
    /// part somewhere), with the least grazing cut-off of `fallback_degrees` (ascending; those above the
    /// array's own) with which they fit; returns it with the array it was drawn with. Where none fits, the
    /// last budget's error. One walk of the ladder for every caller that draws lines for one array (`sheen
    /// inspect`, the quality benchmark's scoring); the fairing walks it for all of a run's arrays at once.
    pub fn within_node_budget<T>(
        &self,
        fallback_degrees: &[f64],
        mut draw: impl FnMut(&LightArray) -> Result<T, crate::core::highlight::HighlightError>,
    ) -> Result<(T, LightArray), crate::core::highlight::HighlightError> {
        let mut outcome = draw(self).map(|t| (t, *self));
        for &degrees in fallback_degrees.iter().filter(|&&d| self.grazing_degrees() < d) {
            match outcome {
                Err(crate::core::highlight::HighlightError::TooManyNodes { .. }) => {
                    let Ok(cut) = self.with_grazing(degrees) else { continue };
                    outcome = draw(&cut).map(|t| (t, cut));
                }
                _ => break,
            }
        }
        outcome
    }

    /// The same array with `other`'s grazing cut-off: for arrays derived from a user's (turned, swept), which
    /// must cut their lines where the user's do.
    pub fn with_grazing_of(mut self, other: &LightArray) -> Self {
        self.grazing_sin = other.grazing_sin;
        self
    }

    /// The same array with every node kept: what the fairing works with. The cut-off is a way of viewing
    /// and inspecting; `sheen fair` and a replayed session have none, so the app's Fair must not either.
    pub fn without_grazing(mut self) -> Self {
        self.grazing_sin = 0.0;
        self
    }

    /// `sin` of the grazing cut-off angle (0 when off): nodes need `|N·Z|` at least this.
    pub fn grazing_sin(&self) -> f64 {
        self.grazing_sin
    }

    /// The grazing cut-off in degrees (0 when off).
    pub fn grazing_degrees(&self) -> f64 {
        self.grazing_sin.asin().to_degrees()
    }

    /// The same array moved so that its origin is `origin`; used by sweeping.
    pub fn with_origin(mut self, origin: DVec3) -> Self {
        if origin.is_finite() {
            self.origin = origin;
        }
        self
    }

    /// Highlight distance d_P of point `p` with unit normal `n` (eq. 1): the signed distance, across the
    /// sources, from source 0 to where the normal line of P meets the light plane. `None` where it is
    /// undefined: the normal is zero or lies (almost) in the plane.
    pub fn highlight_distance(&self, p: DVec3, n: DVec3) -> Option<f64> {
        let zn = self.plane_normal.dot(n);
        if zn.abs() < MIN_NORMAL_DOT || !zn.is_finite() {
            return None;
        }
        Some((p - self.origin).cross(self.direction).dot(n) / zn)
    }

    /// Coordinates of `p` projected into the light plane: (along H, along [`LightArray::across`]), from the
    /// origin.
    pub fn plane_coordinates(&self, p: DVec3) -> (f64, f64) {
        let r = p - self.origin;
        (r.dot(self.direction), r.dot(self.across()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn validation() {
        let ok =
            LightArray::from_json(r#"{"origin":[0,0,1],"plane_normal":[0,0,2],"direction":[1,0,5],"spacing":0.1}"#);
        let light = ok.expect("valid");
        assert_eq!(light.plane_normal(), DVec3::Z);
        assert_eq!(light.direction(), DVec3::X);
        assert_eq!(light.across(), DVec3::NEG_Y);
        let bad = |s: &str| LightArray::from_json(s).err();
        assert_eq!(
            bad(r#"{"origin":[0,0,1],"plane_normal":[0,0,1],"direction":[0,0,3],"spacing":0.1}"#),
            Some(LightError::DirectionParallel)
        );
        assert_eq!(
            bad(r#"{"origin":[0,0,1],"plane_normal":[0,0,1],"direction":[1,0,0],"spacing":0}"#),
            Some(LightError::Spacing(0.0))
        );
        assert!(matches!(
            bad(r#"{"origin":[0,0,1e999],"plane_normal":[0,0,1],"direction":[1,0,0],"spacing":1}"#),
            Some(LightError::Json(_))
        ));
        assert_eq!(
            bad(r#"{"origin":[0,0,1],"plane_normal":[0,0,0],"direction":[1,0,0],"spacing":1}"#),
            Some(LightError::ZeroNormal)
        );
        assert_eq!(
            bad(r#"{"origin":[0,0,1],"plane_normal":[0,0,1],"direction":[1,0,0],"spacing":1,"count":0}"#),
            Some(LightError::Count)
        );
        assert!(matches!(bad(r#"{"origin":[0,0],"plane_normal":[0,0,1]}"#), Some(LightError::Json(_))));
    }

    #[test]
    fn distance_of_points_under_a_source() {
        // Plane z = 1, sources along x, 0.5 apart. A point with normal +z straight under source 3 (at
        // y = −1.5, since H×Z = −y) has d = m·s = 1.5, and so does a tilted normal that meets the plane there.
        let light = LightArray::new(DVec3::Z, DVec3::Z, DVec3::X, 0.5, None).expect("light");
        let under = light.source_point(3) + DVec3::new(7.0, 0.0, -1.0);
        assert_eq!(light.highlight_distance(under, DVec3::Z), Some(1.5));
        let p = DVec3::new(2.0, 0.25, -1.0);
        let n = (light.source_point(3) + DVec3::X * 4.0 - p).normalize();
        let d = light.highlight_distance(p, n).expect("defined");
        assert!((d - 1.5).abs() < 1e-12, "{d}");
        assert_eq!(light.highlight_distance(DVec3::ZERO, DVec3::X), None);
    }
}
