//! The artifact envelope (`kind`, `schema_version`, `provenance`, `warnings`), strict reading
//! and atomic writing.
//!
//! Reading is strict: the file must be JSON of the expected `kind`, with a `schema_version`
//! this build knows, and no unknown fields; every error names the file, the field path
//! (from `serde_path_to_error`) and the value. Writing goes to a temporary file in the same
//! folder, which is then renamed over the target, so a failed stage leaves no partial output
//! and Make's timestamps can be trusted.

use crate::error::{Error, InputError, Result};
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use std::io::Write;
use std::path::{Path, PathBuf};

/// Where an artifact came from: the tool, the command line, the input files and the seed.
/// Deterministic: no wall-clock times, so the same inputs give byte-identical files.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Provenance {
    /// `xytable <version>`.
    pub tool: String,
    /// The command line, program name first.
    pub command: Vec<String>,
    /// The input files with their SHA-256.
    pub inputs: Vec<InputFile>,
    /// The random seed, where one was used.
    #[serde(default)]
    pub seed: Option<u64>,
}

/// One input file of a stage.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InputFile {
    /// The path as given on the command line.
    pub path: String,
    /// Lower-case hex SHA-256 of the file's bytes.
    pub sha256: String,
}

impl Provenance {
    /// Provenance for this process: tool version and command line, no inputs yet.
    pub fn from_args(command: &[String]) -> Self {
        Provenance {
            tool: format!("xytable {}", env!("CARGO_PKG_VERSION")),
            command: command.to_vec(),
            inputs: Vec::new(),
            seed: None,
        }
    }

    /// Records an input file with the hash of its bytes.
    pub fn add_input(&mut self, path: &Path, bytes: &[u8]) {
        self.inputs.push(InputFile { path: path.display().to_string(), sha256: sha256_hex(bytes) });
    }
}

/// Lower-case hex SHA-256 of `bytes`.
pub fn sha256_hex(bytes: &[u8]) -> String {
    let digest = Sha256::digest(bytes);
    digest.iter().map(|b| format!("{b:02x}")).collect()
}

/// Reads a whole file, refusing directories, with the path in the error.
pub fn read_bytes(path: &Path) -> Result<Vec<u8>> {
    if path.is_dir() {
        return Err(InputError::new("is a directory, expected a file").in_file(path).into());
    }
    std::fs::read(path).map_err(|source| Error::Io { path: path.to_path_buf(), source })
}

/// Reads an artifact of `kind` whose `schema_version` is one of `versions`, returning the
/// wire value and the file's bytes (for provenance hashes).
///
/// Errors (all exit code 2) name the file and: the JSON syntax error with line and column;
/// `.kind` when it is missing or another kind; `.schema_version` when it is missing or not
/// known to this build (naming both); or the field path and message of the first value that
/// does not fit the wire type (unknown fields included).
pub fn read_artifact<T: DeserializeOwned>(
    path: &Path,
    kind: &str,
    versions: &[u32],
) -> Result<(T, Vec<u8>)> {
    let bytes = read_bytes(path)?;
    let wire = parse_artifact(&bytes, kind, versions).map_err(|e| e.in_file(path))?;
    Ok((wire, bytes))
}

/// Parses an artifact of `kind` from its bytes (what [`read_artifact`] does after reading the
/// file; errors carry no file name): the envelope checks of [`parse_artifact_value`], then
/// the wire type by [`from_value_with_path`]. Also the entry point of the fuzz targets.
pub fn parse_artifact<T: DeserializeOwned>(
    bytes: &[u8],
    kind: &str,
    versions: &[u32],
) -> Result<T, InputError> {
    from_value_with_path(parse_artifact_value(bytes, kind, versions)?)
}

/// Parses JSON bytes and checks the envelope's `kind` and `schema_version`.
pub fn parse_artifact_value(
    bytes: &[u8],
    kind: &str,
    versions: &[u32],
) -> Result<serde_json::Value, InputError> {
    let text =
        std::str::from_utf8(bytes).map_err(|e| InputError::new(format!("not UTF-8 text: {e}")))?;
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    if text.trim().is_empty() {
        return Err(InputError::new(format!("empty file, expected a JSON `{kind}` artifact")));
    }
    let value: serde_json::Value =
        serde_json::from_str(text).map_err(|e| InputError::new(format!("invalid JSON: {e}")))?;
    let obj = value
        .as_object()
        .ok_or_else(|| InputError::new(format!("expected a JSON object (a `{kind}` artifact)")))?;
    match obj.get("kind") {
        None => return Err(InputError::new(format!("missing, expected \"{kind}\"")).field(".kind")),
        Some(serde_json::Value::String(k)) if k == kind => {}
        Some(other) => {
            return Err(
                InputError::new(format!("expected \"{kind}\", found {other}")).field(".kind")
            )
        }
    }
    let known = versions.iter().map(u32::to_string).collect::<Vec<_>>().join(", ");
    match obj.get("schema_version") {
        None => {
            return Err(InputError::new(format!("missing, expected one of {known}"))
                .field(".schema_version"))
        }
        Some(v) => {
            let ok = v.as_u64().is_some_and(|n| versions.iter().any(|&k| u64::from(k) == n));
            if !ok {
                return Err(InputError::new(format!(
                    "version {v} is not known to this build of xytable, which reads version {known}"
                ))
                .field(".schema_version")
                .hint("upgrade xytable, or write the file in a version it reads"));
            }
        }
    }
    Ok(value)
}

/// Deserializes a JSON value into a wire type, with the field path of the first error.
pub fn from_value_with_path<T: DeserializeOwned>(
    value: serde_json::Value,
) -> Result<T, InputError> {
    serde_path_to_error::deserialize(value).map_err(|e| {
        let path = e.path().to_string();
        let field = if path == "." { ".".to_string() } else { format!(".{path}") };
        InputError::new(e.into_inner().to_string()).field(field)
    })
}

/// Serializes `value` as pretty JSON with a final newline and writes it atomically.
///
/// JSON has no NaN or infinity: serde_json writes a non-finite f64 as `null`. Wire types
/// therefore hold quantities that can be infinite or undefined as `Option<f64>` (`null`
/// meaning "none"), and stages check their numbers before writing.
pub fn write_json_atomic<T: Serialize>(path: &Path, value: &T) -> Result<()> {
    // Serialize directly (not through serde_json::Value, whose map sorts keys): the fields
    // keep their declaration order, so `kind` and `schema_version` come first.
    let mut text = serde_json::to_string_pretty(value)
        .map_err(|e| Error::Numerical(format!("{}: cannot serialize: {e}", path.display())))?;
    text.push('\n');
    write_text_atomic(path, &text)
}

/// Writes `text` to `path` through a temporary file in the same folder and a rename.
pub fn write_text_atomic(path: &Path, text: &str) -> Result<()> {
    write_bytes_atomic(path, text.as_bytes())
}

/// Writes `bytes` to `path` through a temporary file in the same folder and a rename.
pub fn write_bytes_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let io_err = |source| Error::Io { path: path.to_path_buf(), source };
    if path.is_dir() {
        return Err(InputError::new("is a directory, expected a file to write")
            .in_file(path)
            .into());
    }
    // A device or pipe (`-o /dev/null`, `-o /dev/stdout`, a fifo) is written in place: a
    // rename over it would replace the special file with a regular one.
    if let Ok(meta) = std::fs::metadata(path) {
        if !meta.is_file() {
            return std::fs::OpenOptions::new()
                .write(true)
                .open(path)
                .and_then(|mut f| f.write_all(bytes))
                .map_err(io_err);
        }
    }
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let name = path
        .file_name()
        .ok_or_else(|| Error::from(InputError::new("not a file name").in_file(path)))?;
    let tmp = dir.join(format!(".{}.tmp-{}", name.to_string_lossy(), std::process::id()));
    let result = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if let Err(e) = result {
        let _ = std::fs::remove_file(&tmp);
        return Err(io_err(e));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_device_is_written_in_place_not_replaced() {
        // `-o /dev/null` must leave /dev/null a character device (a rename over it made it a
        // regular file, which then fed its contents to every reader of /dev/null).
        use std::os::unix::fs::FileTypeExt;
        write_text_atomic(Path::new("/dev/null"), "{}\n").unwrap();
        let meta = std::fs::metadata("/dev/null").unwrap();
        assert!(meta.file_type().is_char_device());
        let tmp = format!("/dev/.null.tmp-{}", std::process::id());
        assert!(!Path::new(&tmp).exists(), "{tmp} left behind");
    }

    #[test]
    fn envelope_errors_name_the_field() {
        let e = parse_artifact_value(br#"{"kind":"model","schema_version":1}"#, "statespace", &[1])
            .unwrap_err();
        assert_eq!(e.field.as_deref(), Some(".kind"));
        assert!(e.message.contains("\"model\""), "{e}");
        let e = parse_artifact_value(
            br#"{"kind":"statespace","schema_version":7}"#,
            "statespace",
            &[1],
        )
        .unwrap_err();
        assert_eq!(e.field.as_deref(), Some(".schema_version"));
        assert!(e.message.contains('7') && e.message.contains('1'), "{e}");
        let e = parse_artifact_value(br#"{"kind":"statespace""#, "statespace", &[1]).unwrap_err();
        assert!(e.message.contains("invalid JSON"), "{e}");
        let e = parse_artifact_value(b"  \n", "statespace", &[1]).unwrap_err();
        assert!(e.message.contains("empty"), "{e}");
    }

    #[test]
    fn atomic_write_replaces_whole_file_and_leaves_no_temporary() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("a.json");
        write_text_atomic(&p, "first\n").unwrap();
        write_text_atomic(&p, "second\n").unwrap();
        assert_eq!(std::fs::read_to_string(&p).unwrap(), "second\n");
        let names: Vec<_> =
            std::fs::read_dir(dir.path()).unwrap().map(|e| e.unwrap().file_name()).collect();
        assert_eq!(names.len(), 1, "{names:?}");
        let bad = dir.path().join("missing-dir").join("a.json");
        assert!(matches!(write_text_atomic(&bad, "x"), Err(Error::Io { .. })));
        assert!(!bad.exists());
    }

    #[test]
    fn sha256_of_abc() {
        // FIPS 180-2, appendix B.1.
        assert_eq!(
            sha256_hex(b"abc"),
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"
        );
    }
}
