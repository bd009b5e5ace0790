//! The reader core shared by the MDP kinds ([`crate::format`]) and the POMDP kinds
//! ([`crate::pomdp::format`]) of the model file format: reading a file within a size limit, the
//! documented limits on the sizes a header may declare, and the checks of sizes and name lists
//! that both kinds make.
//!
//! Each kind words its findings in its own style (`n_states: 0, expected at least 1` for MDPs,
//! `n_states is 0, expected at least 1` for POMDPs, as `docs/model-format.md` and `docs/pomdp.md`
//! show), so the checks here return [`Problem`]s that the two readers format.
//!
//! The sizes are checked, with checked arithmetic, before anything sized by them is allocated,
//! and the readers allocate a per-state table only once the file has proven that it holds one
//! row per state (a crafted `"n_states": 1000000000000000` is a finding, not an abort).

use std::path::Path;

use crate::error::{Error, Result};
use crate::format::RowSpec;

/// Largest model file a reader opens (1 GiB); the text is read into memory whole.
pub const MAX_MODEL_FILE_BYTES: u64 = 1 << 30;
/// Most states a model file may declare (2^24).
pub const MAX_STATES: usize = 1 << 24;
/// Most actions a model file may declare (2^16).
pub const MAX_ACTIONS: usize = 1 << 16;
/// Most observations a POMDP file may declare (2^20; observations get a default name each).
pub const MAX_OBSERVATIONS: usize = 1 << 20;
/// Longest horizon a finite-horizon file may declare, and the longest truncation of a discounted
/// POMDP (2^20 epochs).
pub const MAX_HORIZON: usize = 1 << 20;
/// Most entries of one table whose size the header fixes (2^28 numbers, 2 GiB of `f64`): the
/// `n_states x n_actions` rewards and Q-values, the `n_states x n_observations` observation
/// matrices, and the `(horizon + 1) x n_states` values of a finite-horizon solution.
pub const MAX_TABLE_ENTRIES: usize = 1 << 28;

/// A broken size rule: `field` has `value`, the rule wants `expected`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) struct Problem {
    /// The field or product of fields, as written in the file (`n_states x n_actions`).
    pub field: String,
    /// The offending value.
    pub value: String,
    /// What the rule allows (`at least 1`, `at most 16777216 (the reader's limit)`).
    pub expected: String,
}

/// The sizes a model file's header declares.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Sizes {
    pub n_states: usize,
    pub n_actions: usize,
    /// POMDP kinds only.
    pub n_observations: Option<usize>,
    /// Finite-horizon kinds only.
    pub horizon: Option<usize>,
}

impl Problem {
    fn new(field: impl Into<String>, value: impl ToString, expected: impl Into<String>) -> Self {
        Problem { field: field.into(), value: value.to_string(), expected: expected.into() }
    }
}

/// Every broken size rule of a header: counts of at least 1, each size at most its limit, and the
/// tables the sizes fix at most [`MAX_TABLE_ENTRIES`] entries.
pub(crate) fn size_problems(sizes: Sizes) -> Vec<Problem> {
    let mut out = Vec::new();
    let mut count = |field: &str, n: usize, limit: usize| {
        if n == 0 {
            out.push(Problem::new(field, 0, "at least 1"));
        } else if n > limit {
            out.push(Problem::new(field, n, format!("at most {limit} (the reader's limit)")));
        }
    };
    count("n_states", sizes.n_states, MAX_STATES);
    count("n_actions", sizes.n_actions, MAX_ACTIONS);
    if let Some(n) = sizes.n_observations {
        count("n_observations", n, MAX_OBSERVATIONS);
    }
    if let Some(h) = sizes.horizon
        && h > MAX_HORIZON
    {
        out.push(Problem::new("horizon", h, format!("at most {MAX_HORIZON} (the reader's limit)")));
    }
    if !out.is_empty() {
        return out;
    }
    let mut table = |field: &str, a: usize, b: usize| {
        match a.checked_mul(b) {
            Some(n) if n <= MAX_TABLE_ENTRIES => {}
            product => out.push(Problem::new(
                field,
                product.map_or_else(|| format!("{a} x {b}, beyond usize"), |n| format!("{a} x {b} = {n}")),
                format!("at most {MAX_TABLE_ENTRIES} entries (the reader's limit)"),
            )),
        }
    };
    table("n_states x n_actions", sizes.n_states, sizes.n_actions);
    if let Some(n) = sizes.n_observations {
        table("n_states x n_observations", sizes.n_states, n);
    }
    if let Some(h) = sizes.horizon {
        table("(horizon + 1) x n_states", h + 1, sizes.n_states);
    }
    out
}

/// The problem with a list of names, if it does not hold one name per element.
pub(crate) fn names_problem(names: Option<&[String]>, field: &str, expected: usize) -> Option<Problem> {
    names.filter(|list| list.len() != expected).map(|list| Problem::new(field, format!("{} names", list.len()), expected.to_string()))
}

/// Whether `rows[a][r]` has `n_actions` entries of `n_rows` rows each: the file then holds at
/// least `n_actions x n_rows` rows, which proves its sizes are not an empty claim, so tables of
/// that size may be allocated.
pub(crate) fn holds_rows(rows: Option<&[Vec<RowSpec>]>, n_actions: usize, n_rows: usize) -> bool {
    rows.is_some_and(|rows| rows.len() == n_actions && rows.iter().all(|per_action| per_action.len() == n_rows))
}

/// Reads a file of the model format family as text, as the readers do: a file above
/// [`MAX_MODEL_FILE_BYTES`] or not UTF-8 is an [`Error::ModelFile`] naming the path. For callers
/// that look at the text first (for example to dispatch on its `kind` with
/// [`crate::read_header`]).
pub fn read_model_text(path: &Path) -> Result<String> {
    read_text(path).map_err(|message| Error::ModelFile { path: path.display().to_string(), message })
}

/// Reads a model file as text, refusing one above [`MAX_MODEL_FILE_BYTES`]; the error is the
/// message without the path, which each reader wraps in its own error.
pub(crate) fn read_text(path: &Path) -> std::result::Result<String, String> {
    let len = std::fs::metadata(path).map_err(|e| e.to_string())?.len();
    if len > MAX_MODEL_FILE_BYTES {
        return Err(format!("the file has {len} bytes, more than the limit {MAX_MODEL_FILE_BYTES}"));
    }
    let bytes = std::fs::read(path).map_err(|e| e.to_string())?;
    String::from_utf8(bytes).map_err(|e| format!("not UTF-8 text: {}", e.utf8_error()))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sizes(n_states: usize, n_actions: usize, n_observations: Option<usize>, horizon: Option<usize>) -> Vec<String> {
        size_problems(Sizes { n_states, n_actions, n_observations, horizon })
            .into_iter()
            .map(|p| format!("{}: {}, expected {}", p.field, p.value, p.expected))
            .collect()
    }

    #[test]
    fn sizes_are_checked_against_their_limits_and_products_without_overflow() {
        assert!(sizes(10, 3, Some(2), Some(5)).is_empty());
        assert_eq!(sizes(0, 3, Some(0), None), ["n_states: 0, expected at least 1", "n_observations: 0, expected at least 1"]);
        assert_eq!(
            sizes(1_000_000_000_000_000, 2, None, Some(MAX_HORIZON + 1)),
            [
                "n_states: 1000000000000000, expected at most 16777216 (the reader's limit)".to_string(),
                format!("horizon: {}, expected at most {MAX_HORIZON} (the reader's limit)", MAX_HORIZON + 1),
            ]
        );
        assert_eq!(
            sizes(MAX_STATES, MAX_ACTIONS, None, None),
            [format!("n_states x n_actions: 16777216 x 65536 = 1099511627776, expected at most {MAX_TABLE_ENTRIES} entries (the reader's limit)")]
        );
        assert_eq!(sizes(1 << 20, 1, None, Some(1 << 10)).len(), 1);
        assert_eq!(sizes(1 << 20, 1, Some(1 << 9), None).len(), 1);
    }

    #[test]
    fn names_and_rows_are_counted() {
        let names = vec!["a".to_string()];
        assert_eq!(names_problem(Some(&names), "state_names", 2).unwrap().value, "1 names");
        assert!(names_problem(Some(&names), "state_names", 1).is_none());
        assert!(names_problem(None, "state_names", 5).is_none());
        let rows = vec![vec![RowSpec::Dense(vec![1.0]); 2]; 3];
        assert!(holds_rows(Some(&rows), 3, 2));
        assert!(!holds_rows(Some(&rows), 3, 1_000_000));
        assert!(!holds_rows(Some(&rows), 2, 2));
        assert!(!holds_rows(None, 3, 2));
    }
}
