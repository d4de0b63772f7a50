//! atan2 in plain arithmetic (the algorithm of fdlibm/musl's `atan2` and
//! `atan`, error < 1 ulp), inlined where the coupling of eqs. (4)–(5) needs
//! the oscillators' angles: about a third of the instructions of the libm
//! call it replaces (glibc's correctly rounded atan2), which was one of the
//! largest items of a controller step under callgrind. Results differ from
//! libm's by at most an ulp or so (tested), a rounding-level difference.

// The constants are fdlibm's as published (the decimal digits name the exact
// doubles; atan(1)hi is π/4 by design).
#![allow(clippy::excessive_precision, clippy::approx_constant)]

use std::f64::consts::{FRAC_PI_2, PI};

const ATAN_HI: [f64; 4] = [
    4.636_476_090_008_060_935_15e-01, // atan(0.5)hi
    7.853_981_633_974_482_789_99e-01, // atan(1.0)hi
    9.827_937_232_473_290_540_82e-01, // atan(1.5)hi
    1.570_796_326_794_896_558_00e+00, // atan(inf)hi
];
const ATAN_LO: [f64; 4] = [
    2.269_877_745_296_168_709_24e-17,
    3.061_616_997_868_383_017_93e-17,
    1.390_331_103_123_099_845_16e-17,
    6.123_233_995_736_766_035_87e-17,
];
const AT: [f64; 11] = [
    3.333_333_333_333_293_180_27e-01,
    -1.999_999_999_987_648_324_76e-01,
    1.428_571_427_250_346_637_11e-01,
    -1.111_111_040_546_235_578_80e-01,
    9.090_887_133_436_506_561_96e-02,
    -7.691_876_205_044_829_994_95e-02,
    6.661_073_137_387_531_206_69e-02,
    -5.833_570_133_790_573_486_45e-02,
    4.976_877_994_615_932_360_17e-02,
    -3.653_157_274_421_691_552_70e-02,
    1.628_582_011_536_578_236_23e-02,
];
const PI_LO: f64 = 1.224_646_799_147_353_177_2e-16;

/// atan(x) for x ≥ 0 (finite or +∞), error < 1 ulp.
#[must_use]
#[inline]
fn atan_positive(x: f64) -> f64 {
    let ix = (x.to_bits() >> 32) as u32;
    if ix >= 0x4410_0000 {
        // |x| ≥ 2^66: π/2 to rounding.
        return ATAN_HI[3];
    }
    let (id, x) = if ix < 0x3fdc_0000 {
        // |x| < 0.4375
        if ix < 0x3e40_0000 {
            // |x| < 2^−27: atan x = x to rounding.
            return x;
        }
        (None, x)
    } else if ix < 0x3fe6_0000 {
        (Some(0), (2.0 * x - 1.0) / (2.0 + x))
    } else if ix < 0x3ff3_0000 {
        (Some(1), (x - 1.0) / (x + 1.0))
    } else if ix < 0x4003_8000 {
        (Some(2), (x - 1.5) / (1.0 + 1.5 * x))
    } else {
        (Some(3), -1.0 / x)
    };
    let z = x * x;
    let w = z * z;
    let s1 = z * (AT[0] + w * (AT[2] + w * (AT[4] + w * (AT[6] + w * (AT[8] + w * AT[10])))));
    let s2 = w * (AT[1] + w * (AT[3] + w * (AT[5] + w * (AT[7] + w * AT[9]))));
    match id {
        None => x - x * (s1 + s2),
        Some(k) => ATAN_HI[k] - ((x * (s1 + s2) - ATAN_LO[k]) - x),
    }
}

/// The angle of (x, y) in (−π, π], as `y.atan2(x)` to within an ulp or so,
/// with the same special cases (signed zeros, infinities, NaN).
#[must_use]
#[inline]
pub fn atan2(y: f64, x: f64) -> f64 {
    if x.is_nan() || y.is_nan() {
        return x + y;
    }
    let negative_y = y.is_sign_negative();
    let negative_x = x.is_sign_negative();
    let signed = |a: f64| if negative_y { -a } else { a };
    if y == 0.0 {
        return if negative_x { signed(PI) } else { y };
    }
    if x == 0.0 {
        return signed(FRAC_PI_2);
    }
    if x.is_infinite() || y.is_infinite() {
        // Rare: left to libm.
        return y.atan2(x);
    }
    let ex = (x.to_bits() >> 52) & 0x7ff;
    let ey = (y.to_bits() >> 52) & 0x7ff;
    if ey > ex + 64 {
        // |y/x| > 2^64.
        return signed(FRAC_PI_2);
    }
    let z = if negative_x && ex > ey + 64 {
        // |y/x| < 2^−64 with x < 0.
        0.0
    } else {
        atan_positive((y / x).abs())
    };
    match (negative_y, negative_x) {
        (false, false) => z,
        (true, false) => -z,
        (false, true) => PI - (z - PI_LO),
        (true, true) => (z - PI_LO) - PI,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Distance in ulps of the same sign.
    fn ulps(a: f64, b: f64) -> u64 {
        if a == b {
            return 0;
        }
        assert_eq!(a.is_sign_negative(), b.is_sign_negative(), "{a} {b}");
        a.to_bits().abs_diff(b.to_bits())
    }

    #[test]
    fn atan2_is_libms_to_an_ulp() {
        // A deterministic spread of points over every quadrant and many scales.
        let mut state = 0x2545_f491_4f6c_dd1d_u64;
        let mut next = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut worst = 0;
        for k in 0..200_000 {
            let scale = 10f64.powi((k % 13) - 6);
            let (x, y) = ((next() - 0.5) * scale, (next() - 0.5) * 1.7 * scale);
            worst = worst.max(ulps(atan2(y, x), y.atan2(x)));
        }
        assert!(worst <= 1, "worst {worst} ulp");
        for (y, x) in [
            (0.0, 1.0),
            (-0.0, 1.0),
            (0.0, -1.0),
            (-0.0, -1.0),
            (1.0, 0.0),
            (-1.0, 0.0),
            (1.0, 1.0),
            (-1.0, -1.0),
            (1e-300, -1.0),
            (-1e300, 1e-300),
            (1.0, f64::INFINITY),
            (f64::INFINITY, -1.0),
        ] {
            assert_eq!(
                atan2(y, x).to_bits(),
                y.atan2(x).to_bits(),
                "atan2({y}, {x})"
            );
        }
        assert!(atan2(f64::NAN, 1.0).is_nan() && atan2(1.0, f64::NAN).is_nan());
    }
}
