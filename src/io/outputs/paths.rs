//! Where a declared path leads, and whether an output may be written there: the
//! collision and writability checks of [`super::Outputs::check`] and its commit.

use super::{refuse, NAME_MAX};
use crate::error::{Error, Result};
use std::os::unix::fs::MetadataExt;
use std::path::{Component, Path, PathBuf};

/// Where a path leads: its device and inode when it exists, and its absolute path with the
/// existing folders resolved (symlinks followed).
#[derive(Debug, Clone)]
pub(super) struct Resolved {
    pub(super) id: Option<(u64, u64)>,
    pub(super) path: PathBuf,
    /// An existing device, fifo or socket: written in place, never replaced.
    pub(super) special: bool,
}

impl Resolved {
    pub(super) fn of(p: &Path) -> Resolved {
        let meta = std::fs::metadata(p).ok();
        Resolved {
            id: meta.as_ref().map(|m| (m.dev(), m.ino())),
            path: resolved_path(p),
            special: meta.is_some_and(|m| !m.is_file() && !m.is_dir()),
        }
    }

    pub(super) fn same(&self, other: &Resolved) -> bool {
        match (self.id, other.id) {
            (Some(a), Some(b)) => a == b,
            _ => self.path == other.path,
        }
    }

    /// True when this path lies inside the folder `dir` (or is it).
    pub(super) fn inside(&self, dir: &Resolved) -> bool {
        self.path.starts_with(&dir.path)
    }
}

/// The absolute form of `p` with its longest existing prefix canonicalised (symlinks
/// followed) and the rest appended lexically (`.` dropped, `..` popping a component).
pub(super) fn resolved_path(p: &Path) -> PathBuf {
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
pub(super) struct Declared {
    pub(super) role: String,
    pub(super) path: PathBuf,
    pub(super) at: Resolved,
}

impl Declared {
    pub(super) fn new(role: &str, path: &Path) -> Self {
        Declared { role: role.to_string(), path: path.to_path_buf(), at: Resolved::of(path) }
    }
}

/// Creates the folder `dir` and its missing parents; returns the folders it created, the
/// deepest first (the order to remove them in).
pub(super) fn create_dirs(dir: &Path) -> std::io::Result<Vec<PathBuf>> {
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
pub(super) fn parent_of(path: &Path) -> PathBuf {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// Refuses `o` when it resolves to one of `inputs` or of the `earlier` outputs.
pub(super) fn check_against(o: &Declared, inputs: &[Declared], earlier: &[Declared]) -> Result<()> {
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
pub(super) fn check_writable_file(o: &Declared) -> Result<()> {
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
pub(super) fn check_replaceable(dir: &Path, role: &str) -> Result<()> {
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
