//! numpy's legacy global generator (`np.random.seed` + `np.random.choice`), so that `reset(seed)`
//! draws the same target as the original for the same seed (docs/chemgymrl-reference.md §1).
//!
//! MT19937 with `init_genrand`, evaluated lazily: the state words and the twist are computed only
//! up to the outputs actually drawn (a target draw after [`LegacyRng::new`] or
//! [`LegacyRng::reseed`] needs ~400 of the 624 words). [`LegacyRng::reseed_pair`], a bench's
//! seeded reset of its two streams, runs the initialisation chain once, with a step one addition
//! shorter, and twists the 200 words an image draws in its shadow. `rand()` reads values
//! computed a chunk at a time, so that a draw is one load (the image kernel's picks branch on it,
//! and a mispredicted branch waits for the draw). Every path gives the reference generator's
//! outputs bit for bit (checked against `rand_mt` in the tests).

const N: usize = 624;
const M: usize = 397;
const MATRIX_A: u32 = 0x9908_b0df;
const UPPER: u32 = 0x8000_0000;
const LOWER: u32 = 0x7fff_ffff;
/// Words twisted at a time: a seeded reset that draws one target pays for a few dozen words,
/// an image that draws hundreds pays the per-chunk bookkeeping once per chunk.
const CHUNK: usize = 32;
/// Words of the first block that [`LegacyRng::reseed_pair`] twists while seeding: the 200 that
/// one 100-pixel layer image draws (a bench's reset draws at most one full image, and its target
/// a few words of the same stream); later words are twisted on demand.
const SEEDED_WORDS: usize = 200;

/// MT19937 seeded with `init_genrand(seed)`, as `numpy.random.seed(seed)` does for an integer.
#[derive(Debug, Clone)]
pub struct LegacyRng {
    /// State words; entries below `twisted` belong to the next generation.
    state: Box<[u32; N]>,
    /// The tempered outputs of the twisted words (tempered a chunk at a time, which the
    /// compiler vectorises, instead of one word per draw).
    out: Box<[u32; N]>,
    /// `rand()`'s values of the current block's word pairs (2m, 2m + 1), valid for the even
    /// words from `idx` up to `paired` (computed a chunk at a time, which the compiler
    /// vectorises, instead of one value per draw).
    pairs: Box<[f64; N / 2]>,
    /// End of the valid `pairs`; at most `idx` (none valid) once a single word is drawn.
    paired: usize,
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
        LegacyRng { state, out: Box::new([0u32; N]), pairs: Box::new([0.0; N / 2]), paired: 0, initialized: 1, twisted: 0, idx: 0, first_block: true }
    }

    /// Re-seeds in place (no allocation).
    pub fn reseed(&mut self, seed: u64) {
        self.state[0] = seed as u32;
        self.paired = 0;
        self.initialized = 1;
        self.twisted = 0;
        self.idx = 0;
        self.first_block = true;
    }

    /// Re-seeds `self` and `other` with the same seed (a bench's target and layer-image
    /// streams), computing the initial generation's serial chain once for both and twisting
    /// the first `SEEDED_WORDS` (200) words on the way (see `LegacyRng::seed_and_twist`).
    pub fn reseed_pair(&mut self, other: &mut LegacyRng, seed: u64) {
        self.seed_and_twist(seed);
        other.state[..M + SEEDED_WORDS].copy_from_slice(&self.state[..M + SEEDED_WORDS]);
        other.out[..SEEDED_WORDS].copy_from_slice(&self.out[..SEEDED_WORDS]);
        other.paired = 0;
        other.initialized = self.initialized;
        other.twisted = self.twisted;
        other.idx = 0;
        other.first_block = true;
    }

    /// Re-seeds with `init_genrand(seed)` and twists words 0..`SEEDED_WORDS` of the first
    /// block while the initialisation chain runs; the rest of the block follows on demand.
    ///
    /// The chain x_i = 1812433253·(x_{i−1} ⊕ (x_{i−1} ≫ 30)) + i is serial. Here each step
    /// starts from the product p = x_i − i: x_i ≫ 30 equals p ≫ 30, known one addition earlier,
    /// unless adding i < 1024 carries into bit 30, which needs bits 10..29 of p all set (then
    /// the step is taken the plain way, out of line); the chain's step is one addition shorter
    /// ([`next_product`]). Word k's twist reads the initial words k, k + 1 and k + 397, so the
    /// words are twisted (and tempered) eight at a time as soon as the chain has produced the
    /// words they read, in the shadow of the chain's next steps instead of after it, and the
    /// chain stops at word 596, the last that twisting words below 200 reads (27 steps short of
    /// 624). The words and their order are the reference's: word k < 227 reads only untwisted
    /// words, as in the reference's in-place twist.
    fn seed_and_twist(&mut self, seed: u64) {
        const BLOCK: usize = 8;
        const _: () = assert!(SEEDED_WORDS.is_multiple_of(BLOCK) && SEEDED_WORDS <= N - M);
        let st = &mut *self.state;
        let out = &mut *self.out;
        let x0 = seed as u32;
        st[0] = x0;
        let mut p = INIT_MULT.wrapping_mul(x0 ^ (x0 >> 30));
        let mut i = 1;
        while i < M {
            let x = p.wrapping_add(i as u32);
            st[i] = x;
            p = next_product(p, x);
            i += 1;
        }
        for j in M..M + SEEDED_WORDS {
            let x = p.wrapping_add(j as u32);
            st[j] = x;
            p = next_product(p, x);
            let k = j + 1 - M;
            if k.is_multiple_of(BLOCK) {
                twist_block::<BLOCK>(st, out, k - BLOCK);
            }
        }
        self.paired = 0;
        self.initialized = M + SEEDED_WORDS;
        self.twisted = SEEDED_WORDS;
        self.idx = 0;
        self.first_block = true;
    }

    fn init_upto(&mut self, end: usize) {
        let end = end.min(N);
        if self.initialized >= end {
            return;
        }
        let start = self.initialized;
        let mut x = self.state[start - 1];
        let mut p = x.wrapping_sub((start - 1) as u32);
        for i in start..end {
            p = next_product(p, x);
            x = p.wrapping_add(i as u32);
            self.state[i] = x;
        }
        self.initialized = end;
    }

    /// Twists words `start..end` of the current block in order (the reference's in-place
    /// twist: word i reads words i+1 and i+397 mod 624, the latter already twisted when
    /// i ≥ 227), without the modulo: the three index ranges are separate loops.
    fn twist_range(&mut self, start: usize, end: usize) {
        let st = &mut *self.state;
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
            self.paired = 0;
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
        // The next draw may start at an odd word, which no pair value covers.
        self.paired = 0;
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
        if self.idx < self.paired {
            let r = self.pairs[self.idx / 2];
            self.idx += 2;
            return r;
        }
        self.rand_pairing()
    }

    /// [`LegacyRng::rand`] when no pair value is ready: from an even word, computes the values
    /// of every twisted pair ahead (twisting the next chunk first if none is left), else takes
    /// two words.
    #[inline(never)]
    fn rand_pairing(&mut self) -> f64 {
        if self.idx.is_multiple_of(2) {
            if self.idx >= self.twisted {
                self.refill();
            }
            let (start, end) = (self.idx, self.idx + (self.twisted - self.idx) / 2 * 2);
            if end > start {
                for (r, w) in self.pairs[start / 2..end / 2].iter_mut().zip(self.out[start..end].chunks_exact(2)) {
                    *r = unit_double(w[0], w[1]);
                }
                self.paired = end;
                self.idx += 2;
                return self.pairs[start / 2];
            }
        }
        let (a, b) = (self.next_u32(), self.next_u32());
        unit_double(a, b)
    }
}

/// `init_genrand`'s multiplier.
const INIT_MULT: u32 = 1_812_433_253;
/// Bits 10..29 of a product p: adding i < 1024 to p carries into bit 30 only when all are set.
const CARRY_BITS: u32 = 0x3fff_fc00;

/// The chain's next product 1812433253·(x ⊕ (x ≫ 30)) from word x = p + i (i < 1024) and its
/// product p: x ≫ 30 is p ≫ 30 when the addition carries nothing into bit 30.
#[inline(always)]
fn next_product(p: u32, x: u32) -> u32 {
    if p & CARRY_BITS == CARRY_BITS {
        return next_product_carried(x);
    }
    INIT_MULT.wrapping_mul(x ^ (p >> 30))
}

/// [`next_product`] the plain way (out of line, so that the common case stays a branch the
/// processor predicts instead of a select on the chain).
#[cold]
#[inline(never)]
fn next_product_carried(x: u32) -> u32 {
    INIT_MULT.wrapping_mul(x ^ (x >> 30))
}

/// MT19937's twist of a word from its own value, the next word's and the word 397 ahead.
#[inline(always)]
fn twist(cur: u32, next: u32, far: u32) -> u32 {
    let y = (cur & UPPER) | (next & LOWER);
    far ^ (y >> 1) ^ if y & 1 != 0 { MATRIX_A } else { 0 }
}

/// Twists and tempers words k0..k0 + B (< 227) of the first block, whose initial words up to
/// k0 + B − 1 + 397 are computed (one block of [`LegacyRng::seed_and_twist`]; the compiler
/// vectorises it).
#[inline(always)]
fn twist_block<const B: usize>(st: &mut [u32; N], out: &mut [u32; N], k0: usize) {
    let mut cur = [0u32; B];
    cur.copy_from_slice(&st[k0..k0 + B]);
    let mut next = [0u32; B];
    next.copy_from_slice(&st[k0 + 1..k0 + 1 + B]);
    let mut far = [0u32; B];
    far.copy_from_slice(&st[k0 + M..k0 + M + B]);
    let mut y = [0u32; B];
    for l in 0..B {
        y[l] = twist(cur[l], next[l], far[l]);
    }
    st[k0..k0 + B].copy_from_slice(&y);
    for (o, &w) in out[k0..k0 + B].iter_mut().zip(&y) {
        *o = temper(w);
    }
}

/// `np.random.rand()` from two consecutive outputs: 53 random bits in [0, 1). Dividing by 2⁵³
/// and multiplying by 2⁻⁵³ give the same bits.
#[inline(always)]
fn unit_double(a: u32, b: u32) -> f64 {
    let (a, b) = (a >> 5, b >> 6);
    (f64::from(a) * 67_108_864.0 + f64::from(b)) * (1.0 / 9_007_199_254_740_992.0)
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

    /// The number of steps of `init_genrand(seed)`'s chain whose product has bits 10..29 all
    /// set (taken out of line by the seeding) and of those where adding i really carries.
    fn carry_steps(seed: u32) -> (usize, usize) {
        let (mut x, mut masked, mut carried) = (seed, 0, 0);
        for i in 1..N as u32 {
            let p = INIT_MULT.wrapping_mul(x ^ (x >> 30));
            x = p.wrapping_add(i);
            masked += usize::from(p & CARRY_BITS == CARRY_BITS);
            carried += usize::from(p >> 30 != x >> 30);
        }
        (masked, carried)
    }

    #[test]
    fn seeding_pairs_equal_rand_mt_including_carried_chain_steps() {
        // Seeds 2901 and 4307 carry into bit 30 at chain steps 339 and 518 (before and inside
        // the fused twist), 7661 only sets bits 10..29 (step 480), 7974 carries at step 609
        // (after the seeding, in the lazy chain): the out-of-line step must give the same
        // words; ordinary seeds and 64-bit ones too. Reads cross the seeded words (200), the
        // first twist range (227) and the block.
        assert_eq!(carry_steps(2901), (1, 1));
        assert_eq!(carry_steps(4307), (1, 1));
        assert_eq!(carry_steps(7661), (1, 0));
        assert_eq!(carry_steps(7974), (1, 1));
        assert_eq!(carry_steps(5489), (0, 0));
        let (mut a, mut b) = (LegacyRng::new(0), LegacyRng::new(0));
        for seed in [2901u64, 4307, 7661, 7974, 5489, 0, 1, 123_456_789, u64::from(u32::MAX), (7u64 << 32) | 4307] {
            for (reads_a, reads_b) in [(1usize, 200usize), (3, 1400), (700, 5), (201, 230)] {
                a.reseed_pair(&mut b, seed);
                let (mut ea, mut eb) = (rand_mt::Mt::new(seed as u32), rand_mt::Mt::new(seed as u32));
                for k in 0..reads_a {
                    assert_eq!(a.next_u32(), ea.next_u32(), "seed {seed} target stream word {k}");
                }
                for k in 0..reads_b / 2 {
                    let (x, y) = (eb.next_u32() >> 5, eb.next_u32() >> 6);
                    let expected = (f64::from(x) * 67_108_864.0 + f64::from(y)) / 9_007_199_254_740_992.0;
                    assert_eq!(b.rand().to_bits(), expected.to_bits(), "seed {seed} image stream draw {k}");
                }
                // The rest of the state is the reference's: both continue into the next block
                // in step.
                for k in 0..700 {
                    assert_eq!(a.next_u32(), ea.next_u32(), "seed {seed} target stream word {} after", reads_a + k);
                    assert_eq!(b.next_u32(), eb.next_u32(), "seed {seed} image stream word {} after", reads_b / 2 * 2 + k);
                }
            }
        }
    }

    #[test]
    fn rand_and_single_words_interleaved_equal_rand_mt() {
        // rand() reads precomputed pair values from even words; a single-word draw in between
        // shifts the parity, and the values must follow (across chunks and blocks, after
        // `new`, `reseed` and `reseed_pair`).
        use rand::{RngExt, SeedableRng};
        let mut pick = rand_chacha::ChaCha8Rng::seed_from_u64(9);
        let (mut a, mut b) = (LegacyRng::new(4), LegacyRng::new(0));
        for round in 0..12u32 {
            let seed = 1000 + round;
            let rng = match round % 3 {
                0 => {
                    a = LegacyRng::new(u64::from(seed));
                    &mut a
                }
                1 => {
                    a.reseed(u64::from(seed));
                    &mut a
                }
                _ => {
                    b.reseed_pair(&mut a, u64::from(seed));
                    &mut a
                }
            };
            let mut eager = rand_mt::Mt::new(seed);
            let single = [0.0, 0.01, 0.2, 0.5][round as usize % 4];
            for k in 0..2500 {
                if pick.random_bool(single) {
                    assert_eq!(rng.next_u32(), eager.next_u32(), "round {round} draw {k}");
                } else {
                    let (x, y) = (eager.next_u32() >> 5, eager.next_u32() >> 6);
                    let expected = (f64::from(x) * 67_108_864.0 + f64::from(y)) / 9_007_199_254_740_992.0;
                    assert_eq!(rng.rand().to_bits(), expected.to_bits(), "round {round} draw {k}");
                }
            }
        }
    }
}
