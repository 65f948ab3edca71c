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
    use std::path::Path;

    use super::*;
    use crate::core::io::{load_from_bytes, FileFormat, IoError, LoadOptions};

    #[test]
    fn context_keeps_the_kind_and_prefixes_the_message() {
        let e = FormatError::Refused("`../secret` leaves the model's folder".into()).context("buffer 0");
        assert_eq!(e, FormatError::Refused("buffer 0: `../secret` leaves the model's folder".into()));
        assert_eq!(e.to_string(), "buffer 0: `../secret` leaves the model's folder");
    }

    /// The kind of each failure, as `load_from_bytes` reports it with the file's path.
    fn kind_of(bytes: &[u8], name: &str) -> FormatError {
        let path = Path::new(name);
        let format = FileFormat::from_path(path).expect("a mesh extension");
        match load_from_bytes(bytes, path, format, LoadOptions::default()) {
            Err(IoError::Format { path: p, problem }) => {
                assert_eq!(p, path);
                problem
            }
            other => panic!("{name}: expected a format error, got {other:?}"),
        }
    }

    #[test]
    fn each_broken_file_reports_the_kind_of_its_problem() {
        assert!(matches!(kind_of(b"OFF BINARY\n", "a.off"), FormatError::Unsupported(_)));
        assert!(matches!(kind_of(b"v 0 0 0\nv 1 0 0\nf 1 2 3\n", "a.obj"), FormatError::BadReference(_)));
        assert!(matches!(kind_of(b"v 0 0 nan\n", "a.obj"), FormatError::NotFinite(_)));
        assert!(matches!(kind_of(b"# nothing\n", "a.obj"), FormatError::Empty(_)));
        assert!(matches!(
            kind_of(b"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n", "a.off"),
            FormatError::BadReference(_)
        ));
        assert!(matches!(
            kind_of(b"solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0\n", "a.stl"),
            FormatError::Malformed(_)
        ));
        assert!(matches!(kind_of(b"", "a.ply"), FormatError::Empty(_)));
        // The message is unchanged by the kind: one line naming the file and the problem.
        let e = load_from_bytes(b"OFF BINARY\n", Path::new("a.off"), FileFormat::Off, LoadOptions::default());
        assert_eq!(e.err().map(|e| e.to_string()).as_deref(), Some("a.off: binary OFF is not supported"));
    }
}
