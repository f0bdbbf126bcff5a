//! The crate's error type.

use std::path::{Path, PathBuf};

/// Everything that can go wrong between a robot description and its model.
///
/// Every variant prints as one line that names the file and, where there is one, the element of
/// the description at fault.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A file could not be read.
    #[error("{}: cannot read file: {message}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// What the operating system said.
        message: String,
    },
    /// The file is not well-formed XML or JSON, or does not have the expected shape.
    #[error("{}: {message}", path.display())]
    Syntax {
        /// The file.
        path: PathBuf,
        /// What the parser said, with the position where it has one.
        message: String,
    },
    /// The description is well-formed but describes something invalid or unsupported.
    #[error("{}: {element}: {message}", path.display())]
    Invalid {
        /// The file.
        path: PathBuf,
        /// The element at fault, such as `link 'chassis'` or `joint 'theta1'`.
        element: String,
        /// What is wrong with it.
        message: String,
    },
    /// Input to an evaluation (a states file) does not fit the model.
    #[error("{}: {message}", path.display())]
    Input {
        /// The input file.
        path: PathBuf,
        /// What is wrong with it.
        message: String,
    },
}

/// The crate's result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// Folds a multi-line message from a third-party parser into one line.
pub(crate) fn one_line(s: impl std::fmt::Display) -> String {
    s.to_string()
        .split_whitespace()
        .collect::<Vec<_>>()
        .join(" ")
}

impl Error {
    pub(crate) fn invalid(
        path: &Path,
        element: impl Into<String>,
        message: impl Into<String>,
    ) -> Error {
        Error::Invalid {
            path: path.to_path_buf(),
            element: element.into(),
            message: message.into(),
        }
    }

    pub(crate) fn syntax(path: &Path, message: impl std::fmt::Display) -> Error {
        Error::Syntax {
            path: path.to_path_buf(),
            message: one_line(message),
        }
    }

    pub(crate) fn io(path: &Path, e: &std::io::Error) -> Error {
        Error::Io {
            path: path.to_path_buf(),
            message: one_line(e),
        }
    }
}
