//! Lanes: the float operations the shaders need, for one value ([`f32`]) or eight at once
//! ([`F8`], `wide::f32x8`: SSE2 on baseline x86-64, NEON on aarch64, AVX where the build
//! enables it). A shader written over [`Lane`] is one formula that runs either way; the
//! vertex stage runs the ocean eight vertices at a time.
//!
//! Kernels written over [`Lane`] can also run as `F8Avx` (one 256-bit AVX register, in
//! `lane/avx2.rs`): the crate's `simd_kernel!` macro defines a function that picks, at run time, the build
//! compiled for AVX2 where the CPU has it, and the baseline build elsewhere. `F8Avx`
//! performs exactly the operations `F8` performs, so both give bit-identical results.
//!
//! Kernels over long runs (the ocean's vertex rows and their stage-1 heights) also run as
//! `F16Avx512` (sixteen lanes in one AVX-512 register, `lane/avx512.rs`) through
//! `simd_kernel_avx512!`, bit-identical again. Measured: the vertex stage 7 % faster on an
//! AVX-512 machine with stage 2 alone in sixteen lanes (stage 1 was slower there, its noise
//! falling to per-lane lookups more often); on the Zen 5 machine of 2026-12-25 stage 1 in
//! sixteen lanes too took vertex:ocean 0.957x as long on one thread (15 runs).
//!
//! The one-lane and eight-lane implementations round differently only in `sin`/`cos` (libm for `f32`, Agner Fog's
//! vector polynomials for `F8`, both within about 2 ulp), so a frame uses one of them
//! throughout and stays deterministic.

use std::ops::{Add, Div, Mul, Neg, Sub};
use std::sync::atomic::{AtomicBool, Ordering};
use wide::f32x8;

#[cfg(target_arch = "x86_64")]
mod avx2;
#[cfg(target_arch = "x86_64")]
mod avx512;
#[cfg(target_arch = "x86_64")]
pub(crate) use avx2::F8Avx;
#[cfg(target_arch = "x86_64")]
pub(crate) use avx512::F16Avx512;

static BASELINE_ONLY: AtomicBool = AtomicBool::new(false);
static NO_AVX512: AtomicBool = AtomicBool::new(false);

/// Makes `simd_kernel!` functions run their baseline build even where AVX2 exists (for
/// tests and comparisons: every build gives the same results).
pub fn set_baseline_only(on: bool) {
    BASELINE_ONLY.store(on, Ordering::Relaxed);
}

/// Makes `simd_kernel_avx512!` functions run their AVX2 (or baseline) build even where
/// AVX-512 exists (for tests and comparisons).
pub fn set_no_avx512(on: bool) {
    NO_AVX512.store(on, Ordering::Relaxed);
}

/// Whether `simd_kernel_avx512!` functions take their AVX-512 build: the CPU has AVX-512F
/// (checked once) and neither [`set_baseline_only`] nor [`set_no_avx512`] is on. Always
/// false off x86-64.
pub fn has_avx512() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        static AVX512: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
        !BASELINE_ONLY.load(Ordering::Relaxed)
            && !NO_AVX512.load(Ordering::Relaxed)
            && *AVX512.get_or_init(|| std::is_x86_feature_detected!("avx512f"))
    }
    #[cfg(not(target_arch = "x86_64"))]
    false
}

/// Whether `simd_kernel!` functions take their AVX2 build: the CPU has AVX2 (checked
/// once) and [`set_baseline_only`] is off. Always false off x86-64.
pub fn has_avx2() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        static AVX2: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
        !BASELINE_ONLY.load(Ordering::Relaxed)
            && *AVX2.get_or_init(|| std::is_x86_feature_detected!("avx2"))
    }
    #[cfg(not(target_arch = "x86_64"))]
    false
}

/// Whether code that counts bits may take a build with the POPCNT instruction (one
/// instruction where the baseline's `count_ones` is some fifteen): as [`has_avx2`], and the
/// CPU has POPCNT (every AVX2 CPU does; checked once).
pub fn has_popcnt() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        static POPCNT: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
        has_avx2() && *POPCNT.get_or_init(|| std::is_x86_feature_detected!("popcnt"))
    }
    #[cfg(not(target_arch = "x86_64"))]
    false
}

/// Runs `f` (inlined here) built with the POPCNT instruction.
///
/// # Safety
/// The CPU must have POPCNT ([`has_popcnt`]).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "popcnt")]
pub fn with_popcnt<R>(f: impl FnOnce() -> R) -> R {
    f()
}

/// `simd_kernel!(fn name(args) => kernel)` defines `fn name(args)`, which runs
/// `kernel::<F8Avx>(args)` compiled for AVX2 where [`has_avx2`], and `kernel::<F8>(args)`
/// otherwise. `kernel` must be `#[inline(always)]` and generic over its [`Lane`] type, so
/// that its whole body is compiled inside the AVX2 function.
macro_rules! simd_kernel {
    ($(#[$m:meta])* $vis:vis fn $name:ident($($a:ident: $t:ty),* $(,)?) => $kernel:ident) => {
        $(#[$m])*
        $vis fn $name($($a: $t),*) {
            #[cfg(target_arch = "x86_64")]
            {
                #[target_feature(enable = "avx2")]
                fn avx2($($a: $t),*) {
                    $kernel::<$crate::lane::F8Avx>($($a),*)
                }
                if $crate::lane::has_avx2() {
                    // SAFETY: the CPU supports AVX2 (run-time check in `has_avx2`).
                    unsafe { avx2($($a),*) };
                    return;
                }
            }
            $kernel::<$crate::lane::F8>($($a),*)
        }
    };
}
pub(crate) use simd_kernel;

/// [`simd_kernel!`] with one more build: `kernel::<F16Avx512>` (sixteen lanes) compiled for
/// AVX-512F where [`has_avx512`], then AVX2, then the baseline. For kernels whose work comes
/// in long runs (grid rows); the fragment shaders' batches of eight stay with
/// [`simd_kernel!`].
macro_rules! simd_kernel_avx512 {
    ($(#[$m:meta])* $vis:vis fn $name:ident($($a:ident: $t:ty),* $(,)?) => $kernel:ident) => {
        $(#[$m])*
        $vis fn $name($($a: $t),*) {
            #[cfg(target_arch = "x86_64")]
            {
                #[target_feature(enable = "avx512f")]
                fn avx512($($a: $t),*) {
                    $kernel::<$crate::lane::F16Avx512>($($a),*)
                }
                if $crate::lane::has_avx512() {
                    // SAFETY: the CPU supports AVX-512F (run-time check in `has_avx512`).
                    unsafe { avx512($($a),*) };
                    return;
                }
                #[target_feature(enable = "avx2")]
                fn avx2($($a: $t),*) {
                    $kernel::<$crate::lane::F8Avx>($($a),*)
                }
                if $crate::lane::has_avx2() {
                    // SAFETY: the CPU supports AVX2 (run-time check in `has_avx2`).
                    unsafe { avx2($($a),*) };
                    return;
                }
            }
            $kernel::<$crate::lane::F8>($($a),*)
        }
    };
}
pub(crate) use simd_kernel_avx512;

/// Eight `f32` lanes.
pub type F8 = f32x8;

/// The float operations of the shaders, lane by lane.
pub trait Lane:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
{
    const LANES: usize;
    /// The lanes as an array (`[f32; LANES]`).
    type Array: Copy + Default + AsRef<[f32]> + AsMut<[f32]>;
    fn to_array(self) -> Self::Array;
    fn from_array(a: Self::Array) -> Self;
    /// The lanes as `i32` (`[i32; LANES]`).
    type IArray: Copy + Default + AsRef<[i32]> + AsMut<[i32]>;
    /// Each lane `as i32` (truncating toward zero, saturating, NaN to 0), converted in lanes:
    /// per-lane table lookups start from these, where converting lane by lane cost a
    /// scalar conversion and range fix per value.
    fn to_i32_array(self) -> Self::IArray;
    fn splat(v: f32) -> Self;
    /// Lane by lane the greater value, and `self` where `o` is NaN (as SSE's `maxps` with
    /// wide's NaN fix).
    fn max(self, o: Self) -> Self;
    /// Lane by lane the lesser value, and `self` where `o` is NaN.
    fn min(self, o: Self) -> Self;
    /// For positive normal `x`: `(m, e)` with `x = m * 2^e`, `m` in `[1, 2)` and `e` an
    /// integer, from the bits (other inputs give the same bit arithmetic's result).
    fn frexp(self) -> (Self, Self);
    /// `2^n` for integer-valued `n` in `[-126, 127]`, from the bits.
    fn exp2i(self) -> Self;
    /// Lane by lane: `if self > o { t } else { f }`.
    fn gt_select(self, o: Self, t: Self, f: Self) -> Self;
    /// Lane by lane: `if self >= o { t } else { f }`.
    fn ge_select(self, o: Self, t: Self, f: Self) -> Self;
    /// Whether `lo <= self <= hi` in every lane (false where a lane is NaN): one compare
    /// and mask test, where checking an array lane by lane cost a scalar loop.
    fn all_in(self, lo: Self, hi: Self) -> bool;
    fn sqrt(self) -> Self;
    fn sin_cos(self) -> (Self, Self);
    #[inline(always)]
    fn sin(self) -> Self {
        self.sin_cos().0
    }
    /// IEEE `floor`, the same bits in every lane type.
    fn floor(self) -> Self;
    fn abs(self) -> Self;
    /// Lane by lane `table[idx & 15]`: in registers for AVX2 (two permutes and a blend),
    /// lane by lane otherwise. Simplex noise takes its gradients' components so, where it
    /// had stored three floats per lane and corner and reloaded them as lanes.
    #[inline(always)]
    fn lookup16(table: &[f32; 16], idx: &Self::IArray) -> Self {
        let mut a = Self::Array::default();
        for (v, &i) in a.as_mut().iter_mut().zip(idx.as_ref()) {
            *v = table[(i & 15) as usize];
        }
        Self::from_array(a)
    }
    /// Applies `f` to every lane.
    #[inline(always)]
    fn map(self, mut f: impl FnMut(f32) -> f32) -> Self {
        let mut a = self.to_array();
        for v in a.as_mut() {
            *v = f(*v);
        }
        Self::from_array(a)
    }
    /// Applies `f` to every lane, building two lane values from its pairs.
    #[inline(always)]
    fn map2(self, mut f: impl FnMut(f32) -> (f32, f32)) -> (Self, Self) {
        let v = self.to_array();
        let (mut a, mut b) = (Self::Array::default(), Self::Array::default());
        for k in 0..Self::LANES {
            (a.as_mut()[k], b.as_mut()[k]) = f(v.as_ref()[k]);
        }
        (Self::from_array(a), Self::from_array(b))
    }
}

impl Lane for f32 {
    const LANES: usize = 1;
    type Array = [f32; 1];
    type IArray = [i32; 1];
    #[inline(always)]
    fn to_i32_array(self) -> [i32; 1] {
        [self as i32]
    }
    #[inline(always)]
    fn to_array(self) -> [f32; 1] {
        [self]
    }
    #[inline(always)]
    fn from_array(a: [f32; 1]) -> Self {
        a[0]
    }
    #[inline(always)]
    fn max(self, o: Self) -> Self {
        if o.is_nan() || self > o {
            self
        } else {
            o
        }
    }
    #[inline(always)]
    fn min(self, o: Self) -> Self {
        if o.is_nan() || self < o {
            self
        } else {
            o
        }
    }
    #[inline(always)]
    fn frexp(self) -> (Self, Self) {
        let b = self.to_bits();
        let m = f32::from_bits((b & 0x007f_ffff) | 0x3f80_0000);
        (m, ((b >> 23) & 0xff) as i32 as f32 - 127.0)
    }
    #[inline(always)]
    fn exp2i(self) -> Self {
        f32::from_bits(((self as i32).wrapping_add(127) << 23) as u32)
    }
    #[inline(always)]
    fn gt_select(self, o: Self, t: Self, f: Self) -> Self {
        if self > o {
            t
        } else {
            f
        }
    }
    #[inline(always)]
    fn ge_select(self, o: Self, t: Self, f: Self) -> Self {
        if self >= o {
            t
        } else {
            f
        }
    }
    #[inline(always)]
    fn all_in(self, lo: Self, hi: Self) -> bool {
        lo <= self && self <= hi
    }
    #[inline(always)]
    fn splat(v: f32) -> Self {
        v
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        f32::sqrt(self)
    }
    #[inline(always)]
    fn sin_cos(self) -> (Self, Self) {
        f32::sin_cos(self)
    }
    #[inline(always)]
    fn floor(self) -> Self {
        crate::math::floor(self)
    }
    #[inline(always)]
    fn abs(self) -> Self {
        f32::abs(self)
    }
}

impl Lane for F8 {
    const LANES: usize = 8;
    type Array = [f32; 8];
    type IArray = [i32; 8];
    #[inline(always)]
    fn to_i32_array(self) -> [i32; 8] {
        // wide's trunc_int saturates as `as i32` does (NaN to 0).
        self.trunc_int().to_array()
    }
    #[inline(always)]
    fn to_array(self) -> [f32; 8] {
        f32x8::to_array(self)
    }
    #[inline(always)]
    fn from_array(a: [f32; 8]) -> Self {
        f32x8::new(a)
    }
    #[inline(always)]
    fn max(self, o: Self) -> Self {
        f32x8::max(self, o)
    }
    #[inline(always)]
    fn min(self, o: Self) -> Self {
        f32x8::min(self, o)
    }
    #[inline(always)]
    fn frexp(self) -> (Self, Self) {
        let b: wide::u32x8 = bytemuck::cast(self);
        let m: f32x8 =
            bytemuck::cast((b & wide::u32x8::splat(0x007f_ffff)) | wide::u32x8::splat(0x3f80_0000));
        let e: wide::i32x8 = bytemuck::cast((b >> 23) & wide::u32x8::splat(0xff));
        (m, e.round_float() - f32x8::splat(127.0))
    }
    #[inline(always)]
    fn exp2i(self) -> Self {
        bytemuck::cast((self.trunc_int() + wide::i32x8::splat(127)) << 23)
    }
    #[inline(always)]
    fn gt_select(self, o: Self, t: Self, f: Self) -> Self {
        o.simd_lt(self).select(t, f)
    }
    #[inline(always)]
    fn ge_select(self, o: Self, t: Self, f: Self) -> Self {
        o.simd_le(self).select(t, f)
    }
    #[inline(always)]
    fn all_in(self, lo: Self, hi: Self) -> bool {
        (lo.simd_le(self) & self.simd_le(hi)).all()
    }
    #[inline(always)]
    fn splat(v: f32) -> Self {
        f32x8::splat(v)
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        f32x8::sqrt(self)
    }
    #[inline(always)]
    fn sin_cos(self) -> (Self, Self) {
        f32x8::sin_cos(self)
    }
    #[inline(always)]
    fn floor(self) -> Self {
        // wide's floor calls libm per lane without SSE4.1; truncate and step down instead,
        // then make it IEEE floor everywhere, as the AVX lanes' rounding instruction is:
        // -0.0 keeps its sign, and NaN and values from 2^23 (whole already) are themselves.
        let t = self.trunc_int().round_float();
        let t = (t - (self.simd_lt(t) & f32x8::splat(1.0))) | (self & f32x8::splat(-0.0));
        self.abs()
            .simd_lt(f32x8::splat(8_388_608.0))
            .select(t, self)
    }
    #[inline(always)]
    fn abs(self) -> Self {
        f32x8::abs(self)
    }
}

/// Lanes holding `f(lane)` (values gathered into lanes). A function, not a closure, so that
/// it is compiled inside the SIMD kernel calling it (a closure the compiler keeps out of line
/// is built for the baseline, with its lane operations as calls).
#[inline(always)]
pub fn gather<L: Lane>(f: impl Fn(usize) -> f32) -> L {
    let mut a = L::Array::default();
    for (k, v) in a.as_mut().iter_mut().enumerate() {
        *v = f(k);
    }
    L::from_array(a)
}

/// Lanes from `v[at..at + LANES]`, the last value of `v` repeated in lanes past its end (a
/// row's last group): one vector load for whole groups, where building the lanes one by one
/// cost a clamp, a load and a store per lane. `v` must not be empty.
#[inline(always)]
pub fn load_clamped<L: Lane>(v: &[f32], at: usize) -> L {
    let mut a = L::Array::default();
    match v.get(at..at + L::LANES) {
        Some(whole) => a.as_mut().copy_from_slice(whole),
        None => {
            let last = v.len() - 1;
            for (k, d) in a.as_mut().iter_mut().enumerate() {
                *d = v[(at + k).min(last)];
            }
        }
    }
    L::from_array(a)
}

/// A 2-vector of lanes.
#[derive(Clone, Copy, Debug)]
pub struct V2<L> {
    pub x: L,
    pub y: L,
}

/// A 3-vector of lanes.
#[derive(Clone, Copy, Debug)]
pub struct V3<L> {
    pub x: L,
    pub y: L,
    pub z: L,
}

impl<L: Lane> V2<L> {
    #[inline(always)]
    pub fn new(x: L, y: L) -> Self {
        V2 { x, y }
    }
    #[inline(always)]
    pub fn dot(self, o: Self) -> L {
        self.x * o.x + self.y * o.y
    }
    /// GLSL `normalize` (the zero vector is not expected).
    #[inline(always)]
    pub fn normalize(self) -> Self {
        let inv = L::splat(1.0) / self.dot(self).sqrt();
        V2::new(self.x * inv, self.y * inv)
    }
}

impl<L: Lane> V3<L> {
    #[inline(always)]
    pub fn new(x: L, y: L, z: L) -> Self {
        V3 { x, y, z }
    }
    #[inline(always)]
    pub fn splat(v: glam::Vec3) -> Self {
        V3::new(L::splat(v.x), L::splat(v.y), L::splat(v.z))
    }
    #[inline(always)]
    pub fn cross(self, o: Self) -> Self {
        V3::new(
            self.y * o.z - self.z * o.y,
            self.z * o.x - self.x * o.z,
            self.x * o.y - self.y * o.x,
        )
    }
    #[inline(always)]
    pub fn normalize(self) -> Self {
        let inv = L::splat(1.0) / (self.x * self.x + self.y * self.y + self.z * self.z).sqrt();
        V3::new(self.x * inv, self.y * inv, self.z * inv)
    }
}

impl<L: Lane> V3<L> {
    /// Each lane's vector from `f(lane)`.
    #[inline(always)]
    pub fn from_fn(mut f: impl FnMut(usize) -> glam::Vec3) -> Self {
        let (mut x, mut y, mut z) = (
            L::Array::default(),
            L::Array::default(),
            L::Array::default(),
        );
        for k in 0..L::LANES {
            let v = f(k);
            (x.as_mut()[k], y.as_mut()[k], z.as_mut()[k]) = (v.x, v.y, v.z);
        }
        V3::new(L::from_array(x), L::from_array(y), L::from_array(z))
    }
    /// The vector of lane `k`.
    #[inline(always)]
    pub fn lane(self, k: usize) -> glam::Vec3 {
        let (x, y, z) = (self.x.to_array(), self.y.to_array(), self.z.to_array());
        glam::Vec3::new(x.as_ref()[k], y.as_ref()[k], z.as_ref()[k])
    }
    #[inline(always)]
    pub fn dot(self, o: Self) -> L {
        self.x * o.x + self.y * o.y + self.z * o.z
    }
    #[inline(always)]
    pub fn length(self) -> L {
        self.dot(self).sqrt()
    }
    /// Each component times `s`.
    #[inline(always)]
    pub fn scale(self, s: L) -> Self {
        V3::new(self.x * s, self.y * s, self.z * s)
    }
    /// Component by component product.
    #[inline(always)]
    pub fn times(self, o: Self) -> Self {
        V3::new(self.x * o.x, self.y * o.y, self.z * o.z)
    }
    /// glam's `normalize_or_zero`: the unit vector, or zero where the reciprocal length is
    /// not finite and positive (zero length, infinite or NaN components).
    #[inline(always)]
    pub fn normalize_or_zero(self) -> Self {
        let c = L::splat;
        let r = c(1.0) / self.length();
        let r = c(f32::INFINITY).gt_select(r, r, c(0.0));
        let r = r.gt_select(c(0.0), r, c(0.0));
        let v = self.scale(r);
        // Zero, not `-0.0`, where the vector is dropped.
        V3::new(
            r.gt_select(c(0.0), v.x, c(0.0)),
            r.gt_select(c(0.0), v.y, c(0.0)),
            r.gt_select(c(0.0), v.z, c(0.0)),
        )
    }
    /// GLSL `mix(a, b, t)` with a weight per lane.
    #[inline(always)]
    pub fn mix(self, b: Self, t: L) -> Self {
        self + (b - self).scale(t)
    }
    /// `m * v` for a 3x3 matrix, column by column as glam sums it.
    #[inline(always)]
    pub fn transform(m: glam::Mat3, v: Self) -> Self {
        V3::splat(m.x_axis).scale(v.x)
            + V3::splat(m.y_axis).scale(v.y)
            + V3::splat(m.z_axis).scale(v.z)
    }
    /// The affine transform of point `v` by `m` (`w = 1`).
    #[inline(always)]
    pub fn transform_point(m: glam::Mat4, v: Self) -> Self {
        V3::transform(glam::Mat3::from_mat4(m), v) + V3::splat(m.w_axis.truncate())
    }
}

impl<L: Lane> Add for V3<L> {
    type Output = Self;
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        V3::new(self.x + o.x, self.y + o.y, self.z + o.z)
    }
}

impl<L: Lane> Sub for V3<L> {
    type Output = Self;
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        V3::new(self.x - o.x, self.y - o.y, self.z - o.z)
    }
}

impl<L: Lane> Neg for V3<L> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        V3::new(-self.x, -self.y, -self.z)
    }
}

/// `log2 x` for positive normal `x`: `x = m 2^e` with `m` in `[sqrt(1/2), sqrt(2))`, and
/// `ln m = 2 atanh(t)`, `t = (m - 1) / (m + 1)`, by its odd series to `t^9` (`|t| < 0.172`:
/// the truncation error is below 1e-9, under `f32` rounding).
#[inline(always)]
pub fn log2<L: Lane>(x: L) -> L {
    let c = L::splat;
    let (m, e) = x.frexp();
    let high = std::f32::consts::SQRT_2;
    let (m, e) = (
        m.gt_select(c(high), m * c(0.5), m),
        m.gt_select(c(high), e + c(1.0), e),
    );
    let t = (m - c(1.0)) / (m + c(1.0));
    let t2 = t * t;
    let series = c(1.0)
        + t2 * (c(1.0 / 3.0) + t2 * (c(1.0 / 5.0) + t2 * (c(1.0 / 7.0) + t2 * c(1.0 / 9.0))));
    e + c(2.0 * std::f32::consts::LOG2_E) * t * series
}

/// `2^v` for `v` clamped to `[-126, 127]`: `2^n e^(f ln 2)` with `n` the nearest integer and
/// `|f| <= 1/2`, the exponential by Taylor series to degree 7 (truncation below 6e-9).
#[inline(always)]
pub fn exp2<L: Lane>(v: L) -> L {
    let c = L::splat;
    let v = v.max(c(-126.0)).min(c(127.0));
    let n = (v + c(0.5)).floor();
    let a = (v - n) * c(std::f32::consts::LN_2);
    let p = c(1.0)
        + a * (c(1.0)
            + a * c(1.0 / 2.0)
                * (c(1.0)
                    + a * c(1.0 / 3.0)
                        * (c(1.0)
                            + a * c(1.0 / 4.0)
                                * (c(1.0)
                                    + a * c(1.0 / 5.0)
                                        * (c(1.0)
                                            + a * c(1.0 / 6.0) * (c(1.0) + a * c(1.0 / 7.0)))))));
    p * n.exp2i()
}

/// GLSL `pow(x, y)` for `x >= 0` as the GPU computes it, `exp2(y log2 x)`, in any lanes: relative
/// error at most `(1 + |y log2 x| + y) 2^-23` (tested; the rounding of `y log2 x` in `f32`), results
/// clamped to `[2^-126, 2^127]`. `x` of 0 (or NaN) gives 0, or 1 where `y` is 0; positive
/// `x` below `f32::MIN_POSITIVE` counts as `MIN_POSITIVE`.
#[inline(always)]
pub fn pow<L: Lane>(x: L, y: f32) -> L {
    let c = L::splat;
    let r = exp2(c(y) * log2(x.max(c(f32::MIN_POSITIVE))));
    x.gt_select(c(0.0), r, c(if y == 0.0 { 1.0 } else { 0.0 }))
}

/// `(sin x, cos x)` for `|x| <= 0.25` by Taylor series to degree 9 / 8: the truncation
/// error is below 1e-13, far under `f32` rounding. The wave-direction jitter angles of both
/// displacement stages lie in `[0, 0.2]`.
#[inline(always)]
pub fn sin_cos_poly<L: Lane>(x: L) -> (L, L) {
    let c = L::splat;
    let x2 = x * x;
    let s = x
        * (c(1.0)
            - x2 * c(1.0 / 6.0)
                * (c(1.0)
                    - x2 * c(1.0 / 20.0)
                        * (c(1.0) - x2 * c(1.0 / 42.0) * (c(1.0) - x2 * c(1.0 / 72.0)))));
    let co = c(1.0)
        - x2 * c(0.5)
            * (c(1.0)
                - x2 * c(1.0 / 12.0)
                    * (c(1.0) - x2 * c(1.0 / 30.0) * (c(1.0) - x2 * c(1.0 / 56.0))));
    (s, co)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pow_is_within_its_bound_and_lanes_equal_one_lane() {
        // Bases over [0, 1.5] (the shaders' clamped dot products) and below, exponents from
        // the scenes' shininess range.
        let mut worst = 0.0f64;
        for y in [0.0f32, 0.5, 1.0, 2.5, 4.0, 16.0, 32.0, 64.0, 128.0, 1000.0] {
            for i in 0..20_000 {
                let x8: [f32; 8] = std::array::from_fn(|k| {
                    let t = (i * 8 + k) as f32 / 160_000.0;
                    if i % 7 == 0 {
                        t * 1e-3
                    } else {
                        t * 1.5
                    }
                });
                let lanes = pow(F8::new(x8), y).to_array();
                for k in 0..8 {
                    let x = x8[k];
                    let one = pow(x, y);
                    assert_eq!(one.to_bits(), lanes[k].to_bits(), "pow({x}, {y}) in lanes");
                    let exact = (x as f64).powf(y as f64);
                    if x == 0.0 {
                        assert_eq!(one, if y == 0.0 { 1.0 } else { 0.0 });
                        continue;
                    }
                    if exact >= 2f64.powi(127) {
                        assert_eq!(one, 2f32.powi(127), "pow({x}, {y}) clamps");
                        continue;
                    }
                    if exact < 1e-30 {
                        assert!(one < 1e-29, "pow({x}, {y}) = {one}");
                        continue;
                    }
                    let bound = (1.0 + (y as f64 * (x as f64).log2()).abs() + y as f64) * 1.2e-7;
                    let err = (one as f64 - exact).abs() / exact;
                    worst = worst.max(err / bound);
                    assert!(
                        err <= bound,
                        "pow({x}, {y}) = {one}, exact {exact}: {err:e}"
                    );
                }
            }
        }
        eprintln!("worst error / bound: {worst:.3}");
        assert_eq!(pow(f32::NAN, 2.0), 0.0);
    }

    #[test]
    fn clamped_loads_repeat_the_last_value_past_the_end() {
        let v: Vec<f32> = (0..13).map(|k| k as f32 * 1.5).collect();
        for len in 1..=v.len() {
            for at in (0..len).step_by(3) {
                let got = load_clamped::<F8>(&v[..len], at).to_array();
                let want: [f32; 8] = std::array::from_fn(|k| v[(at + k).min(len - 1)]);
                assert_eq!(got, want, "{len} values from {at}");
                assert_eq!(load_clamped::<f32>(&v[..len], at), v[at]);
            }
        }
    }

    #[test]
    fn f8_floor_matches_scalar() {
        // IEEE floor bit for bit, -0.0, NaN and the large values (whole already) included.
        for v in [
            [-2.5f32, -2.0, -0.25, 0.0, 0.3, 1.0, 7.99, -1e-7],
            [
                -0.0,
                f32::NAN,
                3e9,
                -3e9,
                8388609.5,
                -8388607.5,
                f32::INFINITY,
                -1e30,
            ],
        ] {
            let f = Lane::floor(F8::new(v)).to_array();
            for k in 0..8 {
                assert_eq!(f[k].to_bits(), v[k].floor().to_bits(), "{}", v[k]);
                assert_eq!(crate::math::floor(v[k]).to_bits(), v[k].floor().to_bits());
            }
        }
    }

    #[test]
    fn f8_sin_cos_close_to_libm() {
        // The displacement's phases reach a few hundred radians.
        let mut worst = 0.0f32;
        for i in 0..2000 {
            let base = -700.0 + i as f32 * 0.7003;
            let x = F8::new(std::array::from_fn(|k| base + k as f32 * 0.0871));
            let (s, c) = Lane::sin_cos(x);
            for k in 0..8 {
                let xv = x.to_array()[k] as f64;
                worst = worst
                    .max((s.to_array()[k] as f64 - xv.sin()).abs() as f32)
                    .max((c.to_array()[k] as f64 - xv.cos()).abs() as f32);
            }
        }
        assert!(worst < 3e-7, "worst abs error {worst}");
    }
}
