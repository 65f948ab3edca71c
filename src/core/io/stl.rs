//! STL reading and writing, ascii and binary.
//!
//! STL stores every facet with its own three corners, so a file vertex here is a facet corner (three per facet,
//! in file order); the parser asks the dispatcher to weld corners with bit-identical positions, which turns the
//! triangle soup into a connected mesh. Binary STL is told apart from ascii by its size (84 bytes plus 50 per
//! facet, as its header count says), because many binary files begin with the word `solid` too.
//!
//! Binary coordinates are `f32`; ascii coordinates are read as `f64` and written back with `f64` shortest
//! round-trip formatting, so an ascii file loses nothing it had. Facet normals are not read; they are
//! recomputed from the positions on writing. The 80-byte binary header and the per-facet attribute words are
//! not kept (a save writes a Sheen header and zero attributes).

use crate::core::io::FormatError;
use glam::{DVec3, Vec3};

use super::tokens::{shown, Tokens};
use super::{Backing, RawMesh};

/// Size of the binary header plus the facet count.
const BINARY_PREFIX: usize = 84;
/// Size of one binary facet record: normal, three corners, attribute word.
const BINARY_FACET: usize = 50;

/// What a faithful STL save needs: the encoding and the facets.
#[derive(Debug, Clone)]
pub(crate) struct StlBacking {
    /// Whether the file was binary (a save keeps the encoding).
    pub binary: bool,
    /// The facets in file vertex indices: facet `i` is `[3i, 3i + 1, 3i + 2]`. Kept explicitly so facets the
    /// dispatcher drops (repeated corners) are still written back.
    pub triangles: Vec<[u32; 3]>,
}

/// Parses an STL file, binary or ascii.
///
/// Binary when the size is exactly what the facet count at offset 80 implies; otherwise ascii when the text
/// starts with `solid`; otherwise an error that says why neither fits.
pub(crate) fn parse(bytes: &[u8]) -> Result<RawMesh, FormatError> {
    let binary_size = binary_size(bytes);
    if let Some((count, expected)) = binary_size {
        if expected == bytes.len() as u64 {
            return parse_binary(bytes, count);
        }
    }
    // Text that contains bytes no ascii STL has is a binary file whose size does not match its header.
    if starts_with_solid(bytes) && !(binary_size.is_some() && looks_binary(bytes)) {
        return parse_ascii(bytes).map_err(|e| e.context("ascii STL"));
    }
    match binary_size {
        Some((count, expected)) => Err(FormatError::Malformed(format!(
            "binary STL is truncated or corrupt: the header's {count} facets need {expected} bytes, the file has {}",
            bytes.len()
        ))),
        None => Err(FormatError::Malformed(format!(
            "not an STL file: it does not start with 'solid' and is too short for binary STL ({} bytes, at least \
             {BINARY_PREFIX} needed)",
            bytes.len()
        ))),
    }
}

/// Writes an STL file (binary or ascii) of `triangles` over `positions`, with normals computed from the corners.
///
/// Binary coordinates are rounded to `f32`; ascii coordinates are written with `f64` shortest round-trip
/// formatting. Triangles referring to a missing position are written with zero corners rather than panicking
/// (the dispatcher never passes such triangles).
pub(crate) fn write(binary: bool, positions: &[DVec3], triangles: &[[u32; 3]]) -> Vec<u8> {
    let corner = |i: u32| positions.get(i as usize).copied().unwrap_or(DVec3::ZERO);
    let facets = triangles.iter().map(|t| {
        let [a, b, c] = t.map(corner);
        ((b - a).cross(c - a).normalize_or_zero(), [a, b, c])
    });
    if binary {
        let mut out = Vec::with_capacity(BINARY_PREFIX + BINARY_FACET * triangles.len());
        let mut header = [0u8; 80];
        let title = b"Sheen binary STL";
        header[..title.len()].copy_from_slice(title);
        out.extend_from_slice(&header);
        // A mesh with more than u32::MAX triangles cannot be expressed in binary STL; the count saturates.
        out.extend_from_slice(&u32::try_from(triangles.len()).unwrap_or(u32::MAX).to_le_bytes());
        for (normal, corners) in facets.take(u32::MAX as usize) {
            for v in std::iter::once(normal).chain(corners) {
                let v = v.as_vec3();
                for c in [v.x, v.y, v.z] {
                    out.extend_from_slice(&c.to_le_bytes());
                }
            }
            out.extend_from_slice(&0u16.to_le_bytes());
        }
        out
    } else {
        let mut s = String::with_capacity(64 + 200 * triangles.len());
        s.push_str("solid sheen\n");
        for (normal, corners) in facets {
            let n = normal.as_vec3();
            s.push_str(&format!("  facet normal {:e} {:e} {:e}\n    outer loop\n", n.x, n.y, n.z));
            for p in corners {
                s.push_str(&format!("      vertex {:e} {:e} {:e}\n", p.x, p.y, p.z));
            }
            s.push_str("    endloop\n  endfacet\n");
        }
        s.push_str("endsolid sheen\n");
        s.into_bytes()
    }
}

/// The facet count at offset 80 and the file size it implies, when the file is long enough to have them.
fn binary_size(bytes: &[u8]) -> Option<(u32, u64)> {
    let count = u32::from_le_bytes(bytes.get(80..84)?.try_into().ok()?);
    Some((count, BINARY_PREFIX as u64 + BINARY_FACET as u64 * u64::from(count)))
}

/// Whether the text begins with `solid` (any case) after optional whitespace and a UTF-8 byte order mark.
fn starts_with_solid(bytes: &[u8]) -> bool {
    let bytes = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes);
    let start = bytes.iter().position(|b| !b.is_ascii_whitespace()).unwrap_or(bytes.len());
    bytes[start..].get(..5).is_some_and(|w| w.eq_ignore_ascii_case(b"solid"))
}

/// Whether the bytes contain something no ascii STL has (a NUL or other control byte).
fn looks_binary(bytes: &[u8]) -> bool {
    bytes.iter().any(|&b| b < 0x20 && !b.is_ascii_whitespace())
}

/// Reads a binary STL whose size has already been checked against `count`.
fn parse_binary(bytes: &[u8], count: u32) -> Result<RawMesh, FormatError> {
    let count = count as usize;
    let corners = count.checked_mul(3).filter(|&n| n <= u32::MAX as usize).ok_or_else(|| {
        FormatError::TooLarge(format!(
            "binary STL has {count} facets, more than Sheen's 32-bit vertex indices can address"
        ))
    })?;
    let mut positions = Vec::with_capacity(corners);
    let body = bytes.get(BINARY_PREFIX..).unwrap_or_default();
    for record in body.chunks_exact(BINARY_FACET).take(count) {
        // Skip the 12-byte normal; read the three corners.
        for corner in record[12..48].chunks_exact(12) {
            let f = |k: usize| f32::from_le_bytes([corner[k], corner[k + 1], corner[k + 2], corner[k + 3]]);
            positions.push(Vec3::new(f(0), f(4), f(8)).as_dvec3());
        }
    }
    if positions.len() != corners {
        return Err(FormatError::Malformed(format!(
            "binary STL is truncated: {count} facets need {} bytes, the file has {}",
            BINARY_PREFIX + BINARY_FACET * count,
            bytes.len()
        )));
    }
    Ok(raw(positions, true, Vec::new()))
}

/// Builds the parser output for `positions` (three corners per facet).
fn raw(positions: Vec<DVec3>, binary: bool, warnings: Vec<String>) -> RawMesh {
    let triangles: Vec<[u32; 3]> = (0..positions.len() as u32 / 3).map(|f| [3 * f, 3 * f + 1, 3 * f + 2]).collect();
    RawMesh {
        positions,
        triangles: triangles.clone(),
        weld_exact: true,
        warnings,
        backing: Backing::Stl(StlBacking { binary, triangles }),
    }
}

/// Reads an ascii STL: any number of `solid ... endsolid` blocks of triangular facets.
fn parse_ascii(bytes: &[u8]) -> Result<RawMesh, FormatError> {
    let mut tokens = Tokens::new(bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes));
    let mut positions: Vec<DVec3> = Vec::new();
    let mut warnings = Vec::new();
    let mut facet = 0usize;
    'solids: loop {
        match tokens.next_token() {
            None => break,
            Some(t) if t.text.eq_ignore_ascii_case(b"solid") => tokens.skip_name(&[b"facet", b"endsolid"]),
            Some(t) => {
                return Err(FormatError::Malformed(format!(
                    "line {}: expected 'solid', found '{}'",
                    t.line,
                    shown(t.text)
                )));
            }
        }
        loop {
            let t = match tokens.next_token() {
                Some(t) => t,
                None => {
                    warnings.push("the ascii STL ends without 'endsolid'".to_string());
                    break 'solids;
                }
            };
            if t.text.eq_ignore_ascii_case(b"endsolid") {
                tokens.skip_name(&[b"solid"]);
                break;
            }
            if !t.text.eq_ignore_ascii_case(b"facet") {
                return Err(FormatError::Malformed(format!(
                    "line {}: expected 'facet' or 'endsolid', found '{}'",
                    t.line,
                    shown(t.text)
                )));
            }
            let context = format!("in facet {facet}");
            tokens.expect("normal", &format!("after 'facet' ({context})"))?;
            for axis in ["x", "y", "z"] {
                tokens.number(&format!("normal {axis}"), &context)?;
            }
            tokens.expect("outer", &context)?;
            tokens.expect("loop", &context)?;
            let mut corners = 0usize;
            loop {
                let t = tokens.next_token().ok_or_else(|| {
                    FormatError::Malformed(format!("the file ends inside facet {facet} (truncated?)"))
                })?;
                if t.text.eq_ignore_ascii_case(b"endloop") {
                    break;
                }
                if !t.text.eq_ignore_ascii_case(b"vertex") {
                    return Err(FormatError::Malformed(format!(
                        "line {}: expected 'vertex' or 'endloop' in facet {facet}, found '{}'",
                        t.line,
                        shown(t.text)
                    )));
                }
                let mut p = [0.0; 3];
                for (c, axis) in p.iter_mut().zip(["x", "y", "z"]) {
                    *c = tokens.number(&format!("vertex {axis}"), &context)?;
                }
                corners += 1;
                if corners <= 3 {
                    positions.push(DVec3::from_array(p));
                }
            }
            if corners != 3 {
                return Err(FormatError::Malformed(format!(
                    "facet {facet} has {corners} vertices; STL facets must be triangles"
                )));
            }
            tokens.expect("endfacet", &context)?;
            facet += 1;
            if positions.len() > u32::MAX as usize - 3 {
                return Err(FormatError::TooLarge(
                    "the file has more corners than Sheen's 32-bit vertex indices can address".into(),
                ));
            }
        }
    }
    Ok(raw(positions, false, warnings))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tetra() -> (Vec<DVec3>, Vec<[u32; 3]>) {
        let p = vec![
            DVec3::new(0.0, 0.0, 0.0),
            DVec3::new(1.0, 0.0, 0.0),
            DVec3::new(0.0, 1.0, 0.0),
            DVec3::new(0.0, 0.0, 1.0),
        ];
        (p, vec![[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]])
    }

    #[test]
    fn binary_round_trip() {
        let (p, t) = tetra();
        let bytes = write(true, &p, &t);
        assert_eq!(bytes.len(), 84 + 50 * 4);
        let raw = parse(&bytes).unwrap();
        assert_eq!(raw.positions.len(), 12);
        assert!(raw.weld_exact);
        assert_eq!(raw.positions[3], p[0]);
        assert_eq!(raw.positions[5], p[3]);
        assert!(matches!(raw.backing, Backing::Stl(StlBacking { binary: true, .. })));
    }

    #[test]
    fn binary_normal_is_unit_or_zero() {
        let (p, t) = tetra();
        let bytes = write(true, &p, &[t[0], [0, 0, 1]]);
        let f = |o: usize| f32::from_le_bytes(bytes[o..o + 4].try_into().unwrap());
        assert_eq!((f(84), f(88), f(92)), (0.0, 0.0, -1.0));
        assert_eq!((f(134), f(138), f(142)), (0.0, 0.0, 0.0));
    }

    #[test]
    fn ascii_round_trip_is_exact_in_f64() {
        let p = vec![DVec3::new(0.1, 1e-300, -3.25), DVec3::new(1.0 / 3.0, 2.0, 0.0), DVec3::new(0.0, 5e7, 1.0)];
        let bytes = write(false, &p, &[[0, 1, 2]]);
        let raw = parse(&bytes).unwrap();
        assert_eq!(raw.positions, p);
        assert!(matches!(raw.backing, Backing::Stl(StlBacking { binary: false, .. })));
    }

    #[test]
    fn binary_starting_with_solid_is_binary() {
        let (p, t) = tetra();
        let mut bytes = write(true, &p, &t);
        bytes[..11].copy_from_slice(b"solid cube ");
        let raw = parse(&bytes).unwrap();
        assert_eq!(raw.positions.len(), 12);
    }

    #[test]
    fn truncated_binary_names_sizes() {
        let (p, t) = tetra();
        let bytes = write(true, &p, &t);
        let e = parse(&bytes[..bytes.len() - 7]).err().unwrap().to_string();
        assert!(e.contains("284") && e.contains("277"), "{e}");
        // Same when the header happens to start with "solid".
        let mut bytes = bytes[..200].to_vec();
        bytes[..5].copy_from_slice(b"solid");
        let e = parse(&bytes).err().unwrap().to_string();
        assert!(e.contains("284") && e.contains("200"), "{e}");
    }

    #[test]
    fn ascii_tolerant_syntax() {
        let text = b"  SOLID my part\r\nFacet Normal 0 0 1\nOUTER LOOP\nvertex 0 0 0 vertex 1 0 0\n\tvertex 0 1 0\n\
            ENDLOOP endfacet\nendsolid my part\nsolid two\nfacet normal nan nan nan outer loop vertex 0 0 0 \
            vertex 1 0 0 vertex 0 0 1 endloop endfacet endsolid";
        let raw = parse(text).unwrap();
        assert_eq!(raw.triangles.len(), 2);
        assert!(raw.warnings.is_empty());
    }

    #[test]
    fn ascii_errors() {
        let cases: [(&[u8], &str); 6] = [
            (b"solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0", "truncated"),
            (b"solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 zero 0\n", "'zero'"),
            (b"solid x\nfacet normal 0 0 1 outer loop vertex 0 0 0 vertex 1 0 0 endloop endfacet", "2 vertices"),
            (
                b"solid x\nfacet normal 0 0 1 outer loop vertex 0 0 0 vertex 1 0 0 vertex 1 1 0 vertex 0 1 0 \
                  endloop endfacet",
                "4 vertices",
            ),
            (b"solid x\nfoo", "line 2"),
            (b"hello world", "not an STL file"),
        ];
        for (text, want) in cases {
            let e = parse(text).err().unwrap().to_string();
            assert!(e.contains(want), "{e:?} should mention {want:?}");
            assert!(!e.contains('\n'), "{e:?}");
        }
    }

    #[test]
    fn ascii_nan_parses_for_the_dispatcher_to_reject() {
        let text = b"solid x facet normal 0 0 1 outer loop vertex nan 0 0 vertex 1 0 0 vertex 0 1 0 endloop endfacet";
        let raw = parse(text).unwrap();
        assert!(raw.positions[0].x.is_nan());
    }
}
