//! Stanford PLY reading and writing: ascii, binary little-endian and binary big-endian.
//!
//! The whole file is kept in a generic form (every element with its property declarations and values, plus the
//! `comment` / `obj_info` lines in header order), so a save writes back exactly what was read (extra vertex
//! properties such as normals or colours, face properties, edges, materials and unknown elements included)
//! with only the vertex `x`, `y`, `z` values replaced. Coordinates stored as `float` stay `float`, `double`
//! stays `double`, and integer coordinates become `double` (a moved vertex rarely lands on integers).
//! Values are held as `f64`, which represents every PLY scalar type exactly.
//!
//! Polygons of the `face` element (list property `vertex_indices` or `vertex_index`) are triangulated as fans
//! for the mesh; the polygons themselves are what a save writes. Every count in the header is checked against
//! what the rest of the file could possibly hold before anything is allocated, so a corrupt or hostile header
//! gives an error instead of exhausting memory.

use crate::core::io::FormatError;
use glam::DVec3;

use super::tokens::Tokens;
use super::{Backing, RawMesh};

mod read;
mod write;

use read::{check_counts, parse_header, read_ascii, read_binary, Header, Reader};
pub(crate) use write::write;

/// How the body of a PLY file is encoded.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Encoding {
    Ascii,
    LittleEndian,
    BigEndian,
}

impl Encoding {
    fn name(self) -> &'static str {
        match self {
            Self::Ascii => "ascii",
            Self::LittleEndian => "binary_little_endian",
            Self::BigEndian => "binary_big_endian",
        }
    }
}

/// The scalar types of PLY.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Scalar {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl Scalar {
    fn from_name(name: &str) -> Option<Self> {
        Some(match name {
            "char" | "int8" => Self::I8,
            "uchar" | "uint8" => Self::U8,
            "short" | "int16" => Self::I16,
            "ushort" | "uint16" => Self::U16,
            "int" | "int32" => Self::I32,
            "uint" | "uint32" => Self::U32,
            "float" | "float32" => Self::F32,
            "double" | "float64" => Self::F64,
            _ => return None,
        })
    }

    fn size(self) -> usize {
        match self {
            Self::I8 | Self::U8 => 1,
            Self::I16 | Self::U16 => 2,
            Self::I32 | Self::U32 | Self::F32 => 4,
            Self::F64 => 8,
        }
    }

    fn is_float(self) -> bool {
        matches!(self, Self::F32 | Self::F64)
    }
}

/// A property's shape: a single value, or a list with its count type and item type.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    Scalar(Scalar),
    List { count: Scalar, item: Scalar },
}

/// One `property` declaration.
#[derive(Debug, Clone)]
struct Property {
    name: String,
    kind: Kind,
    /// The declaration as written back (the input's type spellings, whitespace normalized).
    decl: String,
    /// Where its values are kept: index into the element's scalar row or into its lists.
    slot: usize,
}

/// The values of one list property of an element, all records concatenated.
#[derive(Debug, Clone, Default)]
struct List {
    /// `starts[r]..starts[r + 1]` are record `r`'s items.
    starts: Vec<usize>,
    items: Vec<f64>,
}

/// One `element` with its properties and values.
#[derive(Debug, Clone)]
struct Element {
    name: String,
    count: usize,
    properties: Vec<Property>,
    /// Number of scalar properties; `scalars` holds `count` rows of this many values.
    scalar_count: usize,
    scalars: Vec<f64>,
    lists: Vec<List>,
}

/// A header line to write back, in the order of the input.
#[derive(Debug, Clone)]
enum HeaderItem {
    /// A `comment` or `obj_info` line, verbatim.
    Text(String),
    /// The declaration of element `.0`.
    Element(usize),
    /// Property `.1` of element `.0`.
    Property(usize, usize),
}

/// Everything read from a PLY file, so a save can write it back with only the vertex positions replaced.
///
/// Keeps the encoding, the version, the `comment` / `obj_info` lines, every element (vertex, face and any
/// other) with all its properties and values. The polygon faces are those of the `face` element.
#[derive(Debug, Clone)]
pub(crate) struct PlyBacking {
    encoding: Encoding,
    version: String,
    header: Vec<HeaderItem>,
    elements: Vec<Element>,
    /// Index of the `vertex` element.
    vertex: usize,
    /// Scalar slots of `x`, `y`, `z` in the vertex element.
    xyz: [usize; 3],
    /// Scalar slots of `nx`, `ny`, `nz` (float types) if the file stores vertex normals; they are
    /// recomputed on save where the surface changed.
    normal: Option<[usize; 3]>,
}

/// Parses a PLY file.
pub(crate) fn parse(bytes: &[u8]) -> Result<RawMesh, FormatError> {
    let header = parse_header(bytes)?;
    let Header { encoding, version, items, mut elements, body_start, lines } = header;
    let body = bytes.get(body_start..).unwrap_or_default();
    check_counts(&elements, encoding, body.len())?;
    let mut warnings = Vec::new();
    if encoding == Encoding::Ascii {
        let mut tokens = Tokens::at_line(body, lines + 1);
        for e in &mut elements {
            read_ascii(e, &mut tokens)?;
        }
        let extra = std::iter::from_fn(|| tokens.next_token()).count();
        if extra > 0 {
            warnings.push(format!("{extra} values after the last element were ignored"));
        }
    } else {
        let mut reader = Reader { bytes: body, pos: 0, big: encoding == Encoding::BigEndian };
        for e in &mut elements {
            read_binary(e, &mut reader)?;
        }
        let extra = body.len() - reader.pos;
        if extra > 0 {
            warnings.push(format!("{extra} bytes after the last element were ignored"));
        }
    }

    let vertex = elements
        .iter()
        .position(|e| e.name == "vertex")
        .ok_or_else(|| FormatError::Empty("the PLY file has no 'vertex' element".into()))?;
    let mut xyz = [0usize; 3];
    for (k, axis) in ["x", "y", "z"].into_iter().enumerate() {
        let p = elements[vertex]
            .properties
            .iter_mut()
            .find(|p| p.name == axis)
            .ok_or_else(|| FormatError::Malformed(format!("the vertex element has no '{axis}' property")))?;
        match p.kind {
            Kind::List { .. } => {
                return Err(FormatError::Malformed(format!("the vertex property '{axis}' is a list, not a number")))
            }
            Kind::Scalar(t) if !t.is_float() => {
                // Integer coordinates are written back as double: moved vertices are not integers.
                p.kind = Kind::Scalar(Scalar::F64);
                p.decl = format!("property double {axis}");
            }
            Kind::Scalar(_) => {}
        }
        xyz[k] = p.slot;
    }
    let v = &elements[vertex];
    let slot_of = |name: &str| {
        v.properties.iter().find(|p| p.name == name).and_then(|p| match p.kind {
            Kind::Scalar(t) if t.is_float() => Some(p.slot),
            _ => None,
        })
    };
    let normal = match (slot_of("nx"), slot_of("ny"), slot_of("nz")) {
        (Some(a), Some(b), Some(c)) => Some([a, b, c]),
        _ => None,
    };
    let positions: Vec<DVec3> = (0..v.count)
        .map(|r| {
            let row = &v.scalars[r * v.scalar_count..(r + 1) * v.scalar_count];
            DVec3::new(row[xyz[0]], row[xyz[1]], row[xyz[2]])
        })
        .collect();

    let face = elements.iter().find(|e| e.name == "face").ok_or_else(|| {
        FormatError::Empty("the PLY file has no 'face' element (a point cloud?); Sheen needs triangles".into())
    })?;
    let list = face
        .properties
        .iter()
        .find(|p| matches!(p.kind, Kind::List { .. }) && (p.name == "vertex_indices" || p.name == "vertex_index"))
        .map(|p| &face.lists[p.slot])
        .ok_or_else(|| FormatError::Malformed("the 'face' element has no 'vertex_indices' list property".into()))?;
    let mut triangles = Vec::with_capacity(list.items.len().saturating_sub(2 * face.count));
    for f in 0..face.count {
        let items = &list.items[list.starts[f]..list.starts[f + 1]];
        if items.len() < 3 {
            return Err(FormatError::Malformed(format!(
                "face {f} has {} vertices; a face needs at least 3",
                items.len()
            )));
        }
        let index = |i: f64| -> Result<u32, FormatError> {
            if i < 0.0 {
                return Err(FormatError::BadReference(format!("face {f} has a negative vertex index {i}")));
            }
            if !(i.fract() == 0.0 && i <= f64::from(u32::MAX)) {
                return Err(FormatError::BadReference(format!("face {f} has an invalid vertex index {i}")));
            }
            if i as usize >= positions.len() {
                return Err(FormatError::BadReference(format!(
                    "face {f} refers to vertex {i}, but the file has only {} vertices",
                    positions.len()
                )));
            }
            Ok(i as u32)
        };
        let first = index(items[0])?;
        let mut prev = index(items[1])?;
        for &i in &items[2..] {
            let next = index(i)?;
            triangles.push([first, prev, next]);
            prev = next;
        }
    }

    Ok(RawMesh {
        positions,
        triangles,
        weld_exact: false,
        warnings,
        backing: Backing::Ply(PlyBacking { encoding, version, header: items, elements, vertex, xyz, normal }),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const QUAD: &str = "ply\r\nformat ascii 1.0\r\ncomment hello\r\nelement vertex 4\r\nproperty float x\r\n\
        property float y\r\nproperty float z\r\nproperty uchar red\r\nelement face 1\r\n\
        property list uchar int vertex_indices\r\nend_header\r\n0 0 0 255\r\n1 0 0 1\r\n1 1 0 2\r\n0 1 0.5 3\r\n\
        4 0 1 2 3\r\n";

    fn backing(raw: &RawMesh) -> &PlyBacking {
        match &raw.backing {
            Backing::Ply(b) => b,
            _ => panic!("not a PLY backing"),
        }
    }

    #[test]
    fn ascii_quad_is_fan_triangulated_and_written_back() {
        let raw = parse(QUAD.as_bytes()).unwrap();
        assert_eq!(raw.triangles, vec![[0, 1, 2], [0, 2, 3]]);
        assert_eq!(raw.positions[3], DVec3::new(0.0, 1.0, 0.5));
        assert!(!raw.weld_exact);
        let out = write(Some(backing(&raw)), &raw.positions, &[], None);
        let text = String::from_utf8(out).unwrap();
        assert!(text.contains("comment hello\n"));
        assert!(text.contains("property uchar red\n"));
        assert!(text.contains("\n0 1 0.5 3\n4 0 1 2 3\n"), "{text}");
    }

    #[test]
    fn header_errors() {
        let cases: [(&str, &str); 7] = [
            ("plx\n", "does not start with 'ply'"),
            ("ply\nformat ascii 1.0\nelement vertex 1\n", "end_header"),
            ("ply\nelement vertex 1\nend_header\n", "format"),
            ("ply\nformat text 1.0\nend_header\n", "unknown format"),
            ("ply\nformat ascii 1.0\nproperty float x\nend_header\n", "before any element"),
            ("ply\nformat ascii 1.0\nelement vertex 1\nproperty real x\nend_header\n", "unknown type 'real'"),
            ("ply\nformat ascii 1.0\nelement vertex -3\nend_header\n", "non-negative"),
        ];
        for (text, want) in cases {
            let e = parse(text.as_bytes()).err().unwrap().to_string();
            assert!(e.contains(want), "{e:?} should mention {want:?}");
        }
    }

    #[test]
    fn absurd_counts_are_refused_before_allocating() {
        let text = "ply\nformat binary_little_endian 1.0\nelement vertex 1000000000\nproperty float x\n\
            property float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n";
        let mut bytes = text.as_bytes().to_vec();
        bytes.extend_from_slice(&[0; 40]);
        let e = parse(&bytes).err().unwrap().to_string();
        assert_eq!(e, "header claims 1000000000 vertices but the file holds at most 3");
    }

    #[test]
    fn elements_without_properties_cost_nothing() {
        for format in ["ascii", "binary_little_endian"] {
            let mut bytes = format!(
                "ply\nformat {format} 1.0\nelement nothing 1000000000000\nelement vertex 3\nproperty uchar x\n\
                 property uchar y\nproperty uchar z\nelement face 1\nproperty list uchar uchar vertex_indices\n\
                 end_header\n"
            )
            .into_bytes();
            if format == "ascii" {
                bytes.extend_from_slice(b"0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n");
            } else {
                bytes.extend_from_slice(&[0, 0, 0, 1, 0, 0, 0, 1, 0, 3, 0, 1, 2]);
            }
            let raw = parse(&bytes).unwrap();
            assert_eq!(raw.triangles, vec![[0, 1, 2]]);
            let out = write(Some(backing(&raw)), &raw.positions, &[], None);
            assert!(out.len() < 400, "{format}");
            assert_eq!(parse(&out).unwrap().positions, raw.positions);
        }
    }

    #[test]
    fn integer_coordinates_become_double() {
        let text = "ply\nformat ascii 1.0\nelement vertex 3\nproperty int x\nproperty short y\nproperty float z\n\
            element face 1\nproperty list uchar uint vertex_index\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
        let raw = parse(text.as_bytes()).unwrap();
        let text = String::from_utf8(write(Some(backing(&raw)), &raw.positions, &[], None)).unwrap();
        assert!(text.contains("property double x\nproperty double y\nproperty float z\n"), "{text}");
    }
}
