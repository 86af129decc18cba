//! Counter-based random streams: every draw is keyed by the case seed and by what it is
//! for (a particle at seeding, a cell at a step, a detonation pair), never by the order in
//! which threads reach it. This is what makes results independent of the thread count and
//! a restarted run identical to a straight one.

use rand::SeedableRng;
pub use rand_xoshiro::Xoshiro256PlusPlus as Rng;

/// Purposes of random streams, so that two uses never share a key.
#[derive(Clone, Copy)]
#[repr(u64)]
pub enum Stream {
    AirSeeding = 1,
    ChargeSeeding = 2,
    Detonation = 3,
    Collisions = 4,
    Injection = 5,
    Packing = 6,
    Repose = 7,
}

#[inline]
fn splitmix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// A generator for (seed, purpose, a, b): e.g. (seed, Collisions, step, cell).
#[inline]
pub fn stream(seed: u64, purpose: Stream, a: u64, b: u64) -> Rng {
    let k = splitmix(seed ^ splitmix(purpose as u64 ^ splitmix(a ^ splitmix(b))));
    Rng::seed_from_u64(k)
}

/// A random permutation of `0..n` from `seed` (Fisher-Yates): `order[k]` is the item that
/// goes to place `k`. For tests that put the particles in another storage order.
pub fn permutation(n: usize, seed: u64) -> Vec<u32> {
    use rand::Rng as _;
    let mut order: Vec<u32> = (0..n as u32).collect();
    let mut rng = Rng::seed_from_u64(seed);
    for i in (1..n).rev() {
        order.swap(i, rng.gen_range(0..=i));
    }
    order
}
