//! Writing a result directory all at once: files are staged under a temporary
//! folder inside the destination and renamed into place only when every one of
//! them was written, so a failed run leaves no partial output.
//!
//! Two runs writing into the same directory at once each stage in their own folder and
//! commit under an exclusive lock on the directory, so the directory holds one run's files,
//! never a mix. An interrupted run (SIGINT, SIGTERM) removes its staging folder, and the
//! result directory if it made it, before exiting ([`install_interrupt_cleanup`]).

use crate::error::{KeelError, Result};
use crate::mesh::{io, TriMesh};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Mutex;

/// What an interruption must remove: staging folders in use, and result directories this
/// process created and has not committed into. Commits hold the lock, so an interruption
/// waits for a commit in progress and never sees half of one.
static PENDING: Mutex<Vec<Pending>> = Mutex::new(Vec::new());
static NEXT_ID: AtomicU64 = AtomicU64::new(0);

struct Pending {
    id: u64,
    tmp: PathBuf,
    created_dir: Option<PathBuf>,
}

fn pending() -> std::sync::MutexGuard<'static, Vec<Pending>> {
    PENDING.lock().unwrap_or_else(|e| e.into_inner())
}

/// Removes a staging folder, and the result directory when this run created it and it is
/// still empty.
fn clean(tmp: &Path, created_dir: Option<&Path>) {
    let _ = std::fs::remove_dir_all(tmp);
    if let Some(d) = created_dir {
        let _ = std::fs::remove_dir(d); // only succeeds when empty
    }
}

/// Installs a handler for SIGINT and SIGTERM that removes every staging folder (and result
/// directory this process created but has not filled) and exits with 128 + the signal
/// number (130, 143). A commit in progress finishes first.
pub fn install_interrupt_cleanup() -> std::io::Result<()> {
    #[cfg(unix)]
    {
        use signal_hook::consts::{SIGINT, SIGTERM};
        let mut signals = signal_hook::iterator::Signals::new([SIGINT, SIGTERM])?;
        std::thread::spawn(move || {
            if let Some(sig) = signals.forever().next() {
                let list = pending();
                for p in list.iter() {
                    // The run may still be writing into the folder: a file created after the
                    // listing makes the removal fail, so repeat until the folder is gone (no
                    // file can be created in it after that).
                    for _ in 0..100 {
                        clean(&p.tmp, p.created_dir.as_deref());
                        if !p.tmp.exists() {
                            break;
                        }
                        std::thread::sleep(std::time::Duration::from_millis(2));
                    }
                }
                let name = if sig == SIGINT { "SIGINT" } else { "SIGTERM" };
                eprintln!("\nkeel: interrupted by {name}; no partial result left behind");
                std::process::exit(128 + sig);
            }
        });
    }
    Ok(())
}

/// A set of files to be written together into one directory.
pub struct Staged {
    dir: PathBuf,
    tmp: PathBuf,
    names: Vec<String>,
    /// The destination, when this run created it.
    created_dir: Option<PathBuf>,
    id: u64,
}

fn io_err(path: &Path, source: std::io::Error) -> KeelError {
    KeelError::Output { path: path.to_path_buf(), reason: source.to_string() }
}

/// The files a carving result is made of ([`Staged`] writes them; `keel float` and the
/// others replace them in their --out).
pub const RESULT_FILES: [&str; 6] =
    ["interior.obj", "hollow.stl", "hollow.3mf", "outer.obj", "report.json", "trace.json"];

/// Whether writing a result into a directory replaces or removes a file of this name there.
pub fn replaced_by_a_result(name: &str) -> bool {
    RESULT_FILES.contains(&name) || is_derived(name)
}

/// Files derived from a result (validation, figures) that a new result makes stale.
fn is_derived(name: &str) -> bool {
    matches!(name, "validation.json" | "scene.json" | "mujoco_check.json")
        || ["gz.", "section.", "convergence.", "sim-", "theory-"].iter().any(|p| name.starts_with(p))
            && (name.ends_with(".png") || name.ends_with(".svg"))
}

impl Staged {
    /// Starts staging into `dir`, created if missing, in a folder of this run's own.
    pub fn new(dir: &Path) -> Result<Staged> {
        let id = NEXT_ID.fetch_add(1, Ordering::Relaxed);
        let tmp = dir.join(format!(".keel-staging-{}-{id}", std::process::id()));
        let mut list = pending();
        let created_dir = (!dir.exists()).then(|| dir.to_path_buf());
        std::fs::create_dir_all(dir).map_err(|e| io_err(dir, e))?;
        if let Err(e) = std::fs::create_dir(&tmp) {
            clean(&tmp, created_dir.as_deref());
            return Err(io_err(&tmp, e));
        }
        list.push(Pending { id, tmp: tmp.clone(), created_dir: created_dir.clone() });
        Ok(Staged { dir: dir.to_path_buf(), tmp, names: Vec::new(), created_dir, id })
    }

    pub fn mesh(&mut self, name: &str, mesh: &TriMesh) -> Result<()> {
        io::write_mesh(&self.tmp.join(name), mesh)?;
        self.names.push(name.to_string());
        Ok(())
    }

    pub fn json<T: serde::Serialize>(&mut self, name: &str, value: &T) -> Result<()> {
        let text = serde_json::to_string_pretty(value)
            .map_err(|e| KeelError::InvalidArgument(format!("cannot serialise {name}: {e}")))?;
        self.bytes(name, text.as_bytes())
    }

    pub fn bytes(&mut self, name: &str, data: &[u8]) -> Result<()> {
        let p = self.tmp.join(name);
        std::fs::write(&p, data).map_err(|e| io_err(&p, e))?;
        self.names.push(name.to_string());
        Ok(())
    }

    /// The staging folder, for writers that need a path (plots).
    pub fn staging_path(&self, name: &str) -> PathBuf {
        self.tmp.join(name)
    }

    /// Records a file a writer put at [`Staged::staging_path`].
    pub fn add_existing(&mut self, name: &str) {
        self.names.push(name.to_string());
    }

    /// Moves every staged file into the destination, first removing what an earlier result
    /// there derived (validation, figures), which would no longer match.
    pub fn commit(mut self) -> Result<Vec<PathBuf>> {
        let mut list = pending();
        let lock = std::fs::File::open(&self.dir).map_err(|e| io_err(&self.dir, e))?;
        lock.lock().map_err(|e| io_err(&self.dir, e))?;
        if let Ok(entries) = std::fs::read_dir(&self.dir) {
            for e in entries.flatten() {
                let name = e.file_name().to_string_lossy().into_owned();
                if is_derived(&name) && !self.names.contains(&name) {
                    std::fs::remove_file(e.path()).map_err(|err| io_err(&e.path(), err))?;
                }
            }
        }
        let mut out = Vec::new();
        for n in &self.names {
            let (from, to) = (self.tmp.join(n), self.dir.join(n));
            std::fs::rename(&from, &to).map_err(|e| io_err(&to, e))?;
            out.push(to);
        }
        let _ = std::fs::remove_dir_all(&self.tmp);
        list.retain(|p| p.id != self.id);
        self.created_dir = None; // committed: the directory is the result now
        drop(lock);
        Ok(out)
    }
}

impl Drop for Staged {
    /// An abandoned staging (an error before the commit) leaves nothing behind.
    fn drop(&mut self) {
        let mut list = pending();
        clean(&self.tmp, self.created_dir.as_deref());
        list.retain(|p| p.id != self.id);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names(dir: &Path) -> Vec<String> {
        let mut v: Vec<String> =
            std::fs::read_dir(dir).unwrap().flatten().map(|e| e.file_name().to_string_lossy().into_owned()).collect();
        v.sort();
        v
    }

    /// A commit waits for the directory's lock: while another holder has it, none of the
    /// staged files appear; once released, all of them do, and no staging folder is left.
    #[test]
    fn commit_waits_for_the_directory_lock() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path().join("out");
        std::fs::create_dir(&dir).unwrap();
        let holder = std::fs::File::open(&dir).unwrap();
        holder.lock().unwrap();
        let d = dir.clone();
        let writer = std::thread::spawn(move || {
            let mut s = Staged::new(&d).unwrap();
            s.bytes("a.txt", b"run 1").unwrap();
            s.bytes("b.txt", b"run 1").unwrap();
            s.commit().unwrap();
        });
        std::thread::sleep(std::time::Duration::from_millis(300));
        assert!(names(&dir).iter().all(|n| n.starts_with(".keel-staging-")), "{:?}", names(&dir));
        holder.unlock().unwrap();
        writer.join().unwrap();
        assert_eq!(names(&dir), ["a.txt", "b.txt"]);
    }

    /// Runs committing into one directory at once each leave a complete set: after every
    /// commit both files come from one run, and no staging folder remains.
    #[test]
    fn concurrent_commits_do_not_mix() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path().join("out");
        let threads: Vec<_> = (0..4)
            .map(|k| {
                let d = dir.clone();
                std::thread::spawn(move || {
                    for i in 0..25 {
                        let token = format!("run {k}.{i}");
                        let mut s = Staged::new(&d).unwrap();
                        s.bytes("a.txt", token.as_bytes()).unwrap();
                        s.bytes("b.txt", token.as_bytes()).unwrap();
                        s.commit().unwrap();
                    }
                })
            })
            .collect();
        for t in threads {
            t.join().unwrap();
        }
        assert_eq!(names(&dir), ["a.txt", "b.txt"]);
        assert_eq!(std::fs::read(dir.join("a.txt")).unwrap(), std::fs::read(dir.join("b.txt")).unwrap());
    }

    /// A staging dropped before its commit (an error) removes its folder, and the directory
    /// when it made it.
    #[test]
    fn abandoned_staging_leaves_nothing() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path().join("new");
        let mut s = Staged::new(&dir).unwrap();
        s.bytes("a.txt", b"x").unwrap();
        drop(s);
        assert!(!dir.exists());
        std::fs::create_dir(&dir).unwrap();
        std::fs::write(dir.join("old.txt"), b"kept").unwrap();
        drop(Staged::new(&dir).unwrap());
        assert_eq!(names(&dir), ["old.txt"]);
    }
}
