//! Wavefront OBJ reading and writing.
//!
//! Sheen parses OBJ itself instead of through `tobj`: tobj renumbers vertices per object in order of first
//! use and does not report where each `v` line sits in the text, and a faithful save needs both the file's
//! `v` order and the byte span of every `v` line (it rewrites only those, and only for moved vertices).
//! The tests cross-check this parser against tobj.

use crate::core::io::FormatError;
use glam::DVec3;

use super::{Backing, RawMesh, SaveContext};

/// Where a `v` line sits in the original text.
#[derive(Debug, Clone, Copy)]
struct VertexSpan {
    /// Byte offset of the `v` keyword.
    start: usize,
    /// Byte offset just after the z coordinate; anything after it (w, colours, comments) is kept.
    coords_end: usize,
}

/// The original OBJ text and the location of every `v` line in it.
#[derive(Debug, Clone)]
pub(crate) struct ObjBacking {
    text: Vec<u8>,
    spans: Vec<VertexSpan>,
    /// Set once the text was let go ([`ObjBacking::release_text`]): the file's length and hash, to check
    /// that the file read again at the save is still the one loaded.
    released: Option<(usize, u64)>,
}

/// A hash of file contents (to notice a file that changed on disk; not for security).
fn fingerprint(bytes: &[u8]) -> (usize, u64) {
    use std::hash::Hasher;
    let mut h = std::collections::hash_map::DefaultHasher::new();
    h.write(bytes);
    (bytes.len(), h.finish())
}

impl ObjBacking {
    /// Lets go of the text (as large as the file) until the save, which reads the file again.
    pub(crate) fn release_text(&mut self) {
        if self.released.is_none() {
            self.released = Some(fingerprint(&self.text));
            self.text = Vec::new();
        }
    }

    /// The original text: kept, or read again from `path` and checked against the fingerprint.
    pub(crate) fn text(&self, path: &std::path::Path) -> Result<std::borrow::Cow<'_, [u8]>, String> {
        let Some(expected) = self.released else { return Ok(std::borrow::Cow::Borrowed(&self.text)) };
        let bytes =
            std::fs::read(path).map_err(|e| format!("could not read the input {} again: {e}", path.display()))?;
        if fingerprint(&bytes) != expected {
            return Err(format!(
                "the input {} changed on disk since it was loaded; not saving over its layout",
                path.display()
            ));
        }
        Ok(std::borrow::Cow::Owned(bytes))
    }
}

/// One logical line (continuations with a trailing backslash joined), with its start offset.
struct Line<'a> {
    number: usize,
    /// Tokens with their start and end offsets in the file.
    tokens: Vec<(&'a [u8], usize, usize)>,
}

/// Splits `bytes` into logical lines of whitespace-separated tokens, dropping `#` comments.
fn lines(bytes: &[u8]) -> impl Iterator<Item = Line<'_>> {
    let mut pos = 0usize;
    let mut number = 0usize;
    std::iter::from_fn(move || {
        if pos >= bytes.len() {
            return None;
        }
        number += 1;
        let first_number = number;
        let mut tokens = Vec::new();
        let mut i = pos;
        let mut in_comment = false;
        loop {
            if i >= bytes.len() {
                pos = i;
                break;
            }
            let c = bytes[i];
            if c == b'\n' {
                pos = i + 1;
                break;
            }
            if in_comment {
                i += 1;
                continue;
            }
            if c == b'#' {
                in_comment = true;
                i += 1;
                continue;
            }
            // A backslash followed by the end of the line joins the next line.
            if c == b'\\' {
                let mut j = i + 1;
                while j < bytes.len() && (bytes[j] == b'\r' || bytes[j] == b' ' || bytes[j] == b'\t') {
                    j += 1;
                }
                if j >= bytes.len() || bytes[j] == b'\n' {
                    i = j + 1;
                    number += 1;
                    continue;
                }
            }
            if c.is_ascii_whitespace() {
                i += 1;
                continue;
            }
            let tok_start = i;
            while i < bytes.len() && !bytes[i].is_ascii_whitespace() && bytes[i] != b'#' {
                i += 1;
            }
            tokens.push((&bytes[tok_start..i], tok_start, i));
        }
        Some(Line { number: first_number, tokens })
    })
}

/// Parses a coordinate token.
fn parse_f64(token: &[u8]) -> Option<f64> {
    std::str::from_utf8(token).ok()?.parse::<f64>().ok()
}

/// Resolves an OBJ vertex reference (`7`, `7/2`, `7//3`, `-1/...`) against the `v` count seen so far.
fn vertex_ref(token: &[u8], seen: usize) -> Result<u32, FormatError> {
    let head = token.split(|&c| c == b'/').next().unwrap_or(token);
    let text = std::str::from_utf8(head).map_err(|_| FormatError::Malformed("face index is not text".to_string()))?;
    let index: i64 =
        text.parse().map_err(|_| FormatError::Malformed(format!("face index `{text}` is not an integer")))?;
    let resolved = if index > 0 {
        index - 1
    } else if index < 0 {
        seen as i64 + index
    } else {
        return Err(FormatError::BadReference("face index 0 is invalid (OBJ indices start at 1)".into()));
    };
    if resolved < 0 || resolved >= seen as i64 {
        return Err(FormatError::BadReference(format!(
            "face index {index} refers to a vertex that is not defined before it ({seen} are)"
        )));
    }
    Ok(resolved as u32)
}

/// Parses OBJ text: `v` lines in file order become the file vertices; `f` polygons are triangulated as fans.
/// `bytes` themselves are kept for the save (a copy would be as big as the file, at the moment the load's
/// memory peaks).
pub(crate) fn parse_owned(bytes: Vec<u8>) -> Result<RawMesh, FormatError> {
    let (positions, triangles, warnings, spans) = parse_text(&bytes)?;
    Ok(RawMesh {
        positions,
        triangles,
        weld_exact: false,
        warnings,
        backing: Backing::Obj(ObjBacking { text: bytes, spans, released: None }),
    })
}

/// What [`parse_owned`] reads from the text: positions, triangles, warnings and the spans of the `v` lines.
type Parsed = (Vec<DVec3>, Vec<[u32; 3]>, Vec<String>, Vec<VertexSpan>);

fn parse_text(bytes: &[u8]) -> Result<Parsed, FormatError> {
    let mut positions = Vec::new();
    let mut spans = Vec::new();
    let mut triangles = Vec::new();
    let mut polygon = Vec::new();
    let mut skipped_elements = 0usize;
    for line in lines(bytes) {
        let Some(&(keyword, _, _)) = line.tokens.first() else { continue };
        match keyword {
            b"v" => {
                if line.tokens.len() < 4 {
                    return Err(FormatError::Malformed(format!(
                        "line {}: a vertex needs three coordinates",
                        line.number
                    )));
                }
                let mut xyz = [0.0; 3];
                for (k, value) in xyz.iter_mut().enumerate() {
                    let (tok, _, _) = line.tokens[k + 1];
                    *value = parse_f64(tok).ok_or_else(|| {
                        FormatError::Malformed(format!(
                            "line {}: `{}` is not a number",
                            line.number,
                            String::from_utf8_lossy(tok)
                        ))
                    })?;
                }
                let p = DVec3::from_array(xyz);
                if !p.is_finite() {
                    return Err(FormatError::NotFinite(format!(
                        "line {}: vertex {} has a non-finite coordinate",
                        line.number,
                        positions.len() + 1
                    )));
                }
                positions.push(p);
                spans.push(VertexSpan { start: line.tokens[0].1, coords_end: line.tokens[3].2 });
            }
            b"f" => {
                polygon.clear();
                for &(tok, _, _) in &line.tokens[1..] {
                    polygon.push(
                        vertex_ref(tok, positions.len()).map_err(|e| e.context(format!("line {}", line.number)))?,
                    );
                }
                if polygon.len() < 3 {
                    return Err(FormatError::Malformed(format!(
                        "line {}: a face needs at least three vertices",
                        line.number
                    )));
                }
                for k in 1..polygon.len() - 1 {
                    triangles.push([polygon[0], polygon[k], polygon[k + 1]]);
                }
            }
            b"l" | b"p" | b"curv" | b"curv2" | b"surf" => skipped_elements += 1,
            _ => {}
        }
    }
    let mut warnings = Vec::new();
    if skipped_elements > 0 {
        warnings.push(format!("{skipped_elements} point, line or free-form elements were ignored"));
    }
    if positions.is_empty() {
        return Err(FormatError::Empty("no vertices (`v` lines) found: not an OBJ mesh".into()));
    }
    Ok((positions, triangles, warnings, spans))
}

/// Formats an f64 so it reads back as the same number (shortest round-trip representation).
pub(crate) fn fmt_f64(x: f64) -> String {
    let s = format!("{x:?}");
    s.strip_suffix(".0").map(str::to_string).unwrap_or(s)
}

/// Rewrites the coordinates of moved vertices in the original text; every other byte is kept.
///
/// `text` is the original file ([`ObjBacking::text`]).
pub(crate) fn write(backing: &ObjBacking, text: &[u8], ctx: &SaveContext) -> Vec<u8> {
    let mut out = Vec::with_capacity(text.len() + 64);
    let mut copied = 0usize;
    for (i, span) in backing.spans.iter().enumerate() {
        if !ctx.moved[i] {
            continue;
        }
        let p = ctx.positions[i];
        out.extend_from_slice(&text[copied..span.start]);
        out.extend_from_slice(format!("v {} {} {}", fmt_f64(p.x), fmt_f64(p.y), fmt_f64(p.z)).as_bytes());
        copied = span.coords_end;
    }
    out.extend_from_slice(&text[copied..]);
    out
}

/// Writes a new OBJ with only vertices and triangles (for a conversion from another format).
pub(crate) fn write_fresh(positions: &[DVec3], triangles: &[[u32; 3]]) -> Vec<u8> {
    let mut out = String::with_capacity(positions.len() * 60 + triangles.len() * 30);
    out.push_str("# written by Sheen\n");
    for p in positions {
        out.push_str(&format!("v {} {} {}\n", fmt_f64(p.x), fmt_f64(p.y), fmt_f64(p.z)));
    }
    for t in triangles {
        out.push_str(&format!("f {} {} {}\n", t[0] + 1, t[1] + 1, t[2] + 1));
    }
    out.into_bytes()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse_ok(text: &str) -> RawMesh {
        match parse_owned(text.as_bytes().to_vec()) {
            Ok(raw) => raw,
            Err(e) => panic!("parse failed: {e}"),
        }
    }

    #[test]
    fn negative_indices_continuations_and_polygons() {
        let raw = parse_ok("v 0 0 0\nv 1 0 0\nv 1 1 0 # c\nv 0 1 \\\n 0\nf -4/1/1 -3//2 -2 \\\n -1\n");
        assert_eq!(raw.positions.len(), 4);
        assert_eq!(raw.positions[3], DVec3::new(0.0, 1.0, 0.0));
        assert_eq!(raw.triangles, vec![[0, 1, 2], [0, 2, 3]]);
    }

    #[test]
    fn errors_name_the_line() {
        let e = parse_owned(b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 0\n".to_vec())
            .err()
            .map(|e| e.to_string())
            .unwrap_or_default();
        assert!(e.contains("line 4") && e.contains("index 0"), "{e}");
        let e = parse_owned(b"v 0 0 0\nv 1 x 0\n".to_vec()).err().map(|e| e.to_string()).unwrap_or_default();
        assert!(e.contains("line 2") && e.contains("not a number"), "{e}");
        let e = parse_owned(b"v 0 0 0\nf 1 2 3\n".to_vec()).err().map(|e| e.to_string()).unwrap_or_default();
        assert!(e.contains("not defined"), "{e}");
        let e = parse_owned(b"v 0 0 nan\n".to_vec()).err().map(|e| e.to_string()).unwrap_or_default();
        assert!(e.contains("non-finite"), "{e}");
        let e = parse_owned(b"\x00\x01garbage\xff".to_vec()).err().map(|e| e.to_string()).unwrap_or_default();
        assert!(e.contains("no vertices"), "{e}");
    }

    #[test]
    fn fmt_round_trips() {
        for x in [0.1, -0.0, 1e-300, 123456789.12345679, 1.0 / 3.0, 5e20, 2.0] {
            assert_eq!(fmt_f64(x).parse::<f64>().ok(), Some(x));
        }
    }
}
