//! The crate's error type.

use std::path::{Path, PathBuf};

/// The part of a description an error is about, so that a caller (the `robot_model!` macro)
/// can place the error without reading its text. Prints as the error line shows it.
#[derive(Clone, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum Element {
    /// The description as a whole: `robot`.
    Robot,
    /// The mobile platform: `platform`.
    Platform,
    /// A link: `link 'name'`.
    Link(String),
    /// A joint: `joint 'name'`.
    Joint(String),
    /// A body, links merged by fixed or locked joints: `body 'name' (links a, b)`.
    Body {
        /// The body's own link.
        name: String,
        /// Every link merged into it.
        links: Vec<String>,
    },
    /// A drive wheel named in the description or the macro call: `drive wheel 'name'`.
    DriveWheel(String),
    /// Both drive wheels, right first: `drive wheels 'right' and 'left'`.
    DriveWheels([String; 2]),
    /// The list of drive wheels given: `platform.drive_wheels`.
    DriveWheelList,
    /// Another field of the description, an entry of one, or a generated artefact, as it
    /// prints (`lock 'hand_*'`, `field 'urdf'`, `actuators.coulomb_velocity`, `generated code`).
    Field(String),
}

impl std::fmt::Display for Element {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Element::Robot => write!(f, "robot"),
            Element::Platform => write!(f, "platform"),
            Element::Link(n) => write!(f, "link '{n}'"),
            Element::Joint(n) => write!(f, "joint '{n}'"),
            Element::Body { name, links } => {
                write!(f, "body '{name}' (links {})", links.join(", "))
            }
            Element::DriveWheel(n) => write!(f, "drive wheel '{n}'"),
            Element::DriveWheels([a, b]) => write!(f, "drive wheels '{a}' and '{b}'"),
            Element::DriveWheelList => write!(f, "platform.drive_wheels"),
            Element::Field(s) => write!(f, "{s}"),
        }
    }
}

impl From<&Element> for Element {
    fn from(e: &Element) -> Element {
        e.clone()
    }
}

impl From<&str> for Element {
    fn from(s: &str) -> Element {
        Element::Field(s.to_string())
    }
}

impl From<String> for Element {
    fn from(s: String) -> Element {
        Element::Field(s)
    }
}

/// Everything that can go wrong between a robot description and its model.
///
/// Every variant prints as one line that names the file and, where there is one, the element of
/// the description at fault. Control characters in any part (a newline in a link name, say) are
/// printed escaped (`\n`), so the line stays one line whatever the description holds.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A file could not be read.
    #[error("{}: cannot read file: {}", esc(path.display()), esc(message))]
    Io {
        /// The file.
        path: PathBuf,
        /// What the operating system said.
        message: String,
    },
    /// The file is not well-formed XML or JSON, or does not have the expected shape.
    #[error("{}: {}", esc(path.display()), esc(message))]
    Syntax {
        /// The file.
        path: PathBuf,
        /// What the parser said, with the position where it has one.
        message: String,
    },
    /// The description is well-formed but describes something invalid or unsupported.
    #[error("{}: {}: {}", esc(path.display()), esc(element), esc(message))]
    Invalid {
        /// The file.
        path: PathBuf,
        /// The element at fault, such as `link 'chassis'` or `joint 'theta1'`.
        element: Element,
        /// What is wrong with it.
        message: String,
    },
    /// Input to an evaluation (a states file) does not fit the model.
    #[error("{}: {}", esc(path.display()), esc(message))]
    Input {
        /// The input file.
        path: PathBuf,
        /// What is wrong with it.
        message: String,
    },
}

/// The crate's result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// Escapes control characters (newlines, tabs, ...) so that text prints on one line, as every
/// error message of the generator (and of `robot_model!`) does.
pub fn esc(s: impl std::fmt::Display) -> String {
    let s = s.to_string();
    if !s.chars().any(char::is_control) {
        return s;
    }
    s.chars()
        .map(|c| {
            if c.is_control() {
                c.escape_default().to_string()
            } else {
                c.to_string()
            }
        })
        .collect()
}

/// Folds a multi-line message from a third-party parser into one line.
pub fn one_line(s: impl std::fmt::Display) -> String {
    s.to_string()
        .split_whitespace()
        .collect::<Vec<_>>()
        .join(" ")
}

impl Error {
    pub(crate) fn invalid(
        path: &Path,
        element: impl Into<Element>,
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

#[cfg(test)]
mod tests {
    use super::Error;
    use std::path::Path;

    #[test]
    fn messages_stay_on_one_line() {
        let e = Error::invalid(
            Path::new("a\nb.urdf"),
            super::Element::Link("x\ny".into()),
            "bad\r\tvalue",
        );
        assert_eq!(e.to_string(), r"a\nb.urdf: link 'x\ny': bad\r\tvalue");
        let e = Error::syntax(Path::new("r.urdf"), "line 1\n  more");
        assert_eq!(e.to_string(), "r.urdf: line 1 more");
    }
}
