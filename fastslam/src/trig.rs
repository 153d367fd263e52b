//! Sine, cosine and arctangent for the hot loops. Sine and cosine come from one branch-free
//! routine, evaluated either for one angle or for [`LANES`] angles at once in plain arrays the
//! compiler vectorises; `atan2` has its own module.
//!
//! The polynomials are Cephes' (S. L. Moshier) minimax fits on `[-π/4, π/4]` after a three-part
//! Cody–Waite reduction by `π/2`, the scheme of Agner Fog's vector class library. Every step is
//! a separately rounded IEEE operation (Rust never fuses a multiply and an add on its own), so
//! the lane-wise and the single-angle forms give the same bits on every platform, vectorised or
//! not: a run replays identically on any machine, unlike SIMD libraries whose results change
//! with the FMA support of the build. Within 2 ulp of libm for `|x| ≤ 10⁵` (tested); beyond
//! `2³⁰` the reduction loses accuracy, so such angles (never a heading or a steering angle)
//! go to libm.

use std::iter::Fuse;

mod atan2;
pub(crate) use atan2::atan2;

/// `(sin(a + b), cos(a + b))` from the sines and cosines of `a` and `b` (the angle-sum
/// identities: within 1e-15 of the sine and cosine of the sum, not their bits).
#[inline]
pub(crate) fn sin_cos_of_sum((sa, ca): (f64, f64), (sb, cb): (f64, f64)) -> (f64, f64) {
    (sa * cb + ca * sb, ca * cb - sa * sb)
}

/// The angles evaluated together by [`sin_cos_lanes`].
pub(crate) const LANES: usize = 4;

// The coefficients as Cephes prints them (each rounds to the f64 meant).
#[allow(clippy::excessive_precision)]
const SIN: [f64; 6] = [
    -1.666_666_666_666_663_072_95e-1,
    8.333_333_333_322_118_588_78e-3,
    -1.984_126_982_958_953_859_96e-4,
    2.755_731_362_138_572_452_13e-6,
    -2.505_074_776_285_780_728_66e-8,
    1.589_623_015_765_465_680_60e-10,
];
#[allow(clippy::excessive_precision)]
const COS: [f64; 6] = [
    4.166_666_666_666_659_292_18e-2,
    -1.388_888_888_887_305_641_16e-3,
    2.480_158_728_885_170_453_48e-5,
    -2.755_731_417_929_673_881_12e-7,
    2.087_570_084_197_473_167_78e-9,
    -1.135_853_652_138_768_173_00e-11,
];
/// `π/2` in three parts, the first two with short mantissas so `y·DP1` and `y·DP2` are exact.
#[allow(clippy::excessive_precision)]
const DP1: f64 = 7.853_981_554_508_209_228_515_625e-1 * 2.0;
#[allow(clippy::excessive_precision)]
const DP2: f64 = 7.946_627_356_147_928_367_14e-9 * 2.0;
#[allow(clippy::excessive_precision)]
const DP3: f64 = 3.061_616_997_868_382_943_07e-17 * 2.0;
/// Adding and subtracting `1.5·2⁵²` rounds a smaller number to the nearest integer (ties to
/// even) and leaves that integer in the low mantissa bits of the sum.
const ROUNDER: f64 = 6_755_399_441_055_744.0;
/// Above this magnitude the reduction is not exact enough.
const REDUCTION_LIMIT: f64 = (1u64 << 30) as f64;

/// `(sin x, cos x)` of one angle; the same bits as each lane of [`sin_cos_lanes`].
#[inline]
pub(crate) fn sin_cos(x: f64) -> (f64, f64) {
    if x.abs() <= REDUCTION_LIMIT {
        reduced_sin_cos(x)
    } else {
        x.sin_cos()
    }
}

/// `(sin, cos)` of [`LANES`] angles, lane by lane the bits of [`sin_cos`].
#[inline]
pub(crate) fn sin_cos_lanes(x: [f64; LANES]) -> ([f64; LANES], [f64; LANES]) {
    if x.iter().all(|a| a.abs() <= REDUCTION_LIMIT) {
        let (mut s, mut c) = ([0.0; LANES], [0.0; LANES]);
        for i in 0..LANES {
            (s[i], c[i]) = reduced_sin_cos(x[i]);
        }
        (s, c)
    } else {
        let each = x.map(sin_cos);
        (each.map(|p| p.0), each.map(|p| p.1))
    }
}

/// A quarter turn's neighbourhood where the sine needs no reduction: `x·2/π` rounds to 0 below
/// it, so [`sin_lanes`] gives the bits of [`sin_cos`] from the polynomial alone.
const SMALL: f64 = 0.78;

/// The sines of [`LANES`] angles, lane by lane the bits of [`sin_cos`]`.0`; without the
/// reduction and the cosine when every `|x| < 0.78` (a steering angle, say).
#[inline(always)]
pub(crate) fn sin_lanes(x: [f64; LANES]) -> [f64; LANES] {
    if x.iter().all(|a| a.abs() < SMALL) {
        // Quadrant 0: the reduced angle is |x| itself and only the sign of x applies.
        x.map(|a| f64::from_bits(sin_of_reduced(a.abs()).to_bits() ^ (a.to_bits() & (1 << 63))))
    } else {
        sin_cos_lanes(x).0
    }
}

/// The items of `items` in groups of [`LANES`], in order, the last group padded with `None`:
/// the shape [`sin_cos_lanes`] takes. Allocates nothing.
#[inline(always)]
pub(crate) fn lanes<I: Iterator>(items: I) -> Lanes<Fuse<I>> {
    Lanes(items.fuse())
}

/// The iterator of [`lanes`].
pub(crate) struct Lanes<I>(I);

impl<I: Iterator> Iterator for Lanes<I> {
    type Item = [Option<I::Item>; LANES];

    #[inline(always)]
    fn next(&mut self) -> Option<Self::Item> {
        let mut group: Self::Item = Default::default();
        group[0] = Some(self.0.next()?);
        for slot in &mut group[1..] {
            *slot = self.0.next();
        }
        Some(group)
    }
}

/// The branch-free body, for finite `|x| ≤ REDUCTION_LIMIT`.
#[inline(always)]
fn reduced_sin_cos(x: f64) -> (f64, f64) {
    let xa = x.abs();
    let shifted = xa * std::f64::consts::FRAC_2_PI + ROUNDER;
    let quadrant = shifted.to_bits();
    let y = shifted - ROUNDER;
    let r = ((xa - y * DP1) - y * DP2) - y * DP3;
    let (s, c) = (sin_of_reduced(r), cos_of_reduced(r));
    // Odd quadrants swap sine and cosine; quadrants 2 and 3 flip the sine, 1 and 2 the cosine;
    // a negative angle flips the sine.
    let swap = (quadrant & 1).wrapping_neg();
    let (sb, cb) = (s.to_bits(), c.to_bits());
    let sin_bits = (cb & swap) | (sb & !swap);
    let cos_bits = (sb & swap) | (cb & !swap);
    let sin_sign = ((quadrant << 62) ^ x.to_bits()) & (1 << 63);
    let cos_sign = (quadrant.wrapping_add(1) << 62) & (1 << 63);
    (
        f64::from_bits(sin_bits ^ sin_sign),
        f64::from_bits(cos_bits ^ cos_sign),
    )
}

/// The polynomial in `r²` with coefficients `k`, evaluated in Estrin's order.
#[inline(always)]
fn poly(k: &[f64; 6], r: f64) -> f64 {
    let (r2, r4) = (r * r, r * r * (r * r));
    let r8 = r4 * r4;
    (k[3] * r2 + k[2]) * r4 + ((k[5] * r2 + k[4]) * r8 + (k[1] * r2 + k[0]))
}

/// The sine of a reduced angle `|r| ≤ π/4`.
#[inline(always)]
fn sin_of_reduced(r: f64) -> f64 {
    r + r * (r * r) * poly(&SIN, r)
}

/// The cosine of a reduced angle `|r| ≤ π/4`.
#[inline(always)]
fn cos_of_reduced(r: f64) -> f64 {
    let (r2, r4) = (r * r, r * r * (r * r));
    (1.0 - 0.5 * r2) + r4 * poly(&COS, r)
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// The distance of `a` and `b` in units in the last place.
    pub(crate) fn ulps(a: f64, b: f64) -> u64 {
        if a == b {
            return 0;
        }
        let key = |v: f64| {
            let bits = v.to_bits() as i64;
            if bits < 0 {
                i64::MIN - bits
            } else {
                bits
            }
        };
        key(a).abs_diff(key(b))
    }

    fn angles() -> impl Iterator<Item = f64> {
        let dense = (-200_000..=200_000).map(|i| i as f64 * 1e-4 * std::f64::consts::PI);
        let wide = (-20_000..=20_000).map(|i| i as f64 * 5.123_456_789);
        let special = [
            0.0,
            -0.0,
            1e-300,
            -1e-300,
            1e-8,
            std::f64::consts::FRAC_PI_4,
        ];
        dense.chain(wide).chain(special)
    }

    #[test]
    fn within_two_ulp_of_libm_or_1e_16_absolute() {
        for x in angles() {
            let (s, c) = sin_cos(x);
            let (ls, lc) = x.sin_cos();
            for (ours, libm) in [(s, ls), (c, lc)] {
                assert!(
                    ulps(ours, libm) <= 2 || (ours - libm).abs() <= 1e-16,
                    "x = {x:e}: {ours:e} against libm's {libm:e}"
                );
            }
        }
    }

    #[test]
    fn the_sine_and_cosine_of_a_sum_are_within_1e_15_of_libm_s() {
        // A heading and a bearing each in (−π, π].
        let headings = (-40..=40).map(|i| i as f64 * 0.078_539_816_3);
        for a in headings {
            for b in (-300..=300).map(|i| i as f64 * 0.010_471_975_5) {
                let (s, c) = sin_cos_of_sum(sin_cos(a), sin_cos(b));
                let (ls, lc) = (a + b).sin_cos();
                for (ours, libm) in [(s, ls), (c, lc)] {
                    assert!(
                        (ours - libm).abs() <= 1e-15,
                        "{a} + {b}: {ours:e} against {libm:e}"
                    );
                }
            }
        }
    }

    #[test]
    fn lanes_give_the_bits_of_one_angle_at_a_time() {
        let all: Vec<f64> = angles().chain([1e12, -3e40, f64::NAN]).collect();
        for group in all.chunks(LANES) {
            let mut x = [0.25; LANES];
            x[..group.len()].copy_from_slice(group);
            let (s, c) = sin_cos_lanes(x);
            for i in 0..LANES {
                let (s1, c1) = sin_cos(x[i]);
                assert_eq!(s[i].to_bits(), s1.to_bits(), "sin {:e}", x[i]);
                assert_eq!(c[i].to_bits(), c1.to_bits(), "cos {:e}", x[i]);
            }
        }
    }

    #[test]
    fn lanes_group_every_item_once_in_order() {
        for n in 0..10 {
            let mut items: Vec<usize> = (0..n).collect();
            let mut seen = Vec::new();
            for mut group in lanes(items.iter_mut()) {
                assert!(group[0].is_some());
                seen.extend(group.iter_mut().flatten().map(|v| {
                    **v += 100;
                    **v - 100
                }));
            }
            assert_eq!(seen, (0..n).collect::<Vec<_>>());
            assert!(items.iter().enumerate().all(|(i, v)| *v == i + 100));
        }
    }

    #[test]
    fn sines_of_lanes_give_the_bits_of_sin_cos_on_both_paths() {
        // Steering-sized angles (the path without reduction), the bound, and groups with one
        // large angle (the full path).
        let small = (-7_800..7_800).map(|i| i as f64 * 1e-4);
        let all: Vec<f64> = small
            .chain([
                0.0,
                -0.0,
                1e-300,
                SMALL,
                -SMALL,
                0.779_999_999_999,
                2.5,
                -40.0,
            ])
            .collect();
        for group in all.chunks(LANES) {
            let mut x = [0.1; LANES];
            x[..group.len()].copy_from_slice(group);
            let s = sin_lanes(x);
            for i in 0..LANES {
                assert_eq!(s[i].to_bits(), sin_cos(x[i]).0.to_bits(), "sin {:e}", x[i]);
            }
        }
    }

    #[test]
    fn signs_zeros_and_non_finite_angles() {
        assert_eq!(sin_cos(0.0), (0.0, 1.0));
        assert!(sin_cos(-0.0).0.is_sign_negative());
        assert_eq!(sin_cos(1e12), 1e12f64.sin_cos());
        for x in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let (s, c) = sin_cos(x);
            assert!(s.is_nan() && c.is_nan(), "{x}");
            let (s, c) = sin_cos_lanes([x, 0.0, x, 1.0]);
            assert!(s[0].is_nan() && c[2].is_nan() && s[1] == 0.0 && c[3] == 1f64.cos());
        }
    }
}
