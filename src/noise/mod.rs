//! Noise: `ofNoise` simplex noise (CPU stage 1) and the shaders' hash value noise.

mod simplex;
mod value;

pub use simplex::{of_noise1, of_noise2, of_noise3, simplex1, simplex2, simplex3};
pub use value::{
    corner_hash, fbm, fract, value_noise, HashKey, HashMode, Lattice, LatticeRow, FRAGMENT_HASH,
    VERTEX_HASH,
};
