//! Typed errors of the library. The binary maps [`Error::is_input`] to exit code 2.

use std::path::PathBuf;

/// Every error the library returns.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// Bad input: names the file, the field (dotted path) and the reason. Exit code 2.
    #[error("{file}: {}{reason}", if field.is_empty() { String::new() } else { format!("{field}: ") })]
    Input {
        file: String,
        field: String,
        reason: String,
    },
    /// An I/O failure on a named path.
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    /// A cache entry that could not be read or written (corrupt entries are rebuilt, not
    /// reported through this).
    #[error("cache: {0}")]
    Cache(String),
    /// A numerical failure (singular matrix, non-finite result, no convergence).
    #[error("numerical: {0}")]
    Numerical(String),
    /// Writing a result table failed.
    #[error("store: {0}")]
    Store(String),
}

impl Error {
    /// Shorthand for [`Error::Input`].
    pub fn input(
        file: impl Into<String>,
        field: impl Into<String>,
        reason: impl Into<String>,
    ) -> Self {
        Error::Input {
            file: file.into(),
            field: field.into(),
            reason: reason.into(),
        }
    }
    /// Shorthand for [`Error::Io`].
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Error::Io {
            path: path.into(),
            source,
        }
    }
    /// The same error with `file` as the file of an [`Error::Input`] raised without it
    /// (a stage that checks a value it was handed knows the field, not the study file);
    /// other errors unchanged.
    pub fn in_file(self, file: &str) -> Self {
        match self {
            Error::Input { field, reason, .. } => Error::Input {
                file: file.to_string(),
                field,
                reason,
            },
            e => e,
        }
    }
    /// Bad input or usage (exit code 2), as opposed to a failure while running.
    pub fn is_input(&self) -> bool {
        matches!(self, Error::Input { .. })
    }
}

/// The library's result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn in_file_names_the_file_of_input_errors_only() {
        let e = Error::input("contact", "vehicle.static_load_kn", "must be positive");
        assert_eq!(
            e.in_file("s.toml").to_string(),
            "s.toml: vehicle.static_load_kn: must be positive"
        );
        let n = Error::Numerical("singular".into()).in_file("s.toml");
        assert_eq!(n.to_string(), "numerical: singular");
    }
}
