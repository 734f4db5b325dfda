//! GIF's LZW compression of a frame's palette indices: the stream the gif
//! crate's own encoder (weezl) writes, only faster. The dictionary is one
//! open-addressed hash table of 8 192 words (32 KiB, in the first-level
//! cache) where weezl walks a tree of nodes; compressing frames was a
//! quarter of a GIF render's CPU. (weezl also leaves out the 17th string
//! to start with a given prefix, which this keeps: the stream is then a
//! little shorter, and decodes the same.)
//!
//! Runs of one byte (a frame's unchanged pixels, stored transparent; a
//! cartoon's flat colours) follow a list of their codes per byte instead
//! of the table: LZW took 18–19 % of a cartoon clip's GIF render's CPU,
//! 10–11 % with the lists (a photo's share is the same either way). A
//! stretch of one byte is measured eight bytes at a time and then crossed
//! a code at a time, from the lengths of that byte's runs: most of a
//! photo clip's transparent bytes lie in stretches of 64 or more.
//!
//! The stream: a clear code first; codes start one bit wider than the
//! smallest code size that holds every index (at least 2) and grow by a
//! bit when the next free code passes the widest one, up to 12 bits; when
//! the dictionary's 4 096 codes are spent, a clear code starts it afresh;
//! the end code last, padded to a byte.

/// Largest code width, in bits.
const MAX_BITS: u32 = 12;
/// Codes a dictionary holds before it is cleared.
const MAX_CODES: u32 = 1 << MAX_BITS;
/// The hash table's size (a power of two, twice the most codes).
const SLOTS: usize = 2 * MAX_CODES as usize;

/// The smallest code size the gif format allows for `data`: the bits of its
/// largest index, at least 2 (as the gif crate chooses it).
fn min_code_size(data: &[u8]) -> u32 {
    let max = data.iter().copied().max().unwrap_or(0);
    (u32::from(max) + 1).max(4).next_power_of_two().trailing_zeros()
}

/// Bits packed least significant first, as GIF stores them.
struct Bits {
    out: Vec<u8>,
    acc: u64,
    len: u32,
}

impl Bits {
    #[inline(always)]
    fn put(&mut self, code: u32, width: u32) {
        self.acc |= u64::from(code) << self.len;
        self.len += width;
        if self.len >= 32 {
            self.out.extend_from_slice(&(self.acc as u32).to_le_bytes());
            self.acc >>= 32;
            self.len -= 32;
        }
    }

    fn finish(mut self) -> Vec<u8> {
        let bytes = self.len.div_ceil(8) as usize;
        self.out.extend_from_slice(&self.acc.to_le_bytes()[..bytes]);
        self.out
    }
}

/// The dictionary as it grows: hashed strings, and runs of one byte.
struct Dict {
    table: Vec<u32>,
    /// Runs of one byte (the transparent pixels of what did not change, a
    /// flat colour) skip the table: runs[c][j] is the code of c repeated
    /// j + 2 times (those strings are in no slot).
    runs: Vec<Vec<u16>>,
    /// The next code to add.
    next: u32,
    /// The width codes are written at now.
    width: u32,
    first: u32,
    clear: u32,
    min: u32,
}

impl Dict {
    /// The string `prefix` + `b` is not in the dictionary: `prefix` goes
    /// out, and the string comes in, at `slot` (its table slot and key) or
    /// (None) as the next of b's runs; the codes widen, or, spent, start
    /// afresh after a clear code.
    #[inline(always)]
    fn miss(&mut self, bits: &mut Bits, prefix: u32, slot: Option<(usize, u32)>, b: u8) {
        bits.put(prefix, self.width);
        if self.next < MAX_CODES {
            match slot {
                Some((s, key)) => self.table[s] = key << MAX_BITS | self.next,
                None => self.runs[b as usize].push(self.next as u16),
            }
        }
        self.next += 1;
        if self.next > 1 << self.width && self.width < MAX_BITS {
            self.width += 1;
        }
        if self.next > MAX_CODES {
            bits.put(self.clear, self.width);
            self.table.fill(0);
            self.runs.iter_mut().for_each(Vec::clear);
            self.next = self.first;
            self.width = self.min + 1;
        }
    }
}

/// How many of `s`'s first bytes are `b`, eight at a time.
fn run_length(s: &[u8], b: u8) -> usize {
    let pattern = u64::from_le_bytes([b; 8]);
    let mut words = s.chunks_exact(8);
    let mut n = 0;
    for w in &mut words {
        let x = u64::from_le_bytes(w.try_into().expect("8 bytes")) ^ pattern;
        if x != 0 {
            return n + (x.trailing_zeros() / 8) as usize;
        }
        n += 8;
    }
    n + words.remainder().iter().take_while(|&&x| x == b).count()
}

/// The frame data the gif crate's `write_lzw_pre_encoded_frame` takes: the
/// minimum code size, then the LZW stream of `data`.
pub fn encode(data: &[u8]) -> Vec<u8> {
    let min = min_code_size(data);
    let clear = 1u32 << min;
    let first = clear + 2;
    let mut bits = Bits {
        out: Vec::with_capacity(data.len() / 2 + 16),
        acc: 0,
        len: 0,
    };
    bits.out.push(min as u8);
    let width = min + 1;
    bits.put(clear, width);
    let Some((&head, rest)) = data.split_first() else {
        bits.put(clear + 1, width);
        return bits.finish();
    };
    let mut dict = Dict {
        // A slot holds (prefix code << 8 | byte) << 12 | code, or 0 if
        // empty (a code is never 0: codes added start at `first`).
        table: vec![0u32; SLOTS],
        runs: vec![Vec::new(); 256],
        next: first,
        width,
        first,
        clear,
        min,
    };
    let mut prefix = u32::from(head);
    // The string so far is `run_byte` repeated `run` times (0: not a run).
    let (mut run_byte, mut run) = (head, 1usize);
    let mut i = 0;
    'bytes: while let Some(&b) = rest.get(i) {
        if run > 0 && b == run_byte {
            // The string is b repeated, and so are the bytes ahead: the
            // whole stretch is worked out from the lengths of b's runs in
            // the dictionary, a code at a time, not a byte at a time.
            let mut left = run_length(&rest[i..], b);
            i += left;
            loop {
                // Known: b repeated up to have + 1 times.
                let have = dict.runs[b as usize].len();
                let can = (have + 1).saturating_sub(run).min(left);
                (run, left) = (run + can, left - can);
                if run >= 2 {
                    prefix = u32::from(dict.runs[b as usize][run - 2]);
                }
                if left == 0 {
                    continue 'bytes;
                }
                // One more b is not in the dictionary: the run one longer
                // comes in (runs[b] holds every shorter one).
                dict.miss(&mut bits, prefix, None, b);
                (prefix, run, left) = (u32::from(b), 1, left - 1);
            }
        }
        i += 1;
        let key = prefix << 8 | u32::from(b);
        let mut s = (key.wrapping_mul(0x9E37_79B1) >> (32 - SLOTS.trailing_zeros())) as usize;
        loop {
            let e = dict.table[s];
            if e == 0 {
                break;
            }
            if e >> MAX_BITS == key {
                prefix = e & (MAX_CODES - 1);
                run = 0;
                continue 'bytes;
            }
            s = (s + 1) & (SLOTS - 1);
        }
        // Not in the dictionary: the prefix goes out, prefix + byte comes
        // in, in slot s.
        dict.miss(&mut bits, prefix, Some((s, key)), b);
        prefix = u32::from(b);
        (run_byte, run) = (b, 1);
    }
    let (mut width, next) = (dict.width, dict.next);
    bits.put(prefix, width);
    // Reading that code, a decoder adds one more entry, and may widen.
    if next >= 1 << width && width < MAX_BITS {
        width += 1;
    }
    bits.put(clear + 1, width);
    bits.finish()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// What the gif crate (weezl) writes for `data`.
    fn reference(data: &[u8]) -> Vec<u8> {
        let mut f = gif::Frame {
            buffer: data.to_vec().into(),
            ..Default::default()
        };
        f.make_lzw_pre_encoded();
        f.buffer.into_owned()
    }

    /// `stream` (as [`encode`] returns it) decoded by weezl.
    fn decoded(stream: &[u8]) -> Vec<u8> {
        let mut d = weezl::decode::Decoder::new(weezl::BitOrder::Lsb, stream[0]);
        d.decode(&stream[1..]).expect("a valid LZW stream")
    }

    #[test]
    fn the_stream_decodes_back_and_is_the_gif_crates_or_smaller() {
        let mut rng = crate::test_rng::Lcg::new(7u64);
        let mut next = || rng.next_u32();
        let mut cases: Vec<Vec<u8>> = vec![vec![], vec![0], vec![255], vec![3, 3], vec![200; 60_000]];
        // Long runs of a few bytes (a frame's unchanged pixels, transparent,
        // between changed ones), lengths up to 700: runs that outgrow what
        // the dictionary holds of them, across its clears.
        for alphabet in [2u32, 5, 255] {
            let mut v = Vec::new();
            while v.len() < 200_000 {
                let run = 1 + next() % 700;
                let b = (next() % alphabet) as u8;
                v.extend(std::iter::repeat_n(b, run as usize));
            }
            cases.push(v);
        }
        // Alphabets of 2 to 256 indices (code sizes 2 to 8), short runs and
        // long, lengths that cross the 4 096-code clears many times.
        for alphabet in [2u32, 3, 4, 5, 16, 17, 128, 129, 256] {
            for len in [1usize, 2, 17, 300, 5_000, 65_535] {
                let mut v = Vec::with_capacity(len);
                while v.len() < len {
                    let run = 1 + next() % 6;
                    let b = (next() % alphabet) as u8;
                    v.extend(std::iter::repeat_n(b, run as usize));
                }
                v.truncate(len);
                cases.push(v);
            }
        }
        for data in &cases {
            let (ours, theirs) = (encode(data), reference(data));
            let what = format!("{} bytes of up to {:?}", data.len(), data.iter().max());
            assert_eq!(ours[0], theirs[0], "{what}: the minimum code size");
            assert!(decoded(&ours) == *data, "{what}: decodes back");
            // weezl's dictionary drops the 17th string to start with the
            // same prefix (its node of 16 becomes a full one without it);
            // with 16 indices or fewer that cannot happen, and the streams
            // are the same bytes.
            if data.iter().all(|&b| b < 16) {
                assert!(ours == theirs, "{what}: not weezl's bytes");
            } else {
                assert!(
                    ours.len() <= theirs.len(),
                    "{what}: {} > {} bytes",
                    ours.len(),
                    theirs.len()
                );
            }
        }
    }
}
