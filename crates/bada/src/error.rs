//! The one error type of the crate: every variant names the file (and line and columns where
//! there is one) and what was expected.

use std::path::PathBuf;
use thiserror::Error;

/// Errors reading, resolving or validating BADA 3 data.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum BadaError {
    /// A file could not be read.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating-system error.
        source: std::io::Error,
    },
    /// A fixed-column field does not hold what the format requires.
    #[error("{file}:{line}: cols {first}-{last}: expected {expected} for {field}, found {found}")]
    Field {
        /// The file name.
        file: String,
        /// 1-based line number.
        line: usize,
        /// First column of the field (1-based).
        first: usize,
        /// Last column of the field (1-based, inclusive).
        last: usize,
        /// The field, in the manual's naming, e.g. `C_D2 (CR)`.
        field: String,
        /// What the format requires there.
        expected: String,
        /// What the file holds there, quoted, or `end of line`.
        found: String,
    },
    /// A line is wrong as a whole (not a data line where one is required, not terminated).
    #[error("{file}:{line}: {message}")]
    Line {
        /// The file name.
        file: String,
        /// 1-based line number.
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// The file as a whole is wrong (too few data lines, a missing entry).
    #[error("{file}: {message}")]
    File {
        /// The file name.
        file: String,
        /// What is wrong.
        message: String,
    },
    /// The aircraft code is neither in SYNONYM.NEW nor the name of a model file.
    #[error("{}: no aircraft {code:?} in SYNONYM.NEW nor a file {code}.OPF; known codes: {known}", dir.display())]
    UnknownAircraft {
        /// The model directory.
        dir: PathBuf,
        /// The code asked for.
        code: String,
        /// Some of the codes the directory does have.
        known: String,
    },
    /// Coefficients that parse but cannot describe an aircraft.
    #[error("{file}: {field} = {value}: {message}")]
    Inconsistent {
        /// The file name.
        file: String,
        /// The field, in the manual's naming.
        field: String,
        /// Its value, in the file's units.
        value: f64,
        /// Why it is rejected.
        message: String,
    },
}

/// Result alias of this crate.
pub type Result<T, E = BadaError> = std::result::Result<T, E>;
