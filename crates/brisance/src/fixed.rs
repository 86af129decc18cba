//! Sums whose value does not depend on the order of their terms: a fixed-point accumulator
//! in an `i128` (issue 23; decision D52). Floating-point addition is not associative, so a
//! sum over particles taken in another storage order, in other chunks or on another number
//! of ranks ends in other last bits; integer addition is associative, so a sum of terms
//! first rounded to a fixed grid is the same for any order and any grouping, and partial
//! sums (per chunk, per thread, per rank) add exactly.
//!
//! The grid is the quantum `2^-80` (8.27e-25 of the unit the terms are in: J, N s, kg).
//! A term is rounded to the nearest multiple of the quantum (ties to even), the rounded
//! terms add exactly, and [`Fixed::to_f64`] rounds the total once to the nearest `f64`.
//! The total therefore differs from the exact sum of the `f64` terms by at most half a
//! quantum per term plus half an ulp of the result: below any term the engine sums (a gas
//! particle of 1 ug at 1 m/s holds 5e-7 J, whose own ulp is 1e-22 J).
//!
//! The range is `|x| < 2^47` = 1.4e14 for each term and for each partial sum (1.4e14 J is
//! the energy of 33 kt of TNT). A term out of range or not finite, or a partial sum that
//! leaves the range, makes the accumulator invalid: it stays invalid through every later
//! sum and [`Fixed::to_f64`] gives NaN, as a float sum with such a term would, so the
//! outputs and the ledger's check see it instead of a wrapped value. (Only that failure can
//! depend on the order, where partial sums come near the limit in one order and not in
//! another; a valid total is the same in every order.)

use crate::geometry::Vec3;
use serde::{Deserialize, Serialize};
use std::iter::Sum;
use std::ops::{Add, AddAssign, Neg, Sub, SubAssign};

/// Bits of the accumulator below the unit: the quantum is `2^-FRACTION_BITS`.
pub const FRACTION_BITS: i32 = 80;
/// Magnitude every term and every total must stay below: `2^(127 - FRACTION_BITS)`.
pub const LIMIT: f64 = (1u64 << (127 - FRACTION_BITS)) as f64;
/// `2^-FRACTION_BITS`, the resolution.
pub const QUANTUM: f64 = 1.0 / (1u128 << FRACTION_BITS) as f64;

/// The value that marks an invalid accumulator (also outside the range of valid totals).
const INVALID: i128 = i128::MIN;

/// A sum in units of [`QUANTUM`]. `Fixed::default()` is zero.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Fixed(i128);

impl Fixed {
    pub const ZERO: Fixed = Fixed(0);

    /// `x` rounded to the nearest multiple of the quantum (ties to even); invalid if `x` is
    /// not finite or `|x| >= LIMIT`.
    #[inline]
    pub fn from_f64(x: f64) -> Fixed {
        if !x.is_finite() || x.abs() >= LIMIT {
            return Fixed(INVALID);
        }
        let bits = x.to_bits();
        let biased = ((bits >> 52) & 0x7ff) as i32;
        let fraction = bits & ((1u64 << 52) - 1);
        // x = m 2^e, so x / QUANTUM = m 2^(e + FRACTION_BITS)
        let (m, e) = if biased == 0 {
            (fraction, -1074)
        } else {
            (fraction | (1u64 << 52), biased - 1075)
        };
        let shift = e + FRACTION_BITS;
        let magnitude = if shift >= 0 {
            // |x| < 2^47 keeps m 2^shift below 2^127
            (m as i128) << shift
        } else {
            round_shift(m, (-shift) as u32) as i128
        };
        Fixed(if bits >> 63 == 1 {
            -magnitude
        } else {
            magnitude
        })
    }

    /// The total, rounded to the nearest `f64`; NaN if the accumulator is invalid.
    #[inline]
    pub fn to_f64(self) -> f64 {
        if self.0 == INVALID {
            f64::NAN
        } else {
            // (the scaling by a power of two is exact: no total is subnormal)
            self.0 as f64 * QUANTUM
        }
    }

    /// Whether every term was finite and in range and the total stayed in range.
    pub fn is_valid(self) -> bool {
        self.0 != INVALID
    }

    /// The total in quanta (to move a partial sum between processes exactly).
    pub fn to_bits(self) -> i128 {
        self.0
    }

    pub fn from_bits(q: i128) -> Fixed {
        Fixed(q)
    }
}

/// `m / 2^k` rounded to the nearest integer, ties to even.
#[inline]
fn round_shift(m: u64, k: u32) -> u64 {
    if k >= 64 {
        // m < 2^53 is less than half of 2^k
        return 0;
    }
    let q = m >> k;
    let rest = m & ((1u64 << k) - 1);
    let half = 1u64 << (k - 1);
    if rest > half || (rest == half && q & 1 == 1) {
        q + 1
    } else {
        q
    }
}

impl From<f64> for Fixed {
    #[inline]
    fn from(x: f64) -> Fixed {
        Fixed::from_f64(x)
    }
}

impl From<Fixed> for f64 {
    fn from(s: Fixed) -> f64 {
        s.to_f64()
    }
}

impl Add for Fixed {
    type Output = Fixed;
    #[inline]
    fn add(self, o: Fixed) -> Fixed {
        if self.0 == INVALID || o.0 == INVALID {
            return Fixed(INVALID);
        }
        // a total of -2^127 is out of range too: it is the invalid mark
        Fixed(self.0.checked_add(o.0).unwrap_or(INVALID))
    }
}

impl Neg for Fixed {
    type Output = Fixed;
    #[inline]
    fn neg(self) -> Fixed {
        // the invalid mark is its own negative (i128::MIN has none)
        Fixed(self.0.checked_neg().unwrap_or(INVALID))
    }
}

impl Sub for Fixed {
    type Output = Fixed;
    #[inline]
    fn sub(self, o: Fixed) -> Fixed {
        self + -o
    }
}

impl AddAssign for Fixed {
    #[inline]
    fn add_assign(&mut self, o: Fixed) {
        *self = *self + o;
    }
}

impl AddAssign<f64> for Fixed {
    #[inline]
    fn add_assign(&mut self, x: f64) {
        *self = *self + Fixed::from_f64(x);
    }
}

impl SubAssign for Fixed {
    #[inline]
    fn sub_assign(&mut self, o: Fixed) {
        *self = *self - o;
    }
}

impl SubAssign<f64> for Fixed {
    #[inline]
    fn sub_assign(&mut self, x: f64) {
        *self = *self - Fixed::from_f64(x);
    }
}

impl Sum for Fixed {
    fn sum<I: Iterator<Item = Fixed>>(it: I) -> Fixed {
        it.fold(Fixed::ZERO, |a, b| a + b)
    }
}

impl<'a> Sum<&'a Fixed> for Fixed {
    fn sum<I: Iterator<Item = &'a Fixed>>(it: I) -> Fixed {
        it.fold(Fixed::ZERO, |a, b| a + *b)
    }
}

impl Sum<f64> for Fixed {
    fn sum<I: Iterator<Item = f64>>(it: I) -> Fixed {
        it.fold(Fixed::ZERO, |a, b| a + Fixed::from_f64(b))
    }
}

/// A vector sum, component by component (impulses, momenta). `Fixed3::default()` is zero.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Fixed3(pub [Fixed; 3]);

impl Fixed3 {
    pub const ZERO: Fixed3 = Fixed3([Fixed::ZERO; 3]);

    pub fn from_vec3(v: Vec3) -> Fixed3 {
        Fixed3(v.map(Fixed::from_f64))
    }

    pub fn to_vec3(self) -> Vec3 {
        self.0.map(Fixed::to_f64)
    }

    pub fn is_valid(self) -> bool {
        self.0.iter().all(|c| c.is_valid())
    }
}

impl From<Vec3> for Fixed3 {
    fn from(v: Vec3) -> Fixed3 {
        Fixed3::from_vec3(v)
    }
}

impl From<Fixed3> for Vec3 {
    fn from(s: Fixed3) -> Vec3 {
        s.to_vec3()
    }
}

impl Add for Fixed3 {
    type Output = Fixed3;
    #[inline]
    fn add(self, o: Fixed3) -> Fixed3 {
        Fixed3([self.0[0] + o.0[0], self.0[1] + o.0[1], self.0[2] + o.0[2]])
    }
}

impl Neg for Fixed3 {
    type Output = Fixed3;
    #[inline]
    fn neg(self) -> Fixed3 {
        Fixed3(self.0.map(|c| -c))
    }
}

impl Sub for Fixed3 {
    type Output = Fixed3;
    #[inline]
    fn sub(self, o: Fixed3) -> Fixed3 {
        self + -o
    }
}

impl AddAssign for Fixed3 {
    #[inline]
    fn add_assign(&mut self, o: Fixed3) {
        *self = *self + o;
    }
}

impl AddAssign<Vec3> for Fixed3 {
    #[inline]
    fn add_assign(&mut self, v: Vec3) {
        *self = *self + Fixed3::from_vec3(v);
    }
}

impl SubAssign for Fixed3 {
    #[inline]
    fn sub_assign(&mut self, o: Fixed3) {
        *self = *self - o;
    }
}

impl SubAssign<Vec3> for Fixed3 {
    #[inline]
    fn sub_assign(&mut self, v: Vec3) {
        *self = *self - Fixed3::from_vec3(v);
    }
}

impl Sum for Fixed3 {
    fn sum<I: Iterator<Item = Fixed3>>(it: I) -> Fixed3 {
        it.fold(Fixed3::ZERO, |a, b| a + b)
    }
}

impl<'a> Sum<&'a Fixed3> for Fixed3 {
    fn sum<I: Iterator<Item = &'a Fixed3>>(it: I) -> Fixed3 {
        it.fold(Fixed3::ZERO, |a, b| a + *b)
    }
}

impl Sum<Vec3> for Fixed3 {
    fn sum<I: Iterator<Item = Vec3>>(it: I) -> Fixed3 {
        it.fold(Fixed3::ZERO, |a, b| a + Fixed3::from_vec3(b))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_xoshiro::Xoshiro256PlusPlus;

    /// Terms of many magnitudes and both signs, subnormals and exact halves of the quantum
    /// among them.
    fn terms(n: usize, seed: u64) -> Vec<f64> {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        let mut v: Vec<f64> = (0..n)
            .map(|_| {
                let e: i32 = rng.gen_range(-90..40);
                let s = if rng.gen::<bool>() { 1.0 } else { -1.0 };
                s * rng.gen::<f64>() * 2f64.powi(e)
            })
            .collect();
        v.extend([
            f64::MIN_POSITIVE,
            5e-324,
            -0.0,
            0.5 * QUANTUM,
            1.5 * QUANTUM,
            -2.5 * QUANTUM,
        ]);
        v
    }

    #[test]
    fn a_term_is_the_nearest_multiple_of_the_quantum() {
        for x in terms(20_000, 1) {
            let got = Fixed::from_f64(x).to_bits();
            // x / QUANTUM is exact in f64 (a power-of-two scaling); round it half to even
            let want = (x / QUANTUM).round_ties_even() as i128;
            assert_eq!(got, want, "{x:e}");
        }
        assert_eq!(Fixed::from_f64(0.5 * QUANTUM).to_bits(), 0);
        assert_eq!(Fixed::from_f64(1.5 * QUANTUM).to_bits(), 2);
        assert_eq!(Fixed::from_f64(-2.5 * QUANTUM).to_bits(), -2);
        assert_eq!(Fixed::from_f64(1.0).to_bits(), 1i128 << FRACTION_BITS);
    }

    #[test]
    fn values_on_the_grid_come_back_exactly() {
        for x in [0.0, 1.0, -3.25, 1e-3, 4.2e6, -1e13, LIMIT * (1.0 - 1e-16)] {
            // x is on the grid when its ulp is no finer than the quantum
            if x == 0.0 || x.abs() * 2f64.powi(-52) >= QUANTUM {
                assert_eq!(Fixed::from_f64(x).to_f64(), x);
            }
        }
    }

    #[test]
    fn the_sum_is_the_same_in_any_order_and_grouping() {
        let mut v = terms(50_000, 2);
        let whole: Fixed = v.iter().copied().sum();
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
        for _ in 0..5 {
            for i in (1..v.len()).rev() {
                v.swap(i, rng.gen_range(0..=i));
            }
            let chunk = rng.gen_range(1..5000);
            let parts: Vec<Fixed> = v.chunks(chunk).map(|c| c.iter().copied().sum()).collect();
            let total: Fixed = parts.iter().rev().sum();
            assert_eq!(total, whole);
            // the float sum of the same terms moves with the order; this does not
            let mut f = Fixed::ZERO;
            for &x in &v {
                f += x;
            }
            assert_eq!(f, whole);
        }
        // close to the exact sum (Neumaier's compensated sum stands in for it): within half a
        // quantum per term and an ulp or two of the result
        let (mut sum, mut c) = (0.0f64, 0.0f64);
        for &x in &v {
            let t = sum + x;
            c += if sum.abs() >= x.abs() {
                (sum - t) + x
            } else {
                (x - t) + sum
            };
            sum = t;
        }
        let exact = sum + c;
        let err = (whole.to_f64() - exact).abs();
        assert!(
            err <= 0.5 * v.len() as f64 * QUANTUM + 4.0 * f64::EPSILON * exact.abs(),
            "{err:e}"
        );
    }

    #[test]
    fn out_of_range_and_non_finite_terms_make_it_invalid() {
        for x in [
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            LIMIT,
            -LIMIT,
            1e300,
        ] {
            let mut s = Fixed::from_f64(1.0);
            s += x;
            assert!(!s.is_valid(), "{x}");
            assert!(s.to_f64().is_nan());
            // and it stays so
            s += 2.0;
            s -= Fixed::from_f64(5.0);
            assert!(!(s + Fixed::ZERO).is_valid() && !(-s).is_valid());
        }
        // a total that leaves the range: invalid, not wrapped
        let big = Fixed::from_f64(0.75 * LIMIT);
        assert!((big + big).to_f64().is_nan());
        assert!((-big - big).to_f64().is_nan());
        assert!((big - big).is_valid() && (big - big).to_f64() == 0.0);
    }

    #[test]
    fn vectors_add_by_component() {
        let a = Fixed3::from_vec3([1.0, -2.0, 0.25]);
        let mut s = a + Fixed3::from_vec3([0.5, 0.5, 0.5]);
        s += [1.0, 1.0, 1.0];
        s -= [0.25, 0.0, 0.0];
        assert_eq!(s.to_vec3(), [2.25, -0.5, 1.75]);
        let total: Fixed3 = [[1.0, 2.0, 3.0], [-1.0, -2.0, -3.0]].into_iter().sum();
        assert_eq!(total, Fixed3::ZERO);
        let mut bad = Fixed3::ZERO;
        bad += [0.0, f64::NAN, 0.0];
        assert!(!bad.is_valid() && bad.to_vec3()[0] == 0.0 && bad.to_vec3()[1].is_nan());
    }

    #[test]
    fn serialises_exactly() {
        let s = Fixed::from_f64(-1234.5678) + Fixed::from_f64(3e-20);
        let b = bincode::serialize(&s).unwrap();
        assert_eq!(bincode::deserialize::<Fixed>(&b).unwrap(), s);
    }
}
