//! Crash-safe file output: the one atomic-write helper every gomdp crate uses for its records.

use std::fs::{File, OpenOptions};
use std::io::{self, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// Distinguishes the temporary files of concurrent writers within one process.
static COUNTER: AtomicU64 = AtomicU64::new(0);

/// Most attempts at finding an unused temporary name before giving up.
const MAX_ATTEMPTS: u32 = 64;

/// Writes `bytes` to `path` so that a reader, or a run killed part-way, sees either the old file
/// or the complete new one, never a half-written file.
///
/// The bytes go to a temporary file in the same directory, named `.<file name>.<pid>.<n>.tmp` and
/// created exclusively (an existing file of that name, such as a neighbour's `x.tmp`, is never
/// opened or overwritten); the file is flushed to disk, renamed over `path`, and the directory is
/// flushed too where the platform allows it, so the rename itself survives a power loss.
/// On any error the temporary file is removed; the error's message says what failed but not the
/// path, which callers add (as every gomdp crate does, in its own error type).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> io::Result<()> {
    let name = path
        .file_name()
        .ok_or_else(|| io::Error::new(io::ErrorKind::InvalidInput, "the path does not end in a file name"))?
        .to_string_lossy()
        .into_owned();
    if path.is_dir() {
        return Err(io::Error::new(io::ErrorKind::IsADirectory, "it is a directory, not a file"));
    }
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let (tmp, mut file) = create_temp(&dir, &name)?;
    let written = file.write_all(bytes).and_then(|()| file.sync_all());
    drop(file);
    if let Err(e) = written.and_then(|()| std::fs::rename(&tmp, path)) {
        let _ = std::fs::remove_file(&tmp);
        return Err(e);
    }
    // Flushing a directory is not possible everywhere (Windows cannot open one as a file); the
    // file itself is complete either way.
    if let Ok(d) = File::open(&dir) {
        let _ = d.sync_all();
    }
    Ok(())
}

/// Creates a new, unused temporary file for `name` in `dir`.
fn create_temp(dir: &Path, name: &str) -> io::Result<(PathBuf, File)> {
    let pid = std::process::id();
    for _ in 0..MAX_ATTEMPTS {
        let n = COUNTER.fetch_add(1, Ordering::Relaxed);
        let tmp = dir.join(format!(".{name}.{pid}.{n}.tmp"));
        match OpenOptions::new().write(true).create_new(true).open(&tmp) {
            Ok(file) => return Ok((tmp, file)),
            Err(e) if e.kind() == io::ErrorKind::AlreadyExists => {}
            Err(e) => return Err(io::Error::new(e.kind(), format!("cannot create a temporary file beside it: {e}"))),
        }
    }
    Err(io::Error::new(
        io::ErrorKind::AlreadyExists,
        format!("no unused temporary name beside it after {MAX_ATTEMPTS} attempts"),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(test: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("gomdp-core-fs-{test}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    #[test]
    fn writes_and_replaces_without_touching_a_neighbouring_tmp_file() {
        let dir = scratch("replace");
        let neighbour = dir.join("x.tmp");
        std::fs::write(&neighbour, "keep me").unwrap();
        let target = dir.join("x.json");
        write_atomic(&target, b"first").unwrap();
        write_atomic(&target, b"second").unwrap();
        assert_eq!(std::fs::read_to_string(&target).unwrap(), "second");
        assert_eq!(std::fs::read_to_string(&neighbour).unwrap(), "keep me");
        // Nothing is left behind but the two files.
        let mut names: Vec<String> = std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
        names.sort();
        assert_eq!(names, ["x.json", "x.tmp"]);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_directory_or_a_missing_folder_is_an_error() {
        let dir = scratch("errors");
        let err = write_atomic(&dir, b"x").unwrap_err().to_string();
        assert!(err.contains("is a directory"), "{err}");
        let missing = dir.join("no/such/folder/out.json");
        let err = write_atomic(&missing, b"x").unwrap_err();
        assert_eq!(err.kind(), io::ErrorKind::NotFound, "{err}");
        assert!(err.to_string().starts_with("cannot create a temporary file beside it"), "{err}");
        // A refused write leaves no temporary file behind.
        let sub = dir.join("sub");
        std::fs::create_dir_all(sub.join("inner")).unwrap();
        assert!(write_atomic(&sub, b"x").is_err());
        let leftovers = std::fs::read_dir(&dir).unwrap().filter(|e| e.as_ref().unwrap().file_name().to_string_lossy().ends_with(".tmp")).count();
        assert_eq!(leftovers, 0);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn concurrent_writers_get_distinct_temporary_files() {
        let dir = scratch("concurrent");
        std::thread::scope(|s| {
            for k in 0..8 {
                let dir = &dir;
                s.spawn(move || {
                    for _ in 0..20 {
                        write_atomic(&dir.join(format!("f{}.txt", k % 2)), format!("{k}").repeat(1000).as_bytes()).unwrap();
                    }
                });
            }
        });
        for f in ["f0.txt", "f1.txt"] {
            let text = std::fs::read_to_string(dir.join(f)).unwrap();
            // One writer's complete output, never a mix.
            assert_eq!(text.len(), 1000);
            assert!(text.chars().all(|c| c == text.chars().next().unwrap()));
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
