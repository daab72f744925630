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
use std::path::Path;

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

/// Largest input file read (4 GiB): a CSV of the simulator's longest run (1e7 samples of
/// 13 columns) is about 3 GB; anything larger, or a file that grows without end, is refused
/// before it takes the machine's memory.
pub const MAX_INPUT_BYTES: u64 = 4 << 30;

/// Largest JSON artifact read (1 GiB): a 2,000-state `statespace` is about 90 MB, and
/// parsing holds a tree of several times the file's size.
pub const MAX_ARTIFACT_BYTES: u64 = 1 << 30;

/// Reads a whole regular file of at most [`MAX_INPUT_BYTES`], with the path in the error.
pub fn read_bytes(path: &Path) -> Result<Vec<u8>> {
    read_bytes_limited(path, MAX_INPUT_BYTES)
}

/// Reads a whole file of at most `limit` bytes. Folders and special files (devices such as
/// `/dev/zero`, fifos, sockets) are refused before they are opened, and the size is checked
/// before reading (and again while reading, for a file that grows).
pub fn read_bytes_limited(path: &Path, limit: u64) -> Result<Vec<u8>> {
    use std::io::Read;
    use std::os::unix::fs::FileTypeExt;
    let io_err = |source| Error::Io { path: path.to_path_buf(), source };
    let meta = std::fs::metadata(path).map_err(io_err)?;
    let ft = meta.file_type();
    let what = if ft.is_dir() {
        Some("a directory")
    } else if ft.is_char_device() {
        Some("a character device")
    } else if ft.is_block_device() {
        Some("a block device")
    } else if ft.is_fifo() {
        Some("a fifo (named pipe)")
    } else if ft.is_socket() {
        Some("a socket")
    } else if !ft.is_file() {
        Some("not a regular file")
    } else {
        None
    };
    if let Some(what) = what {
        return Err(InputError::new(format!("is {what}, expected a regular file"))
            .in_file(path)
            .into());
    }
    let too_big = |size: u64| -> Error {
        InputError::new(format!(
            "{size} bytes, more than the {limit} bytes ({} GiB) an input file may have",
            limit >> 30
        ))
        .in_file(path)
        .into()
    };
    if meta.len() > limit {
        return Err(too_big(meta.len()));
    }
    let mut bytes = Vec::with_capacity(meta.len() as usize);
    std::fs::File::open(path)
        .and_then(|f| f.take(limit + 1).read_to_end(&mut bytes))
        .map_err(io_err)?;
    if bytes.len() as u64 > limit {
        return Err(too_big(bytes.len() as u64));
    }
    Ok(bytes)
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
    let bytes = read_bytes_limited(path, MAX_ARTIFACT_BYTES)?;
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
    let value = parse_json_strict(text)?;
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
            let what = match v {
                serde_json::Value::Number(n) if n.as_u64().is_none() => {
                    Some(format!("a whole number (one of {known}), found {n}"))
                }
                serde_json::Value::Number(_) => None,
                serde_json::Value::String(s) => {
                    Some(format!("the number {known}, found the string \"{s}\" (no quotes)"))
                }
                other => Some(format!("a whole number (one of {known}), found {other}")),
            };
            if let Some(what) = what {
                return Err(InputError::new(format!("expected {what}")).field(".schema_version"));
            }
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
///
/// A subcommand writes through [`crate::io::outputs::Outputs`] instead, which also refuses an
/// output on an input and commits several outputs together; this is the one-file form.
pub fn write_json_atomic<T: Serialize>(path: &Path, value: &T) -> Result<()> {
    // Serialize directly (not through serde_json::Value, whose map sorts keys): the fields
    // keep their declaration order, so `kind` and `schema_version` come first.
    write_bytes_atomic(path, &crate::io::outputs::json_bytes(path, value)?)
}

/// Writes `text` to `path` through a temporary file in the same folder and a rename.
pub fn write_text_atomic(path: &Path, text: &str) -> Result<()> {
    write_bytes_atomic(path, text.as_bytes())
}

/// Writes `bytes` to `path` through a temporary file in the same folder and a rename (a
/// device or pipe, `-o /dev/null`, is written in place: a rename would replace it with a
/// regular file). The temporary is removed on failure and on SIGINT/SIGTERM.
pub fn write_bytes_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let mut out = crate::io::outputs::Outputs::new().output("", path).check()?;
    out.bytes(path, bytes.to_vec());
    out.commit()
}

/// Where in a JSON document a value is, for the message of a repeated key (built only then).
#[derive(Clone, Copy)]
enum JsonPath<'p> {
    Root,
    Key(&'p JsonPath<'p>, &'p str),
    Index(&'p JsonPath<'p>, usize),
}

impl std::fmt::Display for JsonPath<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            JsonPath::Root => Ok(()),
            JsonPath::Key(parent, key) => write!(f, "{parent}.{key}"),
            JsonPath::Index(parent, i) => write!(f, "{parent}[{i}]"),
        }
    }
}

/// Builds a `serde_json::Value` as serde_json's own does (same numbers, same maps), but
/// refuses an object that repeats a key (serde_json keeps the last one silently), recording
/// the key's path in `repeated`.
struct StrictValue<'a, 'p> {
    path: JsonPath<'p>,
    repeated: &'a std::cell::RefCell<Option<String>>,
}

impl<'de> serde::de::DeserializeSeed<'de> for StrictValue<'_, '_> {
    type Value = serde_json::Value;
    fn deserialize<D: serde::Deserializer<'de>>(self, d: D) -> Result<Self::Value, D::Error> {
        d.deserialize_any(self)
    }
}

impl<'de> serde::de::Visitor<'de> for StrictValue<'_, '_> {
    type Value = serde_json::Value;

    fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("any JSON value")
    }
    fn visit_bool<E>(self, v: bool) -> Result<Self::Value, E> {
        Ok(serde_json::Value::Bool(v))
    }
    fn visit_i64<E>(self, v: i64) -> Result<Self::Value, E> {
        Ok(serde_json::Value::Number(v.into()))
    }
    fn visit_u64<E>(self, v: u64) -> Result<Self::Value, E> {
        Ok(serde_json::Value::Number(v.into()))
    }
    fn visit_f64<E>(self, v: f64) -> Result<Self::Value, E> {
        Ok(serde_json::Number::from_f64(v).map_or(serde_json::Value::Null, Into::into))
    }
    fn visit_str<E>(self, v: &str) -> Result<Self::Value, E> {
        Ok(serde_json::Value::String(v.to_string()))
    }
    fn visit_string<E>(self, v: String) -> Result<Self::Value, E> {
        Ok(serde_json::Value::String(v))
    }
    fn visit_unit<E>(self) -> Result<Self::Value, E> {
        Ok(serde_json::Value::Null)
    }
    fn visit_none<E>(self) -> Result<Self::Value, E> {
        Ok(serde_json::Value::Null)
    }
    fn visit_seq<A: serde::de::SeqAccess<'de>>(self, mut seq: A) -> Result<Self::Value, A::Error> {
        let mut out = Vec::new();
        loop {
            let path = JsonPath::Index(&self.path, out.len());
            match seq.next_element_seed(StrictValue { path, repeated: self.repeated })? {
                Some(v) => out.push(v),
                None => return Ok(serde_json::Value::Array(out)),
            }
        }
    }
    fn visit_map<A: serde::de::MapAccess<'de>>(self, mut map: A) -> Result<Self::Value, A::Error> {
        let mut out = serde_json::Map::new();
        while let Some(key) = map.next_key::<String>()? {
            if out.contains_key(&key) {
                *self.repeated.borrow_mut() = Some(JsonPath::Key(&self.path, &key).to_string());
                return Err(serde::de::Error::custom(format!("the key \"{key}\" appears twice")));
            }
            let v = map.next_value_seed(StrictValue {
                path: JsonPath::Key(&self.path, &key),
                repeated: self.repeated,
            })?;
            out.insert(key, v);
        }
        Ok(serde_json::Value::Object(out))
    }
}

/// Parses JSON text like `serde_json::from_str::<Value>`, but refuses an object with a key
/// given twice, naming the key's path (`.A`) and where the second one is.
pub fn parse_json_strict(text: &str) -> Result<serde_json::Value, InputError> {
    use serde::de::DeserializeSeed;
    let repeated = std::cell::RefCell::new(None);
    let mut de = serde_json::Deserializer::from_str(text);
    let parsed = StrictValue { path: JsonPath::Root, repeated: &repeated }
        .deserialize(&mut de)
        .and_then(|v| de.end().map(|()| v));
    parsed.map_err(|e| match repeated.into_inner() {
        Some(path) => InputError::new(format!(
            "the key is given twice (the second at line {}, column {}): an artifact names \
             each field once",
            e.line(),
            e.column()
        ))
        .field(path),
        None => InputError::new(format!("invalid JSON: {e}")),
    })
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
    fn a_key_given_twice_is_refused_naming_it() {
        let e = parse_artifact_value(
            b"{\"kind\":\"statespace\",\"schema_version\":1,\"A\":[[1]],\n\"A\":[[2]]}",
            "statespace",
            &[1],
        )
        .unwrap_err();
        assert_eq!(e.field.as_deref(), Some(".A"), "{e}");
        assert!(e.message.contains("twice") && e.message.contains("line 2"), "{e}");
        let e = parse_json_strict(r#"{"a":[{"b":1},{"c":1,"c":2}]}"#).unwrap_err();
        assert_eq!(e.field.as_deref(), Some(".a[1].c"), "{e}");
        // Everything else parses to the same value as serde_json's own.
        let text = r#"{"x":[1,-2,3.5,1e-300,0.30000000000000004,null,true,"s"],"y":{"z":{}}}"#;
        let ours = parse_json_strict(text).unwrap();
        let theirs: serde_json::Value = serde_json::from_str(text).unwrap();
        assert_eq!(ours, theirs);
        assert!(parse_json_strict("{} x").unwrap_err().message.contains("trailing"));
    }

    #[test]
    fn a_schema_version_that_is_not_a_whole_number_says_so() {
        let e = parse_artifact_value(
            br#"{"kind":"statespace","schema_version":1.0}"#,
            "statespace",
            &[1],
        )
        .unwrap_err();
        assert_eq!(e.field.as_deref(), Some(".schema_version"));
        assert!(e.message.contains("whole number") && e.message.contains("1.0"), "{e}");
        let e = parse_artifact_value(
            br#"{"kind":"statespace","schema_version":"1"}"#,
            "statespace",
            &[1],
        )
        .unwrap_err();
        assert!(e.message.contains("string"), "{e}");
    }

    #[test]
    fn special_files_are_refused_before_they_are_read() {
        let e = read_bytes(Path::new("/dev/zero")).unwrap_err();
        assert!(e.to_string().contains("character device"), "{e}");
        let d = tempfile::tempdir().unwrap();
        let e = read_bytes(d.path()).unwrap_err();
        assert!(e.to_string().contains("directory"), "{e}");
        let p = d.path().join("big");
        std::fs::write(&p, [b' '; 100]).unwrap();
        let e = read_bytes_limited(&p, 10).unwrap_err();
        assert!(e.to_string().contains("100 bytes"), "{e}");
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
