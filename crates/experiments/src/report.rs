//! The report that `gomdp reproduce` writes: sections of text, tables and figures.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use crate::error::{Error, Result};

/// How big an experiment run is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Scale {
    /// About a minute for the whole report on a 2-core machine: fewer seeds, charts, generations.
    Quick,
    /// The thesis's sizes.
    Thesis,
}

impl Scale {
    /// `quick` or `thesis`, as recorded in section records and shown in the report.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Scale::Quick => "quick",
            Scale::Thesis => "thesis",
        }
    }

    /// The report folder `gomdp reproduce` writes when no `--out` is given: `report` for the quick
    /// scale, `report-thesis` for the thesis scale, so the two never share a folder.
    #[must_use]
    pub fn default_out_dir(self) -> PathBuf {
        match self {
            Scale::Quick => PathBuf::from("report"),
            Scale::Thesis => PathBuf::from("report-thesis"),
        }
    }
}

/// What every experiment's `reproduce` gets.
pub struct ReproduceContext<'a> {
    /// The report directory; an experiment writes its files under `out_dir/<its name>/`.
    pub out_dir: PathBuf,
    /// Quick or thesis scale.
    pub scale: Scale,
    /// The run seed; derive every stream from it with `gomdp_core::derive_seed`.
    pub seed: u64,
    /// Called with (what, done, total) as work progresses, for the section's progress bar: `what`
    /// names the current step, `done` of `total` units are finished. Long sections call it at
    /// least every few seconds at thesis scale, so the bar's estimate of the remaining time holds.
    pub progress: &'a (dyn Fn(&str, u64, u64) + Sync),
}

impl ReproduceContext<'_> {
    /// `out_dir/name`, created if missing.
    pub fn subdir(&self, name: &str) -> Result<PathBuf> {
        let dir = self.out_dir.join(name);
        std::fs::create_dir_all(&dir).map_err(|e| Error::io(&dir, e))?;
        Ok(dir)
    }
}

/// A figure: a PNG under the report directory.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct Figure {
    /// Path relative to the report directory.
    pub path: PathBuf,
    /// What the figure shows, and the thesis figure it reproduces.
    pub caption: String,
}

/// A table of the report.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct Table {
    /// What the table shows, and the thesis table or numbers it reproduces.
    pub caption: String,
    /// Column headers.
    pub header: Vec<String>,
    /// Rows of formatted cells.
    pub rows: Vec<Vec<String>>,
}

/// One experiment's part of the report.
#[derive(Debug, Clone, Default, serde::Serialize, serde::Deserialize)]
pub struct Section {
    /// Heading.
    pub title: String,
    /// Markdown paragraphs: what was run, with which parameters, and how it compares to the thesis.
    pub body: String,
    /// Tables.
    pub tables: Vec<Table>,
    /// Figures.
    pub figures: Vec<Figure>,
}

impl Table {
    /// Renders the table as GitHub markdown.
    #[must_use]
    pub fn to_markdown(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(s, "**{}**\n", self.caption);
        let _ = writeln!(s, "| {} |", self.header.join(" | "));
        let _ = writeln!(s, "|{}|", vec!["---"; self.header.len()].join("|"));
        for row in &self.rows {
            let _ = writeln!(s, "| {} |", row.join(" | "));
        }
        s
    }
}

/// Writes `out_dir/README.md` from `sections`, atomically (temp file + rename).
pub fn write_report(out_dir: &Path, title: &str, preamble: &str, sections: &[Section]) -> Result<PathBuf> {
    std::fs::create_dir_all(out_dir).map_err(|e| Error::io(out_dir, e))?;
    let mut md = format!("# {title}\n\n{preamble}\n\n");
    for section in sections {
        let _ = writeln!(md, "## {}\n\n{}\n", section.title, section.body.trim_end());
        for table in &section.tables {
            let _ = writeln!(md, "{}", table.to_markdown());
        }
        for fig in &section.figures {
            let _ = writeln!(md, "![{}]({})\n\n*{}*\n", fig.caption, fig.path.display(), fig.caption);
        }
    }
    let path = out_dir.join("README.md");
    save(&path, md.as_bytes())?;
    Ok(path)
}

/// Writes `bytes` to `path` with [`gomdp_core::write_atomic`] (complete or absent, never half
/// written), naming the path on failure.
pub(crate) fn save(path: &Path, bytes: &[u8]) -> Result<()> {
    gomdp_core::write_atomic(path, bytes).map_err(|e| Error::io(path, e))
}
