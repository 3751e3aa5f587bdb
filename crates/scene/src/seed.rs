//! One seed per scene, split into an independent random stream per consumer, so that a
//! consumer's numbers do not depend on what the others draw, nor on the thread count.

/// A consumer of random numbers in a run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stream {
    /// The sensor noise of the scene's camera number `index` (its place in `[[camera]]`).
    Camera(usize),
    /// The encoder noise on the measured joint state.
    Encoders,
    /// Draw number `run` of a scenario family, under the family's seed: its scene's seed.
    Draw(u64),
    /// One varied quantity of a draw (its place in the family), under the draw's seed.
    Quantity(usize),
    /// One approach generator of a draw (its place in the family), under the draw's seed.
    Approach(usize),
    /// A search of a family's parameters, under its seed: 0 for its fixed numbers, then
    /// one per point it proposes.
    Search(u64),
}

impl Stream {
    /// The consumer's number: distinct for distinct consumers of one seed.
    fn number(self) -> u64 {
        match self {
            Stream::Camera(index) => index as u64 + 1,
            Stream::Encoders => u64::MAX,
            // Apart from the others' numbers in their top bits (draws are under another
            // seed anyway).
            Stream::Draw(run) => run ^ (0xd7a0 << 48),
            Stream::Quantity(index) => index as u64 ^ (0x9a17 << 48),
            Stream::Approach(index) => index as u64 ^ (0xa9b0 << 48),
            Stream::Search(index) => index ^ (0x5ea7 << 48),
        }
    }
}

/// The seed of `stream`'s numbers under `seed` (the scene's seed, or a camera's for its
/// rows): the SplitMix64 finaliser of the seed mixed with the consumer's mixed number.
pub fn stream_seed(seed: u64, stream: Stream) -> u64 {
    splitmix64(seed ^ splitmix64(stream.number()))
}

/// SplitMix64's output function: a bijective 64-bit mix with full avalanche.
fn splitmix64(mut x: u64) -> u64 {
    x = (x ^ (x >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    x = (x ^ (x >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    x ^ (x >> 31)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn streams_of_one_seed_differ_and_repeat() {
        let seeds = [
            stream_seed(7, Stream::Camera(0)),
            stream_seed(7, Stream::Camera(1)),
            stream_seed(7, Stream::Encoders),
            stream_seed(8, Stream::Camera(0)),
        ];
        for (i, a) in seeds.iter().enumerate() {
            for b in &seeds[i + 1..] {
                assert_ne!(a, b);
            }
        }
        assert_eq!(seeds[0], stream_seed(7, Stream::Camera(0)));
        // SplitMix64's published first output for state 0 (its increment mixed once).
        assert_eq!(splitmix64(0x9e37_79b9_7f4a_7c15), 0xe220_a839_7b1d_cdaf);
    }
}
