//! The error type shared by the library and the CLI.

use std::path::{Path, PathBuf};

/// Everything that can stop a command; `Input` errors are the user's to fix (exit status 2).
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// Bad user input: a scene file, a mesh, a flag. The message names what and where.
    #[error("{0}")]
    Input(String),
    /// A file could not be read or written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file concerned.
        path: PathBuf,
        /// What the operating system said.
        source: std::io::Error,
    },
    /// An output file could not be encoded.
    #[error("{}: {message}", path.display())]
    Encode {
        /// The file concerned.
        path: PathBuf,
        /// What the encoder said.
        message: String,
    },
}

impl Error {
    /// An input error about `file`, with a message that says what is wrong.
    pub fn input(file: &Path, message: impl std::fmt::Display) -> Self {
        Error::Input(format!("{}: {message}", file.display()))
    }

    /// An I/O error about `path`.
    pub fn io(path: &Path, source: std::io::Error) -> Self {
        Error::Io {
            path: path.to_path_buf(),
            source,
        }
    }

    /// True when the user can fix this by changing their input (exit status 2).
    pub fn is_input(&self) -> bool {
        matches!(self, Error::Input(_))
    }
}

/// The crate's result type.
pub type Result<T> = std::result::Result<T, Error>;
