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
/// | `crash_check` | whole cell (Alg. 8.6: cell centre) | whole cell | where the W = 0 value function's crash check starts from ([`CrashCheck`]) |
/// | `still_lookahead` | capped (eq. 5.2: one step) | capped | how a still-water decision values an end point ([`StillLookahead`]) |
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
    /// Which points of a grid cell the W = 0 value function's crash check starts from
    /// ([`CrashCheck`]; default [`CrashCheck::WholeCell`]). A configuration stored without this
    /// field (written before it existed) reads as [`CrashCheck::CellCentre`], the rule it ran with.
    #[serde(default = "CrashCheck::cell_centre")]
    pub crash_check: CrashCheck,
    /// How a decision in still water (a point belief with assumed current 0: growth 0, or
    /// w_max = 0) values the end point of a move ([`StillLookahead`]; default
    /// [`StillLookahead::Capped`]). A configuration stored without this field reads as
    /// [`StillLookahead::OneStep`], the rule it ran with.
    #[serde(default = "StillLookahead::one_step")]
    pub still_lookahead: StillLookahead,
}

/// How a still-water decision (eq. 5.2 at a point belief with assumed current 0) values the end
/// point e = p + M of a move that neither crashes nor ends in the target.
///
/// V read at e (bilinearly, between grid points) can exceed everything that is reachable from e:
/// the grid DP's cells are valued by the moves of their centres, and beside a coast a move that
/// lands a little off the centre's end point can fall into much worse cells. The one-step
/// lookahead then hops between two points that each see the other's inflated V, until the move
/// limit (seeds 1 and 2 of `SweepConfig::thesis`, docs/nav.md).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum StillLookahead {
    /// r_f + gamma V(e), eq. 5.2 as printed (with the zero-throttle rule of
    /// [`crate::Scenario::action_value`]).
    OneStep,
    /// r_f + gamma min(V(e), max(0, Q*(e))), with Q*(e) the largest one-step value of the moves
    /// from e, each with its crash check along the real path: V at e is never credited above what
    /// the same lookahead can realise from e (0: staying there). This is one Bellman backup of
    /// the interpolated V at e, the rule the zero-throttle action already follows at e = p. At a
    /// point where V(e) is reachable it changes nothing; it only lowers inflated end points.
    ///
    /// Deviation: eq. 5.2 reads V(e) directly.
    Capped,
}

impl StillLookahead {
    /// [`StillLookahead::OneStep`], the rule of configurations stored before the field existed.
    #[must_use]
    pub fn one_step() -> Self {
        StillLookahead::OneStep
    }
}

/// Where the crash check of the W = 0 value function's successors (Algorithm 8.6) starts.
///
/// The policy acts from continuous points and checks its own moves from there; the grid DP values
/// each cell by the moves of one representative point. With [`CrashCheck::CellCentre`] a cell can be
/// valued by a move that is blocked from most of the cell (a path past a coast that only the
/// centre clears), and the policy, reading that value beside the centre, can be drawn to points
/// from which the move does not exist and cycle between them (high chart 144 start 9 of
/// `SweepConfig::thesis(0)`, docs/nav.md).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum CrashCheck {
    /// From the cell centre only: the grid point of Algorithm 8.6 as written.
    CellCentre,
    /// From every point of the cell: a move is feasible for the cell only if the square the cell
    /// sweeps along the move misses every hazard cell, so a cell's value is built from moves that
    /// exist from anywhere in it. The successor is still the cell of the centre's end point.
    ///
    /// Deviation: Algorithm 8.6 checks its grid points only; this is a conservative crash check
    /// (a move feasible from the centre can be infeasible for the cell). It changes no cell of a
    /// chart without islands.
    WholeCell,
}

impl CrashCheck {
    /// [`CrashCheck::CellCentre`], the rule of configurations stored before the field existed.
    #[must_use]
    pub fn cell_centre() -> Self {
        CrashCheck::CellCentre
    }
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
            crash_check: CrashCheck::WholeCell,
            still_lookahead: StillLookahead::Capped,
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

#[cfg(test)]
mod tests {
    use super::*;

    /// A configuration stored before `crash_check` and `still_lookahead` existed reads back with
    /// the rules it ran with, so a sweep directory of the old rules is not resumed under the new.
    #[test]
    fn configurations_without_the_issue_4_rules_read_as_the_old_rules() {
        let config = NavConfig::thesis();
        let mut json = serde_json::to_value(&config).unwrap();
        let fields = json.as_object_mut().unwrap();
        assert!(fields.remove("crash_check").is_some() && fields.remove("still_lookahead").is_some());
        let old: NavConfig = serde_json::from_value(json).unwrap();
        assert_eq!((old.crash_check, old.still_lookahead), (CrashCheck::CellCentre, StillLookahead::OneStep));
        assert_ne!(old, config);
        let round: NavConfig = serde_json::from_str(&serde_json::to_string(&config).unwrap()).unwrap();
        assert_eq!(round, config);
    }
}
