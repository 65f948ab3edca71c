//! Reading PLY: the header (elements, properties, comments) with its counts checked against the file's
//! size before anything is allocated, then the ascii or binary body.

use super::*;
use crate::core::io::tokens::{shown, Token, Tokens};
use crate::core::io::FormatError;

/// The parsed header.
pub(super) struct Header {
    pub(super) encoding: Encoding,
    pub(super) version: String,
    pub(super) items: Vec<HeaderItem>,
    pub(super) elements: Vec<Element>,
    /// Byte offset of the body.
    pub(super) body_start: usize,
    /// Number of header lines (for line numbers in ascii body errors).
    pub(super) lines: usize,
}

/// Parses the header, up to and including the `end_header` line.
pub(super) fn parse_header(bytes: &[u8]) -> Result<Header, FormatError> {
    let mut pos = 0usize;
    let mut line_no = 0usize;
    let mut encoding = None;
    let mut version = String::new();
    let mut items = Vec::new();
    let mut elements: Vec<Element> = Vec::new();
    loop {
        if pos >= bytes.len() {
            return Err(if line_no == 0 {
                FormatError::Malformed("not a PLY file: it does not start with 'ply'".into())
            } else {
                FormatError::Malformed("the PLY header has no 'end_header' line".into())
            });
        }
        let end = bytes[pos..].iter().position(|&b| b == b'\n').map_or(bytes.len(), |i| pos + i);
        let raw = &bytes[pos..end];
        pos = (end + 1).min(bytes.len());
        line_no += 1;
        let raw = raw.strip_suffix(b"\r").unwrap_or(raw);
        if line_no == 1 {
            if raw.trim_ascii() != b"ply" {
                return Err(FormatError::Malformed("not a PLY file: it does not start with 'ply'".into()));
            }
            continue;
        }
        let text = std::str::from_utf8(raw)
            .map_err(|_| FormatError::Malformed(format!("header line {line_no} is not text")))?;
        let words: Vec<&str> = text.split_ascii_whitespace().collect();
        let Some(&keyword) = words.first() else { continue };
        let bad = |what: &str| FormatError::Malformed(format!("header line {line_no}: {what}: '{}'", shown(raw)));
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
    let encoding = encoding.ok_or_else(|| FormatError::Malformed("the PLY header has no 'format' line".into()))?;
    Ok(Header { encoding, version, items, elements, body_start: pos, lines: line_no })
}

/// What `element`'s records are called in messages.
pub(super) fn what(e: &Element) -> String {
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
pub(super) fn check_counts(elements: &[Element], encoding: Encoding, body_len: usize) -> Result<(), FormatError> {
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
            return Err(FormatError::Malformed(format!(
                "header claims {} {} but the file holds at most {at_most}",
                e.count,
                what(e)
            )));
        }
        used += e.count as u128 * per_record;
    }
    Ok(())
}

/// Parses one ascii value of type `t` (integers may be written as integral decimals such as `3.0`).
pub(super) fn ascii_value(text: &[u8], t: Scalar) -> Option<f64> {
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
pub(super) fn prepare_storage(e: &mut Element) -> bool {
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
pub(super) fn read_ascii(e: &mut Element, tokens: &mut Tokens) -> Result<(), FormatError> {
    if !prepare_storage(e) {
        return Ok(());
    }
    let (count, name) = (e.count, e.name.clone());
    for r in 0..count {
        for p in &e.properties {
            let mut value = |t: Scalar, what: &str| -> Result<f64, FormatError> {
                let Token { text, line } = tokens.next_token().ok_or_else(|| {
                    FormatError::Malformed(format!("the file ends inside '{name}' {r} of {count} (truncated?)"))
                })?;
                ascii_value(text, t).ok_or_else(|| {
                    FormatError::Malformed(format!(
                        "line {line}: {what} of '{name}' {r} is not a valid number: '{}'",
                        shown(text)
                    ))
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
                        return Err(FormatError::Malformed(format!("'{name}' {r} has a negative list length {n}")));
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
pub(super) struct Reader<'a> {
    pub(super) bytes: &'a [u8],
    pub(super) pos: usize,
    pub(super) big: bool,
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
pub(super) fn read_binary(e: &mut Element, reader: &mut Reader) -> Result<(), FormatError> {
    if !prepare_storage(e) {
        return Ok(());
    }
    let count = e.count;
    let truncated =
        |r: usize| FormatError::Malformed(format!("the file ends inside '{}' {r} of {count} (truncated?)", e.name));
    for r in 0..count {
        for p in &e.properties {
            match p.kind {
                Kind::Scalar(t) => e.scalars.push(reader.read(t).ok_or_else(|| truncated(r))?),
                Kind::List { count: ct, item } => {
                    let n = reader.read(ct).ok_or_else(|| truncated(r))?;
                    if n < 0.0 {
                        return Err(FormatError::Malformed(format!("'{}' {r} has a negative list length {n}", e.name)));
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
