//! The constants of the navigation problem (thesis §5.2-5.4) and the paper's preset.

use crate::chart::ChartParams;
use crate::error::{Error, Result};

/// Everything that defines the navigation MDP: chart distribution, actions, rewards, horizon and
/// the value-function discretisation.
///
/// | Name | Thesis | Paper preset | Purpose |
/// |---|---|---|---|
/// | `headings` | 16 | 16 | headings of the movement actions |
/// | `speeds` | 0, 0.2, ..., 1 | 0, 0.2, ..., 0.8 | speeds through the water (throttle = speed^2) |
/// | `target_radius` | 0.5 | 0.5 | radius of the circular target |
/// | `target_reward` | 1 | 1 | reward inside the target (terminal) |
/// | `crash_reward` | -100 | -100 | reward on a crash (terminal) |
/// | `fuel_cost` | 0.01 | 0.01 | fuel cost per unit of ‖M‖ |
/// | `gps_cost` | 0.45 | 0.45 | cost of a GPS fix |
/// | `profiler_cost` | 0.1 | 0.01 | cost of a current profile |
/// | `max_moves` | 25 | 25 | movement actions before truncation |
/// | `discount` | 0.9 | 0.9 | discount of the value function |
/// | `grid` | 152 | 152 | value-function grid points per side |
/// | `substeps` | 40 | 5 | Euler sub-steps of the true motion per action |
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct NavConfig {
    /// The distribution of charts.
    pub chart: ChartParams,
    /// Number of headings, evenly spaced from 0 (east) counter-clockwise (thesis: 16).
    pub headings: usize,
    /// Speeds through the water, ascending, first 0 (thesis: 0, 0.2, ..., 1; throttle = speed^2).
    pub speeds: Vec<f64>,
    /// Radius of the circular target (thesis: 0.5).
    pub target_radius: f64,
    /// Positional reward inside the target (thesis: +1).
    pub target_reward: f64,
    /// Positional reward on a crash (thesis: -100).
    pub crash_reward: f64,
    /// Fuel cost per unit of speed, r_f = -fuel_cost ‖M‖ (thesis: 0.01).
    pub fuel_cost: f64,
    /// Cost of a GPS fix (thesis: 0.45).
    pub gps_cost: f64,
    /// Cost of a current profile (thesis: 0.1).
    pub profiler_cost: f64,
    /// Movement actions per episode before truncation (thesis §5.5: 25).
    pub max_moves: usize,
    /// Discount gamma of the value function (authors' code: 0.9; the thesis does not state it).
    pub discount: f64,
    /// Value-function grid points per side (thesis §5.4: 152).
    pub grid: usize,
    /// Euler sub-steps integrating the true motion d' = M + W(d) over one action (eq. 5.1), each
    /// checked for a crash.
    pub substeps: usize,
}

impl NavConfig {
    /// The thesis's settings (§5.2-5.4).
    #[must_use]
    pub fn thesis() -> Self {
        NavConfig {
            chart: ChartParams::thesis(),
            headings: 16,
            speeds: (0..=5).map(|l| f64::from(l) * 0.2).collect(),
            target_radius: 0.5,
            target_reward: 1.0,
            crash_reward: -100.0,
            fuel_cost: 0.01,
            gps_cost: 0.45,
            profiler_cost: 0.1,
            max_moves: 25,
            discount: 0.9,
            grid: 152,
            substeps: 40,
        }
    }

    /// The authors' published code behind the paper version (SubWorld_DP v1.0): 80 movement
    /// actions (5 throttles, speeds 0..0.8), profiler cost 0.01, 5 Euler sub-steps per action.
    #[must_use]
    pub fn paper() -> Self {
        NavConfig {
            chart: ChartParams::paper(),
            speeds: (0..5).map(|l| f64::from(l) * 0.2).collect(),
            profiler_cost: 0.01,
            substeps: 5,
            ..NavConfig::thesis()
        }
    }

    /// A preset by name: `thesis` or `paper`.
    pub fn preset(name: &str) -> Result<Self> {
        match name {
            "thesis" => Ok(NavConfig::thesis()),
            "paper" => Ok(NavConfig::paper()),
            other => Err(Error::Config(format!("unknown preset `{other}`; known: thesis, paper"))),
        }
    }

    /// Checks every field.
    pub fn check(&self) -> Result<()> {
        self.chart.check()?;
        let bad = |m: String| Err(Error::Config(m));
        if self.headings == 0 || self.speeds.is_empty() {
            return bad(format!("need at least one heading and speed, got {} and {:?}", self.headings, self.speeds));
        }
        if self.speeds.iter().any(|s| !s.is_finite() || *s < 0.0) || self.speeds.windows(2).any(|w| w[0] > w[1]) {
            return bad(format!("speeds must be finite, non-negative and ascending, got {:?}", self.speeds));
        }
        if !(self.target_radius > 0.0 && self.target_radius < 0.5 * self.chart.size) {
            return bad(format!("target radius must be in (0, size/2), got {}", self.target_radius));
        }
        if !(self.discount > 0.0 && self.discount < 1.0) {
            return bad(format!("discount must be in (0, 1), got {}", self.discount));
        }
        if self.grid < 4 || self.grid > 4096 {
            return bad(format!("grid must be in [4, 4096], got {}", self.grid));
        }
        if self.substeps == 0 || self.max_moves == 0 {
            return bad(format!("substeps and max_moves must be positive, got {} and {}", self.substeps, self.max_moves));
        }
        for (name, v) in [
            ("target_reward", self.target_reward),
            ("crash_reward", self.crash_reward),
            ("fuel_cost", self.fuel_cost),
            ("gps_cost", self.gps_cost),
            ("profiler_cost", self.profiler_cost),
        ] {
            if !v.is_finite() {
                return bad(format!("{name} must be finite, got {v}"));
            }
        }
        Ok(())
    }

    /// Number of movement actions, headings x speeds (thesis: 96).
    #[must_use]
    pub fn n_moves(&self) -> usize {
        self.headings * self.speeds.len()
    }

    /// Movement vector M of movement action `a` = speed_index * headings + heading_index.
    #[must_use]
    pub fn movement(&self, a: usize) -> [f64; 2] {
        let speed = self.speeds[a / self.headings];
        let theta = 2.0 * std::f64::consts::PI * (a % self.headings) as f64 / self.headings as f64;
        [speed * theta.cos(), speed * theta.sin()]
    }

    /// Speed ‖M‖ of movement action `a`.
    #[must_use]
    pub fn speed(&self, a: usize) -> f64 {
        self.speeds[a / self.headings]
    }

    /// Throttle of movement action `a`: speed = sqrt(throttle), figure 5.1b.
    #[must_use]
    pub fn throttle(&self, a: usize) -> f64 {
        self.speed(a).powi(2)
    }

    /// Fuel reward r_f(a) = -0.01 ‖M‖ (thesis §5.3.1).
    #[must_use]
    pub fn fuel_reward(&self, a: usize) -> f64 {
        -self.fuel_cost * self.speed(a)
    }
}
