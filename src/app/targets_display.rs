//! How the blue target curves and the orange movable marks are drawn (issue 15): on the demo they are dense
//! enough to cover the faired lines they are meant to be compared with.

use crate::render::{LineData, LineInstance};

/// When and how strongly the targets and movable marks are drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum TargetsDisplay {
    /// In full colour, always.
    #[default]
    Full,
    /// Faint (towards the background grey, thinner), always.
    Faint,
    /// In full colour until the region is faired, hidden after (until the region changes).
    BeforeFair,
    /// Never.
    Hidden,
}

impl TargetsDisplay {
    /// Every choice, in the order the Display panel offers them.
    pub const ALL: [TargetsDisplay; 4] =
        [TargetsDisplay::Full, TargetsDisplay::Faint, TargetsDisplay::BeforeFair, TargetsDisplay::Hidden];

    /// What the Display panel calls it.
    pub fn name(self) -> &'static str {
        match self {
            TargetsDisplay::Full => "full",
            TargetsDisplay::Faint => "faint",
            TargetsDisplay::BeforeFair => "before Fair",
            TargetsDisplay::Hidden => "hidden",
        }
    }
}

/// Share of the background grey mixed into a faint target's colour.
const FAINT_MIX: f32 = 0.65;

/// Width scale of a faint target.
const FAINT_WIDTH: f32 = 0.6;

/// Colour of the lines before the last fairing when *Show before* is on: distinct from the black of the
/// faired lines drawn over them.
pub const BEFORE_COLOR: [f32; 4] = [0.85, 0.45, 0.1, 1.0];

/// `lines` in `color`, thinner and without the pull towards the camera (so that lines drawn with one come
/// out on top), as a new set with `generation`.
pub fn recolored(lines: &LineData, color: [f32; 4], generation: u64) -> LineData {
    let instances =
        lines.instances.iter().map(|i| LineInstance { color, style: [i.style[0] * FAINT_WIDTH, 0.0], ..*i }).collect();
    LineData { generation, instances }
}

/// `lines` drawn faint, as a new set with `generation` (the renderer keeps one upload per generation).
pub fn faint(lines: &LineData, generation: u64) -> LineData {
    let grey = [0.72f32, 0.74, 0.78];
    let instances = lines
        .instances
        .iter()
        .map(|i| {
            let mut c = i.color;
            for k in 0..3 {
                c[k] += (grey[k] - c[k]) * FAINT_MIX;
            }
            // No pull towards the camera: the highlight lines, which have one, are drawn over them.
            LineInstance { color: c, style: [i.style[0] * FAINT_WIDTH, 0.0], ..*i }
        })
        .collect();
    LineData { generation, instances }
}
