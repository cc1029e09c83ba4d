//! Resolve: the float-to-8-bit conversion that shading applies to every colour it writes:
//! values are clamped to `[0, 1]` and rounded to nearest (`round(c * 255)`, as a GPU's unorm
//! conversion); NaN becomes 0.

/// `round(clamp(c, 0, 1) * 255)`, NaN to 0.
#[inline]
pub fn to_unorm8(c: f32) -> u8 {
    if c.is_nan() {
        0
    } else {
        (c.clamp(0.0, 1.0) * 255.0 + 0.5) as u8
    }
}
