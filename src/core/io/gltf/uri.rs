//! URIs of glTF buffers: `data:` URIs, percent-coding, and reading an external buffer confined to the
//! glTF file's directory (a crafted URI must not read any other local file).

use crate::core::io::FormatError;
use std::path::{Path, PathBuf};

use base64::Engine as _;

/// Reads the first `length` bytes of the external buffer file `relative` (a checked relative path), which
/// must resolve, links followed, to a regular file inside `dir`, and hold at least `length` bytes. Returns
/// the file's path and its bytes.
pub(super) fn read_confined(dir: &Path, relative: &Path, length: usize) -> Result<(PathBuf, Vec<u8>), FormatError> {
    use std::io::Read;
    let shown = relative.display();
    let root = std::fs::canonicalize(dir)
        .map_err(|e| FormatError::Malformed(format!("cannot resolve the folder {}: {e}", dir.display())))?;
    let file = root.join(relative);
    let canonical = std::fs::canonicalize(&file)
        .map_err(|e| FormatError::Malformed(format!("cannot read {}: {e}", file.display())))?;
    if !canonical.starts_with(&root) {
        return Err(FormatError::Refused(format!(
            "refused '{shown}': it leads (through a link) to {}, outside the glTF file's folder",
            canonical.display()
        )));
    }
    let mut options = std::fs::OpenOptions::new();
    options.read(true);
    #[cfg(unix)]
    {
        use std::os::unix::fs::OpenOptionsExt;
        // Never block on a FIFO or a device while opening; what was opened is checked below.
        options.custom_flags(libc_flags::NONBLOCK_NOFOLLOW);
    }
    let mut opened = options
        .open(&canonical)
        .map_err(|e| FormatError::Malformed(format!("cannot read {}: {e}", canonical.display())))?;
    let meta =
        opened.metadata().map_err(|e| FormatError::Malformed(format!("cannot read {}: {e}", canonical.display())))?;
    if !meta.is_file() {
        return Err(FormatError::Refused(format!("refused '{shown}': {} is not a regular file", canonical.display())));
    }
    if meta.len() < length as u64 {
        return Err(FormatError::Malformed(format!(
            "the file {} is shorter ({} bytes) than the {length} bytes the buffer declares",
            canonical.display(),
            meta.len()
        )));
    }
    if length as u64 > crate::core::io::MAX_FILE_BYTES {
        return Err(FormatError::TooLarge(format!(
            "the buffer declares {length} bytes, more than Sheen reads (16 GiB)"
        )));
    }
    let mut bytes = Vec::with_capacity(length);
    (&mut opened)
        .take(length as u64)
        .read_to_end(&mut bytes)
        .map_err(|e| FormatError::Malformed(format!("cannot read {}: {e}", canonical.display())))?;
    if bytes.len() < length {
        return Err(FormatError::Malformed(format!(
            "the file {} is shorter ({} bytes) than the {length} bytes the buffer declares",
            canonical.display(),
            bytes.len()
        )));
    }
    Ok((canonical, bytes))
}

/// Open flags for external buffers on Unix: `O_NONBLOCK | O_NOFOLLOW` (values of the platform's libc).
#[cfg(unix)]
pub(super) mod libc_flags {
    #[cfg(target_os = "linux")]
    pub(super) const NONBLOCK_NOFOLLOW: i32 = libc::O_NONBLOCK | libc::O_NOFOLLOW;
    // macOS and the BSDs: O_NONBLOCK 0x4, O_NOFOLLOW 0x100.
    #[cfg(not(target_os = "linux"))]
    pub(super) const NONBLOCK_NOFOLLOW: i32 = 0x0004 | 0x0100;
}

/// Splits a base64 `data:` URI into its prefix (up to and including the comma) and its decoded bytes.
pub(super) fn decode_data_uri(uri: &str) -> Result<(String, Vec<u8>), FormatError> {
    let comma = uri.find(',').ok_or_else(|| FormatError::Malformed("data URI without a comma".into()))?;
    let (head, payload) = uri.split_at(comma + 1);
    if !head[..comma].ends_with(";base64") {
        return Err(FormatError::Malformed("data URI is not base64-encoded".into()));
    }
    let engine = base64::engine::GeneralPurpose::new(
        &base64::alphabet::STANDARD,
        base64::engine::GeneralPurposeConfig::new()
            .with_decode_padding_mode(base64::engine::DecodePaddingMode::Indifferent),
    );
    let bytes = engine
        .decode(payload.trim())
        .map_err(|e| FormatError::Malformed(format!("invalid base64 in data URI: {e}")))?;
    Ok((head.to_string(), bytes))
}

/// The relative file path a buffer URI names (percent-decoded). Other URI schemes, absolute paths and paths
/// that climb out of the glTF file's folder (`..`) are refused, with the reason.
pub(super) fn relative_path(uri: &str) -> Result<PathBuf, FormatError> {
    let before_slash = uri.split('/').next().unwrap_or("");
    if let Some(colon) = before_slash.find(':') {
        let scheme = &before_slash[..colon];
        if scheme.len() > 1 {
            return Err(FormatError::Refused(format!(
                "URI scheme '{scheme}:' is not supported (only relative file names and data URIs)"
            )));
        }
    }
    let decoded = percent_decode(uri);
    let decoded = String::from_utf8(decoded)
        .map_err(|_| FormatError::Malformed(format!("URI '{uri}' is not UTF-8 once percent-decoded")))?;
    if decoded.is_empty() {
        return Err(FormatError::Malformed("empty URI".into()));
    }
    let refuse = |why: &str| {
        Err(FormatError::Refused(format!("refused the URI '{uri}': {why} (only files inside the glTF file's folder)")))
    };
    if decoded.contains('\\') || decoded.contains('\0') {
        return refuse("it contains a backslash or a NUL character");
    }
    if decoded.starts_with('/') || decoded.as_bytes().get(1) == Some(&b':') {
        return refuse("it is an absolute path");
    }
    let relative = PathBuf::from(&decoded);
    if relative.has_root() || relative.is_absolute() {
        return refuse("it is an absolute path");
    }
    if relative.components().any(|c| matches!(c, std::path::Component::ParentDir)) {
        return refuse("it climbs out of the folder with '..'");
    }
    Ok(relative)
}

/// Decodes `%XX` escapes; a `%` not followed by two hex digits is kept as it is.
pub(super) fn percent_decode(s: &str) -> Vec<u8> {
    let b = s.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'%' && i + 2 < b.len() {
            let hex = |c: u8| (c as char).to_digit(16);
            if let (Some(h), Some(l)) = (hex(b[i + 1]), hex(b[i + 2])) {
                out.push((h * 16 + l) as u8);
                i += 3;
                continue;
            }
        }
        out.push(b[i]);
        i += 1;
    }
    out
}

/// Percent-encodes a file name for use as a URI (unreserved characters and sub-delimiters stay as they are).
pub(super) fn percent_encode(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for &b in s.as_bytes() {
        if b.is_ascii_alphanumeric() || b"-._~!$&'()*+,;=@".contains(&b) {
            out.push(b as char);
        } else {
            out.push_str(&format!("%{b:02X}"));
        }
    }
    out
}
