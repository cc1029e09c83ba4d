//! Scalar math helpers shared by the stages: exact replacements for libm calls that are slow
//! on baseline x86-64.

/// `floor` without a libm call (baseline x86-64 has no rounding instruction). Exact for
/// `|x| < 2^31`; larger or non-finite values fall back to `f32::floor`.
#[inline(always)]
pub fn floor(x: f32) -> f32 {
    if x.abs() < 2.147_483_6e9 {
        let i = x as i32;
        let f = i as f32;
        if x < f {
            f - 1.0
        } else {
            f
        }
    } else {
        x.floor()
    }
}

/// `(sin x, cos x)` for `|x| <= 0.25` by Taylor series to degree 9 / 8: the truncation
/// error is below 1e-13, far under `f32` rounding, so results match libm to an ulp. The wave
/// direction jitter angles of both displacement stages lie in `[0, 0.2]`; larger arguments
/// take `f32::sin_cos`.
#[inline(always)]
pub fn sin_cos_small(x: f32) -> (f32, f32) {
    if x.abs() > 0.25 {
        return x.sin_cos();
    }
    let x2 = x * x;
    let s = x * (1.0 - x2 / 6.0 * (1.0 - x2 / 20.0 * (1.0 - x2 / 42.0 * (1.0 - x2 / 72.0))));
    let c = 1.0 - x2 / 2.0 * (1.0 - x2 / 12.0 * (1.0 - x2 / 30.0 * (1.0 - x2 / 56.0)));
    (s, c)
}
