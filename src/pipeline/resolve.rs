//! Resolve: the float-to-8-bit conversion that shading applies to every colour it writes
//! (values clamped to `[0, 1]` and rounded to nearest, `round(c * 255)`, as a GPU's unorm
//! conversion; NaN becomes 0), and the multisample resolve: a box filter, the mean of the
//! pixel's 8-bit sample colours rounded to nearest (what `glBlitFramebuffer` from a
//! multisampled framebuffer does on common GPUs).

/// `round(clamp(c, 0, 1) * 255)`, NaN to 0.
#[inline]
pub fn to_unorm8(c: f32) -> u8 {
    if c.is_nan() {
        0
    } else {
        (c.clamp(0.0, 1.0) * 255.0 + 0.5) as u8
    }
}

/// The box resolve of `n` samples whose 8-bit colours add up to `sum`: their mean, rounded
/// to nearest (halves up).
#[inline]
pub fn resolve_box(sum: [u32; 3], n: u32) -> [u8; 3] {
    sum.map(|v| ((v + n / 2) / n) as u8)
}
