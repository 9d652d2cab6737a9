//! Atomic file writing: a temporary file in the target's directory, flushed
//! and synced, then renamed over the target, so that an interrupted run never
//! leaves a half-written file under the final name.

use std::fs::{self, File};
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use crate::SimError;

/// The temporary name used while writing `path`: `.NAME.tmp-PID-N` beside
/// it, `N` counting the writes of this process, so that two threads writing
/// the same target never share a temporary file.
fn temp_path(path: &Path) -> PathBuf {
    static WRITES: AtomicU64 = AtomicU64::new(0);
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "out".to_owned());
    let n = WRITES.fetch_add(1, Ordering::Relaxed);
    path.with_file_name(format!(".{name}.tmp-{}-{n}", std::process::id()))
}

/// Writes a file atomically: `fill` writes the content into a buffered
/// temporary file, which is synced and renamed to `path`. On any error the
/// temporary file is removed and `path` is left as it was.
pub fn write_atomic(
    path: &Path,
    fill: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
) -> Result<(), SimError> {
    let tmp = temp_path(path);
    let result = (|| -> std::io::Result<()> {
        let file = File::create(&tmp)?;
        let mut w = BufWriter::new(file);
        fill(&mut w)?;
        let file = w.into_inner().map_err(|e| e.into_error())?;
        file.sync_all()?;
        fs::rename(&tmp, path)
    })();
    if let Err(source) = result {
        // Best effort: the temporary may not exist if creation failed.
        let _ = fs::remove_file(&tmp);
        return Err(SimError::io(path, source));
    }
    Ok(())
}

#[cfg(test)]
#[allow(
    clippy::float_cmp,
    reason = "tests check exact (bit-identical) values on purpose"
)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("sim-atomic-{}-{name}", std::process::id()));
        let _ = fs::remove_dir_all(&dir);
        fs::create_dir_all(&dir).unwrap();
        dir
    }

    #[test]
    fn writes_and_replaces() {
        let dir = scratch("ok");
        let p = dir.join("a.txt");
        write_atomic(&p, |w| w.write_all(b"first")).unwrap();
        write_atomic(&p, |w| w.write_all(b"second")).unwrap();
        assert_eq!(fs::read_to_string(&p).unwrap(), "second");
        // No temporary left behind.
        assert_eq!(fs::read_dir(&dir).unwrap().count(), 1);
    }

    #[test]
    fn failure_midway_keeps_old_content_and_no_temporary() {
        let dir = scratch("fail");
        let p = dir.join("a.txt");
        write_atomic(&p, |w| w.write_all(b"good")).unwrap();
        let err = write_atomic(&p, |w| {
            w.write_all(b"half-writ")?;
            Err(std::io::Error::other("interrupted"))
        })
        .unwrap_err();
        assert!(matches!(err, SimError::Io { .. }));
        assert_eq!(fs::read_to_string(&p).unwrap(), "good");
        assert_eq!(fs::read_dir(&dir).unwrap().count(), 1);
    }

    #[test]
    fn concurrent_writes_of_one_target_do_not_collide() {
        let dir = scratch("concurrent");
        let p = dir.join("a.txt");
        let bodies: Vec<String> = (0..8)
            .map(|t| format!("writer {t}: {}\n", "x".repeat(4096 + t)))
            .collect();
        std::thread::scope(|s| {
            for body in &bodies {
                let p = &p;
                s.spawn(move || {
                    for _ in 0..20 {
                        write_atomic(p, |w| w.write_all(body.as_bytes())).unwrap();
                    }
                });
            }
        });
        // One whole write won, and no temporary is left behind.
        let got = fs::read_to_string(&p).unwrap();
        assert!(bodies.contains(&got), "mixed content");
        assert_eq!(fs::read_dir(&dir).unwrap().count(), 1);
    }

    #[test]
    fn missing_directory_is_an_io_error() {
        let dir = scratch("missing");
        let err = write_atomic(&dir.join("no/such/dir/a.txt"), |w| w.write_all(b"x")).unwrap_err();
        assert_eq!(err.kind(), crate::ErrorKind::Output);
    }
}
