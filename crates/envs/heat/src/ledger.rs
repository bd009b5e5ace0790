//! The thermodynamic ledger: every step's ΔW and ΔQ, the running totals and eq. (4.2)'s η_K.

use crate::physics::StepRecord;

/// A record of W and Q per step of one trajectory, with running sums (thesis eqs. 4.1-4.2).
///
/// Sums are accumulated in step order, so they do not depend on how the ledger is read.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ThermoLedger {
    steps: Vec<StepRecord>,
    work: f64,
    heat_in: f64,
    best: Option<(f64, usize)>,
}

impl ThermoLedger {
    /// An empty ledger.
    #[must_use]
    pub fn new() -> Self {
        ThermoLedger::default()
    }

    /// An empty ledger with room for `n` steps.
    #[must_use]
    pub fn with_capacity(n: usize) -> Self {
        ThermoLedger {
            steps: Vec::with_capacity(n),
            ..ThermoLedger::default()
        }
    }

    /// Forgets every step, keeping the allocation.
    pub fn clear(&mut self) {
        self.steps.clear();
        self.work = 0.0;
        self.heat_in = 0.0;
        self.best = None;
    }

    /// Appends one step and updates the totals and the best η_K.
    pub fn push(&mut self, record: StepRecord) {
        self.work += record.work;
        self.heat_in += record.heat_in;
        self.steps.push(record);
        if self.heat_in > 0.0 {
            let eta = self.work / self.heat_in;
            if self.best.is_none_or(|(best, _)| eta > best) {
                self.best = Some((eta, self.steps.len()));
            }
        }
    }

    /// The steps, in order.
    #[must_use]
    pub fn steps(&self) -> &[StepRecord] {
        &self.steps
    }

    /// Number of steps K.
    #[must_use]
    pub fn len(&self) -> usize {
        self.steps.len()
    }

    /// Whether no step was recorded.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.steps.is_empty()
    }

    /// Σ ΔW in kJ: the net work done by the gas so far.
    #[must_use]
    pub fn total_work(&self) -> f64 {
        self.work
    }

    /// Σ ΔQ_in in kJ: the heat drawn from the hot bath so far, eq. (4.1).
    #[must_use]
    pub fn total_heat_in(&self) -> f64 {
        self.heat_in
    }

    /// Σ ΔQ in kJ over all baths (hot, cold and isochoric).
    #[must_use]
    pub fn total_heat(&self) -> f64 {
        self.steps.iter().map(|s| s.heat).sum()
    }

    /// η_K = Σ ΔW / Σ ΔQ_in of the whole trajectory, thesis eq. (4.2); `None` before any heat
    /// was drawn.
    #[must_use]
    pub fn efficiency(&self) -> Option<f64> {
        (self.heat_in > 0.0).then(|| self.work / self.heat_in)
    }

    /// η = max_K η_K and the K that attains it (first one on ties), thesis §4.1.
    #[must_use]
    pub fn best_efficiency(&self) -> Option<(f64, usize)> {
        self.best
    }

    /// η_K for K = 1..=len, `None` where no heat had been drawn yet.
    #[must_use]
    pub fn efficiency_curve(&self) -> Vec<Option<f64>> {
        self.running_totals()
            .map(|(work, heat_in)| (heat_in > 0.0).then(|| work / heat_in))
            .collect()
    }

    /// Cumulative (Σ ΔQ_in, Σ ΔW) in kJ after each step, for ΔW-against-ΔQ plots (figure 4.3 c-d).
    #[must_use]
    pub fn work_against_heat(&self) -> Vec<(f64, f64)> {
        self.running_totals()
            .map(|(work, heat_in)| (heat_in, work))
            .collect()
    }

    /// (Σ ΔW, Σ ΔQ_in) in kJ after each step K = 1..=len, summed in step order as in `push`.
    fn running_totals(&self) -> impl Iterator<Item = (f64, f64)> + '_ {
        self.steps.iter().scan((0.0, 0.0), |(work, heat_in), s| {
            *work += s.work;
            *heat_in += s.heat_in;
            Some((*work, *heat_in))
        })
    }
}
