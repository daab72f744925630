//! The staged commit: every file through a temporary beside its target, then the renames
//! (an existing target kept as a hard link until all of them succeeded), and the replaced
//! folders moved into place.

use super::paths::parent_of;
use super::registry::{create_registered, lock, remove_tree, unregister, wait_for_the_end};
use super::{Staged, NAME_MAX};
use crate::error::{Error, Result};
use std::ffi::OsString;
use std::io::Write;
use std::path::PathBuf;

/// `.NAME<suffix>.tmp-PID-I`, with NAME shortened (at a character boundary) so that the
/// whole is at most [`NAME_MAX`] bytes.
pub(super) fn temp_name(name: &std::ffi::OsStr, suffix: &str, i: usize) -> String {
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
pub(super) fn write_all(staged: &[Staged]) -> Result<()> {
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
pub(super) fn commit_folders(building: &[(PathBuf, PathBuf)]) -> Result<()> {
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
