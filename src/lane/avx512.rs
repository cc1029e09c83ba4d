//! [`F16Avx512`]: sixteen lanes in one AVX-512 register, for kernels that
//! [`simd_kernel_avx512!`](super::simd_kernel_avx512) compiles for AVX-512F.
//!
//! Every operation is, lane by lane, the one `wide::f32x8` performs in the baseline (SSE2)
//! build (the same IEEE operations, no FMA, the same integer tricks; see `avx2.rs`), so a
//! kernel gives bit-identical results with any of the lane types (tested below and in
//! `tests/simd.rs`). AVX-512F alone: float bit operations go through the integer forms
//! (`vpandd`, `vpxord`), which AVX-512F has and the float ones (AVX-512DQ) need not be.
//!
//! Soundness: an `F16Avx512` may only be made and used on a CPU with AVX-512F. The type is
//! private to the crate, and its only users are the `avx512` functions that
//! `simd_kernel_avx512!` defines and calls after [`has_avx512`](super::has_avx512) said yes.

use super::Lane;
use std::arch::x86_64::*;
use std::ops::{Add, Div, Mul, Neg, Sub};

#[derive(Clone, Copy, Debug)]
pub struct F16Avx512(__m512);

/// Runs AVX-512 intrinsics. SAFETY (for every use in this file): see the module's soundness
/// note; the intrinsics touch no memory except the arrays passed to loads and stores.
macro_rules! avx {
    ($e:expr) => {
        unsafe { $e }
    };
}

macro_rules! binop {
    ($tr:ident, $f:ident, $intr:ident) => {
        impl $tr for F16Avx512 {
            type Output = F16Avx512;
            #[inline(always)]
            fn $f(self, o: F16Avx512) -> F16Avx512 {
                F16Avx512(avx!($intr(self.0, o.0)))
            }
        }
    };
}
binop!(Add, add, _mm512_add_ps);
binop!(Sub, sub, _mm512_sub_ps);
binop!(Mul, mul, _mm512_mul_ps);
binop!(Div, div, _mm512_div_ps);

#[inline(always)]
fn splat(v: f32) -> __m512 {
    avx!(_mm512_set1_ps(v))
}

#[inline(always)]
fn bits(x: __m512) -> __m512i {
    avx!(_mm512_castps_si512(x))
}

#[inline(always)]
fn float(x: __m512i) -> __m512 {
    avx!(_mm512_castsi512_ps(x))
}

#[inline(always)]
fn and(a: __m512, b: __m512) -> __m512 {
    float(avx!(_mm512_and_si512(bits(a), bits(b))))
}

#[inline(always)]
fn xor(a: __m512, b: __m512) -> __m512 {
    float(avx!(_mm512_xor_si512(bits(a), bits(b))))
}

/// `mask ? t : f` lane by lane.
#[inline(always)]
fn select(mask: __mmask16, t: __m512, f: __m512) -> __m512 {
    avx!(_mm512_mask_blend_ps(mask, f, t))
}

/// All ones in the lanes of `mask`, zero elsewhere.
#[inline(always)]
fn ones(mask: __mmask16) -> __m512i {
    avx!(_mm512_maskz_mov_epi32(mask, _mm512_set1_epi32(-1)))
}

#[inline(always)]
fn is_finite(x: __m512) -> __mmask16 {
    avx!({
        let shifted = _mm512_slli_epi32::<1>(bits(x));
        let exp = _mm512_set1_epi32(0xFF00_0000u32 as i32);
        !_mm512_cmpeq_epi32_mask(_mm512_and_si512(shifted, exp), exp)
    })
}

/// wide's SSE2 `round_int`: `cvtps2dq`, with NaN to 0 and values from 2^31 up to i32::MAX.
#[inline(always)]
fn round_int(x: __m512) -> __m512i {
    avx!({
        let non_nan = _mm512_maskz_mov_ps(_mm512_cmp_ps_mask::<_CMP_EQ_OQ>(x, x), x);
        let flip = ones(_mm512_cmp_ps_mask::<_CMP_GE_OQ>(x, splat(2147483648.0)));
        _mm512_xor_si512(flip, _mm512_cvtps_epi32(non_nan))
    })
}

/// wide's SSE2 `trunc_int` (as `round_int`, truncating).
#[inline(always)]
fn trunc_int(x: __m512) -> __m512i {
    avx!({
        let non_nan = _mm512_maskz_mov_ps(_mm512_cmp_ps_mask::<_CMP_EQ_OQ>(x, x), x);
        let flip = ones(_mm512_cmp_ps_mask::<_CMP_GE_OQ>(x, splat(2147483648.0)));
        _mm512_xor_si512(flip, _mm512_cvttps_epi32(non_nan))
    })
}

/// Rounding to the nearest whole number, ties to even (exceptions suppressed): for the
/// non-negative arguments of `sin_cos` the same as wide's SSE2 `round_ties_even`.
#[inline(always)]
fn round_ties_even(x: __m512) -> __m512 {
    avx!(_mm512_roundscale_ps::<0x08>(x))
}

impl Neg for F16Avx512 {
    type Output = F16Avx512;
    #[inline(always)]
    fn neg(self) -> F16Avx512 {
        F16Avx512(xor(self.0, splat(-0.0)))
    }
}

impl Lane for F16Avx512 {
    const LANES: usize = 16;
    type Array = [f32; 16];
    type IArray = [i32; 16];
    #[inline(always)]
    fn to_i32_array(self) -> [i32; 16] {
        let mut a = [0; 16];
        avx!(_mm512_storeu_si512(
            a.as_mut_ptr().cast(),
            trunc_int(self.0)
        ));
        a
    }
    #[inline(always)]
    fn to_array(self) -> [f32; 16] {
        let mut a = [0.0; 16];
        avx!(_mm512_storeu_ps(a.as_mut_ptr(), self.0));
        a
    }
    #[inline(always)]
    fn from_array(a: [f32; 16]) -> Self {
        F16Avx512(avx!(_mm512_loadu_ps(a.as_ptr())))
    }
    #[inline(always)]
    fn splat(v: f32) -> Self {
        F16Avx512(splat(v))
    }
    #[inline(always)]
    fn max(self, o: Self) -> Self {
        // wide: `o.is_nan().select(self, maxps(self, o))`.
        let m = avx!(_mm512_max_ps(self.0, o.0));
        let o_nan = avx!(_mm512_cmp_ps_mask::<_CMP_UNORD_Q>(o.0, o.0));
        F16Avx512(select(o_nan, self.0, m))
    }
    #[inline(always)]
    fn min(self, o: Self) -> Self {
        let m = avx!(_mm512_min_ps(self.0, o.0));
        let o_nan = avx!(_mm512_cmp_ps_mask::<_CMP_UNORD_Q>(o.0, o.0));
        F16Avx512(select(o_nan, self.0, m))
    }
    #[inline(always)]
    fn frexp(self) -> (Self, Self) {
        avx!({
            let b = bits(self.0);
            let m = _mm512_or_si512(
                _mm512_and_si512(b, _mm512_set1_epi32(0x007f_ffff)),
                _mm512_set1_epi32(0x3f80_0000),
            );
            let e = _mm512_and_si512(_mm512_srli_epi32::<23>(b), _mm512_set1_epi32(0xff));
            (
                F16Avx512(float(m)),
                F16Avx512(_mm512_sub_ps(_mm512_cvtepi32_ps(e), splat(127.0))),
            )
        })
    }
    #[inline(always)]
    fn exp2i(self) -> Self {
        avx!({
            let e = _mm512_add_epi32(trunc_int(self.0), _mm512_set1_epi32(127));
            F16Avx512(float(_mm512_slli_epi32::<23>(e)))
        })
    }
    #[inline(always)]
    fn gt_select(self, o: Self, t: Self, f: Self) -> Self {
        let m = avx!(_mm512_cmp_ps_mask::<_CMP_LT_OQ>(o.0, self.0));
        F16Avx512(select(m, t.0, f.0))
    }
    #[inline(always)]
    fn ge_select(self, o: Self, t: Self, f: Self) -> Self {
        let m = avx!(_mm512_cmp_ps_mask::<_CMP_LE_OQ>(o.0, self.0));
        F16Avx512(select(m, t.0, f.0))
    }
    #[inline(always)]
    fn all_in(self, lo: Self, hi: Self) -> bool {
        let a = avx!(_mm512_cmp_ps_mask::<_CMP_LE_OQ>(lo.0, self.0));
        let b = avx!(_mm512_cmp_ps_mask::<_CMP_LE_OQ>(self.0, hi.0));
        a & b == 0xffff
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        F16Avx512(avx!(_mm512_sqrt_ps(self.0)))
    }
    #[inline(always)]
    #[allow(clippy::excessive_precision)]
    fn sin_cos(self) -> (Self, Self) {
        // wide::f32x8::sin_cos (Agner Fog's vectorclass), step for step, as in `avx2.rs`.
        let dp1 = splat(0.78515625_f32 * 2.0);
        let dp2 = splat(2.4187564849853515625E-4_f32 * 2.0);
        let dp3 = splat(3.77489497744594108E-8_f32 * 2.0);
        let (p0s, p1s, p2s) = (
            splat(-1.6666654611E-1),
            splat(8.3321608736E-3),
            splat(-1.9515295891E-4),
        );
        let (p0c, p1c, p2c) = (
            splat(4.166664568298827E-2),
            splat(-1.388731625493765E-3),
            splat(2.443315711809948E-5),
        );
        let x = self.0;
        avx!({
            let xa = and(x, float(_mm512_set1_epi32(i32::MAX)));
            let y = round_ties_even(_mm512_mul_ps(xa, splat(2.0 / std::f32::consts::PI)));
            let q = round_int(y);
            // mul_neg_add(y, c, b) = b - y * c
            let r = _mm512_sub_ps(xa, _mm512_mul_ps(y, dp1));
            let r = _mm512_sub_ps(r, _mm512_mul_ps(y, dp2));
            let r = _mm512_sub_ps(r, _mm512_mul_ps(y, dp3));
            let x2 = _mm512_mul_ps(r, r);
            // polynomial_2!(v, c0, c1, c2) = (v * v) * c2 + (v * c1 + c0)
            let poly = |v: __m512, c0: __m512, c1: __m512, c2: __m512| {
                _mm512_add_ps(
                    _mm512_mul_ps(_mm512_mul_ps(v, v), c2),
                    _mm512_add_ps(_mm512_mul_ps(v, c1), c0),
                )
            };
            let s = _mm512_add_ps(
                _mm512_mul_ps(poly(x2, p0s, p1s, p2s), _mm512_mul_ps(r, x2)),
                r,
            );
            let c = _mm512_add_ps(
                _mm512_mul_ps(poly(x2, p0c, p1c, p2c), _mm512_mul_ps(x2, x2)),
                _mm512_sub_ps(splat(1.0), _mm512_mul_ps(splat(0.5), x2)),
            );
            let one_i = _mm512_set1_epi32(1);
            // Lanes where q is odd swap sine and cosine.
            let swap = _mm512_test_epi32_mask(q, one_i);
            let overflow = _mm512_cmpgt_epi32_mask(q, _mm512_set1_epi32(0x0200_0000));
            let overflow = overflow & is_finite(xa);
            let s = select(overflow, splat(0.0), s);
            let c = select(overflow, splat(1.0), c);
            let sin1 = select(swap, c, s);
            let sign_sin = _mm512_xor_si512(_mm512_slli_epi32::<30>(q), bits(x));
            let sign_sin = and(float(sign_sin), splat(-0.0));
            let sin1 = xor(sin1, sign_sin);
            let cos1 = select(swap, s, c);
            let sign_cos = _mm512_slli_epi32::<30>(_mm512_and_si512(
                _mm512_add_epi32(q, one_i),
                _mm512_set1_epi32(2),
            ));
            let cos1 = xor(cos1, float(sign_cos));
            let finite = is_finite(x);
            let nan = splat(f32::NAN);
            (
                F16Avx512(select(finite, sin1, nan)),
                F16Avx512(select(finite, cos1, nan)),
            )
        })
    }
    #[inline(always)]
    fn floor(self) -> Self {
        // Round down, exceptions suppressed: IEEE floor, as the other lane types give it.
        F16Avx512(avx!(_mm512_roundscale_ps::<0x09>(self.0)))
    }
    #[inline(always)]
    fn abs(self) -> Self {
        F16Avx512(and(self.0, float(avx!(_mm512_set1_epi32(i32::MAX)))))
    }
}

#[cfg(test)]
mod tests {
    use super::super::F8;
    use super::*;

    /// Every [`Lane`] operation of the baseline eight-lane type and of `F16Avx512` (its two
    /// halves) on the same inputs, bit for bit.
    #[target_feature(enable = "avx512f")]
    fn compare_all(a: [f32; 16], b: [f32; 16]) {
        let half = |v: [f32; 16], h: usize| -> [f32; 8] { std::array::from_fn(|k| v[h * 8 + k]) };
        let (xa, ya) = (F16Avx512::from_array(a), F16Avx512::from_array(b));
        let (x, y) = (
            [F8::new(half(a, 0)), F8::new(half(a, 1))],
            [F8::new(half(b, 0)), F8::new(half(b, 1))],
        );
        let same = |p: [F8; 2], q: F16Avx512, what: &str| {
            let want: Vec<u32> = p
                .iter()
                .flat_map(|v| v.to_array())
                .map(f32::to_bits)
                .collect();
            let got: Vec<u32> = q.to_array().iter().map(|v| v.to_bits()).collect();
            assert_eq!(want, got, "{what} {a:?} {b:?}");
        };
        let both = |f: &dyn Fn(F8, F8) -> F8| [f(x[0], y[0]), f(x[1], y[1])];
        same(both(&|p, q| p + q), xa + ya, "add");
        same(both(&|p, q| p - q), xa - ya, "sub");
        same(both(&|p, q| p * q), xa * ya, "mul");
        same(both(&|p, q| p / q), xa / ya, "div");
        same(both(&|p, _| -p), -xa, "neg");
        same(both(&|p, q| Lane::max(p, q)), Lane::max(xa, ya), "max");
        same(both(&|p, q| Lane::min(p, q)), Lane::min(xa, ya), "min");
        same(
            both(&|p, q| p.gt_select(q, p, q)),
            xa.gt_select(ya, xa, ya),
            "gt_select",
        );
        same(
            both(&|p, q| p.ge_select(q, q, p)),
            xa.ge_select(ya, ya, xa),
            "ge_select",
        );
        same(both(&|p, _| p.frexp().0), xa.frexp().0, "frexp mantissa");
        same(both(&|p, _| p.frexp().1), xa.frexp().1, "frexp exponent");
        same(
            both(&|p, _| Lane::floor(p).exp2i()),
            Lane::floor(xa).exp2i(),
            "exp2i",
        );
        same(both(&|p, _| Lane::sqrt(p)), Lane::sqrt(xa), "sqrt");
        same(both(&|p, _| Lane::abs(p)), Lane::abs(xa), "abs");
        same(both(&|p, _| Lane::floor(p)), Lane::floor(xa), "floor");
        same(both(&|p, _| Lane::sin_cos(p).0), Lane::sin_cos(xa).0, "sin");
        same(both(&|p, _| Lane::sin_cos(p).1), Lane::sin_cos(xa).1, "cos");
        let ints: Vec<i32> = a.iter().map(|&v| v as i32).collect();
        assert_eq!(xa.to_i32_array().to_vec(), ints, "to_i32_array {a:?}");
        let ay = Lane::abs(ya);
        let ayh = [Lane::abs(y[0]), Lane::abs(y[1])];
        let ranges = [
            (
                xa - ay,
                xa + ay,
                [x[0] - ayh[0], x[1] - ayh[1]],
                [x[0] + ayh[0], x[1] + ayh[1]],
            ),
            (ya, xa, y, x),
            (xa, xa, x, x),
        ];
        for (lo, hi, l8, h8) in ranges {
            let want = x[0].all_in(l8[0], h8[0]) && x[1].all_in(l8[1], h8[1]);
            assert_eq!(xa.all_in(lo, hi), want, "all_in {a:?}");
        }
    }

    #[test]
    fn avx512_lanes_equal_baseline_lanes_bit_for_bit() {
        if !std::is_x86_feature_detected!("avx512f") {
            eprintln!("no AVX-512F on this CPU: nothing to compare");
            return;
        }
        let special = [
            0.0,
            -0.0,
            0.5,
            -0.5,
            1.5,
            -2.5,
            1e-30,
            f32::MAX,
            f32::MIN,
            3e9,
            -3e9,
            4e7,
            f32::INFINITY,
            f32::NEG_INFINITY,
            f32::NAN,
            2147483648.0,
        ];
        let mut seed = 0x9e37_79b9_7f4a_7c15u64;
        let mut next = || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            seed
        };
        for round in 0..4000 {
            let mut a = [0f32; 16];
            let mut b = [0f32; 16];
            for k in 0..16 {
                let r = next();
                let scale = [1.0, 10.0, 1000.0, 1e6][(r >> 60) as usize % 4];
                a[k] = ((r as u32) as f32 / u32::MAX as f32 * 2.0 - 1.0) * scale;
                b[k] = (((r >> 32) as u32) as f32 / u32::MAX as f32 * 2.0 - 1.0) * scale;
                if round % 8 == 0 {
                    a[k] = special[(r as usize >> 3) % special.len()];
                }
            }
            // SAFETY: AVX-512F is present (checked above).
            unsafe { compare_all(a, b) };
        }
    }
}
