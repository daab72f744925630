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

use crate::error::{Error, InputError, Result};
use serde::Serialize;
use std::ffi::OsString;
use std::io::Write;
use std::os::unix::fs::MetadataExt;
use std::path::{Component, Path, PathBuf};
use std::sync::Mutex;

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

/// Where a path leads: its device and inode when it exists, and its absolute path with the
/// existing folders resolved (symlinks followed).
#[derive(Debug, Clone)]
struct Resolved {
    id: Option<(u64, u64)>,
    path: PathBuf,
    /// An existing device, fifo or socket: written in place, never replaced.
    special: bool,
}

impl Resolved {
    fn of(p: &Path) -> Resolved {
        let meta = std::fs::metadata(p).ok();
        Resolved {
            id: meta.as_ref().map(|m| (m.dev(), m.ino())),
            path: resolved_path(p),
            special: meta.is_some_and(|m| !m.is_file() && !m.is_dir()),
        }
    }

    fn same(&self, other: &Resolved) -> bool {
        match (self.id, other.id) {
            (Some(a), Some(b)) => a == b,
            _ => self.path == other.path,
        }
    }

    /// True when this path lies inside the folder `dir` (or is it).
    fn inside(&self, dir: &Resolved) -> bool {
        self.path.starts_with(&dir.path)
    }
}

/// The absolute form of `p` with its longest existing prefix canonicalised (symlinks
/// followed) and the rest appended lexically (`.` dropped, `..` popping a component).
fn resolved_path(p: &Path) -> PathBuf {
    if let Ok(c) = std::fs::canonicalize(p) {
        return c;
    }
    let abs = std::path::absolute(p).unwrap_or_else(|_| p.to_path_buf());
    let comps: Vec<Component<'_>> = abs.components().collect();
    for k in (1..comps.len()).rev() {
        let prefix: PathBuf = comps[..k].iter().collect();
        if let Ok(mut out) = std::fs::canonicalize(&prefix) {
            for c in &comps[k..] {
                match c {
                    Component::ParentDir => {
                        out.pop();
                    }
                    Component::CurDir => {}
                    other => out.push(other.as_os_str()),
                }
            }
            return out;
        }
    }
    abs
}

/// One declared path and the flag (or argument name) it came from.
#[derive(Debug, Clone)]
struct Declared {
    role: String,
    path: PathBuf,
    at: Resolved,
}

impl Declared {
    fn new(role: &str, path: &Path) -> Self {
        Declared { role: role.to_string(), path: path.to_path_buf(), at: Resolved::of(path) }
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

    /// Declares the files of provenance records as inputs (a campaign's own file and the
    /// references it names).
    pub fn add_input_files(&mut self, role: &str, files: &[crate::io::artifact::InputFile]) {
        for f in files {
            self.inputs.push(Declared::new(role, Path::new(&f.path)));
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

/// Creates the folder `dir` and its missing parents; returns the folders it created, the
/// deepest first (the order to remove them in).
fn create_dirs(dir: &Path) -> std::io::Result<Vec<PathBuf>> {
    let mut missing = Vec::new();
    let mut p = dir.to_path_buf();
    while !p.as_os_str().is_empty() && !p.exists() {
        missing.push(p.clone());
        if !p.pop() {
            break;
        }
    }
    std::fs::create_dir_all(dir)?;
    Ok(missing)
}

/// The parent folder of `path` (`.` for a bare name).
fn parent_of(path: &Path) -> PathBuf {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// Serialises `value` the way every artifact is written: pretty JSON, fields in declaration
/// order, a final newline.
pub fn json_bytes<T: Serialize>(path: &Path, value: &T) -> Result<Vec<u8>> {
    let mut text = serde_json::to_string_pretty(value)
        .map_err(|e| Error::Numerical(format!("{}: cannot serialize: {e}", path.display())))?;
    text.push('\n');
    Ok(text.into_bytes())
}

/// Refuses `o` when it resolves to one of `inputs` or of the `earlier` outputs.
fn check_against(o: &Declared, inputs: &[Declared], earlier: &[Declared]) -> Result<()> {
    for i in inputs {
        if o.at.same(&i.at) {
            return Err(refuse(
                &o.path,
                &o.role,
                format!(
                    "is the input {} ({}): writing it would destroy that input",
                    i.path.display(),
                    i.role
                ),
                "choose another output path",
            ));
        }
    }
    if o.at.special {
        // `/dev/null` twice is harmless: devices and pipes are written in place.
        return Ok(());
    }
    for e in earlier {
        if o.at.same(&e.at) {
            return Err(refuse(
                &o.path,
                &o.role,
                format!(
                    "is also the output {} of {}: two outputs on one path would lose one",
                    e.path.display(),
                    e.role
                ),
                "give each output its own path",
            ));
        }
    }
    Ok(())
}

/// Refuses an output file that is a folder or whose folder does not exist.
fn check_writable_file(o: &Declared) -> Result<()> {
    if o.path.is_dir() {
        return Err(refuse(
            &o.path,
            &o.role,
            "is a directory, expected a file to write".into(),
            "give a file name",
        ));
    }
    let Some(name) = o.path.file_name() else {
        return Err(refuse(&o.path, &o.role, "is not a file name".into(), "give a file name"));
    };
    if name.len() > NAME_MAX {
        return Err(refuse(
            &o.path,
            &o.role,
            format!(
                "its name has {} bytes, more than the {NAME_MAX} a file name may have",
                name.len()
            ),
            "give a shorter name",
        ));
    }
    let parent = parent_of(&o.path);
    match std::fs::metadata(&parent) {
        Ok(m) if m.is_dir() => Ok(()),
        Ok(_) => Err(refuse(
            &o.path,
            &o.role,
            format!("{} is not a folder", parent.display()),
            "write into an existing folder",
        )),
        Err(source) => Err(Error::Io {
            path: o.path.clone(),
            source: std::io::Error::new(
                source.kind(),
                format!("its folder {} cannot be used: {source}", parent.display()),
            ),
        }),
    }
}

/// An existing campaign folder may be replaced when it holds only what a campaign writes:
/// `NAME.csv` beside a `NAME.csv.json` of kind `run`, the Makefile's `.done`, temporaries.
fn check_replaceable(dir: &Path, role: &str) -> Result<()> {
    let Ok(entries) = std::fs::read_dir(dir) else { return Ok(()) };
    for e in entries {
        let e = e.map_err(|source| Error::Io { path: dir.to_path_buf(), source })?;
        let name = e.file_name().to_string_lossy().into_owned();
        let p = e.path();
        let ok = if name == ".done" || name.contains(".tmp-") {
            true
        } else if let Some(stem) = name.strip_suffix(".csv.json") {
            !stem.is_empty() && is_run_sidecar(&p)
        } else if name.ends_with(".csv") {
            let mut sidecar = p.clone().into_os_string();
            sidecar.push(".json");
            is_run_sidecar(Path::new(&sidecar))
        } else {
            false
        };
        if !ok {
            return Err(refuse(
                dir,
                role,
                format!(
                    "holds {}, which a campaign does not write: a campaign replaces its folder \
                     whole, so it only replaces an empty folder or an earlier campaign's",
                    p.display()
                ),
                "remove the folder or choose another one",
            ));
        }
    }
    Ok(())
}

/// True for a regular file of at most 16 MiB holding a JSON object of kind `run`.
fn is_run_sidecar(p: &Path) -> bool {
    let Ok(meta) = std::fs::symlink_metadata(p) else { return false };
    if !meta.is_file() || meta.len() > 16 << 20 {
        return false;
    }
    let Ok(bytes) = std::fs::read(p) else { return false };
    serde_json::from_slice::<serde_json::Value>(&bytes)
        .ok()
        .is_some_and(|v| v.get("kind").and_then(|k| k.as_str()) == Some("run"))
}

/// `.NAME<suffix>.tmp-PID-I`, with NAME shortened (at a character boundary) so that the
/// whole is at most [`NAME_MAX`] bytes.
fn temp_name(name: &std::ffi::OsStr, suffix: &str, i: usize) -> String {
    let tail = format!("{suffix}.tmp-{}-{i}", std::process::id());
    let name = name.to_string_lossy();
    let room = NAME_MAX - 1 - tail.len();
    let mut end = name.len().min(room);
    while !name.is_char_boundary(end) {
        end -= 1;
    }
    format!(".{}{tail}", &name[..end])
}

/// One staged file on its way: its target, temporary and the hard link that keeps an
/// existing target until the renames are done.
struct Pending {
    target: PathBuf,
    temp: PathBuf,
    backup: Option<PathBuf>,
    existed: bool,
}

/// The staged commit of files (see the module documentation).
fn write_all(staged: &[Staged]) -> Result<()> {
    let mut pending: Vec<Pending> = Vec::new();
    let mut special: Vec<&Staged> = Vec::new();
    let cleanup = |pending: &[Pending]| {
        for p in pending {
            let _ = std::fs::remove_file(&p.temp);
            unregister(&p.temp);
            if let Some(b) = &p.backup {
                let _ = std::fs::remove_file(b);
                unregister(b);
            }
        }
    };
    for (i, s) in staged.iter().enumerate() {
        let meta = std::fs::metadata(&s.path).ok();
        if meta.as_ref().is_some_and(|m| !m.is_file() && !m.is_dir()) {
            special.push(s);
            continue;
        }
        let name = s.path.file_name().unwrap_or_default();
        let temp = parent_of(&s.path).join(temp_name(name, "", i));
        let written = create_registered(&temp, false).and_then(|f| {
            let mut f = f.expect("a file was asked for");
            f.write_all(&s.bytes)?;
            f.sync_all()
        });
        let existed = meta.is_some();
        pending.push(Pending { target: s.path.clone(), temp, backup: None, existed });
        if let Err(source) = written {
            cleanup(&pending);
            return Err(Error::Io { path: s.path.clone(), source });
        }
    }
    for s in special {
        let written = std::fs::OpenOptions::new()
            .write(true)
            .open(&s.path)
            .and_then(|mut f| f.write_all(&s.bytes));
        if let Err(source) = written {
            cleanup(&pending);
            return Err(Error::Io { path: s.path.clone(), source });
        }
    }
    let mut guard = lock();
    if guard.dying {
        wait_for_the_end(guard);
    }
    for (i, p) in pending.iter_mut().enumerate() {
        if p.existed {
            let name = p.target.file_name().unwrap_or_default();
            let backup = parent_of(&p.target).join(temp_name(name, ".old", i));
            if std::fs::hard_link(&p.target, &backup).is_ok() {
                guard.paths.push(backup.clone());
                p.backup = Some(backup);
            }
        }
    }
    let mut failed = None;
    for (i, p) in pending.iter().enumerate() {
        if let Err(source) = std::fs::rename(&p.temp, &p.target) {
            failed = Some((i, source));
            break;
        }
    }
    if let Some((i, source)) = failed {
        // Put back what the renames before the failing one replaced.
        for p in &pending[..i] {
            match &p.backup {
                Some(b) => {
                    let _ = std::fs::rename(b, &p.target);
                }
                None if !p.existed => {
                    let _ = std::fs::remove_file(&p.target);
                }
                None => {}
            }
        }
        let target = pending[i].target.clone();
        drop(guard);
        cleanup(&pending);
        return Err(Error::Io { path: target, source });
    }
    drop(guard);
    for p in &pending {
        unregister(&p.temp);
        if let Some(b) = &p.backup {
            let _ = std::fs::remove_file(b);
            unregister(b);
        }
    }
    Ok(())
}

/// Moves each staging folder onto its target; an existing target (an earlier campaign's)
/// is moved aside first and removed afterwards.
fn commit_folders(building: &[(PathBuf, PathBuf)]) -> Result<()> {
    for (target, staging) in building {
        let mut guard = lock();
        if guard.dying {
            wait_for_the_end(guard);
        }
        let name = target.file_name().map(OsString::from).unwrap_or_else(|| "out".into());
        let old = parent_of(target).join(temp_name(&name, ".old", 0));
        let had_old = target.exists();
        if had_old {
            if let Err(source) = std::fs::rename(target, &old) {
                drop(guard);
                remove_tree(staging);
                unregister(staging);
                return Err(Error::Io { path: target.clone(), source });
            }
            guard.paths.push(old.clone());
        }
        if let Err(source) = std::fs::rename(staging, target) {
            if had_old && std::fs::rename(&old, target).is_ok() {
                guard.paths.retain(|p| p != &old);
            }
            drop(guard);
            remove_tree(staging);
            unregister(staging);
            return Err(Error::Io { path: target.clone(), source });
        }
        guard.paths.retain(|p| p != staging);
        drop(guard);
        if had_old {
            remove_tree(&old);
            unregister(&old);
        }
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------
// The registry of temporaries and the signal cleanup

/// The temporaries in existence, and whether a signal is taking the process down.
struct Registry {
    paths: Vec<PathBuf>,
    dying: bool,
}

static REGISTRY: Mutex<Registry> = Mutex::new(Registry { paths: Vec::new(), dying: false });

fn lock() -> std::sync::MutexGuard<'static, Registry> {
    REGISTRY.lock().unwrap_or_else(|e| e.into_inner())
}

/// A registry that a signal is emptying: the caller waits for the process to end.
fn wait_for_the_end(guard: std::sync::MutexGuard<'static, Registry>) -> ! {
    drop(guard);
    loop {
        std::thread::sleep(std::time::Duration::from_secs(1));
    }
}

/// Creates the file (or folder, `dir`) `path` and registers it, in one step under the
/// registry's lock, so that a signal's cleanup sees every temporary that exists.
fn create_registered(path: &Path, dir: bool) -> std::io::Result<Option<std::fs::File>> {
    let mut g = lock();
    if g.dying {
        wait_for_the_end(g);
    }
    let create = || -> std::io::Result<Option<std::fs::File>> {
        if dir {
            std::fs::create_dir(path)?;
            Ok(None)
        } else {
            Ok(Some(std::fs::OpenOptions::new().write(true).create_new(true).open(path)?))
        }
    };
    let file = match create() {
        // Left by a killed process that had this process id: no live process owns it.
        Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
            remove_tree(path);
            create()?
        }
        other => other?,
    };
    g.paths.push(path.to_path_buf());
    Ok(file)
}

fn unregister(path: &Path) {
    let mut g = lock();
    if let Some(i) = g.paths.iter().rposition(|p| p == path) {
        g.paths.remove(i);
    }
}

/// Removes a file or a folder with everything in it (retrying while other threads are
/// still creating files in it).
fn remove_tree(path: &Path) {
    for _ in 0..20 {
        let r = match std::fs::symlink_metadata(path) {
            Ok(m) if m.is_dir() => std::fs::remove_dir_all(path),
            Ok(_) => std::fs::remove_file(path),
            Err(_) => return,
        };
        if r.is_ok() {
            return;
        }
    }
}

/// Removes every registered temporary and keeps the registry locked (called when a signal
/// ends the process): later attempts to create a temporary wait for the end.
pub fn remove_all_temporaries() {
    let mut g = lock();
    g.dying = true;
    for p in std::mem::take(&mut g.paths).iter().rev() {
        remove_tree(p);
    }
}

/// Installs the cleanup on SIGINT, SIGTERM and SIGHUP: a thread waits for the signal
/// (signal-hook's self-pipe), removes every temporary, then lets the signal's default action
/// end the process, so the parent sees the signal as usual.
pub fn install_signal_cleanup() {
    use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM};
    let Ok(mut signals) = signal_hook::iterator::Signals::new([SIGINT, SIGTERM, SIGHUP]) else {
        return;
    };
    let _ = std::thread::Builder::new().name("signal-cleanup".into()).spawn(move || {
        if let Some(sig) = signals.forever().next() {
            remove_all_temporaries();
            let _ = signal_hook::low_level::emulate_default_handler(sig);
            std::process::exit(128 + sig);
        }
    });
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
mod tests {
    use super::*;

    fn names(dir: &Path) -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }

    #[test]
    fn an_output_on_an_input_is_refused_naming_both() {
        let d = tempfile::tempdir().unwrap();
        let input = d.path().join("run.csv");
        std::fs::write(&input, "t\n0\n").unwrap();
        let e = Outputs::new().input("RUN", &input).output("-o", &input).check().unwrap_err();
        let msg = e.to_string();
        assert!(msg.contains("-o") && msg.contains("RUN") && msg.contains("run.csv"), "{msg}");
        assert_eq!(e.exit_code(), 2);
        // Through another spelling of the path and through a hard link.
        let other = d.path().join(".").join("run.csv");
        assert!(Outputs::new().input("RUN", &input).output("-o", &other).check().is_err());
        let link = d.path().join("link.csv");
        std::fs::hard_link(&input, &link).unwrap();
        assert!(Outputs::new().input("RUN", &input).output("-o", &link).check().is_err());
        assert_eq!(std::fs::read_to_string(&input).unwrap(), "t\n0\n");
    }

    #[test]
    fn two_outputs_on_one_path_are_refused() {
        let d = tempfile::tempdir().unwrap();
        let m = d.path().join("m.json");
        let e = Outputs::new().output("-o", &m).output("--svg", &m).check().unwrap_err();
        assert!(e.to_string().contains("--svg") && e.to_string().contains("-o"), "{e}");
        let pl = d.path().join("pl");
        let fig = pl.join("orbit.svg");
        let e = Outputs::new().folder("--plots", &pl, &["orbit.svg"]).output("-o", &fig).check();
        assert!(e.unwrap_err().to_string().contains("--plots"));
        // Devices are written in place: /dev/null twice is fine.
        let null = PathBuf::from("/dev/null");
        assert!(Outputs::new().output("-o", &null).output("--svg", &null).check().is_ok());
    }

    #[test]
    fn the_commit_writes_all_or_nothing_and_leaves_no_temporary() {
        let d = tempfile::tempdir().unwrap();
        let a = d.path().join("a.json");
        let b = d.path().join("b.json");
        std::fs::write(&a, "old a\n").unwrap();
        let mut o = Outputs::new().output("-o", &a).output("--svg", &b).check().unwrap();
        o.text(&a, "new a\n");
        o.text(&b, "new b\n");
        o.commit().unwrap();
        assert_eq!(std::fs::read_to_string(&a).unwrap(), "new a\n");
        assert_eq!(std::fs::read_to_string(&b).unwrap(), "new b\n");
        assert_eq!(names(d.path()), ["a.json", "b.json"]);
        // The second target became a folder after the check: nothing is written.
        let c = d.path().join("c.json");
        let mut o = Outputs::new().output("-o", &a).output("--svg", &c).check().unwrap();
        std::fs::create_dir(&c).unwrap();
        o.text(&a, "newer a\n");
        o.text(&c, "c\n");
        assert!(o.commit().is_err());
        assert_eq!(std::fs::read_to_string(&a).unwrap(), "new a\n");
        assert_eq!(names(d.path()), ["a.json", "b.json", "c.json"]);
    }

    #[test]
    fn a_stale_temporary_of_this_process_id_is_replaced() {
        let d = tempfile::tempdir().unwrap();
        let a = d.path().join("a.json");
        let stale = d.path().join(temp_name(a.file_name().unwrap(), "", 0));
        std::fs::write(&stale, "left by a killed process").unwrap();
        let mut o = Outputs::new().output("-o", &a).check().unwrap();
        o.text(&a, "a\n");
        o.commit().unwrap();
        assert_eq!(names(d.path()), ["a.json"]);
    }

    #[test]
    fn a_long_name_gets_a_short_temporary() {
        let d = tempfile::tempdir().unwrap();
        let long = d.path().join(format!("{}.json", "é".repeat(120)));
        assert!(long.file_name().unwrap().len() <= NAME_MAX);
        let mut o = Outputs::new().output("-o", &long).check().unwrap();
        o.text(&long, "x\n");
        o.commit().unwrap();
        assert_eq!(std::fs::read_to_string(&long).unwrap(), "x\n");
        let t = temp_name(long.file_name().unwrap(), ".old", 12);
        assert!(t.len() <= NAME_MAX && t.contains(".tmp-"), "{t}");
    }

    #[test]
    fn a_replaced_folder_appears_only_when_complete_and_replaces_an_earlier_one() {
        let d = tempfile::tempdir().unwrap();
        let dir = d.path().join("data");
        let mut o = Outputs::new().whole_folder("--out-dir", &dir).check().unwrap();
        let staging = o.replaced_folder(&dir).unwrap();
        std::fs::write(staging.join("a.csv"), "t\n0\n").unwrap();
        std::fs::write(staging.join("a.csv.json"), r#"{"kind":"run"}"#).unwrap();
        assert!(!dir.exists());
        o.commit().unwrap();
        assert_eq!(names(&dir), ["a.csv", "a.csv.json"]);
        std::fs::write(dir.join(".done"), "").unwrap();
        // A rerun replaces it whole.
        let mut o = Outputs::new().whole_folder("--out-dir", &dir).check().unwrap();
        let staging = o.replaced_folder(&dir).unwrap();
        std::fs::write(staging.join("b.csv"), "t\n0\n").unwrap();
        o.commit().unwrap();
        assert_eq!(names(&dir), ["b.csv"]);
        assert_eq!(names(d.path()), ["data"]);
        // A failed one leaves nothing.
        let o = Outputs::new().whole_folder("--out-dir", &d.path().join("new/data")).check();
        let mut o = o.unwrap();
        o.replaced_folder(&d.path().join("new/data")).unwrap();
        drop(o);
        assert_eq!(names(d.path()), ["data"]);
        // A folder with the user's own files is not replaced.
        std::fs::write(dir.join("notes.txt"), "mine").unwrap();
        let e = Outputs::new().whole_folder("--out-dir", &dir).check().unwrap_err();
        assert!(e.to_string().contains("notes.txt"), "{e}");
    }
}
