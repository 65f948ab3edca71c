//! Project files (`NAME.sheen.json`): the mesh, light arrays, region and fairing parameters of a review, so
//! it can continue the next day and a region picked in the app can be re-run in batch (`sheen fair
//! --session`) on a revised mesh. Display settings are the app's own and are kept as an opaque object.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::fairing::region::RegionJson;
use super::fairing::{FairingParams, Method};
use super::light::{LightArray, LightArrayJson};

/// The current format version.
pub const SESSION_VERSION: u32 = 1;

/// The fairing parameters a user sets.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SessionFairing {
    /// "highlight" or "bilaplacian".
    pub method: SessionMethod,
    /// w1.
    pub w_fair: f64,
    /// w2.
    pub w_diff: f64,
    /// N_max.
    pub max_iterations: usize,
    /// ε.
    pub epsilon: f64,
}

/// The fairing method, as written in a session.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SessionMethod {
    /// The paper's method.
    Highlight,
    /// The bi-Laplacian baseline.
    Bilaplacian,
}

impl From<&FairingParams> for SessionFairing {
    fn from(p: &FairingParams) -> Self {
        Self {
            method: match p.method {
                Method::Highlight => SessionMethod::Highlight,
                Method::Bilaplacian => SessionMethod::Bilaplacian,
            },
            w_fair: p.w_fair,
            w_diff: p.w_diff,
            max_iterations: p.max_iterations,
            epsilon: p.epsilon,
        }
    }
}

impl SessionFairing {
    /// The full parameters (what the session does not store keeps its default).
    pub fn params(&self) -> FairingParams {
        FairingParams {
            method: match self.method {
                SessionMethod::Highlight => Method::Highlight,
                SessionMethod::Bilaplacian => Method::Bilaplacian,
            },
            w_fair: self.w_fair,
            w_diff: self.w_diff,
            max_iterations: self.max_iterations,
            epsilon: self.epsilon,
            ..FairingParams::default()
        }
    }
}

/// A project file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Session {
    /// Format version ([`SESSION_VERSION`]).
    pub version: u32,
    /// The mesh, relative to the session file's folder where possible.
    pub mesh: PathBuf,
    /// The light arrays (the first is the one displayed).
    pub lights: Vec<LightArrayJson>,
    /// The region, as `REGION.json`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub region: Option<RegionJson>,
    /// Fairing parameters.
    pub fairing: SessionFairing,
    /// The app's display settings (camera, light controls, display mode); ignored by the command line.
    #[serde(default, skip_serializing_if = "serde_json::Value::is_null")]
    pub display: serde_json::Value,
}

/// Why a session file is unusable.
#[derive(Debug, thiserror::Error)]
pub enum SessionError {
    /// Reading or writing failed.
    #[error("{path}: {message}")]
    Io {
        /// The file.
        path: PathBuf,
        /// What happened.
        message: String,
    },
    /// Not a valid session.
    #[error("{path}: not a Sheen session: {message}")]
    Invalid {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
}

impl Session {
    /// Reads and validates a session; the mesh path comes back resolved against the file's folder.
    pub fn load(path: &Path) -> Result<Self, SessionError> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| SessionError::Io { path: path.to_path_buf(), message: e.to_string() })?;
        let invalid = |message: String| SessionError::Invalid { path: path.to_path_buf(), message };
        let mut session: Session = serde_json::from_str(&text).map_err(|e| invalid(e.to_string()))?;
        if session.version != SESSION_VERSION {
            return Err(invalid(format!("version {} is not supported (expected {SESSION_VERSION})", session.version)));
        }
        for (k, l) in session.lights.iter().enumerate() {
            let text = serde_json::to_string(l).map_err(|e| invalid(e.to_string()))?;
            LightArray::from_json(&text).map_err(|e| invalid(format!("light array {}: {e}", k + 1)))?;
        }
        session.fairing.params();
        if session.mesh.is_relative() {
            if let Some(dir) = path.parent() {
                session.mesh = dir.join(&session.mesh);
            }
        }
        Ok(session)
    }

    /// The light arrays, validated.
    pub fn light_arrays(&self) -> Result<Vec<LightArray>, String> {
        self.lights
            .iter()
            .map(|l| {
                serde_json::to_string(l)
                    .map_err(|e| e.to_string())
                    .and_then(|t| LightArray::from_json(&t).map_err(|e| e.to_string()))
            })
            .collect()
    }

    /// Writes the session atomically, storing the mesh path relative to the file's folder when it lies
    /// inside it.
    pub fn save(&self, path: &Path) -> Result<(), SessionError> {
        let mut stored = self.clone();
        if let Some(dir) = path.parent() {
            let dir = std::fs::canonicalize(dir).unwrap_or_else(|_| dir.to_path_buf());
            let mesh = std::fs::canonicalize(&self.mesh).unwrap_or_else(|_| self.mesh.clone());
            if let Ok(relative) = mesh.strip_prefix(&dir) {
                stored.mesh = relative.to_path_buf();
            }
        }
        let text = serde_json::to_string_pretty(&stored)
            .map_err(|e| SessionError::Io { path: path.to_path_buf(), message: e.to_string() })?;
        super::io::write_files_atomically(&[super::io::OutputFile {
            path: path.to_path_buf(),
            bytes: text.into_bytes(),
        }])
        .map_err(|e| SessionError::Io { path: path.to_path_buf(), message: e.to_string() })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_session_round_trips_with_a_relative_mesh_path() {
        let dir = tempfile::tempdir().expect("tempdir");
        let mesh = dir.path().join("door.obj");
        std::fs::write(&mesh, "v 0 0 0\n").expect("write");
        let light = LightArray::new(glam::DVec3::Z, glam::DVec3::Z, glam::DVec3::X, 0.1, Some(12)).expect("light");
        let session = Session {
            version: SESSION_VERSION,
            mesh: mesh.clone(),
            lights: vec![light.to_json()],
            region: Some(RegionJson { vertices: Some(vec![3, 1, 4]), sphere: None }),
            fairing: SessionFairing::from(&FairingParams { w_diff: 33.0, ..FairingParams::default() }),
            display: serde_json::json!({"view_mode": "Reflection"}),
        };
        let path = dir.path().join("review.sheen.json");
        session.save(&path).expect("save");
        let text = std::fs::read_to_string(&path).expect("read");
        assert!(text.contains("\"mesh\": \"door.obj\""), "{text}");
        let back = Session::load(&path).expect("load");
        assert_eq!(std::fs::canonicalize(&back.mesh).ok(), std::fs::canonicalize(&mesh).ok());
        assert_eq!(back.lights, session.lights);
        assert_eq!(back.region, session.region);
        assert_eq!(back.fairing, session.fairing);
        assert_eq!(back.display, session.display);
        assert_eq!(back.fairing.params().w_diff, 33.0);
        assert_eq!(back.light_arrays().expect("lights"), vec![light]);
    }

    #[test]
    fn bad_sessions_are_clear_errors() {
        let dir = tempfile::tempdir().expect("tempdir");
        let path = dir.path().join("bad.sheen.json");
        for (text, expected) in [
            ("{", "not a Sheen session"),
            (
                r#"{"version":2,"mesh":"a.obj","lights":[],"fairing":{"method":"highlight","w_fair":1,"w_diff":10,"max_iterations":5,"epsilon":0.001}}"#,
                "version 2",
            ),
            (
                r#"{"version":1,"mesh":"a.obj","lights":[{"origin":[0,0,0],"plane_normal":[0,0,1],"direction":[0,0,1],"spacing":1}],"fairing":{"method":"highlight","w_fair":1,"w_diff":10,"max_iterations":5,"epsilon":0.001}}"#,
                "light array 1",
            ),
            (
                r#"{"version":1,"mesh":"a.obj","lights":[],"fairing":{"method":"magic","w_fair":1,"w_diff":10,"max_iterations":5,"epsilon":0.001}}"#,
                "magic",
            ),
        ] {
            std::fs::write(&path, text).expect("write");
            let e = Session::load(&path).expect_err("invalid").to_string();
            assert!(e.contains(expected), "{e}");
        }
    }
}
