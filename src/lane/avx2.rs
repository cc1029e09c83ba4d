//! [`F8Avx`]: the eight lanes of [`F8`](super::F8) in one AVX register, for kernels that
//! [`simd_kernel!`](super::simd_kernel) compiles for AVX2.
//!
//! Every operation is the one `wide::f32x8` performs in the baseline (SSE2) build, on 256
//! bits instead of two halves of 128 (the same IEEE operations, no FMA, the same integer
//! tricks), so a kernel gives bit-identical results with either type (tested below and in
//! `tests/simd.rs`). The one exception in method, [`Lane::lookup16`], selects table entries
//! with permutes where the baseline indexes lane by lane: the same values either way.
//!
//! Soundness: an `F8Avx` may only be made and used on a CPU with AVX2. The type is private
//! to the crate, and its only users are the `avx2` functions that `simd_kernel!` defines and
//! the AVX2 builds of shading's spans and of the blended pass (`pipeline::shade`,
//! `pipeline::blend`), each called after [`has_avx2`](super::has_avx2) said yes.

use super::Lane;
use std::arch::x86_64::*;
use std::ops::{Add, Div, Mul, Neg, Sub};

#[derive(Clone, Copy, Debug)]
pub struct F8Avx(__m256);

/// Runs AVX intrinsics. SAFETY (for every use in this file): see the module's soundness
/// note; the intrinsics touch no memory except the arrays passed to loads and stores.
macro_rules! avx {
    ($e:expr) => {
        unsafe { $e }
    };
}

macro_rules! binop {
    ($tr:ident, $f:ident, $intr:ident) => {
        impl $tr for F8Avx {
            type Output = F8Avx;
            #[inline(always)]
            fn $f(self, o: F8Avx) -> F8Avx {
                F8Avx(avx!($intr(self.0, o.0)))
            }
        }
    };
}
binop!(Add, add, _mm256_add_ps);
binop!(Sub, sub, _mm256_sub_ps);
binop!(Mul, mul, _mm256_mul_ps);
binop!(Div, div, _mm256_div_ps);

impl Neg for F8Avx {
    type Output = F8Avx;
    #[inline(always)]
    fn neg(self) -> F8Avx {
        F8Avx(avx!(_mm256_xor_ps(self.0, _mm256_set1_ps(-0.0))))
    }
}

#[inline(always)]
fn splat(v: f32) -> __m256 {
    avx!(_mm256_set1_ps(v))
}

#[inline(always)]
fn and(a: __m256, b: __m256) -> __m256 {
    avx!(_mm256_and_ps(a, b))
}

/// `mask ? t : f` for all-ones / all-zeros lane masks.
#[inline(always)]
fn select(mask: __m256, t: __m256, f: __m256) -> __m256 {
    avx!(_mm256_blendv_ps(f, t, mask))
}

#[inline(always)]
fn is_finite(x: __m256) -> __m256 {
    avx!({
        let shifted = _mm256_slli_epi32::<1>(_mm256_castps_si256(x));
        let exp = _mm256_set1_epi32(0xFF00_0000u32 as i32);
        let inf = _mm256_cmpeq_epi32(_mm256_and_si256(shifted, exp), exp);
        _mm256_castsi256_ps(_mm256_xor_si256(inf, _mm256_set1_epi32(-1)))
    })
}

/// wide's SSE2 `round_int`: `cvtps2dq`, with NaN to 0 and values from 2^31 up to i32::MAX.
#[inline(always)]
fn round_int(x: __m256) -> __m256i {
    avx!({
        let non_nan = and(x, _mm256_cmp_ps::<_CMP_EQ_OQ>(x, x));
        let flip = _mm256_castps_si256(_mm256_cmp_ps::<_CMP_GE_OQ>(x, splat(2147483648.0)));
        _mm256_xor_si256(flip, _mm256_cvtps_epi32(non_nan))
    })
}

/// wide's SSE2 `trunc_int` (as `round_int`, truncating).
#[inline(always)]
fn trunc_int(x: __m256) -> __m256i {
    avx!({
        let non_nan = and(x, _mm256_cmp_ps::<_CMP_EQ_OQ>(x, x));
        let flip = _mm256_castps_si256(_mm256_cmp_ps::<_CMP_GE_OQ>(x, splat(2147483648.0)));
        _mm256_xor_si256(flip, _mm256_cvttps_epi32(non_nan))
    })
}

/// Rounding to the nearest whole number, ties to even: for the non-negative arguments of
/// `sin_cos` the same as wide's SSE2 `round_ties_even` (through `cvtps2dq`, keeping `x`
/// where that overflows), in one instruction.
#[inline(always)]
fn round_ties_even(x: __m256) -> __m256 {
    avx!(_mm256_round_ps::<
        { _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC },
    >(x))
}

impl Lane for F8Avx {
    const LANES: usize = 8;
    type Array = [f32; 8];
    type IArray = [i32; 8];
    #[inline(always)]
    fn to_i32_array(self) -> [i32; 8] {
        let mut a = [0; 8];
        avx!(_mm256_storeu_si256(
            a.as_mut_ptr().cast(),
            trunc_int(self.0)
        ));
        a
    }
    #[inline(always)]
    fn to_array(self) -> [f32; 8] {
        let mut a = [0.0; 8];
        avx!(_mm256_storeu_ps(a.as_mut_ptr(), self.0));
        a
    }
    #[inline(always)]
    fn from_array(a: [f32; 8]) -> Self {
        F8Avx(avx!(_mm256_loadu_ps(a.as_ptr())))
    }
    #[inline(always)]
    fn splat(v: f32) -> Self {
        F8Avx(splat(v))
    }
    #[inline(always)]
    fn max(self, o: Self) -> Self {
        // wide: `o.is_nan().select(self, maxps(self, o))`.
        let m = avx!(_mm256_max_ps(self.0, o.0));
        let o_nan = avx!(_mm256_cmp_ps::<_CMP_UNORD_Q>(o.0, o.0));
        F8Avx(select(o_nan, self.0, m))
    }
    #[inline(always)]
    fn min(self, o: Self) -> Self {
        // wide: `o.is_nan().select(self, minps(self, o))`.
        let m = avx!(_mm256_min_ps(self.0, o.0));
        let o_nan = avx!(_mm256_cmp_ps::<_CMP_UNORD_Q>(o.0, o.0));
        F8Avx(select(o_nan, self.0, m))
    }
    #[inline(always)]
    fn frexp(self) -> (Self, Self) {
        avx!({
            let b = _mm256_castps_si256(self.0);
            let m = _mm256_or_si256(
                _mm256_and_si256(b, _mm256_set1_epi32(0x007f_ffff)),
                _mm256_set1_epi32(0x3f80_0000),
            );
            let e = _mm256_and_si256(_mm256_srli_epi32::<23>(b), _mm256_set1_epi32(0xff));
            (
                F8Avx(_mm256_castsi256_ps(m)),
                F8Avx(_mm256_sub_ps(_mm256_cvtepi32_ps(e), splat(127.0))),
            )
        })
    }
    #[inline(always)]
    fn exp2i(self) -> Self {
        avx!({
            let e = _mm256_add_epi32(trunc_int(self.0), _mm256_set1_epi32(127));
            F8Avx(_mm256_castsi256_ps(_mm256_slli_epi32::<23>(e)))
        })
    }
    #[inline(always)]
    fn gt_select(self, o: Self, t: Self, f: Self) -> Self {
        let m = avx!(_mm256_cmp_ps::<_CMP_LT_OQ>(o.0, self.0));
        F8Avx(select(m, t.0, f.0))
    }
    #[inline(always)]
    fn ge_select(self, o: Self, t: Self, f: Self) -> Self {
        let m = avx!(_mm256_cmp_ps::<_CMP_LE_OQ>(o.0, self.0));
        F8Avx(select(m, t.0, f.0))
    }
    #[inline(always)]
    fn lookup16(table: &[f32; 16], idx: &[i32; 8]) -> Self {
        avx!({
            let i = _mm256_loadu_si256(idx.as_ptr().cast());
            // Each half's entry by the low three bits, then the half by bit 3 (moved to the
            // sign bit, which the blend reads).
            let lo = _mm256_permutevar8x32_ps(_mm256_loadu_ps(table.as_ptr()), i);
            let hi = _mm256_permutevar8x32_ps(_mm256_loadu_ps(table[8..].as_ptr()), i);
            F8Avx(_mm256_blendv_ps(
                lo,
                hi,
                _mm256_castsi256_ps(_mm256_slli_epi32::<28>(i)),
            ))
        })
    }
    #[inline(always)]
    fn all_in(self, lo: Self, hi: Self) -> bool {
        let a = avx!(_mm256_cmp_ps::<_CMP_LE_OQ>(lo.0, self.0));
        let b = avx!(_mm256_cmp_ps::<_CMP_LE_OQ>(self.0, hi.0));
        avx!(_mm256_movemask_ps(_mm256_and_ps(a, b))) == 0xff
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        F8Avx(avx!(_mm256_sqrt_ps(self.0)))
    }
    #[inline(always)]
    #[allow(clippy::excessive_precision)]
    fn sin_cos(self) -> (Self, Self) {
        // wide::f32x8::sin_cos (Agner Fog's vectorclass), step for step.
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
            let xa = and(x, _mm256_castsi256_ps(_mm256_set1_epi32(i32::MAX)));
            let y = round_ties_even(_mm256_mul_ps(xa, splat(2.0 / std::f32::consts::PI)));
            let q = round_int(y);
            // mul_neg_add(y, c, b) = b - y * c
            let r = _mm256_sub_ps(xa, _mm256_mul_ps(y, dp1));
            let r = _mm256_sub_ps(r, _mm256_mul_ps(y, dp2));
            let r = _mm256_sub_ps(r, _mm256_mul_ps(y, dp3));
            let x2 = _mm256_mul_ps(r, r);
            // polynomial_2!(v, c0, c1, c2) = (v * v) * c2 + (v * c1 + c0)
            let poly = |v: __m256, c0: __m256, c1: __m256, c2: __m256| {
                _mm256_add_ps(
                    _mm256_mul_ps(_mm256_mul_ps(v, v), c2),
                    _mm256_add_ps(_mm256_mul_ps(v, c1), c0),
                )
            };
            let s = _mm256_add_ps(
                _mm256_mul_ps(poly(x2, p0s, p1s, p2s), _mm256_mul_ps(r, x2)),
                r,
            );
            let c = _mm256_add_ps(
                _mm256_mul_ps(poly(x2, p0c, p1c, p2c), _mm256_mul_ps(x2, x2)),
                _mm256_sub_ps(splat(1.0), _mm256_mul_ps(splat(0.5), x2)),
            );
            let one_i = _mm256_set1_epi32(1);
            let swap = _mm256_xor_si256(
                _mm256_cmpeq_epi32(_mm256_and_si256(q, one_i), _mm256_setzero_si256()),
                _mm256_set1_epi32(-1),
            );
            let swap = _mm256_castsi256_ps(swap);
            let overflow =
                _mm256_castsi256_ps(_mm256_cmpgt_epi32(q, _mm256_set1_epi32(0x0200_0000)));
            let overflow = and(overflow, is_finite(xa));
            let s = select(overflow, splat(0.0), s);
            let c = select(overflow, splat(1.0), c);
            let sin1 = select(swap, c, s);
            let sign_sin = _mm256_xor_si256(_mm256_slli_epi32::<30>(q), _mm256_castps_si256(x));
            let sign_sin = and(_mm256_castsi256_ps(sign_sin), splat(-0.0));
            let sin1 = _mm256_xor_ps(sin1, sign_sin);
            let cos1 = select(swap, s, c);
            let sign_cos = _mm256_slli_epi32::<30>(_mm256_and_si256(
                _mm256_add_epi32(q, one_i),
                _mm256_set1_epi32(2),
            ));
            let cos1 = _mm256_xor_ps(cos1, _mm256_castsi256_ps(sign_cos));
            let finite = is_finite(x);
            let nan = splat(f32::NAN);
            (
                F8Avx(select(finite, sin1, nan)),
                F8Avx(select(finite, cos1, nan)),
            )
        })
    }
    #[inline(always)]
    fn floor(self) -> Self {
        // One instruction; F8's emulation gives the same bits for every input.
        F8Avx(avx!(_mm256_floor_ps(self.0)))
    }
    #[inline(always)]
    fn abs(self) -> Self {
        F8Avx(and(
            self.0,
            avx!(_mm256_castsi256_ps(_mm256_set1_epi32(i32::MAX))),
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::super::F8;
    use super::*;

    /// Every [`Lane`] operation of both eight-lane types on the same inputs, bit for bit.
    #[target_feature(enable = "avx2")]
    fn compare_all(a: [f32; 8], b: [f32; 8]) {
        let (x, y) = (F8::new(a), F8::new(b));
        let (xa, ya) = (F8Avx::from_array(a), F8Avx::from_array(b));
        let bits = |v: [f32; 8]| v.map(f32::to_bits);
        let same = |p: F8, q: F8Avx, what: &str| {
            assert_eq!(bits(p.to_array()), bits(q.to_array()), "{what} {a:?} {b:?}");
        };
        same(x + y, xa + ya, "add");
        same(x - y, xa - ya, "sub");
        same(x * y, xa * ya, "mul");
        same(x / y, xa / ya, "div");
        same(-x, -xa, "neg");
        same(Lane::max(x, y), Lane::max(xa, ya), "max");
        same(Lane::min(x, y), Lane::min(xa, ya), "min");
        let ((m, e), (ma, ea)) = (x.frexp(), xa.frexp());
        same(m, ma, "frexp mantissa");
        same(e, ea, "frexp exponent");
        same(Lane::floor(x).exp2i(), Lane::floor(xa).exp2i(), "exp2i");
        // The one-lane forms: the same values lane by lane.
        for k in 0..8 {
            let one = |v: F8| v.to_array()[k].to_bits();
            let (p, q) = (a[k], b[k]);
            assert_eq!(
                Lane::max(p, q).to_bits(),
                one(Lane::max(x, y)),
                "max {p} {q}"
            );
            assert_eq!(
                Lane::min(p, q).to_bits(),
                one(Lane::min(x, y)),
                "min {p} {q}"
            );
            let (ms, es) = p.frexp();
            assert_eq!((ms.to_bits(), es.to_bits()), (one(m), one(e)), "frexp {p}");
            let f = Lane::floor(x);
            assert_eq!(
                Lane::floor(p).exp2i().to_bits(),
                one(f.exp2i()),
                "exp2i {p}"
            );
        }
        same(x.gt_select(y, x, y), xa.gt_select(ya, xa, ya), "gt_select");
        same(x.ge_select(y, y, x), xa.ge_select(ya, ya, xa), "ge_select");
        let ints = a.map(|v| v as i32);
        assert_eq!(x.to_i32_array(), ints, "to_i32_array {a:?}");
        assert_eq!(xa.to_i32_array(), ints, "to_i32_array {a:?}");
        let avx = |v: F8| F8Avx::from_array(v.to_array());
        let ay = Lane::abs(y);
        for (lo, hi) in [(x - ay, x + ay), (y, x), (x, x), (ay, ay + x)] {
            let (l, h) = (lo.to_array(), hi.to_array());
            let want = (0..8).all(|k| l[k] <= a[k] && a[k] <= h[k]);
            assert_eq!(x.all_in(lo, hi), want, "all_in {a:?} {l:?} {h:?}");
            assert_eq!(
                xa.all_in(avx(lo), avx(hi)),
                want,
                "all_in {a:?} {l:?} {h:?}"
            );
        }
        // Table lookups by any index (negative, above 15: the low four bits count), against
        // indexing lane by lane.
        let table: [f32; 16] = std::array::from_fn(|k| k as f32 * 0.5 - 3.0 + a[k % 8]);
        let idx = a.map(|v| v.to_bits() as i32 >> (v.to_bits() % 13));
        let want = idx.map(|i| table[(i & 15) as usize].to_bits());
        assert_eq!(
            bits(F8::lookup16(&table, &idx).to_array()),
            want,
            "lookup16 {idx:?}"
        );
        assert_eq!(
            bits(F8Avx::lookup16(&table, &idx).to_array()),
            want,
            "lookup16 {idx:?}"
        );
        same(Lane::sqrt(x), Lane::sqrt(xa), "sqrt");
        same(Lane::abs(x), Lane::abs(xa), "abs");
        same(Lane::floor(x), Lane::floor(xa), "floor");
        let (s, c) = Lane::sin_cos(x);
        let (sa, ca) = Lane::sin_cos(xa);
        same(s, sa, "sin");
        same(c, ca, "cos");
    }

    #[test]
    fn avx_lanes_equal_baseline_lanes_bit_for_bit() {
        if !std::is_x86_feature_detected!("avx2") {
            eprintln!("no AVX2 on this CPU: nothing to compare");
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
            let mut a = [0f32; 8];
            let mut b = [0f32; 8];
            for k in 0..8 {
                let r = next();
                let scale = [1.0, 10.0, 1000.0, 1e6][(r >> 60) as usize % 4];
                a[k] = ((r as u32) as f32 / u32::MAX as f32 * 2.0 - 1.0) * scale;
                b[k] = (((r >> 32) as u32) as f32 / u32::MAX as f32 * 2.0 - 1.0) * scale;
                if round % 8 == 0 {
                    a[k] = special[(r as usize >> 3) % special.len()];
                }
            }
            // SAFETY: AVX2 is present (checked above).
            unsafe { compare_all(a, b) };
        }
    }
}
