//! The crate's error type.

/// Errors of training, datasets and grid search.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A hyper-parameter out of its range (checked when the parameters are built).
    #[error("invalid parameter {name} = {value}: {why}")]
    InvalidParam {
        /// Parameter name.
        name: &'static str,
        /// The offending value.
        value: f64,
        /// What it must satisfy.
        why: &'static str,
    },
    /// Inputs of inconsistent sizes.
    #[error("{what}: expected {expected}, got {got}")]
    DimensionMismatch {
        /// Which input.
        what: &'static str,
        /// Expected size.
        expected: usize,
        /// Size found.
        got: usize,
    },
    /// Training data with a single class (or none).
    #[error("training data needs both classes (feasible: {positives}, infeasible: {negatives})")]
    OneClass {
        /// Number of positive samples.
        positives: usize,
        /// Number of negative samples.
        negatives: usize,
    },
    /// A non-finite feature value.
    #[error("non-finite feature at sample {sample}, column {column}")]
    NonFinite {
        /// Sample index.
        sample: usize,
        /// Column index.
        column: usize,
    },
    /// A malformed CSV dataset.
    #[error("{path}:{line}: {why}")]
    Csv {
        /// File (or "<input>").
        path: String,
        /// 1-based line number.
        line: usize,
        /// What is wrong.
        why: String,
    },
    /// Reading or writing a file failed.
    #[error("{path}: {source}")]
    Io {
        /// File.
        path: String,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
    /// The produced model was refused by feasibility-svm.
    #[error("model: {0}")]
    Model(#[from] feasibility_svm::Error),
}

/// `Result` with this crate's [`Error`] as default error type.
pub type Result<T, E = Error> = std::result::Result<T, E>;
