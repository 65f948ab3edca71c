//! Output files: checked as a set before any work starts, then written all or nothing.
//!
//! A command that writes several files (a mesh and its report, a glTF and its buffer, spots and a suggested
//! region) must never leave half of them behind: a report that cannot be written must not leave the mesh
//! written, and one output must never replace another or an input. So every output path is checked up front
//! ([`check_output_paths`]), and a save ([`write_files_atomically`]) first writes every file to a temporary in
//! its folder, then renames them all into place, putting back what was there if any rename fails.
//!
//! Temporaries are anonymous while they are written where the OS allows it (Linux `O_TMPFILE`), so a process
//! killed mid-write leaves nothing; they get a name (`.NAME.sheen-PID-….tmp`) only for the final renames. The
//! named ones a killed process did leave are removed by the next save into that folder once their process is
//! gone.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use super::file_identity::{resolved, FileIdentity};
use super::{IoError, OutputFile};

/// What marks Sheen's temporary files: `.NAME` + this + `PID-NANOS-SEQ[.old].tmp`.
const TEMP_MARK: &str = ".sheen-";

/// Checks, before any work is done, that every path in `outputs` can be written as a new version of that
/// file: its folder exists and is writable, it is not a folder, no two outputs are the same file, and none is
/// one of `inputs` (compared after resolving links and by device and inode, so a hard link, a bind mount or
/// `./name` does not get through).
pub fn check_output_paths(outputs: &[&Path], inputs: &[&Path]) -> Result<(), IoError> {
    let input_ids: Vec<(&Path, Option<FileIdentity>, Option<PathBuf>)> = inputs
        .iter()
        .map(|p| (*p, FileIdentity::of(p), std::fs::canonicalize(p).ok().or_else(|| resolved(p))))
        .collect();
    let mut seen: Vec<(&Path, PathBuf, Option<FileIdentity>)> = Vec::with_capacity(outputs.len());
    let mut probed: Vec<PathBuf> = Vec::new();
    for &out in outputs {
        let target = check_target(out)?;
        let id = FileIdentity::of(&target);
        for (input, input_id, input_path) in &input_ids {
            let same_id = id.is_some() && id == *input_id;
            if same_id || input_path.as_ref() == Some(&target) {
                return Err(refused(out, format!("refusing to overwrite an input file ({})", input.display())));
            }
        }
        for (other, other_target, other_id) in &seen {
            if *other_target == target || (id.is_some() && id == *other_id) {
                return Err(refused(out, format!("two outputs name the same file ({})", other.display())));
            }
        }
        let dir = target.parent().map(Path::to_path_buf).unwrap_or_default();
        if !probed.contains(&dir) {
            probe_writable(out, &dir)?;
            probed.push(dir);
        }
        seen.push((out, target, id));
    }
    Ok(())
}

/// Writes every file to a temporary in its folder, flushes it to disk, and only then renames them all into
/// place; if a rename fails, the files already renamed are put back as they were.
///
/// Refuses (before writing anything) two files with the same target or a target that is a folder. A failure
/// (full disk, permission, crash) leaves every target as it was and no temporary behind.
pub fn write_files_atomically(files: &[OutputFile]) -> Result<(), IoError> {
    let mut targets: Vec<PathBuf> = Vec::with_capacity(files.len());
    for f in files {
        let target = check_target(&f.path)?;
        if targets.contains(&target) {
            return Err(refused(&f.path, "two outputs name the same file".into()));
        }
        targets.push(target);
    }
    let mut dirs: Vec<&Path> = targets.iter().filter_map(|t| t.parent()).collect();
    dirs.sort();
    dirs.dedup();
    for dir in &dirs {
        remove_stale_temporaries(dir);
    }
    // Stage every file; nothing visible has changed until all of them are on disk.
    let mut staged: Vec<Staged> = Vec::with_capacity(files.len());
    for (f, target) in files.iter().zip(&targets) {
        match stage(target, &f.bytes) {
            Ok(s) => staged.push(s),
            Err(source) => {
                discard(staged);
                return Err(IoError::Os { path: f.path.clone(), source });
            }
        }
    }
    let mut named: Vec<PathBuf> = Vec::with_capacity(staged.len());
    let mut failure = None;
    for (s, (f, target)) in staged.into_iter().zip(files.iter().zip(&targets)) {
        if failure.is_some() {
            continue;
        }
        match s.into_named(target) {
            Ok(path) => named.push(path),
            Err(source) => failure = Some(IoError::Os { path: f.path.clone(), source }),
        }
    }
    if let Some(e) = failure {
        for tmp in &named {
            let _ = std::fs::remove_file(tmp);
        }
        return Err(e);
    }
    commit(&named, &targets, files)?;
    for dir in dirs {
        sync_dir(dir);
    }
    Ok(())
}

/// Removes the temporaries that Sheen processes which no longer run left in `dir` (a process killed between
/// naming its temporaries and renaming them). Best effort: a file that cannot be removed stays.
pub(crate) fn remove_stale_temporaries(dir: &Path) {
    // Without /proc there is no safe way to tell a dead process from a live one: leave everything.
    if !Path::new("/proc/self").exists() {
        return;
    }
    let Ok(entries) = std::fs::read_dir(if dir.as_os_str().is_empty() { Path::new(".") } else { dir }) else {
        return;
    };
    let own = std::process::id();
    for entry in entries.flatten() {
        let name = entry.file_name();
        let Some(pid) = name.to_str().and_then(temp_owner) else { continue };
        if pid == own || Path::new(&format!("/proc/{pid}")).exists() {
            continue;
        }
        if entry.file_type().is_ok_and(|t| t.is_file()) {
            let _ = std::fs::remove_file(entry.path());
        }
    }
}

/// The process id in the name of one of Sheen's temporary files, or `None` for any other name.
fn temp_owner(name: &str) -> Option<u32> {
    if !name.starts_with('.') || !name.ends_with(".tmp") {
        return None;
    }
    let rest = &name[name.rfind(TEMP_MARK)? + TEMP_MARK.len()..];
    let mut parts = rest.split('-');
    let pid = parts.next()?.parse().ok()?;
    let nanos = parts.next()?;
    nanos.bytes().all(|b| b.is_ascii_digit()).then_some(pid)
}

/// The target a path will be written to (its folder resolved), after checking that the folder exists and
/// that the target is not a folder itself.
fn check_target(out: &Path) -> Result<PathBuf, IoError> {
    let name = out.file_name().ok_or_else(|| refused(out, "is not a file name".into()))?;
    let parent = match out.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    let dir = std::fs::canonicalize(parent).map_err(|e| match e.kind() {
        std::io::ErrorKind::NotFound => refused(out, format!("the folder {} does not exist", parent.display())),
        _ => IoError::Os { path: out.to_path_buf(), source: e },
    })?;
    if !dir.is_dir() {
        return Err(refused(out, format!("{} is not a folder", parent.display())));
    }
    let target = dir.join(name);
    if std::fs::metadata(&target).is_ok_and(|m| m.is_dir()) {
        return Err(refused(out, "is a folder, not a file".into()));
    }
    Ok(target)
}

/// Creates and removes a temporary in `dir`, so a folder Sheen may not write in is refused before the work.
fn probe_writable(out: &Path, dir: &Path) -> Result<(), IoError> {
    let probe = temp_path(&dir.join("probe"), "");
    match std::fs::OpenOptions::new().write(true).create_new(true).open(&probe) {
        Ok(_) => {
            let _ = std::fs::remove_file(&probe);
            Ok(())
        }
        Err(e) => Err(refused(out, format!("cannot write in the folder {}: {e}", dir.display()))),
    }
}

/// A file written to disk but not yet in place.
enum Staged {
    /// An anonymous file (Linux `O_TMPFILE`): nothing to clean up if the process dies.
    #[cfg(target_os = "linux")]
    Anonymous(std::fs::File),
    /// A named temporary in the target's folder.
    Named(PathBuf),
}

impl Staged {
    /// Gives the staged file its temporary name next to `target`, ready for the rename.
    fn into_named(self, target: &Path) -> std::io::Result<PathBuf> {
        match self {
            #[cfg(target_os = "linux")]
            Staged::Anonymous(file) => {
                let tmp = temp_path(target, "");
                linux::link_anonymous(&file, &tmp)?;
                Ok(tmp)
            }
            Staged::Named(path) => Ok(path),
        }
    }
}

/// Removes what was staged so far.
fn discard(staged: Vec<Staged>) {
    for s in staged {
        if let Staged::Named(path) = s {
            let _ = std::fs::remove_file(path);
        }
    }
}

/// Writes `bytes` to a new, synced temporary for `target`.
fn stage(target: &Path, bytes: &[u8]) -> std::io::Result<Staged> {
    #[cfg(target_os = "linux")]
    if let Some(mut file) = target.parent().and_then(linux::anonymous_file) {
        file.write_all(bytes)?;
        file.sync_all()?;
        return Ok(Staged::Anonymous(file));
    }
    let tmp = temp_path(target, "");
    match write_synced(&tmp, bytes) {
        Ok(()) => Ok(Staged::Named(tmp)),
        Err(e) => {
            let _ = std::fs::remove_file(&tmp);
            Err(e)
        }
    }
}

/// Renames every temporary onto its target, keeping a hard link to each replaced file until all renames
/// succeeded; on a failure the replaced files are put back and the new ones removed.
fn commit(named: &[PathBuf], targets: &[PathBuf], files: &[OutputFile]) -> Result<(), IoError> {
    let mut done: Vec<(&Path, Option<PathBuf>)> = Vec::with_capacity(named.len());
    for (i, (tmp, target)) in named.iter().zip(targets).enumerate() {
        let backup = if std::fs::symlink_metadata(target).is_ok() {
            let backup = temp_path(target, ".old");
            std::fs::hard_link(target, &backup).ok().map(|()| backup)
        } else {
            None
        };
        if let Err(source) = std::fs::rename(tmp, target) {
            if let Some(b) = &backup {
                let _ = std::fs::remove_file(b);
            }
            for (earlier, backup) in done.iter().rev() {
                match backup {
                    Some(b) => {
                        let _ = std::fs::rename(b, earlier);
                    }
                    None => {
                        let _ = std::fs::remove_file(earlier);
                    }
                }
            }
            for tmp in &named[i..] {
                let _ = std::fs::remove_file(tmp);
            }
            return Err(IoError::Os { path: files[i].path.clone(), source });
        }
        done.push((target, backup));
    }
    for (_, backup) in done {
        if let Some(b) = backup {
            let _ = std::fs::remove_file(b);
        }
    }
    Ok(())
}

/// Flushes a folder's entries (the renames) to disk, where the OS allows it.
fn sync_dir(dir: &Path) {
    #[cfg(unix)]
    if let Ok(d) = std::fs::File::open(dir) {
        let _ = d.sync_all();
    }
    #[cfg(not(unix))]
    let _ = dir;
}

/// Writes `bytes` to a new file at `path` and syncs it; used for the temporary file of an atomic save.
pub(crate) fn write_synced(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let mut file = std::fs::OpenOptions::new().write(true).create_new(true).open(path)?;
    file.write_all(bytes)?;
    file.sync_all()
}

/// A hidden temporary name in the target's folder (so the final rename stays on one file system), unique
/// within this process and marked with its id so that a later save can tell when it was left behind.
fn temp_path(target: &Path, kind: &str) -> PathBuf {
    static SEQUENCE: AtomicU64 = AtomicU64::new(0);
    let name = target.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_else(|| "out".into());
    let nanos = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map(|d| d.as_nanos()).unwrap_or(0);
    let unique = format!(
        ".{name}{TEMP_MARK}{}-{nanos}-{}{kind}.tmp",
        std::process::id(),
        SEQUENCE.fetch_add(1, Ordering::Relaxed)
    );
    target.with_file_name(unique)
}

/// An [`IoError::Refused`] for `path`.
fn refused(path: &Path, problem: String) -> IoError {
    IoError::Refused { path: path.to_path_buf(), problem }
}

/// Anonymous temporaries on Linux.
#[cfg(target_os = "linux")]
mod linux {
    use std::ffi::CString;
    use std::os::fd::{AsRawFd, FromRawFd};
    use std::os::unix::ffi::OsStrExt;
    use std::path::Path;

    /// A new unnamed file in `dir` (`O_TMPFILE`), or `None` where the kernel or file system has none.
    pub(super) fn anonymous_file(dir: &Path) -> Option<std::fs::File> {
        let dir = if dir.as_os_str().is_empty() { Path::new(".") } else { dir };
        let c = CString::new(dir.as_os_str().as_bytes()).ok()?;
        // SAFETY: `c` is a valid NUL-terminated path; the returned descriptor is owned by the File below.
        let fd = unsafe { libc::open(c.as_ptr(), libc::O_TMPFILE | libc::O_WRONLY | libc::O_CLOEXEC, 0o666) };
        if fd < 0 {
            return None;
        }
        // SAFETY: `fd` is a freshly opened descriptor that nothing else owns.
        Some(unsafe { std::fs::File::from_raw_fd(fd) })
    }

    /// Gives an anonymous file the name `target` (which must not exist).
    pub(super) fn link_anonymous(file: &std::fs::File, target: &Path) -> std::io::Result<()> {
        let from = CString::new(format!("/proc/self/fd/{}", file.as_raw_fd()))?;
        let to = CString::new(target.as_os_str().as_bytes())?;
        // SAFETY: both are valid NUL-terminated paths.
        let r = unsafe {
            libc::linkat(libc::AT_FDCWD, from.as_ptr(), libc::AT_FDCWD, to.as_ptr(), libc::AT_SYMLINK_FOLLOW)
        };
        if r == 0 {
            Ok(())
        } else {
            Err(std::io::Error::last_os_error())
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn entries(dir: &Path) -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(dir)
            .expect("ls")
            .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }

    #[test]
    fn failed_save_leaves_old_file_intact() {
        let dir = tempfile::tempdir().expect("tempdir");
        let good = dir.path().join("a.txt");
        std::fs::write(&good, b"old").expect("write");
        // The second target's folder does not exist.
        let files = vec![
            OutputFile { path: good.clone(), bytes: b"new".to_vec() },
            OutputFile { path: dir.path().join("missing/b.txt"), bytes: b"x".to_vec() },
        ];
        assert!(write_files_atomically(&files).is_err());
        assert_eq!(std::fs::read(&good).expect("read"), b"old");
        assert_eq!(entries(dir.path()), vec!["a.txt"], "temporary files were left behind");
    }

    #[test]
    fn successful_save_replaces() {
        let dir = tempfile::tempdir().expect("tempdir");
        let target = dir.path().join("a.txt");
        std::fs::write(&target, b"old").expect("write");
        write_files_atomically(&[OutputFile { path: target.clone(), bytes: b"new".to_vec() }]).expect("save");
        assert_eq!(std::fs::read(&target).expect("read"), b"new");
        assert_eq!(entries(dir.path()), vec!["a.txt"]);
    }

    #[test]
    fn a_failing_rename_puts_back_the_files_already_replaced() {
        let dir = tempfile::tempdir().expect("tempdir");
        let first = dir.path().join("a.obj");
        let fresh = dir.path().join("b.json");
        std::fs::write(&first, b"old").expect("write");
        // A folder appears at the last target after the check: its rename fails.
        let blocked = dir.path().join("c.bin");
        let files = [
            OutputFile { path: first.clone(), bytes: b"new".to_vec() },
            OutputFile { path: fresh.clone(), bytes: b"report".to_vec() },
            OutputFile { path: blocked.clone(), bytes: b"buffer".to_vec() },
        ];
        let targets: Vec<PathBuf> = files.iter().map(|f| f.path.clone()).collect();
        let named: Vec<PathBuf> = files
            .iter()
            .map(|f| {
                let tmp = temp_path(&f.path, "");
                write_synced(&tmp, &f.bytes).expect("stage");
                tmp
            })
            .collect();
        std::fs::create_dir(&blocked).expect("mkdir");
        std::fs::write(blocked.join("inside"), b"x").expect("write");
        assert!(commit(&named, &targets, &files).is_err());
        assert_eq!(std::fs::read(&first).expect("read"), b"old", "the replaced file is back");
        assert!(!fresh.exists(), "the new file is gone");
        assert_eq!(entries(dir.path()), vec!["a.obj", "c.bin"], "no temporary or backup is left");
    }

    #[test]
    fn two_files_for_one_target_or_a_folder_target_write_nothing() {
        let dir = tempfile::tempdir().expect("tempdir");
        let a = dir.path().join("a.obj");
        let same = dir.path().join(".").join("a.obj");
        let files =
            [OutputFile { path: a.clone(), bytes: b"1".to_vec() }, OutputFile { path: same, bytes: b"2".to_vec() }];
        assert!(write_files_atomically(&files).is_err());
        assert!(!a.exists());
        std::fs::create_dir(dir.path().join("o.bin")).expect("mkdir");
        let files = [
            OutputFile { path: dir.path().join("o.gltf"), bytes: b"{}".to_vec() },
            OutputFile { path: dir.path().join("o.bin"), bytes: b"x".to_vec() },
        ];
        let e = write_files_atomically(&files).expect_err("a folder is no target");
        assert!(e.to_string().contains("is a folder"), "{e}");
        assert_eq!(entries(dir.path()), vec!["o.bin"]);
    }

    #[test]
    fn output_checks_catch_inputs_through_other_paths_and_missing_folders() {
        let dir = tempfile::tempdir().expect("tempdir");
        let input = dir.path().join("in.obj");
        std::fs::write(&input, b"v 0 0 0\n").expect("write");
        let link = dir.path().join("link.obj");
        std::fs::hard_link(&input, &link).expect("hard link");
        let out = dir.path().join("out.obj");
        let e = check_output_paths(&[&link], &[&input]).expect_err("a hard link to the input");
        assert!(e.to_string().contains("refusing to overwrite an input file"), "{e}");
        assert!(check_output_paths(&[&dir.path().join("./in.obj")], &[&input]).is_err());
        let e = check_output_paths(&[&out, &dir.path().join("nodir/r.json")], &[&input]).expect_err("no folder");
        assert!(e.to_string().contains("does not exist"), "{e}");
        let e = check_output_paths(&[&out, &dir.path().join("./out.obj")], &[&input]).expect_err("same output twice");
        assert!(e.to_string().contains("same file"), "{e}");
        check_output_paths(&[&out, &dir.path().join("r.json")], &[&input]).expect("fine");
        assert_eq!(entries(dir.path()), vec!["in.obj", "link.obj"], "the probe left nothing");
    }

    #[test]
    fn stale_temporaries_of_dead_processes_are_removed_on_the_next_save() {
        let dir = tempfile::tempdir().expect("tempdir");
        // A pid above the kernel's maximum (4194304) belongs to no process.
        let dead = dir.path().join(".big.obj.sheen-4194999-123456-0.tmp");
        let dead_backup = dir.path().join(".big.obj.sheen-4194999-123456-1.old.tmp");
        let alive = dir.path().join(format!(".big.obj.sheen-{}-1-0.tmp", std::process::id()));
        let unrelated = dir.path().join(".notes.tmp");
        for p in [&dead, &dead_backup, &alive, &unrelated] {
            std::fs::write(p, b"x").expect("write");
        }
        write_files_atomically(&[OutputFile { path: dir.path().join("big.obj"), bytes: b"v".to_vec() }]).expect("save");
        assert!(!dead.exists() && !dead_backup.exists(), "stale temporaries stay");
        assert!(alive.exists() && unrelated.exists(), "a live process's or a foreign file was removed");
    }

    #[test]
    fn temp_names_parse_back_to_their_process() {
        let t = temp_path(Path::new("/x/a.sheen-1.obj"), ".old");
        let name = t.file_name().and_then(|n| n.to_str()).expect("name");
        assert_eq!(temp_owner(name), Some(std::process::id()));
        assert_eq!(temp_owner(".a.tmp"), None);
        assert_eq!(temp_owner("a.sheen-12-3.tmp"), None);
    }
}
