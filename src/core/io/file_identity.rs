//! Telling whether two paths name the same file, however they are spelled: through a symlink, a bind mount or
//! a hard link, two paths reach one file, and a save through one of them replaces what the other reads.

use std::path::{Path, PathBuf};

/// The identity of an existing file: its device and inode on Unix (which a bind mount or a hard link share),
/// its canonical path elsewhere.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FileIdentity {
    #[cfg(unix)]
    device: u64,
    #[cfg(unix)]
    inode: u64,
    #[cfg(not(unix))]
    canonical: PathBuf,
}

impl FileIdentity {
    /// The identity of the file `path` names (following symlinks), or `None` when nothing is there.
    pub fn of(path: &Path) -> Option<Self> {
        #[cfg(unix)]
        {
            use std::os::unix::fs::MetadataExt;
            let meta = std::fs::metadata(path).ok()?;
            Some(Self { device: meta.dev(), inode: meta.ino() })
        }
        #[cfg(not(unix))]
        {
            Some(Self { canonical: std::fs::canonicalize(path).ok()? })
        }
    }

    /// The identity of an open file (what was actually opened, whatever happened to its path since).
    pub fn of_open(file: &std::fs::File, path: &Path) -> Option<Self> {
        #[cfg(unix)]
        {
            use std::os::unix::fs::MetadataExt;
            let _ = path;
            let meta = file.metadata().ok()?;
            Some(Self { device: meta.dev(), inode: meta.ino() })
        }
        #[cfg(not(unix))]
        {
            let _ = file;
            Self::of(path)
        }
    }
}

/// Whether `a` and `b` name the same file: the same identity when both exist, else the same path once the
/// folders are resolved (a file about to be created is identified by where it will be).
pub fn same_file(a: &Path, b: &Path) -> bool {
    if let (Some(x), Some(y)) = (FileIdentity::of(a), FileIdentity::of(b)) {
        return x == y;
    }
    a == b || resolved(a).zip(resolved(b)).is_some_and(|(x, y)| x == y)
}

/// `path` with its folder canonicalized and its file name kept (the file itself need not exist); `None` when
/// the folder does not exist or the path has no file name.
pub fn resolved(path: &Path) -> Option<PathBuf> {
    let name = path.file_name()?;
    let parent = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    Some(std::fs::canonicalize(parent).ok()?.join(name))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hard_links_and_dot_paths_are_the_same_file() {
        let dir = tempfile::tempdir().expect("tempdir");
        let a = dir.path().join("a.obj");
        std::fs::write(&a, b"v 0 0 0\n").expect("write");
        let link = dir.path().join("b.obj");
        std::fs::hard_link(&a, &link).expect("hard link");
        assert!(same_file(&a, &link), "a hard link reaches the same file");
        assert!(same_file(&a, &dir.path().join(".").join("a.obj")));
        let fresh = dir.path().join("new.obj");
        assert!(same_file(&fresh, &dir.path().join(".").join("new.obj")));
        assert!(!same_file(&a, &fresh));
    }
}
