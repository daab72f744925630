//! The registry of temporaries and the signal cleanup: every temporary is registered when it
//! is created; on SIGINT, SIGTERM or SIGHUP they are removed and the process dies of the
//! signal.

use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// The temporaries in existence, and whether a signal is taking the process down.
pub(super) struct Registry {
    pub(super) paths: Vec<PathBuf>,
    pub(super) dying: bool,
}

static REGISTRY: Mutex<Registry> = Mutex::new(Registry { paths: Vec::new(), dying: false });

pub(super) fn lock() -> std::sync::MutexGuard<'static, Registry> {
    REGISTRY.lock().unwrap_or_else(|e| e.into_inner())
}

/// A registry that a signal is emptying: the caller waits for the process to end.
pub(super) fn wait_for_the_end(guard: std::sync::MutexGuard<'static, Registry>) -> ! {
    drop(guard);
    loop {
        std::thread::sleep(std::time::Duration::from_secs(1));
    }
}

/// Creates the file (or folder, `dir`) `path` and registers it, in one step under the
/// registry's lock, so that a signal's cleanup sees every temporary that exists.
pub(super) fn create_registered(path: &Path, dir: bool) -> std::io::Result<Option<std::fs::File>> {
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

pub(super) fn unregister(path: &Path) {
    let mut g = lock();
    if let Some(i) = g.paths.iter().rposition(|p| p == path) {
        g.paths.remove(i);
    }
}

/// Removes a file or a folder with everything in it (retrying while other threads are
/// still creating files in it).
pub(super) fn remove_tree(path: &Path) {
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
