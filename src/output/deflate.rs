//! A PNG's image data (Paeth-filtered rows) as a zlib stream, compressed in parallel and
//! byte-identical to what the `png` crate's fast setting writes with fdeflate.
//!
//! fdeflate writes one dynamic Huffman block with a fixed table tuned for filtered PNG data:
//! a code per byte, and runs of zeros (found in 8-byte groups) as a literal zero and a length
//! at distance 1. The `png` crate hands it one filtered row at a time, and each row's codes
//! depend on that row's bytes alone (run state and 8-byte groups start afresh per row). So
//! rows are filtered and encoded in parallel, in groups, and the groups' bit strings joined in
//! order. fdeflate (MIT OR Apache-2.0) has no way to continue a stream from a bit offset, so
//! its code lengths and block header are reproduced here; a test holds the whole PNG to the
//! `image` crate's encoder byte for byte.

use rayon::prelude::*;

/// fdeflate's code length per literal/length symbol (its `HUFFMAN_LENGTHS`).
const LENGTHS: [u8; 286] = [
    2, 3, 4, 5, 5, 6, 6, 7, 7, 7, 8, 8, 8, 8, 8, 9, 9, 9, 9, 9, 9, 9, 10, 10, 10, 10, 10, 10, 10,
    10, 10, 11, 11, 11, 11, 11, 11, 11, 11, 11, 11, 11, 11, 12, 12, 12, 12, 12, 12, 12, 12, 12, 12,
    12, 12, 12, 12, 12, 12, 12, 12, 12, 12, 12, 12, 12, 12, 12, 12, 12, 12, 12, 12, 12, 12, 12, 12,
    12, 12, 12, 12, 12, 12, 12, 12, 12, 12, 12, 12, 12, 12, 12, 12, 12, 12, 12, 12, 12, 12, 12, 12,
    12, 12, 12, 12, 12, 12, 12, 12, 12, 12, 12, 12, 12, 12, 12, 12, 12, 12, 12, 12, 12, 12, 12, 12,
    12, 12, 12, 12, 12, 12, 12, 12, 12, 12, 12, 12, 12, 12, 12, 12, 12, 12, 12, 12, 12, 12, 12, 12,
    12, 12, 12, 12, 12, 12, 12, 12, 12, 12, 12, 12, 12, 12, 12, 12, 12, 12, 12, 12, 12, 12, 12, 12,
    12, 12, 12, 12, 12, 12, 12, 12, 12, 12, 12, 12, 12, 12, 12, 12, 12, 12, 12, 12, 12, 12, 12, 12,
    12, 12, 12, 12, 12, 12, 12, 12, 12, 12, 12, 12, 12, 12, 12, 12, 12, 11, 11, 11, 11, 11, 11, 11,
    11, 11, 11, 10, 11, 10, 10, 10, 10, 10, 10, 10, 10, 10, 9, 9, 9, 9, 9, 8, 9, 8, 8, 8, 8, 8, 7,
    7, 7, 6, 6, 6, 5, 4, 3, 12, 12, 12, 9, 9, 11, 10, 11, 11, 10, 11, 11, 11, 11, 11, 11, 12, 11,
    12, 12, 12, 12, 12, 12, 12, 12, 12, 12, 12, 9,
];

/// The zlib header and the block's header (which encodes [`LENGTHS`], one distance code and
/// no others), as fdeflate writes them: 53 bytes and 5 bits of the last.
const HEADER: [u8; 54] = [
    120, 1, 237, 192, 3, 160, 36, 89, 150, 198, 241, 255, 119, 238, 141, 200, 204, 167, 114, 75,
    99, 174, 109, 219, 182, 109, 219, 182, 109, 219, 182, 109, 105, 140, 158, 150, 74, 175, 158,
    50, 51, 34, 238, 249, 118, 183, 106, 122, 166, 135, 59, 107, 213, 15,
];

/// Canonical Huffman codes of [`LENGTHS`], bit-reversed for deflate's LSB-first packing.
const CODES: [u16; 286] = {
    let mut codes = [0u16; 286];
    let mut code = 0u32;
    let mut len = 1;
    while len <= 15 {
        let mut i = 0;
        while i < 286 {
            if LENGTHS[i] == len {
                codes[i] = (code as u16).reverse_bits() >> (16 - len);
                code += 1;
            }
            i += 1;
        }
        code <<= 1;
        len += 1;
    }
    codes
};

/// Length symbol (257..=285) and its extra bits of a match length `3..=258` (deflate).
const fn length_symbol(len: u32) -> (usize, u8) {
    const BASE: [u32; 29] = [
        3, 4, 5, 6, 7, 8, 9, 10, 11, 13, 15, 17, 19, 23, 27, 31, 35, 43, 51, 59, 67, 83, 99, 115,
        131, 163, 195, 227, 258,
    ];
    const EXTRA: [u8; 29] = [
        0, 0, 0, 0, 0, 0, 0, 0, 1, 1, 1, 1, 2, 2, 2, 2, 3, 3, 3, 3, 4, 4, 4, 4, 5, 5, 5, 5, 0,
    ];
    let mut s = 28;
    while BASE[s] > len {
        s -= 1;
    }
    (257 + s, EXTRA[s])
}

/// Deflate bits, least significant first, as fdeflate's writer packs them.
#[derive(Default)]
struct Bits {
    out: Vec<u8>,
    buffer: u64,
    nbits: u8,
}

impl Bits {
    /// Appends the low `n` (at most 64) bits of `bits`.
    #[inline(always)]
    fn put(&mut self, bits: u64, n: u8) {
        debug_assert!(n <= 64 && self.nbits < 64);
        self.buffer |= bits << self.nbits;
        self.nbits += n;
        if self.nbits >= 64 {
            self.out.extend_from_slice(&self.buffer.to_le_bytes());
            self.nbits -= 64;
            self.buffer = bits.checked_shr((n - self.nbits) as u32).unwrap_or(0);
        }
    }

    #[inline(always)]
    fn literal(&mut self, b: u8) {
        self.put(CODES[b as usize] as u64, LENGTHS[b as usize]);
    }

    /// A run of `run` zeros: a literal zero, then lengths at distance 1 (whose one distance
    /// code is the single bit 0, written with each length).
    fn run(&mut self, mut run: u32) {
        self.literal(0);
        run -= 1;
        while run >= 258 {
            self.put(CODES[285] as u64, LENGTHS[285] + 1);
            run -= 258;
        }
        if run > 4 {
            let (sym, extra) = length_symbol(run);
            self.put(CODES[sym] as u64, LENGTHS[sym]);
            // The length's extra bits (every base less 3 is a multiple of 2^extra), then
            // the distance code.
            self.put(((run - 3) & ((1 << extra) - 1)) as u64, extra + 1);
        } else {
            // Up to four more literal zeros (code 0 of length 2 each).
            self.put(0, run as u8 * LENGTHS[0]);
        }
    }

    /// One call of fdeflate's `write_data`: `data`'s codes, zero runs found in its 8-byte
    /// groups, its tail of under 8 bytes as literals.
    fn data(&mut self, data: &[u8]) {
        let mut run = 0;
        let mut chunks = data.chunks_exact(8);
        for chunk in &mut chunks {
            let word = u64::from_le_bytes(chunk.try_into().unwrap());
            if word == 0 {
                run += 8;
                continue;
            } else if run > 0 {
                let extra = word.trailing_zeros() / 8;
                self.run(run + extra);
                run = 0;
                if extra > 0 {
                    run = word.leading_zeros() / 8;
                    for &b in &chunk[extra as usize..8 - run as usize] {
                        self.literal(b);
                    }
                    continue;
                }
            }
            let tail = word.leading_zeros() / 8;
            if tail > 0 {
                for &b in &chunk[..8 - tail as usize] {
                    self.literal(b);
                }
                run = tail;
                continue;
            }
            for half in [&chunk[..4], &chunk[4..]] {
                let n: [u8; 4] = std::array::from_fn(|k| LENGTHS[half[k] as usize]);
                let bits = CODES[half[0] as usize] as u64
                    | (CODES[half[1] as usize] as u64) << n[0]
                    | (CODES[half[2] as usize] as u64) << (n[0] + n[1])
                    | (CODES[half[3] as usize] as u64) << (n[0] + n[1] + n[2]);
                self.put(bits, n[0] + n[1] + n[2] + n[3]);
            }
        }
        if run > 0 {
            self.run(run);
        }
        for &b in chunks.remainder() {
            self.literal(b);
        }
    }

    /// Appends another bit string.
    fn append(&mut self, other: &Bits) {
        // `out` only ever grows by whole words past any initial bytes; `other` has none.
        debug_assert_eq!(other.out.len() % 8, 0);
        for w in other.out.chunks_exact(8) {
            self.put(u64::from_le_bytes(w.try_into().unwrap()), 64);
        }
        if other.nbits > 0 {
            self.put(other.buffer, other.nbits);
        }
    }

    /// The bytes, the last one padded with zero bits.
    fn finish(mut self) -> Vec<u8> {
        let bytes = (self.nbits as usize).div_ceil(8);
        self.out
            .extend_from_slice(&self.buffer.to_le_bytes()[..bytes]);
        self.out
    }
}

/// PNG's Paeth predictor in Luca Versari's form for FPNGE (as the png crate has it): only
/// unsigned 8-bit operations, so that the row loop vectorizes. `pc` matters only where `c`
/// lies between `a` and `b`, and there it is `|pa - pb|`.
#[inline(always)]
fn paeth(a: u8, b: u8, c: u8) -> u8 {
    let pa = b.max(c) - c.min(b);
    let pb = a.max(c) - c.min(a);
    let pc = if (a < c) == (c < b) {
        pa.max(pb) - pa.min(pb)
    } else {
        255
    };
    if pa <= pb && pa <= pc {
        a
    } else if pb <= pc {
        b
    } else {
        c
    }
}

/// Filter type 4 (Paeth) and the filtered bytes of row `cur` of `bpp` bytes per pixel below
/// `prev` (zeros above the first row), into `out` (one byte longer than `cur`).
fn paeth_row(prev: &[u8], cur: &[u8], bpp: usize, out: &mut [u8]) {
    out[0] = 4;
    let out = &mut out[1..];
    let len = cur.len();
    for i in 0..bpp.min(len) {
        out[i] = cur[i].wrapping_sub(paeth(0, prev[i], 0));
    }
    if len <= bpp {
        return;
    }
    let (o, x) = (&mut out[bpp..], &cur[bpp..]);
    let (a, b, c) = (&cur[..len - bpp], &prev[bpp..], &prev[..len - bpp]);
    for i in 0..o.len() {
        o[i] = x[i].wrapping_sub(paeth(a[i], b[i], c[i]));
    }
}

/// Rows filtered and compressed per parallel task.
const GROUP_ROWS: usize = 32;

/// Adler-32 of `a`'s data followed by `len_b` bytes with checksum `b` (zlib's combine).
fn adler32_combine(a: u32, b: u32, len_b: usize) -> u32 {
    const BASE: u64 = 65521;
    let rem = len_b as u64 % BASE;
    let (a1, a2) = ((a & 0xffff) as u64, (a >> 16) as u64);
    let (b1, b2) = ((b & 0xffff) as u64, (b >> 16) as u64);
    let s1 = (a1 + b1 + BASE - 1) % BASE;
    let s2 = (a2 + b2 + rem * a1 + BASE - rem) % BASE;
    (s1 | s2 << 16) as u32
}

/// The zlib stream of the Paeth-filtered rows of `data` (`height` rows of `row` bytes,
/// `bpp` bytes per pixel), as fdeflate writes it row by row, and the filtered length.
pub(super) fn zlib_paeth(data: &[u8], row: usize, bpp: usize) -> (Vec<u8>, usize) {
    let height = data.len().checked_div(row).unwrap_or(0);
    let groups: Vec<(Bits, u32, usize)> = (0..height.div_ceil(GROUP_ROWS))
        .into_par_iter()
        .map(|g| {
            let (y0, y1) = (g * GROUP_ROWS, ((g + 1) * GROUP_ROWS).min(height));
            let mut bits = Bits::default();
            let mut adler = simd_adler32::Adler32::new();
            let mut filtered = vec![0u8; row + 1];
            let zeros = vec![0u8; if y0 == 0 { row } else { 0 }];
            for y in y0..y1 {
                let prev = if y > 0 {
                    &data[(y - 1) * row..y * row]
                } else {
                    &zeros[..]
                };
                paeth_row(prev, &data[y * row..(y + 1) * row], bpp, &mut filtered);
                adler.write(&filtered);
                bits.data(&filtered);
            }
            (bits, adler.finish(), (y1 - y0) * (row + 1))
        })
        .collect();
    let mut out = Bits {
        out: HEADER[..53].to_vec(),
        ..Default::default()
    };
    out.put(HEADER[53] as u64, 5);
    let (mut adler, mut len) = (1u32, 0);
    for (bits, a, n) in &groups {
        out.append(bits);
        adler = adler32_combine(adler, *a, *n);
        len += n;
    }
    // End of block, padding, checksum.
    out.put(CODES[256] as u64, LENGTHS[256]);
    let mut bytes = out.finish();
    bytes.extend_from_slice(&adler.to_be_bytes());
    (bytes, len)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn adler_combines_as_one_pass() {
        let data: Vec<u8> = (0..100_000u32).map(|i| (i * 7919 % 251) as u8).collect();
        let whole = simd_adler32::adler32(&data.as_slice());
        for cut in [0, 1, 5552, 65_521, 70_000, 100_000] {
            let (a, b) = data.split_at(cut);
            let (ha, hb) = (simd_adler32::adler32(&a), simd_adler32::adler32(&b));
            assert_eq!(adler32_combine(ha, hb, b.len()), whole, "cut at {cut}");
        }
    }

    #[test]
    fn length_symbols_follow_deflate() {
        assert_eq!(length_symbol(3), (257, 0));
        assert_eq!(length_symbol(10), (264, 0));
        assert_eq!(length_symbol(11), (265, 1));
        assert_eq!(length_symbol(12), (265, 1));
        assert_eq!(length_symbol(257), (284, 5));
        assert_eq!(length_symbol(258), (285, 0));
    }
}
