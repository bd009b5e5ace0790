//! numpy's legacy global generator (`np.random.seed` + `np.random.choice`), so that `reset(seed)`
//! draws the same target as the original for the same seed (spec §1).
//!
//! MT19937 with `init_genrand`, evaluated lazily: the state words and the twist are computed only
//! up to the outputs actually drawn (a target draw needs ~400 of the 624 words), which makes a
//! seeded reset several times cheaper than a full re-initialisation while giving the reference
//! generator's outputs bit for bit (checked against `rand_mt` in the tests).

const N: usize = 624;
const M: usize = 397;
const MATRIX_A: u32 = 0x9908_b0df;
const UPPER: u32 = 0x8000_0000;
const LOWER: u32 = 0x7fff_ffff;
/// Words twisted at a time: a seeded reset that draws one target pays for a few dozen words,
/// an image that draws hundreds pays the per-chunk bookkeeping once per chunk.
const CHUNK: usize = 32;

/// MT19937 seeded with `init_genrand(seed)`, as `numpy.random.seed(seed)` does for an integer.
#[derive(Debug, Clone)]
pub struct LegacyRng {
    /// State words; entries below `twisted` belong to the next generation.
    state: Box<[u32; N]>,
    /// The tempered outputs of the twisted words (tempered a chunk at a time, which the
    /// compiler vectorises, instead of one word per draw).
    out: Box<[u32; N]>,
    /// Number of words of the initial generation computed so far.
    initialized: usize,
    /// Number of words of the current block already twisted (and drawable).
    twisted: usize,
    /// Next word to output.
    idx: usize,
    /// Whether the first block has been twisted at least once (later blocks are fully eager).
    first_block: bool,
}

impl LegacyRng {
    /// `np.random.seed(seed)`; numpy accepts seeds below 2³², larger seeds use their low 32 bits.
    #[must_use]
    pub fn new(seed: u64) -> LegacyRng {
        let mut state = Box::new([0u32; N]);
        state[0] = seed as u32;
        LegacyRng { state, out: Box::new([0u32; N]), initialized: 1, twisted: 0, idx: 0, first_block: true }
    }

    /// Re-seeds in place (no allocation).
    pub fn reseed(&mut self, seed: u64) {
        self.state[0] = seed as u32;
        self.initialized = 1;
        self.twisted = 0;
        self.idx = 0;
        self.first_block = true;
    }

    /// Re-seeds `self` and `other` with the same seed (a bench's target and layer-image
    /// streams), computing the initial generation's serial chain once for both.
    pub fn reseed_pair(&mut self, other: &mut LegacyRng, seed: u64) {
        self.reseed(seed);
        self.init_upto(N);
        other.state.copy_from_slice(&self.state[..]);
        other.initialized = N;
        other.twisted = 0;
        other.idx = 0;
        other.first_block = true;
    }

    fn init_upto(&mut self, end: usize) {
        let end = end.min(N);
        if self.initialized >= end {
            return;
        }
        let start = self.initialized;
        let mut prev = self.state[start - 1];
        for (i, slot) in self.state[start..end].iter_mut().enumerate() {
            prev = 1_812_433_253u32.wrapping_mul(prev ^ (prev >> 30)).wrapping_add((start + i) as u32);
            *slot = prev;
        }
        self.initialized = end;
    }

    /// Twists words `start..end` of the current block in order (the reference's in-place
    /// twist: word i reads words i+1 and i+397 mod 624, the latter already twisted when
    /// i ≥ 227), without the modulo: the three index ranges are separate loops.
    fn twist_range(&mut self, start: usize, end: usize) {
        let st = &mut *self.state;
        let twist = |cur: u32, next: u32, far: u32| {
            let y = (cur & UPPER) | (next & LOWER);
            far ^ (y >> 1) ^ if y & 1 != 0 { MATRIX_A } else { 0 }
        };
        for i in start..end.min(N - M) {
            st[i] = twist(st[i], st[i + 1], st[i + M]);
        }
        for i in start.max(N - M)..end.min(N - 1) {
            st[i] = twist(st[i], st[i + 1], st[i + M - N]);
        }
        if start < N && end == N {
            st[N - 1] = twist(st[N - 1], st[0], st[M - 1]);
        }
    }

    /// Twists the next chunk of the current block (in order, so every word reads exactly the
    /// words the reference's full twist would); the first block initialises the words it reads
    /// and is twisted a chunk at a time, later blocks at once.
    #[cold]
    fn refill(&mut self) {
        if self.idx >= N {
            // Start a new block.
            self.idx = 0;
            self.twisted = 0;
            self.first_block = false;
        }
        let start = self.twisted;
        let end = if self.first_block { (start + CHUNK).min(N) } else { N };
        if self.first_block {
            // Twisting word i reads words i+1 and i+397 of the initial generation.
            self.init_upto(end - 1 + M + 1);
        }
        self.twist_range(start, end);
        for (o, &y) in self.out[start..end].iter_mut().zip(&self.state[start..end]) {
            *o = temper(y);
        }
        self.twisted = end;
    }

    /// The next 32-bit output.
    #[inline]
    pub fn next_u32(&mut self) -> u32 {
        if self.idx >= self.twisted {
            self.refill();
        }
        let y = self.out[self.idx];
        self.idx += 1;
        y
    }

    /// `np.random.choice(n)` (legacy `randint(0, n)`): masked rejection sampling on 32-bit draws.
    pub fn choice(&mut self, n: usize) -> usize {
        if n <= 1 {
            return 0;
        }
        let rng = (n - 1) as u32;
        let mask = u32::MAX >> rng.leading_zeros();
        loop {
            let value = self.next_u32() & mask;
            if value <= rng {
                return value as usize;
            }
        }
    }

    /// `np.random.rand()`: a 53-bit float in [0, 1).
    #[inline]
    pub fn rand(&mut self) -> f64 {
        let (a, b) = if self.idx + 2 <= self.twisted {
            let (a, b) = (self.out[self.idx], self.out[self.idx + 1]);
            self.idx += 2;
            (a, b)
        } else {
            (self.next_u32(), self.next_u32())
        };
        let (a, b) = (a >> 5, b >> 6);
        // Dividing by 2⁵³ and multiplying by 2⁻⁵³ give the same bits.
        (f64::from(a) * 67_108_864.0 + f64::from(b)) * (1.0 / 9_007_199_254_740_992.0)
    }
}

/// MT19937's output tempering.
#[inline]
fn temper(mut y: u32) -> u32 {
    y ^= y >> 11;
    y ^= (y << 7) & 0x9d2c_5680;
    y ^= (y << 15) & 0xefc6_0000;
    y ^ (y >> 18)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mt19937_reference_output() {
        // The reference MT19937 with init_genrand(5489) starts 3499211612, 581869302.
        let mut rng = LegacyRng::new(5489);
        assert_eq!(rng.next_u32(), 3_499_211_612);
        assert_eq!(rng.next_u32(), 581_869_302);
    }

    #[test]
    fn lazy_generator_equals_rand_mt_over_several_blocks() {
        for seed in [0u32, 1, 2, 9, 42, 5489, u32::MAX] {
            let mut lazy = LegacyRng::new(u64::from(seed));
            let mut eager = rand_mt::Mt::new(seed);
            for k in 0..2000 {
                assert_eq!(lazy.next_u32(), eager.next_u32(), "seed {seed} output {k}");
            }
        }
        // rand()'s two-word fast path, across chunk and block boundaries and at odd offsets.
        for (seed, skip) in [(0u32, 0), (5u32, 1), (77u32, 31), (123u32, 623)] {
            let mut lazy = LegacyRng::new(u64::from(seed));
            let mut eager = rand_mt::Mt::new(seed);
            for _ in 0..skip {
                assert_eq!(lazy.next_u32(), eager.next_u32());
            }
            for k in 0..1500 {
                let (a, b) = (eager.next_u32() >> 5, eager.next_u32() >> 6);
                let expected = (f64::from(a) * 67_108_864.0 + f64::from(b)) / 9_007_199_254_740_992.0;
                assert_eq!(lazy.rand().to_bits(), expected.to_bits(), "seed {seed} skip {skip} draw {k}");
            }
        }
        let (mut a, mut b) = (LegacyRng::new(1), LegacyRng::new(2));
        a.next_u32();
        for _ in 0..900 {
            b.next_u32();
        }
        a.reseed_pair(&mut b, 11);
        let (mut ea, mut eb) = (rand_mt::Mt::new(11), rand_mt::Mt::new(11));
        for _ in 0..700 {
            assert_eq!(a.next_u32(), ea.next_u32());
        }
        for _ in 0..1300 {
            assert_eq!(b.next_u32(), eb.next_u32());
        }
        let mut reseeded = LegacyRng::new(3);
        reseeded.next_u32();
        reseeded.reseed(7);
        let mut eager = rand_mt::Mt::new(7);
        for _ in 0..700 {
            assert_eq!(reseeded.next_u32(), eager.next_u32());
        }
    }
}
