//! Scalar math helpers: exact replacements for libm calls that are slow on baseline x86-64.

/// `floor` without a libm call (baseline x86-64 has no rounding instruction). Exact for
/// `|x| < 2^31`; larger or non-finite values fall back to `f32::floor`.
#[inline(always)]
pub fn floor(x: f32) -> f32 {
    if x.abs() < 2.147_483_6e9 {
        let i = x as i32;
        // (-0.0 and the negatives above -1 keep their sign, as IEEE floor's -0.0 does.)
        let f = (i as f32).copysign(x);
        if x < f {
            f - 1.0
        } else {
            f
        }
    } else {
        x.floor()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ulp_err(got: f32, want: f64) -> f64 {
        // Error in units of the f32 spacing at the true value (at least the spacing at 2^-24,
        // so near-zero results are judged in absolute terms).
        let spacing = (want.abs().max(1.0 / 16_777_216.0) as f32).to_bits();
        let ulp = (f32::from_bits(spacing + 1) - f32::from_bits(spacing)) as f64;
        (got as f64 - want).abs() / ulp
    }

    #[test]
    fn small_angle_sin_cos_within_one_ulp() {
        for i in -1000..=1000 {
            let x = i as f32 * 0.00025;
            let (s, c) = crate::lane::sin_cos_poly(x);
            assert!(ulp_err(s, (x as f64).sin()) <= 1.0, "sin({x})");
            assert!(ulp_err(c, (x as f64).cos()) <= 1.0, "cos({x})");
        }
    }

    #[test]
    fn floor_matches_std() {
        for v in [
            -2.5f32, -2.0, -0.0, 0.0, 0.3, 1.0, 7.99, -1e-8, 3.0e9, -3.0e9, -0.5, 8388609.0,
        ] {
            assert_eq!(floor(v).to_bits(), v.floor().to_bits(), "{v}");
        }
    }
}
