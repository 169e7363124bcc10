//! PNG encoder for 8-bit RGB and RGBA images (no external crates).
//!
//! The image data is filtered per row (the PNG filter among None, Sub, Up,
//! Average and Paeth with the smallest sum of absolute residuals), then
//! compressed into a zlib stream by DEFLATE with fixed Huffman codes and a
//! hash-chain LZ77 matcher. When compression does not help (noise-like
//! data) the stream falls back to stored blocks. CRC-32 and Adler-32 are
//! computed here.

/// CRC-32 lookup table (IEEE polynomial 0xEDB88320, reflected).
const CRC_TABLE: [u32; 256] = {
    let mut table = [0u32; 256];
    let mut n = 0;
    while n < 256 {
        let mut c = n as u32;
        let mut k = 0;
        while k < 8 {
            c = if c & 1 != 0 { 0xEDB8_8320 ^ (c >> 1) } else { c >> 1 };
            k += 1;
        }
        table[n] = c;
        n += 1;
    }
    table
};

/// CRC-32 (as used by PNG chunks and gzip) of `data`.
pub fn crc32(data: &[u8]) -> u32 {
    crc32_update(0xFFFF_FFFF, data) ^ 0xFFFF_FFFF
}

fn crc32_update(mut c: u32, data: &[u8]) -> u32 {
    for &b in data {
        c = CRC_TABLE[((c ^ b as u32) & 0xFF) as usize] ^ (c >> 8);
    }
    c
}

/// Adler-32 checksum (as used by zlib streams) of `data`.
pub fn adler32(data: &[u8]) -> u32 {
    const MOD: u32 = 65521;
    let (mut a, mut b) = (1u32, 0u32);
    // 5552 is the largest block for which `b` cannot overflow a u32.
    for chunk in data.chunks(5552) {
        for &x in chunk {
            a += x as u32;
            b += a;
        }
        a %= MOD;
        b %= MOD;
    }
    (b << 16) | a
}

/// LSB-first bit writer for DEFLATE.
struct BitWriter {
    out: Vec<u8>,
    acc: u64,
    nbits: u32,
}

impl BitWriter {
    fn new(capacity: usize) -> Self {
        Self {
            out: Vec::with_capacity(capacity),
            acc: 0,
            nbits: 0,
        }
    }

    /// Append the low `n` bits of `bits` (n ≤ 32), least significant first.
    #[inline]
    fn put(&mut self, bits: u32, n: u32) {
        self.acc |= (bits as u64) << self.nbits;
        self.nbits += n;
        while self.nbits >= 8 {
            self.out.push(self.acc as u8);
            self.acc >>= 8;
            self.nbits -= 8;
        }
    }

    fn finish(mut self) -> Vec<u8> {
        if self.nbits > 0 {
            self.out.push(self.acc as u8);
        }
        self.out
    }
}

fn reverse_bits(code: u32, len: u32) -> u32 {
    code.reverse_bits() >> (32 - len)
}

const LEN_BASE: [u16; 29] = [
    3, 4, 5, 6, 7, 8, 9, 10, 11, 13, 15, 17, 19, 23, 27, 31, 35, 43, 51, 59, 67, 83, 99, 115, 131, 163, 195, 227, 258,
];
const LEN_EXTRA: [u8; 29] = [
    0, 0, 0, 0, 0, 0, 0, 0, 1, 1, 1, 1, 2, 2, 2, 2, 3, 3, 3, 3, 4, 4, 4, 4, 5, 5, 5, 5, 0,
];
const DIST_BASE: [u16; 30] = [
    1, 2, 3, 4, 5, 7, 9, 13, 17, 25, 33, 49, 65, 97, 129, 193, 257, 385, 513, 769, 1025, 1537, 2049, 3073, 4097, 6145,
    8193, 12289, 16385, 24577,
];
const DIST_EXTRA: [u8; 30] = [
    0, 0, 0, 0, 1, 1, 2, 2, 3, 3, 4, 4, 5, 5, 6, 6, 7, 7, 8, 8, 9, 9, 10, 10, 11, 11, 12, 12, 13, 13,
];

/// Fixed-Huffman code tables (codes already bit-reversed for LSB-first output).
struct FixedCodes {
    /// Literal/length symbol 0..=287 → (reversed code, length).
    lit: [(u16, u8); 288],
    /// Match length 3..=258 → length-code index 0..29.
    len_index: [u8; 259],
}

impl FixedCodes {
    fn new() -> Self {
        let mut lit = [(0u16, 0u8); 288];
        for (sym, entry) in lit.iter_mut().enumerate() {
            let s = sym as u32;
            let (code, len) = match s {
                0..=143 => (0x30 + s, 8),
                144..=255 => (0x190 + s - 144, 9),
                256..=279 => (s - 256, 7),
                _ => (0xC0 + s - 280, 8),
            };
            *entry = (reverse_bits(code, len) as u16, len as u8);
        }
        let mut len_index = [0u8; 259];
        for (len, entry) in len_index.iter_mut().enumerate().skip(3) {
            *entry = (LEN_BASE.partition_point(|&b| b as usize <= len) - 1) as u8;
        }
        Self { lit, len_index }
    }

    #[inline]
    fn literal(&self, w: &mut BitWriter, sym: usize) {
        let (c, l) = self.lit[sym];
        w.put(c as u32, l as u32);
    }

    #[inline]
    fn matched(&self, w: &mut BitWriter, len: usize, dist: usize) {
        let li = self.len_index[len] as usize;
        self.literal(w, 257 + li);
        if LEN_EXTRA[li] > 0 {
            w.put((len - LEN_BASE[li] as usize) as u32, LEN_EXTRA[li] as u32);
        }
        let di = DIST_BASE.partition_point(|&b| b as usize <= dist) - 1;
        w.put(reverse_bits(di as u32, 5), 5);
        if DIST_EXTRA[di] > 0 {
            w.put((dist - DIST_BASE[di] as usize) as u32, DIST_EXTRA[di] as u32);
        }
    }
}

const WINDOW: usize = 1 << 15;
const HASH_BITS: u32 = 15;
const MAX_MATCH: usize = 258;
const MAX_CHAIN: usize = 48;
const GOOD_ENOUGH: usize = 128;

#[inline]
fn hash3(d: &[u8], i: usize) -> usize {
    let v = (d[i] as u32) | (d[i + 1] as u32) << 8 | (d[i + 2] as u32) << 16;
    (v.wrapping_mul(0x9E37_79B1) >> (32 - HASH_BITS)) as usize
}

/// Raw DEFLATE (RFC 1951) with one fixed-Huffman block and greedy LZ77.
fn deflate_fixed(data: &[u8]) -> Vec<u8> {
    let codes = FixedCodes::new();
    let mut w = BitWriter::new(data.len() / 4 + 64);
    w.put(1, 1); // BFINAL
    w.put(1, 2); // BTYPE = 01, fixed Huffman
    let n = data.len();
    let mut head = vec![-1i32; 1 << HASH_BITS];
    let mut prev = vec![-1i32; WINDOW];
    let insert = |head: &mut [i32], prev: &mut [i32], p: usize| {
        let h = hash3(data, p);
        prev[p & (WINDOW - 1)] = head[h];
        head[h] = p as i32;
    };
    let mut i = 0;
    while i < n {
        let mut best_len = 0;
        let mut best_dist = 0;
        if i + 3 <= n {
            let max_len = MAX_MATCH.min(n - i);
            let mut cand = head[hash3(data, i)];
            let mut chain = 0;
            while cand >= 0 && chain < MAX_CHAIN {
                let c = cand as usize;
                if c >= i || i - c > WINDOW - 1 {
                    break;
                }
                if data[c + best_len.min(max_len - 1)] == data[i + best_len.min(max_len - 1)] {
                    let l = data[c..c + max_len]
                        .iter()
                        .zip(&data[i..i + max_len])
                        .take_while(|(a, b)| a == b)
                        .count();
                    if l > best_len {
                        best_len = l;
                        best_dist = i - c;
                        if l >= GOOD_ENOUGH.min(max_len) {
                            break;
                        }
                    }
                }
                let next = prev[c & (WINDOW - 1)];
                if next >= cand {
                    break;
                }
                cand = next;
                chain += 1;
            }
        }
        if best_len >= 3 {
            codes.matched(&mut w, best_len, best_dist);
            for p in i..(i + best_len).min(n.saturating_sub(2)) {
                insert(&mut head, &mut prev, p);
            }
            i += best_len;
        } else {
            codes.literal(&mut w, data[i] as usize);
            if i + 3 <= n {
                insert(&mut head, &mut prev, i);
            }
            i += 1;
        }
    }
    codes.literal(&mut w, 256); // end of block
    w.finish()
}

/// Raw DEFLATE made only of stored (uncompressed) blocks.
fn deflate_stored(data: &[u8]) -> Vec<u8> {
    let mut out = Vec::with_capacity(data.len() + 5 * (data.len() / 65535 + 1));
    let mut chunks = data.chunks(65535).peekable();
    if chunks.peek().is_none() {
        out.extend_from_slice(&[1, 0, 0, 0xFF, 0xFF]);
    }
    while let Some(c) = chunks.next() {
        out.push(chunks.peek().is_none() as u8); // BFINAL, BTYPE = 00, padding to the byte boundary
        let len = c.len() as u16;
        out.extend_from_slice(&len.to_le_bytes());
        out.extend_from_slice(&(!len).to_le_bytes());
        out.extend_from_slice(c);
    }
    out
}

/// zlib stream (RFC 1950) of `data`: fixed-Huffman DEFLATE, or stored
/// blocks when those are smaller.
pub fn zlib_compress(data: &[u8]) -> Vec<u8> {
    let fixed = deflate_fixed(data);
    let stored_len = data.len() + 5 * data.len().div_ceil(65535).max(1);
    let body = if fixed.len() < stored_len {
        fixed
    } else {
        deflate_stored(data)
    };
    let mut out = Vec::with_capacity(body.len() + 6);
    out.extend_from_slice(&[0x78, 0x9C]); // 32 KiB window, deflate; (0x789C % 31 == 0)
    out.extend_from_slice(&body);
    out.extend_from_slice(&adler32(data).to_be_bytes());
    out
}

#[inline]
fn paeth(a: u8, b: u8, c: u8) -> u8 {
    let p = a as i16 + b as i16 - c as i16;
    let (pa, pb, pc) = ((p - a as i16).abs(), (p - b as i16).abs(), (p - c as i16).abs());
    if pa <= pb && pa <= pc {
        a
    } else if pb <= pc {
        b
    } else {
        c
    }
}

/// Filter the scanlines: each output row is a filter-type byte followed
/// by the filtered bytes (filter chosen by minimum sum of |residual|).
fn filter_rows(width: usize, height: usize, bpp: usize, data: &[u8]) -> Vec<u8> {
    let stride = width * bpp;
    let mut out = Vec::with_capacity(height * (stride + 1));
    let zero = vec![0u8; stride];
    let mut cand: [Vec<u8>; 5] = std::array::from_fn(|_| vec![0u8; stride]);
    for y in 0..height {
        let row = &data[y * stride..(y + 1) * stride];
        let up = if y > 0 {
            &data[(y - 1) * stride..y * stride]
        } else {
            &zero[..]
        };
        for i in 0..stride {
            let a = if i >= bpp { row[i - bpp] } else { 0 };
            let c = if i >= bpp { up[i - bpp] } else { 0 };
            let (x, b) = (row[i], up[i]);
            cand[0][i] = x;
            cand[1][i] = x.wrapping_sub(a);
            cand[2][i] = x.wrapping_sub(b);
            cand[3][i] = x.wrapping_sub(((a as u16 + b as u16) / 2) as u8);
            cand[4][i] = x.wrapping_sub(paeth(a, b, c));
        }
        let score = |v: &[u8]| v.iter().map(|&r| (r as i8).unsigned_abs() as u64).sum::<u64>();
        let best = (0..5).min_by_key(|&f| score(&cand[f])).unwrap_or(0);
        out.push(best as u8);
        out.extend_from_slice(&cand[best]);
    }
    out
}

fn chunk(out: &mut Vec<u8>, kind: &[u8; 4], data: &[u8]) {
    out.extend_from_slice(&(data.len() as u32).to_be_bytes());
    out.extend_from_slice(kind);
    out.extend_from_slice(data);
    let crc = crc32_update(crc32_update(0xFFFF_FFFF, kind), data) ^ 0xFFFF_FFFF;
    out.extend_from_slice(&crc.to_be_bytes());
}

fn encode(width: usize, height: usize, data: &[u8], channels: usize) -> Vec<u8> {
    assert!(
        width >= 1 && height >= 1,
        "PNG dimensions must be at least 1×1 (got {width}×{height})"
    );
    assert!(width < 1 << 31 && height < 1 << 31, "PNG dimensions must be below 2^31");
    assert_eq!(
        data.len(),
        width * height * channels,
        "pixel buffer length must be width·height·{channels}"
    );
    let mut ihdr = Vec::with_capacity(13);
    ihdr.extend_from_slice(&(width as u32).to_be_bytes());
    ihdr.extend_from_slice(&(height as u32).to_be_bytes());
    // bit depth 8; colour type 2 (RGB) or 6 (RGBA); deflate; adaptive filtering; no interlace
    ihdr.extend_from_slice(&[8, if channels == 4 { 6 } else { 2 }, 0, 0, 0]);
    let idat = zlib_compress(&filter_rows(width, height, channels, data));
    let mut out = Vec::with_capacity(idat.len() + 64);
    out.extend_from_slice(&[0x89, b'P', b'N', b'G', b'\r', b'\n', 0x1A, b'\n']);
    chunk(&mut out, b"IHDR", &ihdr);
    chunk(&mut out, b"IDAT", &idat);
    chunk(&mut out, b"IEND", &[]);
    out
}

/// Encode an 8-bit RGB image as a PNG file.
///
/// `rgb` holds `width·height` pixels row by row from the top, three bytes
/// (R, G, B) each.
///
/// # Panics
/// If a dimension is zero or ≥ 2³¹, or `rgb.len() != 3·width·height`.
pub fn encode_rgb(width: usize, height: usize, rgb: &[u8]) -> Vec<u8> {
    encode(width, height, rgb, 3)
}

/// Encode an 8-bit RGBA image (non-premultiplied alpha) as a PNG file.
///
/// `rgba` holds `width·height` pixels row by row from the top, four bytes each.
///
/// # Panics
/// If a dimension is zero or ≥ 2³¹, or `rgba.len() != 4·width·height`.
pub fn encode_rgba(width: usize, height: usize, rgba: &[u8]) -> Vec<u8> {
    encode(width, height, rgba, 4)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn checksums_match_reference_values() {
        assert_eq!(crc32(b"123456789"), 0xCBF4_3926);
        assert_eq!(crc32(b""), 0);
        assert_eq!(adler32(b"Wikipedia"), 0x11E6_0398);
        assert_eq!(adler32(b""), 1);
        let big = vec![0xFFu8; 100_000];
        // Reference computed with the naive definition.
        let (mut a, mut b) = (1u64, 0u64);
        for &x in &big {
            a = (a + x as u64) % 65521;
            b = (b + a) % 65521;
        }
        assert_eq!(adler32(&big), ((b << 16) | a) as u32);
    }

    #[test]
    fn flat_image_compresses_strongly() {
        let (w, h) = (1200, 900);
        let png = encode_rgb(w, h, &vec![200u8; w * h * 3]);
        assert!(png.len() < 25_000, "flat 1200×900 PNG is {} bytes", png.len());
        assert_eq!(&png[..8], &[0x89, b'P', b'N', b'G', b'\r', b'\n', 0x1A, b'\n']);
        assert_eq!(u32::from_be_bytes(png[16..20].try_into().unwrap()), 1200);
        assert_eq!(u32::from_be_bytes(png[20..24].try_into().unwrap()), 900);
    }

    #[test]
    fn noise_falls_back_to_stored_blocks() {
        let mut x = 0x1234_5678u32;
        let data: Vec<u8> = (0..200_000)
            .map(|_| {
                x ^= x << 13;
                x ^= x >> 17;
                x ^= x << 5;
                (x >> 24) as u8
            })
            .collect();
        let z = zlib_compress(&data);
        assert!(
            z.len() <= data.len() + 6 + 5 * 4,
            "stored fallback not taken: {}",
            z.len()
        );
        assert_eq!(z[2] & 0b110, 0, "first block should be stored");
    }

    #[test]
    #[should_panic(expected = "pixel buffer length")]
    fn wrong_buffer_length_panics() {
        encode_rgb(2, 2, &[0; 11]);
    }
}
