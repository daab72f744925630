//! State-space systems `ẋ = Ax + Bu, y = Cx + Du` (continuous) or
//! `x[k+1] = Ax[k] + Bu[k], y[k] = Cx[k] + Du[k]` (discrete, sample time `dt`).

use crate::linalg::Mat;

/// Continuous time, or discrete time with its sample time in seconds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TimeBase {
    /// Continuous time (s-domain).
    Continuous,
    /// Discrete time with sample time `dt` > 0 in seconds (z-domain).
    Discrete {
        /// Sample time in seconds.
        dt: f64,
    },
}

impl TimeBase {
    /// The sample time, `None` for continuous time.
    pub fn dt(&self) -> Option<f64> {
        match self {
            TimeBase::Continuous => None,
            TimeBase::Discrete { dt } => Some(*dt),
        }
    }
    /// True for discrete time.
    pub fn is_discrete(&self) -> bool {
        matches!(self, TimeBase::Discrete { .. })
    }
}

/// Errors of LTI operations: the operands do not fit together.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LtiError {
    /// Matrix dimensions are inconsistent.
    #[error("{what}: expected {expected}, found {found}")]
    Dimension {
        /// Which matrix or operation.
        what: String,
        /// The expected shape.
        expected: String,
        /// The shape found.
        found: String,
    },
    /// A matrix entry is NaN or infinite.
    #[error("{what}[{row}][{col}]: expected a finite number, found {value}")]
    NotFinite {
        /// Which matrix.
        what: &'static str,
        /// Row index (0-based).
        row: usize,
        /// Column index (0-based).
        col: usize,
        /// The value found.
        value: f64,
    },
    /// Systems with different time bases were combined.
    #[error("time bases differ: {0:?} and {1:?}")]
    TimeBase(TimeBase, TimeBase),
    /// A sample time that is not a positive finite number.
    #[error("sample time: expected a positive finite number of seconds, found {0}")]
    BadSampleTime(f64),
}

/// A state-space system with `n` states, `m` inputs and `p` outputs.
#[derive(Debug, Clone, PartialEq)]
pub struct StateSpace {
    /// State matrix, n × n.
    pub a: Mat,
    /// Input matrix, n × m.
    pub b: Mat,
    /// Output matrix, p × n.
    pub c: Mat,
    /// Feed-through matrix, p × m.
    pub d: Mat,
    /// Continuous or discrete time.
    pub time: TimeBase,
}

impl StateSpace {
    /// Builds a system, checking that the dimensions fit, every entry is finite and the
    /// sample time (if any) is positive.
    pub fn new(a: Mat, b: Mat, c: Mat, d: Mat, time: TimeBase) -> Result<Self, LtiError> {
        let n = a.nrows();
        let dim = |what: &str, expected: (usize, usize), m: &Mat| {
            if m.shape() != expected {
                Err(LtiError::Dimension {
                    what: what.to_string(),
                    expected: format!("{} × {}", expected.0, expected.1),
                    found: format!("{} × {}", m.nrows(), m.ncols()),
                })
            } else {
                Ok(())
            }
        };
        dim("A", (n, n), &a)?;
        let (p, m) = d.shape();
        dim("B", (n, m), &b)?;
        dim("C", (p, n), &c)?;
        for (what, mat) in [("A", &a), ("B", &b), ("C", &c), ("D", &d)] {
            check_finite(what, mat)?;
        }
        if let TimeBase::Discrete { dt } = time {
            if !(dt.is_finite() && dt > 0.0) {
                return Err(LtiError::BadSampleTime(dt));
            }
        }
        Ok(StateSpace { a, b, c, d, time })
    }

    /// A static gain `y = D u` (no states).
    pub fn gain(d: Mat, time: TimeBase) -> Result<Self, LtiError> {
        let (p, m) = d.shape();
        StateSpace::new(Mat::zeros(0, 0), Mat::zeros(0, m), Mat::zeros(p, 0), d, time)
    }

    /// Number of states n.
    pub fn nstates(&self) -> usize {
        self.a.nrows()
    }
    /// Number of inputs m.
    pub fn ninputs(&self) -> usize {
        self.d.ncols()
    }
    /// Number of outputs p.
    pub fn noutputs(&self) -> usize {
        self.d.nrows()
    }
}

fn check_finite(what: &'static str, m: &Mat) -> Result<(), LtiError> {
    for j in 0..m.ncols() {
        for i in 0..m.nrows() {
            let v = m[(i, j)];
            if !v.is_finite() {
                return Err(LtiError::NotFinite { what, row: i, col: j, value: v });
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rejects_inconsistent_dimensions_and_nan() {
        let e = StateSpace::new(
            Mat::zeros(2, 2),
            Mat::zeros(3, 1),
            Mat::zeros(1, 2),
            Mat::zeros(1, 1),
            TimeBase::Continuous,
        )
        .unwrap_err();
        assert!(matches!(e, LtiError::Dimension { .. }), "{e}");
        let mut a = Mat::zeros(2, 2);
        a[(1, 0)] = f64::NAN;
        let e = StateSpace::new(
            a,
            Mat::zeros(2, 1),
            Mat::zeros(1, 2),
            Mat::zeros(1, 1),
            TimeBase::Continuous,
        )
        .unwrap_err();
        assert!(matches!(e, LtiError::NotFinite { what: "A", row: 1, col: 0, .. }), "{e}");
    }
}
