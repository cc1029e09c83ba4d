//! Image comparison: how far one image is from another.

use crate::{Error, Image};

/// Mean absolute difference per channel, in 8-bit levels (0 for identical images).
pub fn mean_abs_error(a: &Image, b: &Image) -> Result<f64, Error> {
    if (a.width, a.height) != (b.width, b.height) {
        return Err(Error::Invalid(format!(
            "images differ in size: {}x{} and {}x{}",
            a.width, a.height, b.width, b.height
        )));
    }
    let sum: u64 = a
        .data
        .iter()
        .zip(&b.data)
        .map(|(&x, &y)| x.abs_diff(y) as u64)
        .sum();
    Ok(sum as f64 / a.data.len().max(1) as f64)
}
