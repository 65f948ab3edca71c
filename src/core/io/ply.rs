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

use glam::DVec3;

use super::tokens::{shown, Token, Tokens};
use super::{Backing, RawMesh};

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
pub(crate) fn parse(bytes: &[u8]) -> Result<RawMesh, String> {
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

    let vertex = elements.iter().position(|e| e.name == "vertex").ok_or("the PLY file has no 'vertex' element")?;
    let mut xyz = [0usize; 3];
    for (k, axis) in ["x", "y", "z"].into_iter().enumerate() {
        let p = elements[vertex]
            .properties
            .iter_mut()
            .find(|p| p.name == axis)
            .ok_or_else(|| format!("the vertex element has no '{axis}' property"))?;
        match p.kind {
            Kind::List { .. } => return Err(format!("the vertex property '{axis}' is a list, not a number")),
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

    let face = elements
        .iter()
        .find(|e| e.name == "face")
        .ok_or("the PLY file has no 'face' element (a point cloud?); Sheen needs triangles")?;
    let list = face
        .properties
        .iter()
        .find(|p| matches!(p.kind, Kind::List { .. }) && (p.name == "vertex_indices" || p.name == "vertex_index"))
        .map(|p| &face.lists[p.slot])
        .ok_or("the 'face' element has no 'vertex_indices' list property")?;
    let mut triangles = Vec::with_capacity(list.items.len().saturating_sub(2 * face.count));
    for f in 0..face.count {
        let items = &list.items[list.starts[f]..list.starts[f + 1]];
        if items.len() < 3 {
            return Err(format!("face {f} has {} vertices; a face needs at least 3", items.len()));
        }
        let index = |i: f64| -> Result<u32, String> {
            if i < 0.0 {
                return Err(format!("face {f} has a negative vertex index {i}"));
            }
            if !(i.fract() == 0.0 && i <= f64::from(u32::MAX)) {
                return Err(format!("face {f} has an invalid vertex index {i}"));
            }
            if i as usize >= positions.len() {
                return Err(format!(
                    "face {f} refers to vertex {i}, but the file has only {} vertices",
                    positions.len()
                ));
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
fn write_fresh(positions: &[DVec3], triangles: &[[u32; 3]]) -> Vec<u8> {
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
fn write_backed(b: &PlyBacking, positions: &[DVec3], normals: Option<(&[DVec3], &[bool])>) -> Vec<u8> {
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
fn put(out: &mut Vec<u8>, encoding: Encoding, big: bool, t: Scalar, v: f64) {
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

/// The parsed header.
struct Header {
    encoding: Encoding,
    version: String,
    items: Vec<HeaderItem>,
    elements: Vec<Element>,
    /// Byte offset of the body.
    body_start: usize,
    /// Number of header lines (for line numbers in ascii body errors).
    lines: usize,
}

/// Parses the header, up to and including the `end_header` line.
fn parse_header(bytes: &[u8]) -> Result<Header, String> {
    let mut pos = 0usize;
    let mut line_no = 0usize;
    let mut encoding = None;
    let mut version = String::new();
    let mut items = Vec::new();
    let mut elements: Vec<Element> = Vec::new();
    loop {
        if pos >= bytes.len() {
            return Err(if line_no == 0 {
                "not a PLY file: it does not start with 'ply'".into()
            } else {
                "the PLY header has no 'end_header' line".into()
            });
        }
        let end = bytes[pos..].iter().position(|&b| b == b'\n').map_or(bytes.len(), |i| pos + i);
        let raw = &bytes[pos..end];
        pos = (end + 1).min(bytes.len());
        line_no += 1;
        let raw = raw.strip_suffix(b"\r").unwrap_or(raw);
        if line_no == 1 {
            if raw.trim_ascii() != b"ply" {
                return Err("not a PLY file: it does not start with 'ply'".into());
            }
            continue;
        }
        let text = std::str::from_utf8(raw).map_err(|_| format!("header line {line_no} is not text"))?;
        let words: Vec<&str> = text.split_ascii_whitespace().collect();
        let Some(&keyword) = words.first() else { continue };
        let bad = |what: &str| format!("header line {line_no}: {what}: '{}'", shown(raw));
        match keyword {
            "comment" | "obj_info" => items.push(HeaderItem::Text(text.trim().to_string())),
            "format" => {
                encoding = Some(match words.get(1).copied() {
                    Some("ascii") => Encoding::Ascii,
                    Some("binary_little_endian") => Encoding::LittleEndian,
                    Some("binary_big_endian") => Encoding::BigEndian,
                    _ => return Err(bad("unknown format (expected ascii, binary_little_endian or binary_big_endian)")),
                });
                version = words.get(2).copied().unwrap_or("1.0").to_string();
            }
            "element" => {
                let (Some(name), Some(count), None) = (words.get(1), words.get(2), words.get(3)) else {
                    return Err(bad("expected 'element NAME COUNT'"));
                };
                let count: u64 = count.parse().map_err(|_| bad("the element count is not a non-negative integer"))?;
                let count = usize::try_from(count).map_err(|_| bad("the element count is too large"))?;
                items.push(HeaderItem::Element(elements.len()));
                elements.push(Element {
                    name: name.to_string(),
                    count,
                    properties: Vec::new(),
                    scalar_count: 0,
                    scalars: Vec::new(),
                    lists: Vec::new(),
                });
            }
            "property" => {
                let e = elements.len().checked_sub(1).ok_or_else(|| bad("a property before any element"))?;
                let element = &mut elements[e];
                let ty = |name: &str| Scalar::from_name(name).ok_or_else(|| bad(&format!("unknown type '{name}'")));
                let (kind, name) = match words[1..] {
                    ["list", count, item, name] => {
                        let count = ty(count)?;
                        if count.is_float() {
                            return Err(bad("a list count must have an integer type"));
                        }
                        (Kind::List { count, item: ty(item)? }, name)
                    }
                    [t, name] if t != "list" => (Kind::Scalar(ty(t)?), name),
                    _ => return Err(bad("expected 'property TYPE NAME' or 'property list COUNT_TYPE TYPE NAME'")),
                };
                let slot = match kind {
                    Kind::Scalar(_) => {
                        element.scalar_count += 1;
                        element.scalar_count - 1
                    }
                    Kind::List { .. } => {
                        element.lists.push(List::default());
                        element.lists.len() - 1
                    }
                };
                items.push(HeaderItem::Property(e, element.properties.len()));
                element.properties.push(Property { name: name.to_string(), kind, decl: words.join(" "), slot });
            }
            "end_header" => break,
            _ => return Err(bad("unknown header keyword")),
        }
    }
    let encoding = encoding.ok_or("the PLY header has no 'format' line")?;
    Ok(Header { encoding, version, items, elements, body_start: pos, lines: line_no })
}

/// What `element`'s records are called in messages.
fn what(e: &Element) -> String {
    match e.name.as_str() {
        "vertex" => "vertices".into(),
        "face" => "faces".into(),
        name => format!("'{name}' elements"),
    }
}

/// Checks every element count against the least space its records take, before anything is allocated.
///
/// Binary: each scalar takes its size, each list at least its count. Ascii: each property takes at least one
/// token, and `n` bytes hold at most `(n + 1) / 2` tokens.
fn check_counts(elements: &[Element], encoding: Encoding, body_len: usize) -> Result<(), String> {
    let ascii = encoding == Encoding::Ascii;
    let capacity = if ascii { (body_len as u128).div_ceil(2) } else { body_len as u128 };
    let mut used = 0u128;
    for e in elements {
        let per_record: u128 = e
            .properties
            .iter()
            .map(|p| match p.kind {
                _ if ascii => 1,
                Kind::Scalar(t) => t.size() as u128,
                Kind::List { count, .. } => count.size() as u128,
            })
            .sum();
        if per_record == 0 {
            continue;
        }
        let at_most = capacity.saturating_sub(used) / per_record;
        if e.count as u128 > at_most {
            return Err(format!("header claims {} {} but the file holds at most {at_most}", e.count, what(e)));
        }
        used += e.count as u128 * per_record;
    }
    Ok(())
}

/// Parses one ascii value of type `t` (integers may be written as integral decimals such as `3.0`).
fn ascii_value(text: &[u8], t: Scalar) -> Option<f64> {
    let s = std::str::from_utf8(text).ok()?;
    if t.is_float() {
        return s.parse::<f64>().ok();
    }
    match s.parse::<i64>() {
        Ok(i) => Some(i as f64),
        Err(_) => s.parse::<f64>().ok().filter(|v| v.is_finite() && v.fract() == 0.0),
    }
}

/// Allocates an element's value storage for its records (bounded by `check_counts`); `false` when the
/// element has no properties and so nothing to read.
fn prepare_storage(e: &mut Element) -> bool {
    if e.properties.is_empty() {
        return false;
    }
    e.scalars = Vec::with_capacity(e.count * e.scalar_count);
    for list in &mut e.lists {
        list.starts = Vec::with_capacity(e.count + 1);
        list.starts.push(0);
    }
    true
}

/// Reads all records of an element from the ascii body.
fn read_ascii(e: &mut Element, tokens: &mut Tokens) -> Result<(), String> {
    if !prepare_storage(e) {
        return Ok(());
    }
    let (count, name) = (e.count, e.name.clone());
    for r in 0..count {
        for p in &e.properties {
            let mut value = |t: Scalar, what: &str| -> Result<f64, String> {
                let Token { text, line } = tokens
                    .next_token()
                    .ok_or_else(|| format!("the file ends inside '{name}' {r} of {count} (truncated?)"))?;
                ascii_value(text, t).ok_or_else(|| {
                    format!("line {line}: {what} of '{name}' {r} is not a valid number: '{}'", shown(text))
                })
            };
            match p.kind {
                Kind::Scalar(t) => {
                    let v = value(t, &format!("property '{}'", p.name))?;
                    e.scalars.push(v);
                }
                Kind::List { count: ct, item } => {
                    let n = value(ct, &format!("the length of list '{}'", p.name))?;
                    if n < 0.0 {
                        return Err(format!("'{name}' {r} has a negative list length {n}"));
                    }
                    let list = &mut e.lists[p.slot];
                    for _ in 0..n as u64 {
                        let v = value(item, &format!("an item of list '{}'", p.name))?;
                        list.items.push(v);
                    }
                    list.starts.push(list.items.len());
                }
            }
        }
    }
    Ok(())
}

/// Reads binary values with the file's byte order.
struct Reader<'a> {
    bytes: &'a [u8],
    pos: usize,
    big: bool,
}

impl Reader<'_> {
    /// Reads one value, or `None` at the end of the data.
    fn read(&mut self, t: Scalar) -> Option<f64> {
        let b = self.bytes.get(self.pos..self.pos + t.size())?;
        self.pos += t.size();
        macro_rules! num {
            ($ty:ty) => {{
                let a = b.try_into().ok()?;
                if self.big {
                    <$ty>::from_be_bytes(a)
                } else {
                    <$ty>::from_le_bytes(a)
                }
            }};
        }
        Some(match t {
            Scalar::I8 => f64::from(num!(i8)),
            Scalar::U8 => f64::from(num!(u8)),
            Scalar::I16 => f64::from(num!(i16)),
            Scalar::U16 => f64::from(num!(u16)),
            Scalar::I32 => f64::from(num!(i32)),
            Scalar::U32 => f64::from(num!(u32)),
            Scalar::F32 => f64::from(num!(f32)),
            Scalar::F64 => num!(f64),
        })
    }
}

/// Reads all records of an element from the binary body.
fn read_binary(e: &mut Element, reader: &mut Reader) -> Result<(), String> {
    if !prepare_storage(e) {
        return Ok(());
    }
    let count = e.count;
    let truncated = |r: usize| format!("the file ends inside '{}' {r} of {count} (truncated?)", e.name);
    for r in 0..count {
        for p in &e.properties {
            match p.kind {
                Kind::Scalar(t) => e.scalars.push(reader.read(t).ok_or_else(|| truncated(r))?),
                Kind::List { count: ct, item } => {
                    let n = reader.read(ct).ok_or_else(|| truncated(r))?;
                    if n < 0.0 {
                        return Err(format!("'{}' {r} has a negative list length {n}", e.name));
                    }
                    let n = n as usize;
                    if n.saturating_mul(item.size()) > reader.bytes.len() - reader.pos {
                        return Err(truncated(r));
                    }
                    let list = &mut e.lists[p.slot];
                    for _ in 0..n {
                        list.items.push(reader.read(item).ok_or_else(|| truncated(r))?);
                    }
                    list.starts.push(list.items.len());
                }
            }
        }
    }
    Ok(())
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
            let e = parse(text.as_bytes()).err().unwrap();
            assert!(e.contains(want), "{e:?} should mention {want:?}");
        }
    }

    #[test]
    fn absurd_counts_are_refused_before_allocating() {
        let text = "ply\nformat binary_little_endian 1.0\nelement vertex 1000000000\nproperty float x\n\
            property float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n";
        let mut bytes = text.as_bytes().to_vec();
        bytes.extend_from_slice(&[0; 40]);
        let e = parse(&bytes).err().unwrap();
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
