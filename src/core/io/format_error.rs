//! What is wrong with a mesh file's contents, as the format parsers report it: a kind a caller can act on
//! (tell the user to decode a compressed file, to fix a broken export, that a path was refused) and the
//! one-line message the user reads.

/// A mesh file's contents that a parser cannot turn into triangles. Every variant carries the one-line
/// message shown to the user, which names what and where (line, element, buffer) in the file.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum FormatError {
    /// The bytes break the format's grammar: a bad or missing token, a wrong count, a truncated body.
    #[error("{0}")]
    Malformed(String),
    /// Valid in the format, but a variant Sheen does not read (binary OFF, a compression extension, a
    /// glTF version): the file has to be converted first.
    #[error("{0}")]
    Unsupported(String),
    /// Something in the file refers to what does not exist: a vertex index past the vertices, a buffer,
    /// accessor or node index out of range, a node that is its own ancestor.
    #[error("{0}")]
    BadReference(String),
    /// A reference the loader refuses to follow, for the safety of the user's other files: a URI outside
    /// the model's folder, an absolute path, a remote URL, a link.
    #[error("{0}")]
    Refused(String),
    /// A coordinate is NaN or infinite, or the coordinates span more than `f64` can measure.
    #[error("{0}")]
    NotFinite(String),
    /// More than Sheen can address or hold: counts beyond 32-bit indices, a hierarchy too large.
    #[error("{0}")]
    TooLarge(String),
    /// Nothing to load: no vertices, no faces, a point cloud.
    #[error("{0}")]
    Empty(String),
}

impl FormatError {
    /// The same error with `context` (where in the file: "buffer 2", "ascii STL") before its message.
    pub fn context(self, context: impl std::fmt::Display) -> Self {
        let wrap = |m: String| format!("{context}: {m}");
        match self {
            Self::Malformed(m) => Self::Malformed(wrap(m)),
            Self::Unsupported(m) => Self::Unsupported(wrap(m)),
            Self::BadReference(m) => Self::BadReference(wrap(m)),
            Self::Refused(m) => Self::Refused(wrap(m)),
            Self::NotFinite(m) => Self::NotFinite(wrap(m)),
            Self::TooLarge(m) => Self::TooLarge(wrap(m)),
            Self::Empty(m) => Self::Empty(wrap(m)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn context_keeps_the_kind_and_prefixes_the_message() {
        let e = FormatError::Refused("`../secret` leaves the model's folder".into()).context("buffer 0");
        assert_eq!(e, FormatError::Refused("buffer 0: `../secret` leaves the model's folder".into()));
        assert_eq!(e.to_string(), "buffer 0: `../secret` leaves the model's folder");
    }
}
