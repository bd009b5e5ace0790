//! The true motion of the submarine (eq. 5.1) and one episode of the controlled-sensing policy.

use crate::chart::wrap;
use crate::policy::{Belief, Decision, Navigator, Taken};
use crate::scenario::Scenario;

/// The sea as it really is: a scenario with the true water current for `w_max`.
#[derive(Clone, Copy)]
pub struct Sea<'a> {
    scenario: &'a Scenario,
    w_max: f64,
}

/// The result of one movement action.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Motion {
    /// Where the action ended: d(t') of eq. 5.1 (the crash point when it crashed), unwrapped.
    pub end: [f64; 2],
    /// Whether the submarine hit land part-way (t' < 1).
    pub crashed: bool,
}

impl<'a> Sea<'a> {
    /// The sea of `scenario` with maximum current `w_max`.
    #[must_use]
    pub fn new(scenario: &'a Scenario, w_max: f64) -> Self {
        Sea { scenario, w_max }
    }

    /// The scenario.
    #[must_use]
    pub fn scenario(&self) -> &'a Scenario {
        self.scenario
    }

    /// Maximum current.
    #[must_use]
    pub fn w_max(&self) -> f64 {
        self.w_max
    }

    /// The true current W(p), eqs. 8.3-8.5.
    #[must_use]
    pub fn current(&self, p: [f64; 2], scratch: &mut Vec<[f64; 2]>) -> [f64; 2] {
        self.scenario.chart().current(p[0], p[1], self.w_max, scratch)
    }

    /// Movement action `a` from `p`: d' = M + W(d) over one time unit by `substeps` Euler steps,
    /// each end checked against the exact land function, so a crash part-way is caught (eq. 5.1).
    #[must_use]
    pub fn advance(&self, p: [f64; 2], a: usize, scratch: &mut Vec<[f64; 2]>) -> Motion {
        let cfg = self.scenario.config();
        let chart = self.scenario.chart();
        let m = cfg.movement(a);
        let n = cfg.substeps;
        let dt = 1.0 / n as f64;
        let mut x = p;
        for _ in 0..n {
            let w = if self.w_max > 0.0 { self.current(x, scratch) } else { [0.0, 0.0] };
            x = [x[0] + (m[0] + w[0]) * dt, x[1] + (m[1] + w[1]) * dt];
            if chart.is_land(x[0], x[1]) {
                return Motion { end: x, crashed: true };
            }
        }
        Motion { end: x, crashed: false }
    }
}

/// How an episode ended (thesis §5.5).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum NavOutcome {
    /// Reached the target within the move budget.
    Success,
    /// Hit an island.
    Crash,
    /// Neither within `max_moves` moves.
    Timeout,
}

impl NavOutcome {
    /// "success", "crash" or "timeout" (the `info["outcome"]` label).
    #[must_use]
    pub fn label(self) -> &'static str {
        match self {
            NavOutcome::Success => "success",
            NavOutcome::Crash => "crash",
            NavOutcome::Timeout => "timeout",
        }
    }
}

/// One movement step of an episode, for trajectory plots (figure 5.5).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Waypoint {
    /// True position when the action was chosen (after any measurements), unwrapped.
    pub position: [f64; 2],
    /// The agent's estimate when the action was chosen.
    pub estimate: [f64; 2],
    /// Positional uncertainty when the action was chosen.
    pub sigma_p: f64,
    /// A GPS fix was taken before this action.
    pub gps: bool,
    /// A profile was taken before this action.
    pub profiler: bool,
    /// The movement action.
    pub action: usize,
}

/// One episode of the policy.
#[derive(Debug, Clone, PartialEq)]
pub struct Voyage {
    /// How it ended.
    pub outcome: NavOutcome,
    /// Movement actions taken.
    pub moves: usize,
    /// GPS fixes taken.
    pub gps_fixes: usize,
    /// Profiles taken.
    pub profiles: usize,
    /// Total measurement cost.
    pub measurement_cost: f64,
    /// Undiscounted return (positional + fuel + measurement rewards).
    pub episodic_return: f64,
    /// The steps, in order.
    pub waypoints: Vec<Waypoint>,
    /// Final true position (the crash point on a crash), unwrapped.
    pub end: [f64; 2],
    /// Final estimate, unwrapped.
    pub end_estimate: [f64; 2],
    /// Final positional uncertainty.
    pub end_sigma_p: f64,
}

/// Runs `navigator` from `start` on `sea` for at most `max_moves` movement actions
/// (Algorithm 8.7's loop).
#[must_use]
pub fn sail(sea: &Sea<'_>, navigator: &Navigator<'_>, start: [f64; 2]) -> Voyage {
    let scn = sea.scenario();
    let cfg = scn.config();
    let size = scn.chart().size();
    let mut scratch = Vec::new();
    let mut belief: Belief = navigator.initial_belief(start, sea.current(start, &mut scratch));
    let mut pos = start;
    let mut v = Voyage {
        outcome: NavOutcome::Timeout,
        moves: 0,
        gps_fixes: 0,
        profiles: 0,
        measurement_cost: 0.0,
        episodic_return: 0.0,
        waypoints: Vec::new(),
        end: start,
        end_estimate: start,
        end_sigma_p: 0.0,
    };
    while v.moves < cfg.max_moves {
        let mut taken = Taken::default();
        let a = loop {
            match navigator.decide(&belief, &taken) {
                Decision::Move(a) => break a,
                Decision::Gps { then_profile } => {
                    taken.gps = true;
                    taken.profile_pending = then_profile;
                    v.gps_fixes += 1;
                    v.measurement_cost += cfg.gps_cost;
                    navigator.observe_gps(&mut belief, [wrap(pos[0], size), wrap(pos[1], size)]);
                }
                Decision::Profiler => {
                    taken.profiler = true;
                    taken.profile_pending = false;
                    v.profiles += 1;
                    v.measurement_cost += cfg.profiler_cost;
                    navigator.observe_profile(&mut belief, sea.current(pos, &mut scratch));
                }
            }
        };
        v.waypoints.push(Waypoint {
            position: pos,
            estimate: belief.position,
            sigma_p: belief.sigma_p,
            gps: taken.gps,
            profiler: taken.profiler,
            action: a,
        });
        let motion = sea.advance(pos, a, &mut scratch);
        navigator.advance(&mut belief, a);
        v.moves += 1;
        v.episodic_return += cfg.fuel_reward(a);
        pos = motion.end;
        if motion.crashed {
            v.outcome = NavOutcome::Crash;
            v.episodic_return += cfg.crash_reward;
            break;
        }
        if scn.in_target(pos) {
            v.outcome = NavOutcome::Success;
            v.episodic_return += cfg.target_reward;
            break;
        }
    }
    v.episodic_return -= v.measurement_cost;
    v.end = pos;
    v.end_estimate = belief.position;
    v.end_sigma_p = belief.sigma_p;
    v
}
