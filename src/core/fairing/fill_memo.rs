//! The bi-harmonic fills of one run's target choice, kept by what determines them, so that none is made
//! twice.
//!
//! The validation fills the region held back from the hidden band at several margins; the chosen source
//! (and the baseline's tail test) then fills the region itself. Where the two grown regions coincide (a
//! small region, whose margin is the fewest rings: the held region grown by one margin is then the region
//! grown by two) the fill is the same system with the same data. The isotropic and anisotropic fills of
//! one grown region share its patch and its matrix's pattern, whose symbolic analysis costs about as much
//! as the numeric factorization. A kept fill is the one that would be made afresh, bit for bit: the key
//! holds everything the fill reads besides the surface, which is the run's own.

use std::sync::{Arc, Mutex};

use glam::DVec3;

use super::anisotropy::Anisotropy;
use super::patch::Patch;
use super::FairingError;
use crate::core::qp::SharedAnalysis;

/// The fills of one run (of one surface): one [`GrownFill`] per grown region.
#[derive(Debug, Default)]
pub struct FillMemo {
    grown: Mutex<Vec<Arc<GrownFill>>>,
}

/// One grown region of the surface: its fairing patch, its fill matrix's symbolic analysis and the
/// fills made on it, one per Laplacian.
#[derive(Debug)]
pub struct GrownFill {
    vertices: Vec<u32>,
    movable: Vec<u32>,
    /// The patch around the grown region; `None` where none can be cut (the fill is then given up).
    pub patch: Option<Patch>,
    /// The fill matrix's analysis, shared by the fills of every Laplacian (they have one pattern).
    pub analysis: SharedAnalysis,
    fills: Mutex<Vec<KeptFill>>,
}

/// A fill made with one Laplacian: all patch positions, or `None` where it could not be made.
type KeptFill = (Anisotropy, Option<Arc<Vec<DVec3>>>);

impl FillMemo {
    /// The grown region with these `vertices` and `movable` vertices (global ids, as the caller computed
    /// them), its patch cut by `cut` the first time it is asked for.
    pub fn grown(&self, vertices: Vec<u32>, movable: Vec<u32>, cut: impl FnOnce() -> Option<Patch>) -> Arc<GrownFill> {
        let find =
            |kept: &[Arc<GrownFill>]| kept.iter().find(|g| g.vertices == vertices && g.movable == movable).cloned();
        if let Some(found) = self.grown.lock().ok().and_then(|kept| find(&kept)) {
            return found;
        }
        // Cut outside the lock, so that the fills of other grown regions proceed meanwhile.
        let patch = cut();
        let Ok(mut kept) = self.grown.lock() else {
            return Arc::new(GrownFill::new(vertices, movable, patch));
        };
        if let Some(found) = find(&kept) {
            return found;
        }
        let made = Arc::new(GrownFill::new(vertices, movable, patch));
        kept.push(made.clone());
        made
    }
}

impl GrownFill {
    fn new(vertices: Vec<u32>, movable: Vec<u32>, patch: Option<Patch>) -> Self {
        Self { vertices, movable, patch, analysis: SharedAnalysis::default(), fills: Mutex::new(Vec::new()) }
    }

    /// The fill of this grown region's patch with the Laplacian of `anisotropy` (all patch positions;
    /// `None` where it cannot be made), made by `fill` the first time it is asked for. A cancelled fill is
    /// not kept.
    pub fn fill(
        &self,
        anisotropy: Anisotropy,
        fill: impl FnOnce() -> Result<Option<Vec<DVec3>>, FairingError>,
    ) -> Result<Option<Arc<Vec<DVec3>>>, FairingError> {
        let find = |kept: &[KeptFill]| kept.iter().find(|(a, _)| *a == anisotropy).map(|(_, f)| f.clone());
        if let Some(found) = self.fills.lock().ok().and_then(|kept| find(&kept)) {
            return Ok(found);
        }
        let made = fill()?.map(Arc::new);
        if let Ok(mut kept) = self.fills.lock() {
            if let Some(found) = find(&kept) {
                return Ok(found);
            }
            kept.push((anisotropy, made.clone()));
        }
        Ok(made)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_fill_is_made_once_per_grown_region_and_laplacian() {
        let memo = FillMemo::default();
        let a = memo.grown(vec![1, 2, 3], vec![2], || None);
        let b = memo.grown(vec![1, 2, 3], vec![2], || panic!("cut twice"));
        assert!(Arc::ptr_eq(&a, &b));
        let other = memo.grown(vec![1, 2, 3], vec![2, 3], || None);
        assert!(!Arc::ptr_eq(&a, &other), "another movable set is another fill");
        let made = a.fill(Anisotropy::ISOTROPIC, || Ok(Some(vec![DVec3::X]))).expect("fill");
        let again = b.fill(Anisotropy::ISOTROPIC, || panic!("filled twice")).expect("fill");
        assert_eq!(made, again);
        let soft = Anisotropy::new(DVec3::Y, 0.5);
        assert_eq!(a.fill(soft, || Ok(None)).expect("fill"), None);
        assert_eq!(a.fill(soft, || panic!("a failed fill is kept too")).expect("fill"), None);
        // A cancelled fill is not kept: the next request makes it.
        assert_eq!(other.fill(soft, || Err(FairingError::Cancelled)), Err(FairingError::Cancelled));
        assert!(other.fill(soft, || Ok(Some(vec![DVec3::Z]))).expect("fill").is_some());
    }
}
