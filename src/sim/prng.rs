//! A seeded, portable pseudo-random generator: xoshiro256** seeded by SplitMix64, with
//! Box–Muller normal deviates.
//!
//! Purpose: reproducible reference signals and measurement noise. The same seed gives the
//! same stream on every platform and every build, independently of any crate's version
//! (which is why the `rand` crate is not used: its streams may change between versions).
//!
//! Method: SplitMix64 (Steele, Lea, Flood 2014) expands the 64-bit seed into the 256-bit
//! state of xoshiro256** (Blackman & Vigna 2018, reference C code `xoshiro256starstar.c`);
//! uniforms in [0, 1) take the top 53 bits; normals use the Box–Muller transform on
//! `(0, 1]` uniforms, both deviates of a pair used.
//!
//! References: D. Blackman, S. Vigna, "Scrambled linear pseudorandom number generators",
//! ACM TOMS 47(4), 2021; G. Steele, D. Lea, C. Flood, "Fast splittable pseudorandom number
//! generators", OOPSLA 2014; G. E. P. Box, M. E. Muller, Ann. Math. Stat. 29, 1958.

/// SplitMix64: one step of the generator with state `s`.
pub fn splitmix64(s: &mut u64) -> u64 {
    *s = s.wrapping_add(0x9e37_79b9_7f4a_7c15);
    let mut z = *s;
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// Mixes a seed with a stream label (e.g. a run name) into an independent seed.
pub fn derive_seed(seed: u64, label: &str) -> u64 {
    // FNV-1a over the label, then SplitMix64 of the combination.
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in label.bytes() {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    let mut s = seed ^ h.rotate_left(17);
    splitmix64(&mut s)
}

/// xoshiro256** with a cached second Box–Muller deviate.
#[derive(Debug, Clone)]
pub struct Rng {
    s: [u64; 4],
    spare_normal: Option<f64>,
}

impl Rng {
    /// A generator seeded from `seed` through SplitMix64.
    pub fn new(seed: u64) -> Self {
        let mut sm = seed;
        let s =
            [splitmix64(&mut sm), splitmix64(&mut sm), splitmix64(&mut sm), splitmix64(&mut sm)];
        Rng { s, spare_normal: None }
    }

    /// The next 64 random bits (xoshiro256**).
    pub fn next_u64(&mut self) -> u64 {
        let s = &mut self.s;
        let result = s[1].wrapping_mul(5).rotate_left(7).wrapping_mul(9);
        let t = s[1] << 17;
        s[2] ^= s[0];
        s[3] ^= s[1];
        s[1] ^= s[2];
        s[0] ^= s[3];
        s[2] ^= t;
        s[3] = s[3].rotate_left(45);
        result
    }

    /// A uniform deviate in [0, 1) with 53 random bits.
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// A fair coin: +1 or −1.
    pub fn sign(&mut self) -> f64 {
        if self.next_u64() >> 63 == 1 {
            1.0
        } else {
            -1.0
        }
    }

    /// A standard normal deviate (Box–Muller).
    pub fn normal(&mut self) -> f64 {
        if let Some(z) = self.spare_normal.take() {
            return z;
        }
        let u1 = 1.0 - self.uniform(); // (0, 1]
        let u2 = self.uniform();
        let r = (-2.0 * u1.ln()).sqrt();
        let phi = 2.0 * std::f64::consts::PI * u2;
        self.spare_normal = Some(r * phi.sin());
        r * phi.cos()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn splitmix64_matches_the_reference_sequence() {
        // Reference values of splitmix64.c (Vigna) for seed 1234567: the published test
        // vector 6457827717110365317, 3203168211198807973, 9817491932198370423.
        let mut s = 1_234_567u64;
        assert_eq!(splitmix64(&mut s), 6_457_827_717_110_365_317);
        assert_eq!(splitmix64(&mut s), 3_203_168_211_198_807_973);
        assert_eq!(splitmix64(&mut s), 9_817_491_932_198_370_423);
    }

    #[test]
    fn xoshiro_step_follows_the_reference_algorithm() {
        // State [1, 2, 3, 4]: result = rotl(2·5, 7)·9 = 11520; next state from the C code
        // by hand: t = 2<<17; s2 = 3^1 = 2; s3 = 4^2 = 6; s1 = 2^2 = 0; s0 = 1^6 = 7;
        // s2 = 2 ^ t; s3 = rotl(6, 45).
        let mut r = Rng { s: [1, 2, 3, 4], spare_normal: None };
        assert_eq!(r.next_u64(), 11520);
        assert_eq!(r.s, [7, 0, 2 ^ (2 << 17), 6u64.rotate_left(45)]);
    }

    #[test]
    fn normals_have_unit_variance() {
        // 1e5 deviates: the sample mean has s.d. 1/sqrt(1e5) ≈ 0.0032 and the sample variance
        // s.d. sqrt(2/1e5) ≈ 0.0045; bands of 5 s.d.
        let mut r = Rng::new(42);
        let n = 100_000;
        let z: Vec<f64> = (0..n).map(|_| r.normal()).collect();
        let mean = z.iter().sum::<f64>() / n as f64;
        let var = z.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / n as f64;
        assert!(mean.abs() < 0.016, "{mean}");
        assert!((var - 1.0).abs() < 0.023, "{var}");
        assert_ne!(derive_seed(1, "a"), derive_seed(1, "b"));
    }
}
