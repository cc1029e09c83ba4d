//! The rasterizer's front end for a batch of triangles: which of them need no more work.
//!
//! Most triangles of a frame end before setup: culled by their vertices' outcodes (outside
//! one frustum plane, or using a dropped vertex) or shown hidden by the coarse depth buffer
//! ([`VisBuffer::hides`]). Deciding that one triangle at a time cost about as much as
//! setting the rest up; here it is decided eight at a time in AVX2 lanes (run-time
//! detection), with exactly the scalar decisions ([`fate`]) as the reference and the
//! fallback. Only the triangles left over ([`Triage::work`]) go on to clipping and setup,
//! in their order, so nothing downstream changes.

use super::clip::{by_codes, Codes};
use super::raster::VisBuffer;
use super::vertex::VertexBuffer;

/// Most triangles one [`triage`] takes (the rasterizer's batch).
pub const MAX: usize = 256;

/// What the front end decided for one triangle.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Fate {
    /// Culled by its outcodes.
    Culled,
    /// Inside the guard band and shown hidden by the coarse depth buffer.
    Hidden,
    /// Everything else: to clip (where it must be) and set up, the coarse test made.
    Work,
}

/// A batch's decisions as bit sets (bit `k` of word `k / 64` is the batch's triangle `k`).
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Triage {
    /// Triangles to clip and set up ([`Fate::Work`]).
    pub work: [u64; MAX / 64],
    /// Those of `work` with every corner in window form ([`Codes::Inside`]: no clipping).
    pub inside: [u64; MAX / 64],
    pub culled: u64,
    pub hidden: u64,
}

impl Triage {
    fn set(&mut self, k: usize, f: Fate) {
        let (w, b) = (k / 64, 1u64 << (k % 64));
        match f {
            Fate::Culled => self.culled += 1,
            Fate::Hidden => self.hidden += 1,
            Fate::Work => self.work[w] |= b,
        }
    }

    /// Whether work triangle `k` needs no clipping.
    #[inline(always)]
    pub fn is_inside(&self, k: usize) -> bool {
        self.inside[k / 64] >> (k % 64) & 1 != 0
    }

    /// The batch's triangles to go on with, in order.
    pub fn each_work(&self) -> impl Iterator<Item = usize> + '_ {
        self.work.iter().enumerate().flat_map(move |(w, &bits)| {
            std::iter::successors((bits != 0).then_some(bits), |b| {
                let b = b & (b - 1);
                (b != 0).then_some(b)
            })
            .map(move |b| w * 64 + b.trailing_zeros() as usize)
        })
    }
}

/// The scalar decision for triangle `tri` of `vb` (the reference the lanes must equal);
/// without `coarse` (the profiler's fragment counts) nothing is tested for depth.
#[inline(always)]
pub fn fate(vb: &VertexBuffer, tri: [u32; 3], vis: &VisBuffer, coarse: bool) -> Fate {
    match by_codes(tri.map(|i| vb.code[i as usize])) {
        Codes::Culled => Fate::Culled,
        Codes::Clip => Fate::Work,
        Codes::Inside if !coarse => Fate::Work,
        Codes::Inside => {
            if vis.hides(&tri.map(|i| vb.pos[i as usize])) {
                Fate::Hidden
            } else {
                Fate::Work
            }
        }
    }
}

/// Decides every triangle of `tris` (at most [`MAX`]) against `vis` as it stands.
pub fn triage(vb: &VertexBuffer, tris: &[[u32; 3]], vis: &VisBuffer, coarse: bool) -> Triage {
    assert!(tris.len() <= MAX);
    let mut t = Triage::default();
    let mut done = 0;
    #[cfg(target_arch = "x86_64")]
    if crate::lane::has_avx2() {
        // SAFETY: the CPU supports AVX2 (run-time check in `has_avx2`).
        done = unsafe { avx2::triage(vb, tris, vis, coarse, &mut t) };
    }
    for (k, &tri) in tris.iter().enumerate().skip(done) {
        let f = fate(vb, tri, vis, coarse);
        t.set(k, f);
        if f == Fate::Work && by_codes(tri.map(|i| vb.code[i as usize])) == Codes::Inside {
            t.inside[k / 64] |= 1 << (k % 64);
        }
    }
    t
}

/// Whether every index of `tris` addresses a vertex of `vb` (its positions and outcodes):
/// one pass over the batch (vectorized where it is inlined into the AVX2 build), so that
/// the lanes load without a bounds test each.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn indices_in(vb: &VertexBuffer, tris: &[[u32; 3]]) -> bool {
    let n = vb.pos.len().min(vb.code.len());
    let most = tris.as_flattened().iter().fold(0, |m, &i| m.max(i));
    tris.is_empty() || (most as usize) < n
}

#[cfg(target_arch = "x86_64")]
mod avx2 {
    use super::Triage;
    use crate::pipeline::clip::{by_codes, Codes};
    use crate::pipeline::raster::{VisBuffer, TILE_BITS};
    use crate::pipeline::setup::eight;
    use crate::pipeline::vertex::VertexBuffer;
    use std::arch::x86_64::*;

    /// Decides the whole groups of eight of `tris` into `t` (empty so far) and returns how
    /// many triangles it decided (the rest are left to the scalar [`fate`](super::fate)).
    ///
    /// (Gathers were tried for the loads: on Zen 3 they cost as much as the scalar front
    /// end saved.)
    /// An index out of range (a bug of its source) leaves the whole batch to the scalar code,
    /// which panics on it.
    #[target_feature(enable = "avx2")]
    pub(super) fn triage(
        vb: &VertexBuffer,
        tris: &[[u32; 3]],
        vis: &VisBuffer,
        coarse: bool,
        t: &mut Triage,
    ) -> usize {
        if !super::indices_in(vb, tris) {
            return 0;
        }
        let groups = tris.len() / 8;
        for g in 0..groups {
            let group: &[[u32; 3]; 8] = tris[g * 8..g * 8 + 8].try_into().expect("eight");
            // The outcodes' verdicts, a bit per lane.
            let (mut culled, mut inside) = (0u32, 0u32);
            for (k, tri) in group.iter().enumerate() {
                // SAFETY: every index is in range (`indices_in` above).
                let v = by_codes(tri.map(|i| unsafe { *vb.code.get_unchecked(i as usize) }));
                culled |= ((v == Codes::Culled) as u32) << k;
                inside |= ((v == Codes::Inside) as u32) << k;
            }
            let mut hidden = 0;
            if coarse && inside != 0 {
                let corners = [0, 1, 2].map(|c| {
                    // SAFETY: every index is in range (`indices_in` above).
                    let [x, y, z, _] = unsafe { eight::corner(&vb.pos, group, c) };
                    [x, y, z]
                });
                hidden = coarse_test(&corners, inside, vis);
            }
            let work = !(culled | hidden) & 0xff;
            let (w, at) = (g / 8, g % 8 * 8);
            t.work[w] |= (work as u64) << at;
            t.inside[w] |= ((work & inside) as u64) << at;
            t.culled += culled.count_ones() as u64;
            t.hidden += hidden.count_ones() as u64;
        }
        groups * 8
    }

    /// [`VisBuffer::hides`] of the `inside` lanes of eight triangles (`corners[c]`: corner
    /// `c`'s window x, y, z): the lanes shown hidden. As in `hides`, boxes of up to 3x3
    /// coarse tiles are tested (the tiles of their corners, edges and middle, the same tile
    /// more than once for smaller ones) and larger ones, like lanes with no box, are not
    /// hidden.
    #[target_feature(enable = "avx2")]
    fn coarse_test(corners: &[[__m256; 3]; 3], inside: u32, vis: &VisBuffer) -> u32 {
        let [x, y, z] = [0, 1, 2].map(|k| corners.map(|c| c[k]));
        // `min(a, b)` of `raster`: `a < b ? a : b`, which is what MINPS computes.
        let lo = |v: [__m256; 3]| _mm256_min_ps(_mm256_min_ps(v[0], v[1]), v[2]);
        let hi = |v: [__m256; 3]| _mm256_max_ps(_mm256_max_ps(v[0], v[1]), v[2]);
        let margin = _mm256_set1_ps(super::super::raster::BOX_MARGIN);
        let trunc = |v: __m256| _mm256_cvttps_epi32(v);
        let zero = _mm256_setzero_si256();
        let x0 = _mm256_max_epi32(trunc(_mm256_sub_ps(lo(x), margin)), zero);
        let y0 = _mm256_max_epi32(trunc(_mm256_sub_ps(lo(y), margin)), zero);
        let x1 = _mm256_min_epi32(
            trunc(_mm256_add_ps(hi(x), margin)),
            _mm256_set1_epi32(vis.width as i32 - 1),
        );
        let y1 = _mm256_min_epi32(
            trunc(_mm256_add_ps(hi(y), margin)),
            _mm256_set1_epi32(vis.height as i32 - 1),
        );
        let mask = |v: __m256i| _mm256_movemask_ps(_mm256_castsi256_ps(v)) as u32;
        let empty = mask(_mm256_or_si256(
            _mm256_cmpgt_epi32(x0, x1),
            _mm256_cmpgt_epi32(y0, y1),
        ));
        let (tx0, ty0) = (
            _mm256_srai_epi32::<{ TILE_BITS as i32 }>(x0),
            _mm256_srai_epi32::<{ TILE_BITS as i32 }>(y0),
        );
        let w = _mm256_sub_epi32(_mm256_srai_epi32::<{ TILE_BITS as i32 }>(x1), tx0);
        let h = _mm256_sub_epi32(_mm256_srai_epi32::<{ TILE_BITS as i32 }>(y1), ty0);
        let two = _mm256_set1_epi32(2);
        let large = mask(_mm256_or_si256(
            _mm256_cmpgt_epi32(w, two),
            _mm256_cmpgt_epi32(h, two),
        ));
        // The key as `hides` computes it: in f64, then rounded to f32 once.
        let abs = |v: __m256| _mm256_andnot_ps(_mm256_set1_ps(-0.0), v);
        let (zlo, big) = (lo(z), hi(z.map(abs)));
        let scale = _mm256_set1_pd(1.0 / (1u64 << 20) as f64);
        let half = |l: __m128, b: __m128| {
            let d = _mm256_sub_pd(_mm256_cvtps_pd(l), _mm256_mul_pd(_mm256_cvtps_pd(b), scale));
            _mm256_cvtpd_ps(d)
        };
        let key = _mm256_set_m128(
            half(
                _mm256_extractf128_ps::<1>(zlo),
                _mm256_extractf128_ps::<1>(big),
            ),
            half(_mm256_castps256_ps128(zlo), _mm256_castps256_ps128(big)),
        );
        // `ordered`: the sign bit set flips every bit, otherwise only the sign.
        let bits = _mm256_castps_si256(_mm256_add_ps(key, _mm256_setzero_ps()));
        let key = _mm256_xor_si256(
            bits,
            _mm256_or_si256(_mm256_srai_epi32::<31>(bits), _mm256_set1_epi32(i32::MIN)),
        );
        let t00 = _mm256_add_epi32(
            _mm256_mullo_epi32(ty0, _mm256_set1_epi32(vis.tiles_x() as i32)),
            tx0,
        );
        let (mut keys, mut tiles, mut ws, mut hs) = ([0u32; 8], [0i32; 8], [0i32; 8], [0i32; 8]);
        // SAFETY: stores of eight 32-bit lanes into arrays of eight.
        unsafe {
            _mm256_storeu_si256(keys.as_mut_ptr() as *mut __m256i, key);
            _mm256_storeu_si256(tiles.as_mut_ptr() as *mut __m256i, t00);
            _mm256_storeu_si256(ws.as_mut_ptr() as *mut __m256i, w);
            _mm256_storeu_si256(hs.as_mut_ptr() as *mut __m256i, h);
        }
        let mut hidden = 0;
        let mut open = inside & !(empty | large) & 0xff;
        while open != 0 {
            let k = open.trailing_zeros() as usize;
            open &= open - 1;
            let (t, w, h) = (tiles[k] as usize, ws[k] as usize, hs[k] as usize);
            let bound = |j: usize, i: usize| vis.tile_bound(t + j * vis.tiles_x() + i);
            // Most boxes span at most 2x2 tiles: their four corners are every tile.
            let mut far = bound(0, 0)
                .max(bound(0, w))
                .max(bound(h, 0))
                .max(bound(h, w));
            if w == 2 || h == 2 {
                let (mw, mh) = (w / 2, h / 2);
                far = far
                    .max(bound(0, mw))
                    .max(bound(mh, 0))
                    .max(bound(mh, mw))
                    .max(bound(mh, w))
                    .max(bound(h, mw));
            }
            if keys[k] > far {
                hidden |= 1 << k;
            }
        }
        hidden
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::rng::Rng;
    use crate::pipeline::vertex::Viewport;
    use glam::Vec4;

    /// A vertex buffer of random clip positions in clusters of four (some far outside,
    /// some behind the eye, some NaN, most a pixel or two apart within their cluster),
    /// projected as the vertex stage projects them.
    fn buffer(rng: &mut Rng, n: usize, w: u32, h: u32) -> VertexBuffer {
        let mut centre = Vec4::ZERO;
        let mut pos: Vec<Vec4> = (0..n)
            .map(|k| {
                if k % 4 == 0 {
                    let wc = rng.uniform(0.05, 4.0);
                    let spread = if k % 7 == 0 { 12.0 } else { 1.1 };
                    centre = Vec4::new(
                        rng.uniform(-spread, spread) * wc,
                        rng.uniform(-spread, spread) * wc,
                        rng.uniform(-1.2, 1.2) * wc,
                        if k % 31 == 0 { -wc } else { wc },
                    );
                }
                let r = if k % 3 == 0 { 0.2 } else { 0.03 } * centre.w.abs();
                let p = centre
                    + Vec4::new(
                        rng.uniform(-r, r),
                        rng.uniform(-r, r),
                        rng.uniform(-0.05, 0.05) * centre.w,
                        0.0,
                    );
                if k % 97 == 0 {
                    Vec4::NAN
                } else {
                    p
                }
            })
            .collect();
        let mut code = vec![0; n];
        Viewport {
            width: w,
            height: h,
        }
        .project(&mut pos, &mut code);
        VertexBuffer {
            pos,
            varyings: Vec::new(),
            stride: 0,
            code,
            ..Default::default()
        }
    }

    #[test]
    fn lanes_decide_as_the_scalar_front_end() {
        // Random buffers and batches (neighbouring vertices, so boxes are small as on the
        // grid, and random ones), against a coarse buffer with random bounds: every
        // triangle gets the scalar decision (batch tails, which the lanes leave to the
        // scalar code, included).
        let mut rng = Rng::new(17);
        let (w, h) = (96, 64);
        let mut seen = [0usize; 3];
        for round in 0..60 {
            let n = 200 + round * 40;
            let vb = buffer(&mut rng, n, w, h);
            let vis = VisBuffer::new(w, h, 1);
            vis.randomize_bounds(&mut rng);
            let len = if round % 5 == 0 { 253 } else { MAX };
            let tris: Vec<[u32; 3]> = (0..len)
                .map(|_| {
                    let a = rng.uniform(0.0, n as f32) as u32 % (n as u32 & !3);
                    if rng.uniform(0.0, 1.0) < 0.5 {
                        [0; 3].map(|_| rng.uniform(0.0, n as f32) as u32 % n as u32)
                    } else {
                        let b = a - a % 4;
                        [b, b + 1 + (a % 2), b + 3]
                    }
                })
                .collect();
            for coarse in [true, false] {
                let t = triage(&vb, &tris, &vis, coarse);
                let mut got = vec![false; tris.len()];
                for k in t.each_work() {
                    got[k] = true;
                }
                let (mut culled, mut hidden) = (0, 0);
                for (k, &tri) in tris.iter().enumerate() {
                    let want = fate(&vb, tri, &vis, coarse);
                    seen[want as usize] += 1;
                    match (want, got[k]) {
                        (Fate::Culled, false) => culled += 1,
                        (Fate::Hidden, false) => hidden += 1,
                        (Fate::Work, true) => {
                            let codes = tri.map(|i| vb.code[i as usize]);
                            assert_eq!(t.is_inside(k), by_codes(codes) == Codes::Inside);
                        }
                        (want, got) => panic!("triangle {k} {tri:?}: {want:?}, lanes {got:?}"),
                    }
                }
                assert_eq!((t.culled, t.hidden), (culled, hidden));
            }
        }
        assert!(seen.iter().all(|&s| s > 500), "{seen:?}");
    }

    #[test]
    fn an_index_out_of_range_panics_instead_of_reading_past_the_buffer() {
        // The lanes load without bounds tests once the batch's indices are checked; one
        // index past the buffer sends the batch to the scalar code, which panics on it.
        let mut rng = Rng::new(3);
        let vb = buffer(&mut rng, 64, 96, 64);
        let vis = VisBuffer::new(96, 64, 1);
        let mut tris: Vec<[u32; 3]> = (0..64).map(|k| [k, (k + 1) % 64, (k + 2) % 64]).collect();
        assert!(std::panic::catch_unwind(|| triage(&vb, &tris, &vis, true)).is_ok());
        tris[37][1] = 64;
        assert!(std::panic::catch_unwind(|| triage(&vb, &tris, &vis, true)).is_err());
    }
}
