//! The uncertainty-aware controlled-sensing policy of thesis §5.3.2 (eqs. 5.3-5.4, Algorithm 8.7).
//!
//! The agent keeps a position estimate p̂ with uncertainty radius sigma_p and a current estimate Ŵ
//! with uncertainty radius sigma_w. Each movement action is valued by eq. 5.3: the mean of
//! r + gamma V(a_M) over the disc of start positions |x'| <= sigma_p and the disc of currents
//! |w'| <= sigma_w (eq. 5.4 when either radius is 0), with V the W = 0 value function.
//!
//! Choices where the thesis leaves one (each documented in docs/nav.md):
//! - **Uncertainty growth.** Over one action the current uncertainty grows by the growth rate g
//!   (Alg. 8.7 line 22), so an action is valued with sigma_w + g, and afterwards sigma_w += g and
//!   sigma_p += sigma_w (line 23: "relative to the water current uncertainty"). sigma_w is capped
//!   at 2 w_max: two currents bounded by w_max differ by at most that.
//! - **Bounded estimates.** Current samples Ŵ + w' are clipped radially to |.| <= w_max (§5.4), so
//!   at w_max = 0 the growth rate changes nothing (§5.5).
//! - **Growth 0.** The agent "assumes there does not exist any water current" (§5.5): Ŵ = 0 and
//!   sigma = 0 throughout, so the policy is exactly the W = 0 DP policy at the dead-reckoned position.
//! - **Zero throttle in still water.** Where an action does not move the submarine (M + w = 0),
//!   each sample values it by the best move really reachable from the sample's start
//!   ([`Scenario::action_value`]), not by gamma V read at the same point, which could stall the
//!   agent beside a narrow passage (docs/nav.md). The plain DP policy uses the same rule.
//! - **Still-water end points.** In still water (w = 0: every decision at growth 0 or w_max = 0)
//!   a move's end point e is credited with min(V(e), best real move from e) rather than V(e)
//!   ([`crate::StillLookahead::Capped`], [`Scenario::action_values`]), so the lookahead cannot
//!   hop between two points that each see the other's inflated V (docs/nav.md). The plain DP policy
//!   uses the same rule.
//! - **Measurement test.** Alg. 8.7 compares the "minimal value" V_min with the measurement costs;
//!   we read V_min as the expected loss from uncertainty, Q(p̂, 0, Ŵ, 0, a*) - max_a Q(p̂, sigma_p,
//!   Ŵ, sigma_w, a) + sigma_p + sigma_w (what a perfect measurement could recover this step, plus
//!   the authors' published code's penalty of one unit of value per unit of uncertainty radius for
//!   the later steps a one-step lookahead cannot see; zero when sigma = 0). Then, as in
//!   Alg. 8.7: loss > GPS + profiler cost: both; loss > GPS cost or p̂ in the target: GPS; loss >
//!   profiler cost: profiler; after one measurement the values are re-determined (cases 3 and 4 of
//!   figure 5.3) and the other measurement is taken if the new loss exceeds its cost.
//! - **GPS current estimate.** A fix after k moves gives the mean current over them,
//!   Ŵ = (drift assumed + position error) / k, whose uncertainty for the current position we take
//!   as g k / 2 (the path midpoint is k/2 moves back); it replaces Ŵ only when that is smaller than
//!   sigma_w (a recent profile is better).
//!
//! Quadrature: each disc uses an equal-area polar rule ([`DiscRule`]); the default, one ring of 6
//! points at radius sigma / sqrt(2), is exact for polynomials of degree 3 and gives 36 samples per
//! action when both radii are non-zero, 6 when one is. Its accuracy against a 16 x 64 rule is
//! measured by [`quadrature_error`] (docs/nav.md).

use crate::scenario::Scenario;
use crate::value::Interpolation;

/// An equal-area polar quadrature rule on the unit disc: `rings` rings at radii
/// sqrt((j + 1/2) / rings), `spokes` points on each (alternate rings rotated by half a spoke),
/// all of equal weight.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct DiscRule {
    /// Number of rings.
    pub rings: usize,
    /// Points per ring.
    pub spokes: usize,
}

impl DiscRule {
    /// The default rule: one ring of 6 points at radius 1/sqrt(2) (degree 3).
    #[must_use]
    pub fn standard() -> Self {
        DiscRule { rings: 1, spokes: 6 }
    }

    /// The nodes on the unit disc.
    #[must_use]
    pub fn nodes(&self) -> Vec<[f64; 2]> {
        let mut out = Vec::with_capacity(self.rings * self.spokes);
        for j in 0..self.rings {
            let r = ((j as f64 + 0.5) / self.rings as f64).sqrt();
            for k in 0..self.spokes {
                let phi = 2.0 * std::f64::consts::PI * (k as f64 + 0.5 * (j % 2) as f64) / self.spokes as f64;
                out.push([r * phi.cos(), r * phi.sin()]);
            }
        }
        out
    }
}

/// The policy's parameters.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct NavigatorConfig {
    /// Uncertainty growth rate g: current uncertainty added per movement action (thesis §5.3.2).
    pub growth: f64,
    /// Maximum current the agent assumes, bounding its current estimates (thesis §5.4).
    pub w_max: f64,
    /// Quadrature over each uncertainty disc.
    pub rule: DiscRule,
    /// How V is read between grid points.
    pub interpolation: Interpolation,
}

/// The agent's belief: estimates and uncertainty radii (thesis §5.3.2).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Belief {
    /// Position estimate (x̂, ŷ), unwrapped.
    pub position: [f64; 2],
    /// Positional uncertainty sigma_p.
    pub sigma_p: f64,
    /// Current estimate Ŵ.
    pub current: [f64; 2],
    /// Current uncertainty sigma_w.
    pub sigma_w: f64,
    /// Movement actions since the last GPS fix (or the start).
    pub moves_since_fix: u32,
    /// Sum of the current estimates used in dead reckoning since the last fix.
    pub assumed_drift: [f64; 2],
}

/// What the policy does next.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Decision {
    /// Take movement action `a`.
    Move(usize),
    /// Take a GPS fix; `then_profile` when Alg. 8.7 line 6 asks for both measurements.
    Gps {
        /// Take the profiler straight after.
        then_profile: bool,
    },
    /// Take a current profile.
    Profiler,
}

/// Measurements already taken before the current movement action.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Taken {
    /// A GPS fix was taken.
    pub gps: bool,
    /// A profile was taken.
    pub profiler: bool,
    /// Alg. 8.7 line 6 asked for both: profile next without re-testing.
    pub profile_pending: bool,
}

/// The controlled-sensing policy of Algorithm 8.7 on one scenario.
pub struct Navigator<'a> {
    scenario: &'a Scenario,
    config: NavigatorConfig,
    nodes: Vec<[f64; 2]>,
    /// max V over the grid, bounding each quadrature sample for pruning.
    v_max: f64,
}

impl<'a> Navigator<'a> {
    /// The policy on `scenario`.
    #[must_use]
    pub fn new(scenario: &'a Scenario, config: NavigatorConfig) -> Self {
        let v_max = scenario.value().values().iter().copied().fold(f64::NEG_INFINITY, f64::max);
        Navigator { scenario, config, nodes: config.rule.nodes(), v_max }
    }

    /// The parameters.
    #[must_use]
    pub fn config(&self) -> &NavigatorConfig {
        &self.config
    }

    /// Alg. 8.7 lines 1-3: the true start and, unless g = 0, the true local current, both with
    /// zero uncertainty (case 1 of figure 5.3).
    #[must_use]
    pub fn initial_belief(&self, start: [f64; 2], current_at_start: [f64; 2]) -> Belief {
        let current = if self.config.growth > 0.0 { self.clip(current_at_start) } else { [0.0, 0.0] };
        Belief { position: start, sigma_p: 0.0, current, sigma_w: 0.0, moves_since_fix: 0, assumed_drift: [0.0, 0.0] }
    }

    /// The quadrature samples of a belief: start offsets and currents (eq. 5.3's two discs, a
    /// single point for a zero radius, eq. 5.4).
    fn samples(&self, b: &Belief) -> (Vec<[f64; 2]>, Vec<[f64; 2]>) {
        let sigma_w = if self.config.growth > 0.0 { self.cap(b.sigma_w + self.config.growth) } else { 0.0 };
        let point = [[0.0, 0.0]];
        let p_nodes: &[[f64; 2]] = if b.sigma_p > 0.0 { &self.nodes } else { &point };
        let w_nodes: &[[f64; 2]] = if sigma_w > 0.0 { &self.nodes } else { &point };
        let starts = p_nodes.iter().map(|n| [b.position[0] + b.sigma_p * n[0], b.position[1] + b.sigma_p * n[1]]).collect();
        let currents = w_nodes
            .iter()
            .map(|n| self.clip([b.current[0] + sigma_w * n[0], b.current[1] + sigma_w * n[1]]))
            .collect();
        (starts, currents)
    }

    /// Q of action `a` over the samples, or `None` as soon as it is certain to fall below
    /// `prune_below` (each remaining sample bounded by `upper`). The summation order is fixed, so
    /// an unpruned value is bit-identical to the full evaluation.
    fn evaluate(&self, starts: &[[f64; 2]], currents: &[[f64; 2]], a: usize, prune_below: f64, upper: f64) -> Option<f64> {
        let k = starts.len() * currents.len();
        let inv = 1.0 / k as f64;
        let mut sum = 0.0;
        let mut left = k;
        for p in starts {
            for w in currents {
                sum += self.scenario.action_value(*p, *w, a, self.config.interpolation);
                left -= 1;
                if left > 0 && (sum + left as f64 * upper) * inv < prune_below - 1e-9 {
                    return None;
                }
            }
        }
        Some(if k == 1 { sum } else { sum * inv })
    }

    /// Eq. 5.3 (eq. 5.4 when a radius is 0) for every movement action, into `q`.
    pub fn q_values(&self, b: &Belief, q: &mut [f64]) {
        let (starts, currents) = self.samples(b);
        let cfg = self.scenario.config();
        let mut still = None;
        for (a, qa) in q.iter_mut().enumerate() {
            // The zero-speed actions of every heading are one and the same.
            if cfg.speed(a) == 0.0
                && let Some(v) = still
            {
                *qa = v;
                continue;
            }
            *qa = self.evaluate(&starts, &currents, a, f64::NEG_INFINITY, 0.0).unwrap_or(f64::NEG_INFINITY);
            if cfg.speed(a) == 0.0 {
                still = Some(*qa);
            }
        }
    }

    /// The movement action maximising eq. 5.3 (first maximiser on ties) and its value: the same
    /// as the argmax of [`Navigator::q_values`], with actions tried best point estimate first and
    /// pruned once they cannot win.
    #[must_use]
    pub fn best_move(&self, b: &Belief) -> (usize, f64) {
        let point = self.point_values(b);
        self.best_move_ordered(b, &point)
    }

    fn best_move_ordered(&self, b: &Belief, point: &[f64]) -> (usize, f64) {
        let cfg = self.scenario.config();
        let (starts, currents) = self.samples(b);
        if starts.len() * currents.len() == 1 {
            return argmax(point);
        }
        let mut order: Vec<usize> = (0..point.len()).collect();
        order.sort_by(|&x, &y| point[y].total_cmp(&point[x]).then(x.cmp(&y)));
        let v_max = self.v_max;
        let first_still = (0..point.len()).find(|&a| cfg.speed(a) == 0.0);
        let mut best = (usize::MAX, f64::NEG_INFINITY);
        for a in order {
            if cfg.speed(a) == 0.0 && Some(a) != first_still {
                continue;
            }
            let upper = cfg.fuel_reward(a) + cfg.target_reward.max(cfg.discount * v_max).max(cfg.crash_reward);
            if let Some(q) = self.evaluate(&starts, &currents, a, best.1, upper)
                && (q > best.1 || (q == best.1 && a < best.0))
            {
                best = (a, q);
            }
        }
        best
    }

    /// Eq. 5.4's last line at the estimates for every action.
    fn point_values(&self, b: &Belief) -> Vec<f64> {
        let mut q = vec![0.0; self.scenario.config().n_moves()];
        self.scenario.action_values(b.position, b.current, self.config.interpolation, &mut q);
        q
    }

    /// Expected loss from uncertainty, with the best action: the value of the best action if the
    /// estimates were exact minus the best value under uncertainty (eq. 5.3), plus the
    /// uncertainty radii sigma_p + sigma_w themselves (the authors' code subtracts them from its
    /// value estimate: a one-step lookahead cannot see that being lost also spoils later moves).
    /// Zero when both radii are 0.
    #[must_use]
    pub fn uncertainty_loss(&self, b: &Belief) -> (usize, f64) {
        let point = self.point_values(b);
        let (a, q_unc) = self.best_move_ordered(b, &point);
        (a, argmax(&point).1 - q_unc + b.sigma_p + b.sigma_w)
    }

    /// Alg. 8.7 lines 5-21 with the thesis's precedence (§5.3.2): what to do next, given the
    /// measurements already taken before this movement action.
    #[must_use]
    pub fn decide(&self, b: &Belief, taken: &Taken) -> Decision {
        if taken.profile_pending && !taken.profiler {
            return Decision::Profiler;
        }
        let cfg = self.scenario.config();
        let (a, loss) = self.uncertainty_loss(b);
        let in_target = self.scenario.in_target(b.position);
        match (taken.gps, taken.profiler) {
            (false, false) => {
                if loss > cfg.gps_cost + cfg.profiler_cost {
                    Decision::Gps { then_profile: true }
                } else if loss > cfg.gps_cost || in_target {
                    Decision::Gps { then_profile: false }
                } else if loss > cfg.profiler_cost {
                    Decision::Profiler
                } else {
                    Decision::Move(a)
                }
            }
            (true, false) if loss > cfg.profiler_cost => Decision::Profiler,
            (false, true) if loss > cfg.gps_cost || in_target => Decision::Gps { then_profile: false },
            _ => Decision::Move(a),
        }
    }

    /// GPS fix at the true position `p` (case 3 of figure 5.3): sigma_p = 0 and, after k >= 1
    /// moves, the mean current over them with uncertainty g k / 2 when that beats sigma_w.
    pub fn observe_gps(&self, b: &mut Belief, p: [f64; 2]) {
        let size = self.scenario.chart().size();
        let k = b.moves_since_fix;
        if k > 0 && self.config.growth > 0.0 {
            let err = [
                crate::chart::torus_delta(b.position[0], p[0], size),
                crate::chart::torus_delta(b.position[1], p[1], size),
            ];
            let sigma = 0.5 * self.config.growth * f64::from(k);
            if sigma < b.sigma_w {
                let kf = f64::from(k);
                b.current = self.clip([(b.assumed_drift[0] + err[0]) / kf, (b.assumed_drift[1] + err[1]) / kf]);
                b.sigma_w = sigma;
            }
        }
        b.position = p;
        b.sigma_p = 0.0;
        b.moves_since_fix = 0;
        b.assumed_drift = [0.0, 0.0];
    }

    /// Current profile `w` at the true position (case 4 of figure 5.3): Ŵ = w, sigma_w = 0.
    pub fn observe_profile(&self, b: &mut Belief, w: [f64; 2]) {
        if self.config.growth > 0.0 {
            b.current = self.clip(w);
            b.sigma_w = 0.0;
        }
    }

    /// Alg. 8.7 lines 22-24 after movement action `a`.
    pub fn advance(&self, b: &mut Belief, a: usize) {
        let m = self.scenario.config().movement(a);
        let g = self.config.growth;
        if g > 0.0 {
            b.sigma_w = self.cap(b.sigma_w + g);
            b.sigma_p += b.sigma_w;
        }
        b.position = [b.position[0] + m[0] + b.current[0], b.position[1] + m[1] + b.current[1]];
        b.assumed_drift = [b.assumed_drift[0] + b.current[0], b.assumed_drift[1] + b.current[1]];
        b.moves_since_fix += 1;
    }

    /// Current uncertainty is at most 2 w_max: both the estimate and the truth are bounded by w_max.
    fn cap(&self, sigma_w: f64) -> f64 {
        sigma_w.min(2.0 * self.config.w_max)
    }

    fn clip(&self, w: [f64; 2]) -> [f64; 2] {
        let n = w[0].hypot(w[1]);
        let max = self.config.w_max;
        if n > max {
            if n > 0.0 { [w[0] * max / n, w[1] * max / n] } else { [0.0, 0.0] }
        } else {
            w
        }
    }
}

/// Index and value of the first maximum.
fn argmax(q: &[f64]) -> (usize, f64) {
    let mut best = (0, f64::NEG_INFINITY);
    for (i, &v) in q.iter().enumerate() {
        if v > best.1 {
            best = (i, v);
        }
    }
    best
}

/// Mean and largest |Q_rule - Q_fine| over all actions and the given beliefs: the accuracy of
/// the quadrature `rule` against the much finer `fine` rule.
#[must_use]
pub fn quadrature_error(scenario: &Scenario, config: NavigatorConfig, fine: DiscRule, beliefs: &[Belief]) -> (f64, f64) {
    let coarse = Navigator::new(scenario, config);
    let reference = Navigator::new(scenario, NavigatorConfig { rule: fine, ..config });
    let n = scenario.config().n_moves();
    let (mut q1, mut q2) = (vec![0.0; n], vec![0.0; n]);
    let (mut sum, mut max, mut count) = (0.0, 0.0f64, 0usize);
    for b in beliefs {
        coarse.q_values(b, &mut q1);
        reference.q_values(b, &mut q2);
        for (x, y) in q1.iter().zip(&q2) {
            sum += (x - y).abs();
            max = max.max((x - y).abs());
            count += 1;
        }
    }
    (sum / count.max(1) as f64, max)
}
