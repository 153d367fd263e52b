//! `atan2` for the bearing predictions. The vector is reduced by octants, each with one
//! division: `π/2 − atan(x/y)` above `tan 3π/8`, `π/4 + atan((y−x)/(y+x))` above 0.66. Then
//! Cephes' (S. L. Moshier) rational approximation of `atan` on `[0, 0.66]` applies, and the
//! quadrant is added with `π` in two parts. Every step is one separately rounded IEEE operation,
//! so the bits are the same on every platform; libm's differ between versions. Within 2 ulp of
//! libm (tested). Zeros, infinities, NaN and magnitudes beyond `BOUNDS` go to libm.

use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI};

// The coefficients as Cephes prints them (each rounds to the f64 meant).
#[allow(clippy::excessive_precision)]
const P: [f64; 5] = [
    -8.750_608_600_031_904_122_785e-1,
    -1.615_753_718_733_365_076_637e1,
    -7.500_855_792_314_704_667_340e1,
    -1.228_866_684_490_136_173_410e2,
    -6.485_021_904_942_025_371_773e1,
];
/// The denominator's coefficients below its leading 1.
#[allow(clippy::excessive_precision)]
const Q: [f64; 5] = [
    2.485_846_490_142_306_297_962e1,
    1.650_270_098_316_988_542_046e2,
    4.328_810_604_912_902_668_951e2,
    4.853_903_996_359_136_964_868e2,
    1.945_506_571_482_613_964_425e2,
];
#[allow(clippy::excessive_precision)]
const TAN_3PI_8: f64 = 2.414_213_562_373_095_048_80;
/// `π/2` minus its f64, the low part of the reductions' bases.
#[allow(clippy::excessive_precision)]
const FRAC_PI_2_LO: f64 = 6.123_233_995_736_765_886_130e-17;
/// `π` minus its f64.
const PI_LO: f64 = 2.0 * FRAC_PI_2_LO;

/// Inputs whose magnitudes lie in `BOUNDS` take the fast path: their ratios are normal numbers
/// and their sums finite.
const BOUNDS: (f64, f64) = (1e-150, 1e150);

/// `atan2(y, x)` in `[-π, π]`, the angle of the vector `(x, y)`.
#[inline]
pub(crate) fn atan2(y: f64, x: f64) -> f64 {
    let (ya, xa) = (y.abs(), x.abs());
    let (lo, hi) = BOUNDS;
    // Zeros, infinities, NaN and extreme magnitudes: libm's conventions.
    if !(ya > lo && xa > lo && ya < hi && xa < hi) {
        return y.atan2(x);
    }
    // The angle of (|x|, |y|) in the first quadrant, reduced by octants so that one division
    // gives the polynomial's argument: π/2 − atan(|x|/|y|) when steep,
    // π/4 + atan((|y|−|x|)/(|y|+|x|)) near the diagonal.
    let (base, low, arg) = if ya > TAN_3PI_8 * xa {
        (FRAC_PI_2, FRAC_PI_2_LO, -xa / ya)
    } else if ya > 0.66 * xa {
        (FRAC_PI_4, 0.5 * FRAC_PI_2_LO, (ya - xa) / (ya + xa))
    } else {
        (0.0, 0.0, ya / xa)
    };
    let z = arg * arg;
    let num = (((P[0] * z + P[1]) * z + P[2]) * z + P[3]) * z + P[4];
    let den = ((((z + Q[0]) * z + Q[1]) * z + Q[2]) * z + Q[3]) * z + Q[4];
    let first = base + ((arg * (z * num / den) + arg) + low);
    let angle = if x < 0.0 { (PI - first) + PI_LO } else { first };
    angle.copysign(y)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::trig::tests::ulps;

    /// Points on circles of many radii at many angles, and skewed ratios near the reductions'
    /// bounds, in all four quadrants.
    fn points() -> Vec<(f64, f64)> {
        let mut out = Vec::new();
        for &r in &[1e-200, 1e-9, 0.37, 1.0, 25.0, 3e7, 1e200] {
            for i in 0..40_000 {
                let a = -PI + (i as f64 + 0.5) * (2.0 * PI / 40_000.0);
                out.push((r * a.sin(), r * a.cos()));
            }
        }
        for &t in &[0.66, TAN_3PI_8, 1.0, 1e-300, 1e300, 1e-8, 1e8] {
            for k in -50..=50 {
                let t = t * (1.0 + k as f64 * f64::EPSILON);
                for (sy, sx) in [(1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0)] {
                    out.push((sy * t, sx * 1.0));
                }
            }
        }
        out
    }

    #[test]
    fn within_two_ulp_of_libm() {
        let mut worst = 0;
        for (y, x) in points() {
            let (ours, libm) = (atan2(y, x), y.atan2(x));
            let e = ulps(ours, libm);
            worst = worst.max(e);
            assert!(
                e <= 2,
                "atan2({y:e}, {x:e}) = {ours:e} against libm's {libm:e}"
            );
        }
        assert!(
            worst >= 1,
            "the comparison saw no difference at all: is libm called?"
        );
    }

    #[test]
    fn zeros_infinities_and_nan_are_libms() {
        let special = [
            0.0,
            -0.0,
            1.0,
            -1.0,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
        ];
        for &y in &special {
            for &x in &special {
                let (ours, libm) = (atan2(y, x), y.atan2(x));
                assert!(
                    ours.to_bits() == libm.to_bits() || (ours.is_nan() && libm.is_nan()),
                    "atan2({y}, {x}) = {ours} against {libm}"
                );
            }
        }
        // Ratios that overflow or underflow.
        assert_eq!(atan2(1e300, 1e-300), 1e300f64.atan2(1e-300));
        assert_eq!(atan2(-1e-300, 1e300), (-1e-300f64).atan2(1e300));
        assert_eq!(atan2(1e-300, -1e300), 1e-300f64.atan2(-1e300));
    }

    #[test]
    fn the_half_turn_is_in_the_range() {
        assert_eq!(atan2(1e-17, -1.0), PI);
        assert!(atan2(-1e-17, -1.0) == -PI);
        assert!(atan2(1.0, 1.0) == FRAC_PI_4);
    }
}
