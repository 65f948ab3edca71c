//! Writing PLY: a fresh file, or the file as read with the vertex coordinates (and normals) replaced.

use glam::DVec3;

use super::*;

/// Writes a PLY file.
///
/// With a backing, writes the loaded file back (same encoding, header lines and elements) with the vertex
/// coordinates replaced by `positions` (one per file vertex; `triangles` is ignored) and, if the file has
/// `nx ny nz`, the normals of vertices in `normals` whose flag is set replaced by the given unit normal.
/// Without one (a format conversion), writes binary little-endian with `double` coordinates and the
/// triangles as faces.
pub(crate) fn write(
    backing: Option<&PlyBacking>,
    positions: &[DVec3],
    triangles: &[[u32; 3]],
    normals: Option<(&[DVec3], &[bool])>,
) -> Vec<u8> {
    match backing {
        Some(b) => write_backed(b, positions, normals),
        None => write_fresh(positions, triangles),
    }
}

/// Writes a new binary little-endian PLY of the given triangles.
pub(super) fn write_fresh(positions: &[DVec3], triangles: &[[u32; 3]]) -> Vec<u8> {
    let index_type = if positions.len() > i32::MAX as usize { "uint" } else { "int" };
    let mut out = format!(
        "ply\nformat binary_little_endian 1.0\ncomment written by Sheen\nelement vertex {}\nproperty double x\n\
         property double y\nproperty double z\nelement face {}\nproperty list uchar {index_type} vertex_indices\n\
         end_header\n",
        positions.len(),
        triangles.len()
    )
    .into_bytes();
    out.reserve(24 * positions.len() + 13 * triangles.len());
    for p in positions {
        for c in p.to_array() {
            out.extend_from_slice(&c.to_le_bytes());
        }
    }
    for t in triangles {
        out.push(3);
        for i in t {
            out.extend_from_slice(&i.to_le_bytes());
        }
    }
    out
}

/// Writes the loaded file back with new vertex positions.
pub(super) fn write_backed(b: &PlyBacking, positions: &[DVec3], normals: Option<(&[DVec3], &[bool])>) -> Vec<u8> {
    let mut out = format!("ply\nformat {} {}\n", b.encoding.name(), b.version);
    for item in &b.header {
        match *item {
            HeaderItem::Text(ref s) => out.push_str(s),
            HeaderItem::Element(e) => out.push_str(&format!("element {} {}", b.elements[e].name, b.elements[e].count)),
            HeaderItem::Property(e, p) => out.push_str(&b.elements[e].properties[p].decl),
        }
        out.push('\n');
    }
    out.push_str("end_header\n");
    let mut out = out.into_bytes();
    let big = b.encoding == Encoding::BigEndian;
    for (e, element) in b.elements.iter().enumerate() {
        if element.properties.is_empty() {
            // Records without properties have no bytes (binary) or are empty lines (ascii): nothing to write,
            // and a huge claimed count must not make the save loop.
            continue;
        }
        let is_vertex = e == b.vertex;
        for r in 0..element.count {
            let row = &element.scalars[r * element.scalar_count..(r + 1) * element.scalar_count];
            for (k, p) in element.properties.iter().enumerate() {
                if b.encoding == Encoding::Ascii && k > 0 {
                    out.push(b' ');
                }
                match p.kind {
                    Kind::Scalar(t) => {
                        let mut v = row[p.slot];
                        if is_vertex {
                            if let (Some(axis), Some(q)) = (b.xyz.iter().position(|&s| s == p.slot), positions.get(r)) {
                                v = q[axis];
                            }
                            if let (Some(slots), Some((n, changed))) = (b.normal, normals) {
                                if let Some(axis) = slots.iter().position(|&s| s == p.slot) {
                                    if changed.get(r).copied().unwrap_or(false) && n[r] != DVec3::ZERO {
                                        v = n[r][axis];
                                    }
                                }
                            }
                        }
                        put(&mut out, b.encoding, big, t, v);
                    }
                    Kind::List { count, item } => {
                        let list = &element.lists[p.slot];
                        let items = &list.items[list.starts[r]..list.starts[r + 1]];
                        put(&mut out, b.encoding, big, count, items.len() as f64);
                        for &v in items {
                            if b.encoding == Encoding::Ascii {
                                out.push(b' ');
                            }
                            put(&mut out, b.encoding, big, item, v);
                        }
                    }
                }
            }
            if b.encoding == Encoding::Ascii {
                out.push(b'\n');
            }
        }
    }
    out
}

/// Appends one value of type `t` (ascii: integers as integers, floats with `f64` shortest round-trip text).
pub(super) fn put(out: &mut Vec<u8>, encoding: Encoding, big: bool, t: Scalar, v: f64) {
    macro_rules! bytes {
        ($x:expr) => {
            if big {
                out.extend_from_slice(&$x.to_be_bytes())
            } else {
                out.extend_from_slice(&$x.to_le_bytes())
            }
        };
    }
    if encoding == Encoding::Ascii {
        let text = if t.is_float() { format!("{v}") } else { format!("{}", v as i64) };
        out.extend_from_slice(text.as_bytes());
        return;
    }
    match t {
        Scalar::I8 => bytes!(v as i8),
        Scalar::U8 => bytes!(v as u8),
        Scalar::I16 => bytes!(v as i16),
        Scalar::U16 => bytes!(v as u16),
        Scalar::I32 => bytes!(v as i32),
        Scalar::U32 => bytes!(v as u32),
        Scalar::F32 => bytes!(v as f32),
        Scalar::F64 => bytes!(v),
    }
}
