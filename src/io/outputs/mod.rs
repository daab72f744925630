//! The output policy of every subcommand: nothing the user gave is destroyed, nothing
//! partial is left behind.
//!
//! A subcommand declares what it reads and what it will write before it reads anything:
//!
//! ```ignore
//! let mut out = Outputs::new()
//!     .input("RUN", &args.run)
//!     .input("--validate", &args.validate)
//!     .output("-o", &args.out)
//!     .output("--svg", &args.svg)
//!     .check()?;
//! // … read, compute …
//! out.json(&args.out, &wire)?;
//! out.commit()
//! ```
//!
//! - **Collisions** ([`Outputs::check`], again in [`Outputs::commit`]): an output that
//!   resolves to an input (the same device and inode, so through symlinks and hard links too,
//!   or the same path once its existing folders are resolved) or to another output of the
//!   command (sidecars and the figures of a figure folder included) is refused, exit 2,
//!   naming both. So is an output that is a folder, or whose folder does not exist, before
//!   any work is done.
//! - **Staged commit** ([`Outputs::commit`]): the finished artifacts are held in memory;
//!   each is written to a temporary file beside its target, and only when all of them are
//!   written are they renamed into place. A target that already exists is kept as a hard
//!   link until every rename succeeded, so a failing rename restores it. A device or pipe
//!   (`-o /dev/null`, a fifo) is written in place after the temporaries and before the
//!   renames.
//! - **Replaced folders** ([`Outputs::replaced_folder`], `simulate --campaign --out-dir`): the
//!   folder is built under a temporary name beside it and renamed into place when complete;
//!   a folder of an earlier campaign is replaced whole, any other non-empty folder refused.
//! - **Signals** ([`install_signal_cleanup`]): every temporary is registered; on SIGINT,
//!   SIGTERM or SIGHUP they are removed and the process dies of the signal (so the shell and
//!   `make` see it). A commit holds the registry while it renames, so a signal lands before
//!   or after it, never in the middle.
//!
//! Every temporary's name contains `.tmp-<pid>` and is at most [`NAME_MAX`] bytes, however
//! long the target's name.

mod commit;
mod paths;
mod registry;

use crate::error::{Error, InputError, Result};
use commit::{commit_folders, temp_name, write_all};
use paths::{
    check_against, check_replaceable, check_writable_file, create_dirs, parent_of, resolved_path,
    Declared,
};
use registry::{create_registered, remove_tree, unregister};
use serde::Serialize;
use std::ffi::OsString;
use std::io::Write;
use std::path::{Path, PathBuf};

pub use registry::{install_signal_cleanup, remove_all_temporaries};

/// The longest file name (bytes) of the file systems we write to (Linux NAME_MAX).
pub const NAME_MAX: usize = 255;

/// A path argument that may be absent: `&PathBuf`, `&Path`, `&Option<PathBuf>`, `&[PathBuf]`.
pub trait PathArgs {
    /// The paths given.
    fn paths(&self) -> Vec<&Path>;
}

impl PathArgs for Path {
    fn paths(&self) -> Vec<&Path> {
        vec![self]
    }
}
impl PathArgs for PathBuf {
    fn paths(&self) -> Vec<&Path> {
        vec![self.as_path()]
    }
}
impl PathArgs for Option<PathBuf> {
    fn paths(&self) -> Vec<&Path> {
        self.iter().map(PathBuf::as_path).collect()
    }
}
impl PathArgs for Option<&Path> {
    fn paths(&self) -> Vec<&Path> {
        self.iter().copied().collect()
    }
}
impl PathArgs for [PathBuf] {
    fn paths(&self) -> Vec<&Path> {
        self.iter().map(PathBuf::as_path).collect()
    }
}
impl PathArgs for Vec<PathBuf> {
    fn paths(&self) -> Vec<&Path> {
        self.iter().map(PathBuf::as_path).collect()
    }
}

/// An output folder and the names written into it (a figure folder), or `replaced` (a
/// campaign folder, replaced whole).
#[derive(Debug, Clone)]
struct Folder {
    decl: Declared,
    names: Vec<String>,
    replaced: bool,
}

/// A finished artifact waiting for the commit.
#[derive(Debug)]
struct Staged {
    path: PathBuf,
    bytes: Vec<u8>,
}

/// The output policy of one command (see the module documentation).
#[derive(Debug, Default)]
pub struct Outputs {
    inputs: Vec<Declared>,
    outputs: Vec<Declared>,
    folders: Vec<Folder>,
    staged: Vec<Staged>,
    /// Replaced folders being built: (target, staging folder).
    building: Vec<(PathBuf, PathBuf)>,
    /// Folders this command created (parents of a staging folder, figure folders): removed
    /// again, when empty, if the command fails.
    created_dirs: Vec<PathBuf>,
}

/// A refusal naming the path and the flag it came from (none for an unnamed output).
fn refuse(path: &Path, role: &str, message: String, hint: &str) -> Error {
    let e = InputError::new(message).in_file(path).hint(hint);
    if role.is_empty() {
        e.into()
    } else {
        e.field(role.to_string()).into()
    }
}

impl Outputs {
    /// No inputs or outputs yet.
    pub fn new() -> Self {
        Outputs::default()
    }

    /// Declares the input file(s) `paths` given by `role` (a flag such as `--plant`, or an
    /// argument name such as `RUN`).
    pub fn input<P: PathArgs + ?Sized>(mut self, role: &str, paths: &P) -> Self {
        self.add_input(role, paths);
        self
    }

    /// Declares inputs found while reading (files a campaign names).
    pub fn add_input<P: PathArgs + ?Sized>(&mut self, role: &str, paths: &P) {
        for p in paths.paths() {
            self.inputs.push(Declared::new(role, p));
        }
    }

    /// Declares the output file(s) `paths` of `role` (`-o`, `--svg`, "the sidecar of -o").
    pub fn output<P: PathArgs + ?Sized>(mut self, role: &str, paths: &P) -> Self {
        for p in paths.paths() {
            self.outputs.push(Declared::new(role, p));
        }
        self
    }

    /// Declares an output folder of `role` that receives files with these `names` (a
    /// figure folder; created at the commit if missing).
    pub fn folder<P: PathArgs + ?Sized>(mut self, role: &str, dir: &P, names: &[&str]) -> Self {
        for p in dir.paths() {
            self.folders.push(Folder {
                decl: Declared::new(role, p),
                names: names.iter().map(|s| s.to_string()).collect(),
                replaced: false,
            });
        }
        self
    }

    /// Declares an output folder of `role` that the command fills and replaces whole (see
    /// [`Outputs::replaced_folder`]).
    pub fn whole_folder<P: PathArgs + ?Sized>(mut self, role: &str, dir: &P) -> Self {
        for p in dir.paths() {
            self.folders.push(Folder {
                decl: Declared::new(role, p),
                names: Vec::new(),
                replaced: true,
            });
        }
        self
    }

    /// Checks the declared paths (see the module documentation) and returns the policy,
    /// ready to stage outputs.
    pub fn check(self) -> Result<Self> {
        self.check_declared()?;
        Ok(self)
    }

    /// Every declared output path, the figures of figure folders included, with its role.
    fn planned(&self) -> Vec<Declared> {
        let mut out = self.outputs.clone();
        for f in &self.folders {
            for name in &f.names {
                let p = f.decl.path.join(name);
                out.push(Declared::new(&format!("{} (its figure {name})", f.decl.role), &p));
            }
        }
        out
    }

    fn check_declared(&self) -> Result<()> {
        let planned = self.planned();
        for (i, o) in planned.iter().enumerate() {
            check_against(o, &self.inputs, &planned[..i])?;
            // A file in a declared folder that does not exist yet: the commit creates it.
            let in_new_folder = self
                .folders
                .iter()
                .any(|f| !f.replaced && o.path.starts_with(&f.decl.path) && !f.decl.path.exists());
            if !in_new_folder {
                check_writable_file(o)?;
            }
        }
        for f in &self.folders {
            let d = &f.decl;
            if let Ok(meta) = std::fs::metadata(&d.path) {
                if !meta.is_dir() {
                    return Err(refuse(
                        &d.path,
                        &d.role,
                        "exists and is not a folder, expected a folder to write into".into(),
                        "give a folder, or a path that does not exist yet",
                    ));
                }
            }
            if f.replaced {
                let cwd = std::env::current_dir().map(|c| resolved_path(&c)).unwrap_or_default();
                if cwd.starts_with(&d.at.path) {
                    return Err(refuse(
                        &d.path,
                        &d.role,
                        "is the current folder or holds it: the command replaces this folder \
                         whole"
                            .into(),
                        "give a folder below the current one",
                    ));
                }
            }
            for i in &self.inputs {
                let what = if i.at.same(&d.at) {
                    "is"
                } else if f.replaced && i.at.inside(&d.at) {
                    "holds"
                } else {
                    continue;
                };
                return Err(refuse(
                    &d.path,
                    &d.role,
                    format!(
                        "{what} the input {} ({}): writing this folder would destroy it",
                        i.path.display(),
                        i.role
                    ),
                    "choose another output folder",
                ));
            }
            for o in &planned {
                if o.at.same(&d.at) || (f.replaced && o.at.inside(&d.at)) {
                    return Err(refuse(
                        &o.path,
                        &o.role,
                        format!(
                            "is inside the folder {} that {} writes (or is it)",
                            d.path.display(),
                            d.role
                        ),
                        "choose another output path",
                    ));
                }
            }
            if f.replaced {
                check_replaceable(&d.path, &d.role)?;
            }
        }
        for (i, a) in self.folders.iter().enumerate() {
            for b in &self.folders[..i] {
                if a.decl.at.same(&b.decl.at) && (a.replaced || b.replaced) {
                    return Err(refuse(
                        &a.decl.path,
                        &a.decl.role,
                        format!("is also the folder of {}", b.decl.role),
                        "choose another output folder",
                    ));
                }
            }
        }
        Ok(())
    }

    /// Stages `value` as pretty JSON with a final newline for `path` (the bytes
    /// [`crate::io::write_json_atomic`] writes).
    pub fn json<T: Serialize>(&mut self, path: &Path, value: &T) -> Result<()> {
        let bytes = json_bytes(path, value)?;
        self.bytes(path, bytes);
        Ok(())
    }

    /// Stages `text` for `path`.
    pub fn text(&mut self, path: &Path, text: impl Into<String>) {
        self.bytes(path, text.into().into_bytes());
    }

    /// Stages `bytes` for `path`.
    pub fn bytes(&mut self, path: &Path, bytes: Vec<u8>) {
        self.staged.push(Staged { path: path.to_path_buf(), bytes });
    }

    /// Starts building the replaced folder `dir` (declared by [`Outputs::whole_folder`]):
    /// returns the temporary folder beside it to write into; [`Outputs::commit`] renames it
    /// into place (an earlier campaign's folder is replaced whole).
    pub fn replaced_folder(&mut self, dir: &Path) -> Result<PathBuf> {
        let io = |source| Error::Io { path: dir.to_path_buf(), source };
        // `out/.` and `a/../out` are the folder `out`: its parent holds the staging folder.
        let target = resolved_path(dir);
        let parent = parent_of(&target);
        let created = create_dirs(&parent).map_err(io)?;
        self.created_dirs.extend(created);
        let name = target.file_name().map(OsString::from).unwrap_or_else(|| "out".into());
        let staging = parent.join(temp_name(&name, "", 0));
        create_registered(&staging, true).map_err(io)?;
        self.building.push((target, staging.clone()));
        Ok(staging)
    }

    /// Writes every staged output and moves every replaced folder into place, all or nothing
    /// (see the module documentation; a command stages files or builds a replaced folder,
    /// and the files are written first). Refuses (exit 2) before writing anything when a staged
    /// path collides with an input or another output.
    pub fn commit(mut self) -> Result<()> {
        let staged = std::mem::take(&mut self.staged);
        // The final check, on what is really written.
        let planned = self.planned();
        let decls: Vec<Declared> = staged
            .iter()
            .map(|s| {
                let role = planned.iter().find(|d| d.path == s.path).map_or("output", |d| &d.role);
                Declared::new(role, &s.path)
            })
            .collect();
        for (i, d) in decls.iter().enumerate() {
            check_against(d, &self.inputs, &decls[..i])?;
        }
        // A figure folder is made even when no figure goes into it (as it always was).
        for f in &self.folders {
            if !f.replaced {
                let created = create_dirs(&f.decl.path)
                    .map_err(|source| Error::Io { path: f.decl.path.clone(), source })?;
                self.created_dirs.extend(created);
            }
        }
        for d in &decls {
            check_writable_file(d)?;
        }
        write_all(&staged)?;
        let building = std::mem::take(&mut self.building);
        let result = commit_folders(&building);
        if result.is_ok() {
            self.created_dirs.clear();
        }
        result
    }
}

impl Drop for Outputs {
    fn drop(&mut self) {
        // An uncommitted command (an error, a panic): its staging folders go, and the
        // folders it created for them.
        for (_, staging) in self.building.drain(..) {
            remove_tree(&staging);
            unregister(&staging);
        }
        for d in self.created_dirs.drain(..) {
            let _ = std::fs::remove_dir(&d);
        }
    }
}

/// Serialises `value` the way every artifact is written: pretty JSON, fields in declaration
/// order, a final newline.
pub fn json_bytes<T: Serialize>(path: &Path, value: &T) -> Result<Vec<u8>> {
    let mut text = serde_json::to_string_pretty(value).map_err(|e| {
        Error::numerical(e).context(format!("{}: cannot serialize", path.display()))
    })?;
    text.push('\n');
    Ok(text.into_bytes())
}

/// Writes `bytes` to stdout and flushes. A closed pipe (`| head`) is an `Io` error of kind
/// `BrokenPipe` that the command line ends quietly with; any other failure (`> /dev/full`)
/// is an I/O error on `stdout`.
pub fn write_stdout(bytes: &[u8]) -> Result<()> {
    let mut out = std::io::stdout().lock();
    out.write_all(bytes)
        .and_then(|()| out.flush())
        .map_err(|source| Error::Io { path: PathBuf::from("stdout"), source })
}

#[cfg(test)]
mod tests;
