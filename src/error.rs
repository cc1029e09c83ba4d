//! The one error type of the library: each variant carries a message that names the field or
//! path at fault, ready to print.

use std::fmt;
use std::path::PathBuf;

#[derive(Debug)]
pub enum Error {
    /// A scene value, key or file content is wrong; the message names the field.
    Scene(String),
    /// A file could not be read or written.
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    /// An image could not be encoded.
    Encode(String),
    /// A request the library cannot serve (thread pool, sizes, options).
    Invalid(String),
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::Scene(m) => write!(f, "scene: {m}"),
            Error::Io { path, source } => write!(f, "{}: {source}", path.display()),
            Error::Encode(m) => write!(f, "encoding: {m}"),
            Error::Invalid(m) => write!(f, "{m}"),
        }
    }
}

impl std::error::Error for Error {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            Error::Io { source, .. } => Some(source),
            _ => None,
        }
    }
}
