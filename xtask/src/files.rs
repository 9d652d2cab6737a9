//! The files the commands read and write: the committed paths and reading
//! and writing with the file named in the error.

use std::path::{Path, PathBuf};

use serde::de::DeserializeOwned;

use crate::error::Error;

/// Path of the shipped paper scenario.
pub(crate) fn scenario_path(root: &Path) -> PathBuf {
    root.join("crates/sim/scenarios/paper.toml")
}

/// Path of the committed expected-results file.
pub(crate) fn expected_path(root: &Path) -> PathBuf {
    root.join("xtask/expected-results.json")
}

/// Path of the committed tuning record.
pub(crate) fn tuning_record_path(root: &Path) -> PathBuf {
    root.join("xtask/tuning-record.json")
}

/// Reads a file, naming it in the error.
pub(crate) fn read(path: &Path) -> Result<String, Error> {
    std::fs::read_to_string(path).map_err(|source| Error::Io {
        path: path.to_path_buf(),
        source,
    })
}

/// Writes a file (creating its directory), naming it in the error.
pub(crate) fn write(path: &Path, contents: &str) -> Result<(), Error> {
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir).map_err(|source| Error::Io {
            path: dir.to_path_buf(),
            source,
        })?;
    }
    std::fs::write(path, contents).map_err(|source| Error::Io {
        path: path.to_path_buf(),
        source,
    })
}

/// Writes `value` as pretty-printed JSON with a final newline (the form of
/// every committed record), naming the file in the error.
pub(crate) fn write_json<T: serde::Serialize>(path: &Path, value: &T) -> Result<(), Error> {
    let json = serde_json::to_string_pretty(value).map_err(|source| Error::Json {
        path: path.to_path_buf(),
        source,
    })?;
    write(path, &(json + "\n"))
}

/// The JSON file at `path` parsed, or `None` when it cannot be read. A file
/// that can be read but does not parse is an error.
pub(crate) fn read_json_if_present<T: DeserializeOwned>(path: &Path) -> Result<Option<T>, Error> {
    match read(path) {
        Ok(text) => serde_json::from_str(&text)
            .map(Some)
            .map_err(|source| Error::Json {
                path: path.to_path_buf(),
                source,
            }),
        Err(_) => Ok(None),
    }
}
