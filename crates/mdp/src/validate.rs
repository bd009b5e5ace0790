//! Validation findings: every rule a tabular model must satisfy, each finding naming its row.
//!
//! Validation never stops at the first problem: the checks push every [`Finding`] into a list, so
//! `gomdp check` can print all of them at once (house style, errors).

use std::fmt;

use crate::sparse::SparseMatrix;

/// Tolerance on row sums of stochastic matrices: `|sum - 1| <= ROW_SUM_TOLERANCE`.
pub const ROW_SUM_TOLERANCE: f64 = 1e-9;

/// One broken rule, located at a row or field of the model.
///
/// Displays as `location: message`, for example
/// `transitions[action 2][state 5]: row sums to 0.97, not 1 (tolerance 1e-9)`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Finding {
    /// Where the problem is, e.g. `transitions[action 2][state 5]` or `discount`.
    pub location: String,
    /// What is wrong, naming the offending value.
    pub message: String,
}

impl Finding {
    /// A finding at `location`.
    #[must_use]
    pub fn new(location: impl Into<String>, message: impl Into<String>) -> Self {
        Finding { location: location.into(), message: message.into() }
    }
}

impl fmt::Display for Finding {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}", self.location, self.message)
    }
}

/// Joins findings with `"; "` for one-line error messages.
#[must_use]
pub fn join_findings(findings: &[Finding]) -> String {
    findings.iter().map(ToString::to_string).collect::<Vec<_>>().join("; ")
}

/// Checks that every row of `matrix` is a probability mass function (thesis §2.1.1: "each row
/// P_s(a, t) ... defines a PMF"): entries finite and in [0, 1], sum within [`ROW_SUM_TOLERANCE`]
/// of 1. `row_location(row)` names the row in findings.
pub fn check_stochastic_rows(matrix: &SparseMatrix, row_location: &dyn Fn(usize) -> String, findings: &mut Vec<Finding>) {
    for row in 0..matrix.n_rows() {
        let (cols, vals) = matrix.row(row);
        let mut sum = 0.0;
        let mut all_finite = true;
        for (col, p) in cols.iter().zip(vals) {
            if !p.is_finite() {
                all_finite = false;
                findings.push(Finding::new(row_location(row), format!("probability {p} of successor {col} is not finite")));
            } else if !(0.0..=1.0).contains(p) {
                findings.push(Finding::new(row_location(row), format!("probability {p} of successor {col} outside [0, 1]")));
            }
            sum += p;
        }
        if all_finite && (sum - 1.0).abs() > ROW_SUM_TOLERANCE {
            findings.push(Finding::new(row_location(row), format!("row sums to {sum}, not 1 (tolerance {ROW_SUM_TOLERANCE:e})")));
        }
    }
}

/// Checks that a discount lies in [0, 1) (thesis eq. (2.6)).
pub fn check_discount(discount: f64, findings: &mut Vec<Finding>) {
    if !(0.0..1.0).contains(&discount) {
        findings.push(Finding::new("discount", format!("{discount} outside [0, 1)")));
    }
}

/// Checks that every value of `values` is finite; `location(i)` names entry `i`.
pub fn check_finite(values: &[f64], what: &str, location: &dyn Fn(usize) -> String, findings: &mut Vec<Finding>) {
    for (i, v) in values.iter().enumerate() {
        if !v.is_finite() {
            findings.push(Finding::new(location(i), format!("{what} {v} is not finite")));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stochastic_rows_report_every_bad_row() {
        let m = SparseMatrix::from_dense(&[vec![0.5, 0.47], vec![1.2, -0.2], vec![f64::NAN, 1.0]]).unwrap();
        let mut findings = Vec::new();
        check_stochastic_rows(&m, &|r| format!("row {r}"), &mut findings);
        let text: Vec<String> = findings.iter().map(ToString::to_string).collect();
        assert_eq!(
            text,
            vec![
                "row 0: row sums to 0.97, not 1 (tolerance 1e-9)".to_string(),
                "row 1: probability 1.2 of successor 0 outside [0, 1]".to_string(),
                "row 1: probability -0.2 of successor 1 outside [0, 1]".to_string(),
                "row 2: probability NaN of successor 0 is not finite".to_string(),
            ]
        );
    }

    #[test]
    fn discount_range_is_half_open() {
        let mut findings = Vec::new();
        for d in [0.0, 0.5, 0.999_999] {
            check_discount(d, &mut findings);
        }
        assert!(findings.is_empty());
        for d in [1.0, -0.1, f64::NAN] {
            check_discount(d, &mut findings);
        }
        assert_eq!(findings.len(), 3);
        assert_eq!(findings[0].to_string(), "discount: 1 outside [0, 1)");
    }
}
