//! A seeded generator for the unit tests (Knuth's MMIX linear congruential
//! one): the same numbers on every machine, with no dependency.

pub(crate) struct Lcg(u64);

impl Lcg {
    pub(crate) fn new(seed: u64) -> Lcg {
        Lcg(seed)
    }

    fn step(&mut self) -> u64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        self.0
    }

    /// The state's top 31 bits.
    pub(crate) fn next_u32(&mut self) -> u32 {
        (self.step() >> 33) as u32
    }

    /// Uniform in [0, 1), from the state's top 24 bits.
    pub(crate) fn unit(&mut self) -> f32 {
        (self.step() >> 40) as f32 / (1u64 << 24) as f32
    }
}
