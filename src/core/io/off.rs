//! OFF (Object File Format) reading and writing, ascii only.
//!
//! Accepts the keyword `OFF` with the Geomview prefixes `ST` (texture coordinates), `C` (colours) and `N`
//! (normals) in that order, or no keyword at all; the counts may follow the keyword on its line. `#` starts a
//! comment anywhere. Vertices are one per line: the first three numbers are the position and whatever follows
//! (normals, colours, texture coordinates, in any count) is kept verbatim and written back. Faces are
//! `n i1 .. in` followed by optional colour values, also kept verbatim; polygons are triangulated as fans for
//! the mesh and written back whole. `4OFF`, `nOFF` and binary OFF are refused with a clear message.
//!
//! Comment lines before the first vertex are written back after the keyword; later comments are dropped.
//! Extra per-vertex values (such as `NOFF` normals) are written back unchanged even when the vertex moved.

use crate::core::io::FormatError;
use glam::DVec3;

use super::tokens::shown;
use super::{Backing, RawMesh};

/// Least bytes one vertex line takes (`0 0 0` and a line end).
const MIN_VERTEX_BYTES: usize = 6;
/// Least bytes one face line takes (`3 0 1 2` and a line end).
const MIN_FACE_BYTES: usize = 8;

/// Everything read from an OFF file beyond the positions, so a save writes the file back faithfully.
#[derive(Debug, Clone)]
pub(crate) struct OffBacking {
    /// The header keyword as read (`OFF`, `COFF`, `NOFF`, ...); `OFF` when the file had none.
    keyword: String,
    /// Comment lines before the first vertex, verbatim (with their `#`).
    comments: Vec<String>,
    /// The edge count of the counts line (unused by readers, kept as read).
    edges: u64,
    /// For each vertex, the text after its three coordinates; empty when no vertex has any.
    vertex_extras: Vec<String>,
    /// `face_starts[f]..face_starts[f + 1]` index `face_indices` for polygon `f`.
    face_starts: Vec<usize>,
    /// The polygons' vertex indices, concatenated.
    face_indices: Vec<u32>,
    /// For each face, the text after its indices (colour values); empty when no face has any.
    face_extras: Vec<String>,
}

/// The content lines of an OFF file: comments removed, blank lines skipped, with line numbers and offsets.
struct Lines<'a> {
    bytes: &'a [u8],
    pos: usize,
    line: usize,
    /// Comment lines met so far, collected while `keep_comments` is set.
    comments: Vec<String>,
    keep_comments: bool,
}

impl<'a> Lines<'a> {
    /// The next line with content, as `(line number, text without comment)`.
    fn next_line(&mut self) -> Result<Option<(usize, &'a str)>, FormatError> {
        while self.pos < self.bytes.len() {
            let rest = &self.bytes[self.pos..];
            let len = rest.iter().position(|&b| b == b'\n').unwrap_or(rest.len());
            let raw = &rest[..len];
            self.pos += (len + 1).min(rest.len());
            self.line += 1;
            let content = match raw.iter().position(|&b| b == b'#') {
                Some(hash) => {
                    if self.keep_comments && raw[..hash].trim_ascii().is_empty() {
                        let comment = String::from_utf8_lossy(raw.trim_ascii()).into_owned();
                        self.comments.push(comment);
                    }
                    &raw[..hash]
                }
                None => raw,
            };
            let text = std::str::from_utf8(content.trim_ascii()).map_err(|_| {
                FormatError::Unsupported(format!("line {} is not text (binary OFF is not supported)", self.line))
            })?;
            if !text.is_empty() {
                return Ok(Some((self.line, text)));
            }
        }
        Ok(None)
    }

    /// Bytes not read yet.
    fn remaining(&self) -> usize {
        self.bytes.len() - self.pos
    }
}

/// Splits off the first `n` whitespace-separated words of `text`; returns them and the trimmed rest.
fn split_words(text: &str, n: usize) -> (Vec<&str>, &str) {
    let mut words = Vec::with_capacity(n.min(64));
    // ASCII whitespace throughout: Unicode's (which `trim_start` uses) also has the vertical tab, and a
    // mixture left a line of only "\x0b" with no words at all.
    fn skip(s: &str) -> &str {
        s.trim_start_matches(|c: char| c.is_ascii_whitespace())
    }
    let mut rest = skip(text);
    while words.len() < n && !rest.is_empty() {
        let end = rest.find(|c: char| c.is_ascii_whitespace()).unwrap_or(rest.len());
        words.push(&rest[..end]);
        rest = skip(&rest[end..]);
    }
    (words, rest)
}

/// Parses an ascii OFF file.
pub(crate) fn parse(bytes: &[u8]) -> Result<RawMesh, FormatError> {
    let mut lines = Lines { bytes, pos: 0, line: 0, comments: Vec::new(), keep_comments: true };
    let (line, first) =
        lines.next_line()?.ok_or_else(|| FormatError::Malformed("not an OFF file: it has no 'OFF' header".into()))?;
    let (words, _) = split_words(first, usize::MAX);
    let Some(&first_word) = words.first() else {
        return Err(FormatError::Malformed(format!("line {line}: not an OFF header (expected 'OFF')")));
    };
    let (keyword, mut counts) = if first_word.parse::<f64>().is_ok() {
        ("OFF".to_string(), words)
    } else {
        let keyword = first_word;
        check_keyword(keyword, line)?;
        if words.get(1).is_some_and(|w| w.eq_ignore_ascii_case("binary")) {
            return Err(FormatError::Unsupported("binary OFF is not supported".into()));
        }
        (keyword.to_string(), words[1..].to_vec())
    };
    let mut counts_line = line;
    if counts.is_empty() {
        let (line, text) = lines
            .next_line()?
            .ok_or_else(|| FormatError::Malformed("the file ends before the vertex and face counts".into()))?;
        counts = split_words(text, usize::MAX).0;
        counts_line = line;
    }
    let count = |k: usize, what: &str| -> Result<u64, FormatError> {
        let w = counts
            .get(k)
            .ok_or_else(|| FormatError::Malformed(format!("line {counts_line}: the {what} count is missing")))?;
        w.parse::<u64>().map_err(|_| {
            FormatError::Malformed(format!(
                "line {counts_line}: the {what} count '{}' is not a non-negative integer",
                shown(w.as_bytes())
            ))
        })
    };
    let (nv, nf) = (count(0, "vertex")?, count(1, "face")?);
    let edges = if counts.len() > 2 { count(2, "edge")? } else { 0 };

    let remaining = lines.remaining() as u64 + 1;
    let at_most = remaining / MIN_VERTEX_BYTES as u64;
    if nv > at_most {
        return Err(FormatError::Malformed(format!(
            "header claims {nv} vertices but the file holds at most {at_most}"
        )));
    }
    // Each count is bounded on its own (not their sum), so a malformed line gets its own precise message.
    let at_most = remaining / MIN_FACE_BYTES as u64;
    if nf > at_most {
        return Err(FormatError::Malformed(format!("header claims {nf} faces but the file holds at most {at_most}")));
    }
    if nv > u64::from(u32::MAX) {
        return Err(FormatError::TooLarge(format!("{nv} vertices is more than Sheen's 32-bit indices can address")));
    }
    // Both counts are now bounded by the file size.
    let (nv, nf) = (nv as usize, nf as usize);

    let mut positions = Vec::with_capacity(nv);
    let mut vertex_extras = Vec::with_capacity(nv);
    for v in 0..nv {
        let (line, text) = lines
            .next_line()?
            .ok_or_else(|| FormatError::Malformed(format!("the file ends after {v} of {nv} vertices (truncated?)")))?;
        lines.keep_comments = false;
        let (words, rest) = split_words(text, 3);
        if words.len() < 3 {
            return Err(FormatError::Malformed(format!(
                "line {line}: vertex {v} has {} coordinates, 3 are needed",
                words.len()
            )));
        }
        let mut p = [0.0; 3];
        for (c, w) in p.iter_mut().zip(&words) {
            *c = w.parse::<f64>().map_err(|_| {
                FormatError::Malformed(format!(
                    "line {line}: vertex {v} has a coordinate that is not a number: '{}'",
                    shown(w.as_bytes())
                ))
            })?;
        }
        positions.push(DVec3::from_array(p));
        vertex_extras.push(rest.to_string());
    }
    lines.keep_comments = false;

    let mut face_starts = Vec::with_capacity(nf + 1);
    face_starts.push(0);
    let mut face_indices = Vec::with_capacity(3 * nf);
    let mut face_extras = Vec::with_capacity(nf);
    let mut triangles = Vec::with_capacity(nf);
    for f in 0..nf {
        let (line, text) = lines
            .next_line()?
            .ok_or_else(|| FormatError::Malformed(format!("the file ends after {f} of {nf} faces (truncated?)")))?;
        let (first, rest) = split_words(text, 1);
        let n = first.first().and_then(|w| w.parse::<u64>().ok()).ok_or_else(|| {
            FormatError::Malformed(format!(
                "line {line}: face {f} does not start with its vertex count: '{}'",
                shown(text.as_bytes())
            ))
        })?;
        if n < 3 {
            return Err(FormatError::Malformed(format!(
                "line {line}: face {f} has {n} vertices; a face needs at least 3"
            )));
        }
        // Count before allocating: `n` comes from the file.
        let available = rest.split_ascii_whitespace().count();
        if (available as u64) < n {
            return Err(FormatError::Malformed(format!(
                "line {line}: face {f} lists {n} vertices but only {available} indices follow"
            )));
        }
        let (words, extra) = split_words(rest, n as usize);
        let start = face_indices.len();
        for w in words {
            let i = w.parse::<i64>().map_err(|_| {
                FormatError::Malformed(format!(
                    "line {line}: face {f} has a vertex index that is not an integer: '{}'",
                    shown(w.as_bytes())
                ))
            })?;
            if i < 0 {
                return Err(FormatError::BadReference(format!(
                    "line {line}: face {f} has a negative vertex index {i}"
                )));
            }
            if i as u64 >= nv as u64 {
                return Err(FormatError::BadReference(format!(
                    "line {line}: face {f} refers to vertex {i}, but the file has only {nv} vertices"
                )));
            }
            face_indices.push(i as u32);
        }
        let polygon = &face_indices[start..];
        for k in 1..polygon.len() - 1 {
            triangles.push([polygon[0], polygon[k], polygon[k + 1]]);
        }
        face_starts.push(face_indices.len());
        face_extras.push(extra.to_string());
    }

    let mut warnings = Vec::new();
    let mut trailing = 0usize;
    while lines.next_line()?.is_some() {
        trailing += 1;
    }
    if trailing > 0 {
        warnings.push(format!("{trailing} lines after the last face were ignored"));
    }
    if vertex_extras.iter().all(String::is_empty) {
        vertex_extras = Vec::new();
    }
    if face_extras.iter().all(String::is_empty) {
        face_extras = Vec::new();
    }
    let backing =
        OffBacking { keyword, comments: lines.comments, edges, vertex_extras, face_starts, face_indices, face_extras };
    Ok(RawMesh { positions, triangles, weld_exact: false, warnings, backing: Backing::Off(backing) })
}

/// Checks the header keyword: `[ST][C][N]OFF`, any case; names what is not supported.
fn check_keyword(keyword: &str, line: usize) -> Result<(), FormatError> {
    let not_off = || {
        FormatError::Malformed(format!(
            "not an OFF file: line {line} starts with '{}', not 'OFF'",
            shown(keyword.as_bytes())
        ))
    };
    let split = keyword.len().checked_sub(3).filter(|&i| keyword.is_char_boundary(i)).ok_or_else(not_off)?;
    let (prefix, off) = keyword.split_at(split);
    if !off.eq_ignore_ascii_case("OFF") {
        return Err(not_off());
    }
    // Geomview's `nOFF` (lower-case n) announces a dimension line; `NOFF` announces normals.
    if prefix.ends_with('n') && off == "OFF" {
        return Err(FormatError::Unsupported(format!("'{keyword}' (OFF with a dimension line) is not supported")));
    }
    let upper = prefix.to_ascii_uppercase();
    let mut rest = upper.as_str();
    for part in ["ST", "C", "N"] {
        rest = rest.strip_prefix(part).unwrap_or(rest);
    }
    match rest {
        "" => Ok(()),
        "4" => Err(FormatError::Unsupported(format!("'{keyword}' (4-dimensional OFF) is not supported"))),
        _ => Err(FormatError::Malformed(format!("unknown OFF keyword '{}'", shown(keyword.as_bytes())))),
    }
}

/// Writes an ascii OFF file.
///
/// With a backing, writes the loaded file back (keyword, header comments, polygons, extra vertex and face
/// values) with `positions` (one per file vertex; `triangles` is ignored). Without one (a format conversion),
/// writes `OFF` with the triangles. Coordinates use `f64` shortest round-trip formatting.
/// `normals` (unit normal and changed flag per file vertex), when given with a backing whose keyword has the
/// `N` prefix, replace the stored normals (the first three values after the coordinates) of changed vertices.
pub(crate) fn write(
    backing: Option<&OffBacking>,
    positions: &[DVec3],
    triangles: &[[u32; 3]],
    normals: Option<(&[DVec3], &[bool])>,
) -> Vec<u8> {
    let mut s = String::with_capacity(64 + 60 * positions.len() + 24 * triangles.len());
    let extra = |list: &[String], i: usize| list.get(i).filter(|e| !e.is_empty()).map(|e| format!(" {e}"));
    match backing {
        Some(b) => {
            let faces = b.face_starts.len().saturating_sub(1);
            s.push_str(&b.keyword);
            s.push('\n');
            for c in &b.comments {
                s.push_str(c);
                s.push('\n');
            }
            s.push_str(&format!("{} {faces} {}\n", positions.len(), b.edges));
            let prefix = b.keyword.to_ascii_uppercase();
            let has_normals = prefix.strip_suffix("OFF").is_some_and(|p| p.contains('N'));
            for (i, p) in positions.iter().enumerate() {
                s.push_str(&format!("{} {} {}", p.x, p.y, p.z));
                let replaced = match normals {
                    Some((n, changed)) if has_normals && changed.get(i) == Some(&true) && n[i] != DVec3::ZERO => {
                        b.vertex_extras.get(i).and_then(|e| {
                            let rest: Vec<&str> = e.split_whitespace().skip(3).collect();
                            (e.split_whitespace().count() >= 3).then(|| {
                                let mut t = format!(" {} {} {}", n[i].x, n[i].y, n[i].z);
                                for r in rest {
                                    t.push(' ');
                                    t.push_str(r);
                                }
                                t
                            })
                        })
                    }
                    _ => None,
                };
                s.push_str(&replaced.or_else(|| extra(&b.vertex_extras, i)).unwrap_or_default());
                s.push('\n');
            }
            for f in 0..faces {
                let polygon = b.face_indices.get(b.face_starts[f]..b.face_starts[f + 1]).unwrap_or_default();
                s.push_str(&polygon.len().to_string());
                for i in polygon {
                    s.push_str(&format!(" {i}"));
                }
                s.push_str(&extra(&b.face_extras, f).unwrap_or_default());
                s.push('\n');
            }
        }
        None => {
            s.push_str(&format!("OFF\n{} {} 0\n", positions.len(), triangles.len()));
            for p in positions {
                s.push_str(&format!("{} {} {}\n", p.x, p.y, p.z));
            }
            for [a, b, c] in triangles {
                s.push_str(&format!("3 {a} {b} {c}\n"));
            }
        }
    }
    s.into_bytes()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn backing(raw: &RawMesh) -> &OffBacking {
        match &raw.backing {
            Backing::Off(b) => b,
            _ => panic!("not an OFF backing"),
        }
    }

    #[test]
    fn quad_with_colours_comments_and_inline_counts() {
        let text = "# made by hand\nCOFF 4 1 0 # counts here\n0 0 0 255 0 0 255\n1 0 0 0 255 0 255\n\n\
            1 1 0 0 0 255 255\n0 1 0.25 9 9 9 # comment\n4 0 1 2 3 1 0 0\n";
        let raw = parse(text.as_bytes()).unwrap();
        assert_eq!(raw.triangles, vec![[0, 1, 2], [0, 2, 3]]);
        assert_eq!(raw.positions[3], DVec3::new(0.0, 1.0, 0.25));
        let out = String::from_utf8(write(Some(backing(&raw)), &raw.positions, &[], None)).unwrap();
        assert_eq!(
            out,
            "COFF\n# made by hand\n4 1 0\n0 0 0 255 0 0 255\n1 0 0 0 255 0 255\n1 1 0 0 0 255 255\n0 1 0.25 9 9 9\n\
             4 0 1 2 3 1 0 0\n"
        );
        let again = parse(out.as_bytes()).unwrap();
        assert_eq!(again.positions, raw.positions);
        assert_eq!(again.triangles, raw.triangles);
    }

    #[test]
    fn keywords() {
        for k in ["OFF", "off", "COFF", "NOFF", "CNOFF", "STOFF", "STCNOFF"] {
            assert!(check_keyword(k, 1).is_ok(), "{k}");
        }
        assert!(check_keyword("4OFF", 1).unwrap_err().to_string().contains("4-dimensional"));
        assert!(check_keyword("nOFF", 1).unwrap_err().to_string().contains("dimension"));
        assert!(check_keyword("PLY", 1).unwrap_err().to_string().contains("not an OFF file"));
        let e = parse(b"OFF BINARY\n").err().unwrap().to_string();
        assert_eq!(e, "binary OFF is not supported");
    }

    #[test]
    fn errors() {
        let cases: [(&str, &str); 10] = [
            ("OFF\n", "counts"),
            ("OFF\n3 1\n0.0000000 0.0000000 0.0000000\n1.0000000 0.0000000 0.0000000\n", "after 2 of 3 vertices"),
            ("OFF\n3 1\n0 0 0\n1 0 0\n", "header claims 3 vertices but the file holds at most 2"),
            ("OFF\n3 1\n0 0 0\n1 0\n0 1 0\n3 0 1 2\n", "line 4: vertex 1 has 2 coordinates"),
            ("OFF\n3 1\n0 0 0\n1 0 x\n0 1 0\n3 0 1 2\n", "'x'"),
            ("OFF\n3 1\n0 0 0\n1 0 0\n0 1 0\n2 0 1\n", "2 vertices"),
            ("OFF\n3 1\n0 0 0\n1 0 0\n0 1 0\n3 0 -1 2\n", "negative"),
            ("OFF\n3 1\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n", "refers to vertex 7"),
            ("OFF\n3 1\n0 0 0\n1 0 0\n0 1 0\n5 0 1 2\n", "lists 5 vertices but only 3 indices"),
            ("OFF\n1000000000 1 0\n0 0 0\n", "header claims 1000000000 vertices but the file holds at most 1"),
        ];
        for (text, want) in cases {
            let e = parse(text.as_bytes()).err().unwrap().to_string();
            assert!(e.contains(want), "{e:?} should mention {want:?}");
        }
    }

    #[test]
    fn fresh_write() {
        let p = [DVec3::new(0.1, 0.2, 0.3), DVec3::X, DVec3::Y];
        let out = String::from_utf8(write(None, &p, &[[0, 1, 2]], None)).unwrap();
        assert_eq!(out, "OFF\n3 1 0\n0.1 0.2 0.3\n1 0 0\n0 1 0\n3 0 1 2\n");
    }
}
