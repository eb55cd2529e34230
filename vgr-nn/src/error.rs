use thiserror::Error;

/// What went wrong building, running or training a network.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum NnError {
    /// The layer sizes do not describe a network.
    #[error("invalid layer sizes {sizes:?}: {reason}")]
    InvalidLayers {
        /// The sizes given.
        sizes: Vec<usize>,
        /// Why they are invalid.
        reason: &'static str,
    },
    /// A slice has the wrong length.
    #[error("{what}: expected length {expected}, got {got}")]
    DimensionMismatch {
        /// Which argument.
        what: &'static str,
        /// The length required.
        expected: usize,
        /// The length given.
        got: usize,
    },
    /// A value that must be finite is NaN or infinite.
    #[error("{what}[{index}] is not finite ({value})")]
    NotFinite {
        /// Which argument.
        what: &'static str,
        /// Position of the offending value.
        index: usize,
        /// The value.
        value: f64,
    },
    /// A normalisation scale with no finite reciprocal (zero or
    /// subnormal): the output map divides by it.
    #[error("{what}: scale[{index}] = {value} has no finite reciprocal")]
    DegenerateScale {
        /// Which normalisation.
        what: &'static str,
        /// Position of the offending scale.
        index: usize,
        /// The scale.
        value: f64,
    },
    /// The dataset has no samples.
    #[error("the dataset is empty")]
    EmptyDataset,
    /// A training parameter is out of range.
    #[error("invalid training parameter {name}: {reason}")]
    InvalidConfig {
        /// Which parameter.
        name: &'static str,
        /// Why it is invalid.
        reason: String,
    },
    /// The weights became non-finite during training (learning rate too high).
    #[error("training diverged at epoch {epoch}")]
    Diverged {
        /// The epoch at which the error stopped being finite.
        epoch: usize,
    },
}

/// `Err(NotFinite)` at the first non-finite value of `values`.
pub(crate) fn ensure_all_finite(what: &'static str, values: &[f64]) -> Result<(), NnError> {
    match values.iter().position(|x| !x.is_finite()) {
        Some(index) => Err(NnError::NotFinite {
            what,
            index,
            value: values[index],
        }),
        None => Ok(()),
    }
}

/// `Err(DimensionMismatch)` unless `got == expected`.
pub(crate) fn ensure_len(what: &'static str, expected: usize, got: usize) -> Result<(), NnError> {
    if expected == got {
        Ok(())
    } else {
        Err(NnError::DimensionMismatch {
            what,
            expected,
            got,
        })
    }
}
