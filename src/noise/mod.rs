//! Noise: `ofNoise` simplex noise (CPU stage 1) and the shaders' hash value noise.

mod simplex;
mod value;

pub use simplex::{
    of_noise1, of_noise2, of_noise2_lanes, of_noise3, of_noise3_lanes, simplex1, simplex2,
    simplex2_lanes, simplex3, simplex3_lanes,
};
pub use value::{
    corner_hash, fbm, fbm_run, fract, row_blend, value_noise, HashKey, HashMode, Lattice,
    LatticeColumn, LatticeRow, FRAGMENT_HASH, VERTEX_HASH,
};
