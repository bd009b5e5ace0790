//! Occupancy grids: the discretised navigation space that Algorithm 8.1 turns into a cubical complex.
//!
//! Files are either PGM images (`P2` ASCII or `P5` binary greymap; a pixel brighter than half the
//! maximum is free water, darker is blocked land) or the text format (one row per line, top row
//! first, `x` to the right, `y` downwards):
//! `.` (also ` `, `0`, `S`, `G`) is a free cell, `#` (also `1`, `X`, `@`) is a blocked cell;
//! lines starting with `;` are comments; trailing empty lines are ignored; all rows must have the
//! same length.

use std::path::Path;

use crate::error::{Error, Result};

/// How the edges of the grid are glued.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Boundary {
    /// A rectangle in the plane: no wrap-around.
    Planar,
    /// A flat torus: column `W-1` touches column 0 and row `H-1` touches row 0 (the nautical charts
    /// of thesis chapter 5). Needs `W, H >= 3` so that wrap-around neighbours are distinct.
    Periodic,
}

/// Most cells a grid may have (2^26, about 67 million): every constructor and reader checks
/// `width x height` against it, with checked arithmetic, before allocating anything, so a crafted
/// header such as `P2 4294967296 4294967296 255` is an error instead of an abort.
pub const MAX_GRID_CELLS: usize = 1 << 26;

/// `width x height` when it is at least 1 and at most [`MAX_GRID_CELLS`].
fn cell_count(width: usize, height: usize) -> Result<usize> {
    if width == 0 || height == 0 {
        return Err(Error::InvalidGrid(format!("grid must be at least 1 x 1, got {width} x {height}")));
    }
    match width.checked_mul(height) {
        Some(n) if n <= MAX_GRID_CELLS => Ok(n),
        _ => Err(Error::InvalidGrid(format!("a {width} x {height} grid has more cells than the limit {MAX_GRID_CELLS}"))),
    }
}

/// A `width x height` grid of free (navigable) and blocked cells; cell `(x, y)` has index `y * width + x`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct OccupancyGrid {
    width: usize,
    height: usize,
    free: Vec<bool>,
}

impl OccupancyGrid {
    /// Builds a grid from a row-major free mask (`free[y * width + x]`).
    pub fn new(width: usize, height: usize, free: Vec<bool>) -> Result<Self> {
        if free.len() != cell_count(width, height)? {
            return Err(Error::InvalidGrid(format!("{} cells for a {width} x {height} grid", free.len())));
        }
        Ok(OccupancyGrid { width, height, free })
    }

    /// An obstacle-free grid.
    pub fn open(width: usize, height: usize) -> Result<Self> {
        OccupancyGrid::new(width, height, vec![true; cell_count(width, height)?])
    }

    /// Samples a membership oracle `chi(x, y) -> bool` (thesis Algorithm 8.1, line 4): cell `(i, j)`
    /// covers `[x0 + i h, x0 + (i+1) h] x [y0 + j h, y0 + (j+1) h]` and is free iff one of its
    /// `samples x samples` sample points (cell-centred sub-grid) lies in the space.
    ///
    /// Deviation: the thesis tests `C ∩ X ≠ ∅` exactly; a sampled oracle can only approximate it, so
    /// features thinner than `h / samples` may be missed.
    pub fn from_oracle(
        width: usize,
        height: usize,
        origin: (f64, f64),
        step: f64,
        samples: usize,
        chi: impl Fn(f64, f64) -> bool,
    ) -> Result<Self> {
        if !(step.is_finite() && step > 0.0) {
            return Err(Error::InvalidGrid(format!("grid step must be positive, got {step}")));
        }
        let samples = samples.max(1);
        let mut free = vec![false; cell_count(width, height)?];
        for j in 0..height {
            for i in 0..width {
                let mut hit = false;
                'cell: for a in 0..samples {
                    for b in 0..samples {
                        let x = origin.0 + (i as f64 + (a as f64 + 0.5) / samples as f64) * step;
                        let y = origin.1 + (j as f64 + (b as f64 + 0.5) / samples as f64) * step;
                        if chi(x, y) {
                            hit = true;
                            break 'cell;
                        }
                    }
                }
                free[j * width + i] = hit;
            }
        }
        OccupancyGrid::new(width, height, free)
    }

    /// Parses the text format described in the module docs.
    pub fn parse(text: &str) -> Result<Self> {
        let mut rows: Vec<Vec<bool>> = Vec::new();
        for (line_no, line) in text.lines().enumerate() {
            let line = line.trim_end_matches('\r');
            if line.starts_with(';') {
                continue;
            }
            let mut row = Vec::with_capacity(line.len());
            for (col, ch) in line.chars().enumerate() {
                row.push(match ch {
                    '.' | ' ' | '0' | 'S' | 'G' => true,
                    '#' | '1' | 'X' | '@' => false,
                    other => {
                        return Err(Error::InvalidGrid(format!(
                            "line {}, column {}: unknown cell character {other:?} (use '.' free, '#' blocked)",
                            line_no + 1,
                            col + 1
                        )));
                    }
                });
            }
            rows.push(row);
        }
        while rows.last().is_some_and(Vec::is_empty) {
            rows.pop();
        }
        let height = rows.len();
        let width = rows.first().map_or(0, Vec::len);
        if height == 0 || width == 0 {
            return Err(Error::InvalidGrid("empty grid".into()));
        }
        for (y, row) in rows.iter().enumerate() {
            if row.len() != width {
                return Err(Error::InvalidGrid(format!("row {} has {} cells, expected {width}", y + 1, row.len())));
            }
        }
        OccupancyGrid::new(width, height, rows.concat())
    }

    /// Reads a grid file: a PGM image (`P2`/`P5` magic) or the text format.
    pub fn read(path: &Path) -> Result<Self> {
        let bytes = std::fs::read(path).map_err(|e| Error::File { path: path.to_path_buf(), message: e.to_string() })?;
        let parsed = if bytes.starts_with(b"P2") || bytes.starts_with(b"P5") {
            OccupancyGrid::parse_pgm(&bytes)
        } else {
            match std::str::from_utf8(&bytes) {
                Ok(text) => OccupancyGrid::parse(text),
                Err(e) => Err(Error::InvalidGrid(format!("not UTF-8 text and not a PGM image: {e}"))),
            }
        };
        parsed.map_err(|e| Error::File { path: path.to_path_buf(), message: e.to_string() })
    }

    /// Parses a PGM greymap (`P2` ASCII or `P5` binary, 8- or 16-bit): pixels brighter than half
    /// of the maximum value are free.
    pub fn parse_pgm(bytes: &[u8]) -> Result<Self> {
        let mut pos = 2;
        let mut header = [0usize; 3];
        for value in &mut header {
            // Skip whitespace and `#` comments, then read one decimal number.
            loop {
                match bytes.get(pos) {
                    Some(b) if b.is_ascii_whitespace() => pos += 1,
                    Some(b'#') => {
                        while bytes.get(pos).is_some_and(|b| *b != b'\n') {
                            pos += 1;
                        }
                    }
                    _ => break,
                }
            }
            let start = pos;
            while bytes.get(pos).is_some_and(u8::is_ascii_digit) {
                pos += 1;
            }
            *value = std::str::from_utf8(&bytes[start..pos])
                .ok()
                .and_then(|s| s.parse().ok())
                .ok_or_else(|| Error::InvalidGrid(format!("bad PGM header at byte {start}")))?;
        }
        let [width, height, max] = header;
        if max == 0 || max > 65535 {
            return Err(Error::InvalidGrid(format!("PGM maximum value {max} outside 1..=65535")));
        }
        let n = cell_count(width, height)?;
        let pixels: Vec<usize> = if bytes.starts_with(b"P5") {
            let data = &bytes[(pos + 1).min(bytes.len())..];
            let per = if max < 256 { 1 } else { 2 };
            if data.len() < n * per {
                return Err(Error::InvalidGrid(format!("PGM has {} data bytes, expected {}", data.len(), n * per)));
            }
            (0..n).map(|i| if per == 1 { usize::from(data[i]) } else { usize::from(data[2 * i]) << 8 | usize::from(data[2 * i + 1]) }).collect()
        } else {
            let text = std::str::from_utf8(&bytes[pos..]).map_err(|e| Error::InvalidGrid(format!("PGM P2 data is not text: {e}")))?;
            let values: std::result::Result<Vec<usize>, _> = text.split_ascii_whitespace().take(n).map(str::parse).collect();
            let values = values.map_err(|e| Error::InvalidGrid(format!("bad PGM pixel: {e}")))?;
            if values.len() < n {
                return Err(Error::InvalidGrid(format!("PGM has {} pixels, expected {n}", values.len())));
            }
            values
        };
        OccupancyGrid::new(width, height, pixels.iter().map(|&v| 2 * v > max).collect())
    }

    /// The grid in the text format (`.` free, `#` blocked), one line per row.
    #[must_use]
    pub fn to_text(&self) -> String {
        let mut s = String::with_capacity((self.width + 1) * self.height);
        for y in 0..self.height {
            for x in 0..self.width {
                s.push(if self.is_free(x, y) { '.' } else { '#' });
            }
            s.push('\n');
        }
        s
    }

    /// Number of columns.
    #[must_use]
    pub fn width(&self) -> usize {
        self.width
    }

    /// Number of rows.
    #[must_use]
    pub fn height(&self) -> usize {
        self.height
    }

    /// Whether cell `(x, y)` is free; cells outside the grid are blocked.
    #[must_use]
    pub fn is_free(&self, x: usize, y: usize) -> bool {
        x < self.width && y < self.height && self.free[y * self.width + x]
    }

    /// Whether the cell with index `cell` is free.
    #[must_use]
    pub fn is_free_index(&self, cell: usize) -> bool {
        self.free.get(cell).copied().unwrap_or(false)
    }

    /// The row-major free mask.
    #[must_use]
    pub fn free_mask(&self) -> &[bool] {
        &self.free
    }

    /// Number of free cells.
    #[must_use]
    pub fn n_free(&self) -> usize {
        self.free.iter().filter(|f| **f).count()
    }

    /// Blocks or frees cell `(x, y)`.
    pub fn set(&mut self, x: usize, y: usize, free: bool) -> Result<()> {
        if x >= self.width || y >= self.height {
            return Err(Error::InvalidCell { x, y, reason: format!("outside the {} x {} grid", self.width, self.height) });
        }
        self.free[y * self.width + x] = free;
        Ok(())
    }

    /// Blocks the axis-aligned rectangle `[x0, x1) x [y0, y1)` (clipped to the grid).
    pub fn block_rect(&mut self, x0: usize, y0: usize, x1: usize, y1: usize) {
        for y in y0..y1.min(self.height) {
            for x in x0..x1.min(self.width) {
                self.free[y * self.width + x] = false;
            }
        }
    }

    /// The same grid with only the cells of `part` free (the induced sub-complex `K[P]` of
    /// Algorithm 8.5).
    pub fn restricted_to(&self, part: &[bool]) -> Result<Self> {
        if part.len() != self.free.len() {
            return Err(Error::InvalidGrid(format!("part mask has {} cells, grid {}", part.len(), self.free.len())));
        }
        let free = self.free.iter().zip(part).map(|(a, b)| *a && *b).collect();
        OccupancyGrid::new(self.width, self.height, free)
    }

    /// Index of cell `(x, y)`.
    #[must_use]
    pub fn index(&self, x: usize, y: usize) -> usize {
        y * self.width + x
    }

    /// Coordinates of the cell with index `cell`.
    #[must_use]
    pub fn coords(&self, cell: usize) -> (usize, usize) {
        (cell % self.width, cell / self.width)
    }

    /// Checks that `(x, y)` is a free cell and returns its index.
    pub fn free_cell(&self, x: usize, y: usize) -> Result<usize> {
        if x >= self.width || y >= self.height {
            return Err(Error::InvalidCell { x, y, reason: format!("outside the {} x {} grid", self.width, self.height) });
        }
        if !self.is_free(x, y) {
            return Err(Error::InvalidCell { x, y, reason: "blocked".into() });
        }
        Ok(self.index(x, y))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parse_round_trips_and_rejects_bad_input() {
        let g = OccupancyGrid::parse("; ring\n...\n.#.\n...\n\n").unwrap();
        assert_eq!((g.width(), g.height(), g.n_free()), (3, 3, 8));
        assert!(!g.is_free(1, 1));
        assert_eq!(OccupancyGrid::parse(&g.to_text()).unwrap(), g);
        let err = OccupancyGrid::parse("..\n.?\n").unwrap_err().to_string();
        assert!(err.contains("line 2, column 2"), "{err}");
        let err = OccupancyGrid::parse("...\n..\n").unwrap_err().to_string();
        assert!(err.contains("row 2 has 2 cells"), "{err}");
        assert!(OccupancyGrid::parse("\n\n").is_err());
    }

    #[test]
    fn pgm_images_parse() {
        let ascii = b"P2\n# a ring\n3 3\n255\n255 255 255\n255 0 255\n255 255 255\n";
        let g = OccupancyGrid::parse_pgm(ascii).unwrap();
        assert_eq!(g, OccupancyGrid::parse("...\n.#.\n...\n").unwrap());
        let mut binary = b"P5 3 1 255\n".to_vec();
        binary.extend_from_slice(&[0, 200, 100]);
        let g = OccupancyGrid::parse_pgm(&binary).unwrap();
        assert_eq!(g.free_mask(), &[false, true, false]);
        assert!(OccupancyGrid::parse_pgm(b"P5 3 1 255\n\x00").is_err());
        assert!(OccupancyGrid::parse_pgm(b"P2 x").is_err());
    }

    /// A 33-byte PGM whose header claims 2^32 x 2^32 pixels: the product wraps to 0 in unchecked
    /// 64-bit arithmetic, and the grid would then fail later with an abort.
    #[test]
    fn a_pgm_header_beyond_the_cell_limit_is_an_error_naming_both() {
        let crafted = b"P2 4294967296 4294967296 255
0 0
";
        assert_eq!(crafted.len(), 33);
        let err = OccupancyGrid::parse_pgm(crafted).unwrap_err().to_string();
        assert_eq!(err, format!("invalid grid: a 4294967296 x 4294967296 grid has more cells than the limit {MAX_GRID_CELLS}"));
        // Just above the limit, with a product that does not wrap, is refused before allocating.
        let big = format!("P5 {} 2 255\n", MAX_GRID_CELLS / 2 + 1);
        assert!(OccupancyGrid::parse_pgm(big.as_bytes()).unwrap_err().to_string().contains("more cells than the limit"));
        assert!(OccupancyGrid::open(1 << 20, 1 << 20).is_err());
        assert!(OccupancyGrid::open(0, 3).unwrap_err().to_string().contains("at least 1 x 1"));
        assert!(OccupancyGrid::from_oracle(usize::MAX, 2, (0.0, 0.0), 1.0, 1, |_, _| true).is_err());
        // At the limit's scale a small grid still reads.
        assert_eq!(OccupancyGrid::open(8, 8).unwrap().n_free(), 64);
    }

    #[test]
    fn oracle_sampling_finds_a_disk_obstacle() {
        // Free space = plane minus the disk of radius 1.5 around (5, 5).
        let g = OccupancyGrid::from_oracle(10, 10, (0.0, 0.0), 1.0, 3, |x, y| {
            (x - 5.0).powi(2) + (y - 5.0).powi(2) > 1.5f64.powi(2)
        })
        .unwrap();
        assert!(!g.is_free(4, 4) || !g.is_free(5, 5));
        assert!(g.is_free(0, 0));
        assert!(OccupancyGrid::from_oracle(2, 2, (0.0, 0.0), -1.0, 1, |_, _| true).is_err());
    }
}
