//! The tool library's error type. Every message is one line that names what is wrong: the file
//! and what could not be done with it, the scenario key, the CSV line and column, the option.

use std::path::{Path, PathBuf};

/// An error of the `mm` tool's library ([`crate`]).
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A file or directory that could not be read, written, created or renamed.
    #[error("{}: {action}: {source}", path.display())]
    Io {
        /// The file or directory.
        path: PathBuf,
        /// What could not be done, e.g. "cannot read file".
        action: &'static str,
        /// The operating system's error.
        #[source]
        source: std::io::Error,
    },
    /// The robot description, as the generator reports it.
    #[error(transparent)]
    Description(#[from] mm_codegen::Error),
    /// A run that stopped (a fault of the controller, the plant or the integrator).
    #[error(transparent)]
    Run(#[from] mm_runtime::error::SimError),
    /// A log, figure or output file that could not be written.
    #[error(transparent)]
    Output(#[from] mm_runtime::error::OutputError),
    /// Input that is not valid (a scenario's key, a data file's line, an option, a run that
    /// stopped): the message names it.
    #[error("{0}")]
    Invalid(String),
}

/// The tool library's result.
pub type Result<T, E = Error> = std::result::Result<T, E>;

impl Error {
    /// The map from an I/O error on `path` to [`Error::Io`], for `map_err`.
    pub fn io<'a>(
        path: &'a Path,
        action: &'static str,
    ) -> impl FnOnce(std::io::Error) -> Error + 'a {
        move |source| Error::Io {
            path: path.to_path_buf(),
            action,
            source,
        }
    }
}

impl From<String> for Error {
    fn from(message: String) -> Self {
        Error::Invalid(message)
    }
}

impl From<&str> for Error {
    fn from(message: &str) -> Self {
        Error::Invalid(message.to_string())
    }
}

/// The message, for the callers that prefix it with where it happened.
impl From<Error> for String {
    fn from(e: Error) -> Self {
        e.to_string()
    }
}
