//! The WebM container (a subset of Matroska, itself EBML): writing one VP9
//! video track with optional alpha, and reading such a file back (mien's
//! own or another muxer's) for tests and `mien bench`.
//!
//! No crate writes VP9 alpha: `webm` (libwebm) has no BlockAdditions. The
//! writer is therefore here, and small: every element is built bottom-up
//! into a `Vec<u8>`, so each size is known before its parent is written.
//!
//! Layout written (docs/stickers.md, "WebM"):
//!
//! ```text
//! EBML header (DocType webm, version 4)
//! Segment
//!   Info      TimestampScale 1 ms, Duration, MuxingApp, WritingApp
//!   Tracks    one TrackEntry: V_VP9, PixelWidth/Height, AlphaMode 1 if alpha
//!   Cluster…  Timestamp, then per frame a BlockGroup { Block,
//!             ReferenceBlock (unless a keyframe), BlockDuration,
//!             BlockAdditions { BlockMore { BlockAddID 1,
//!             BlockAdditional = the alpha frame } } (if alpha) }
//! ```
//!
//! Every block carries its duration (a held frame is one block that lasts
//! longer), so that players show the last frame until the clip's end
//! instead of stopping at its start. A block without one (a SimpleBlock,
//! as other muxers write) reads as lasting until the next block.

/// Element IDs (with their length-marker bits, as written).
pub mod id {
    pub const EBML: u32 = 0x1A45_DFA3;
    pub const EBML_VERSION: u32 = 0x4286;
    pub const EBML_READ_VERSION: u32 = 0x42F7;
    pub const EBML_MAX_ID_LENGTH: u32 = 0x42F2;
    pub const EBML_MAX_SIZE_LENGTH: u32 = 0x42F3;
    pub const DOC_TYPE: u32 = 0x4282;
    pub const DOC_TYPE_VERSION: u32 = 0x4287;
    pub const DOC_TYPE_READ_VERSION: u32 = 0x4285;
    pub const SEGMENT: u32 = 0x1853_8067;
    pub const INFO: u32 = 0x1549_A966;
    pub const TIMESTAMP_SCALE: u32 = 0x2A_D7B1;
    pub const DURATION: u32 = 0x4489;
    pub const MUXING_APP: u32 = 0x4D80;
    pub const WRITING_APP: u32 = 0x5741;
    pub const TRACKS: u32 = 0x1654_AE6B;
    pub const TRACK_ENTRY: u32 = 0xAE;
    pub const TRACK_NUMBER: u32 = 0xD7;
    pub const TRACK_UID: u32 = 0x73C5;
    pub const TRACK_TYPE: u32 = 0x83;
    pub const FLAG_LACING: u32 = 0x9C;
    pub const CODEC_ID: u32 = 0x86;
    pub const MAX_BLOCK_ADDITION_ID: u32 = 0x55EE;
    pub const VIDEO: u32 = 0xE0;
    pub const PIXEL_WIDTH: u32 = 0xB0;
    pub const PIXEL_HEIGHT: u32 = 0xBA;
    pub const ALPHA_MODE: u32 = 0x53C0;
    pub const COLOUR: u32 = 0x55B0;
    pub const MATRIX_COEFFICIENTS: u32 = 0x55B1;
    pub const RANGE: u32 = 0x55B9;
    pub const CLUSTER: u32 = 0x1F43_B675;
    pub const TIMESTAMP: u32 = 0xE7;
    pub const SIMPLE_BLOCK: u32 = 0xA3;
    pub const BLOCK_GROUP: u32 = 0xA0;
    pub const BLOCK: u32 = 0xA1;
    pub const BLOCK_DURATION: u32 = 0x9B;
    pub const REFERENCE_BLOCK: u32 = 0xFB;
    pub const BLOCK_ADDITIONS: u32 = 0x75A1;
    pub const BLOCK_MORE: u32 = 0xA6;
    pub const BLOCK_ADD_ID: u32 = 0xEE;
    pub const BLOCK_ADDITIONAL: u32 = 0xA5;
    pub const AUDIO: u32 = 0xE1;
}

/// One frame as stored: its start in ms, the VP9 frame, and the alpha
/// frame if the track has alpha.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Block {
    pub start_ms: u64,
    /// How long it shows (BlockDuration), if the file says.
    pub duration_ms: Option<u64>,
    pub keyframe: bool,
    pub data: Vec<u8>,
    pub alpha: Option<Vec<u8>>,
}

/// A WebM with one video track, as written or read.
#[derive(Debug, Clone, PartialEq)]
pub struct Movie {
    pub width: u32,
    pub height: u32,
    pub codec: String,
    /// AlphaMode 1: each block carries an alpha frame.
    pub alpha: bool,
    /// The whole clip's length (Info's Duration), in ms.
    pub duration_ms: f64,
    /// Tracks of any kind (mien writes one).
    pub tracks: usize,
    /// Whether any track is audio (mien writes none).
    pub audio: bool,
    pub blocks: Vec<Block>,
}

fn put_id(out: &mut Vec<u8>, id: u32) {
    let bytes = id.to_be_bytes();
    let skip = bytes.iter().take_while(|&&b| b == 0).count();
    out.extend_from_slice(&bytes[skip..]);
}

/// The shortest EBML size field for `n`.
fn put_size(out: &mut Vec<u8>, n: u64) {
    // A length of k bytes holds 7k bits; all ones is reserved (unknown).
    let k = (1..=8u32)
        .find(|&k| n < (1u64 << (7 * k)) - 1)
        .expect("element under 2^56 bytes");
    let v = n | (1u64 << (7 * k));
    out.extend_from_slice(&v.to_be_bytes()[8 - k as usize..]);
}

fn element(out: &mut Vec<u8>, id: u32, body: &[u8]) {
    put_id(out, id);
    put_size(out, body.len() as u64);
    out.extend_from_slice(body);
}

fn uint(out: &mut Vec<u8>, id: u32, v: u64) {
    let bytes = v.to_be_bytes();
    let skip = bytes.iter().take_while(|&&b| b == 0).count().min(7);
    element(out, id, &bytes[skip..]);
}

fn sint(out: &mut Vec<u8>, id: u32, v: i64) {
    let bytes = v.to_be_bytes();
    // Drop leading bytes that only repeat the sign.
    let mut skip = 0;
    while skip < 7 {
        let (b, next) = (bytes[skip], bytes[skip + 1]);
        if (b == 0 && next & 0x80 == 0) || (b == 0xFF && next & 0x80 != 0) {
            skip += 1;
        } else {
            break;
        }
    }
    element(out, id, &bytes[skip..]);
}

fn master(out: &mut Vec<u8>, id: u32, build: impl FnOnce(&mut Vec<u8>)) {
    let mut body = Vec::new();
    build(&mut body);
    element(out, id, &body);
}

/// A Block or SimpleBlock's body: track 1, timestamp relative to the
/// cluster, flags, the frame.
fn block_body(relative: i16, flags: u8, data: &[u8]) -> Vec<u8> {
    let mut b = Vec::with_capacity(data.len() + 4);
    b.push(0x81);
    b.extend_from_slice(&relative.to_be_bytes());
    b.push(flags);
    b.extend_from_slice(data);
    b
}

/// A cluster's blocks are at most this far (ms) after its timestamp (the
/// relative timestamp is an i16).
const CLUSTER_SPAN_MS: u64 = 30_000;

/// The file's bytes.
pub fn write(movie: &Movie, writing_app: &str) -> Vec<u8> {
    let mut out = Vec::new();
    master(&mut out, id::EBML, |h| {
        uint(h, id::EBML_VERSION, 1);
        uint(h, id::EBML_READ_VERSION, 1);
        uint(h, id::EBML_MAX_ID_LENGTH, 4);
        uint(h, id::EBML_MAX_SIZE_LENGTH, 8);
        element(h, id::DOC_TYPE, b"webm");
        uint(h, id::DOC_TYPE_VERSION, 4);
        uint(h, id::DOC_TYPE_READ_VERSION, 2);
    });
    master(&mut out, id::SEGMENT, |s| {
        master(s, id::INFO, |i| {
            uint(i, id::TIMESTAMP_SCALE, 1_000_000);
            element(i, id::DURATION, &movie.duration_ms.to_be_bytes());
            element(i, id::MUXING_APP, b"mien");
            element(i, id::WRITING_APP, writing_app.as_bytes());
        });
        master(s, id::TRACKS, |t| {
            master(t, id::TRACK_ENTRY, |e| {
                uint(e, id::TRACK_NUMBER, 1);
                uint(e, id::TRACK_UID, 1);
                uint(e, id::TRACK_TYPE, 1);
                uint(e, id::FLAG_LACING, 0);
                element(e, id::CODEC_ID, movie.codec.as_bytes());
                if movie.alpha {
                    uint(e, id::MAX_BLOCK_ADDITION_ID, 1);
                }
                master(e, id::VIDEO, |v| {
                    uint(v, id::PIXEL_WIDTH, movie.width.into());
                    uint(v, id::PIXEL_HEIGHT, movie.height.into());
                    if movie.alpha {
                        uint(v, id::ALPHA_MODE, 1);
                    }
                    master(v, id::COLOUR, |c| {
                        // BT.601 (SMPTE 170M), studio range: as mien
                        // converts RGB (super::yuv).
                        uint(c, id::MATRIX_COEFFICIENTS, 6);
                        uint(c, id::RANGE, 1);
                    });
                });
            });
        });
        let mut k = 0;
        // The block before (a later one refers to it unless a keyframe).
        let mut previous: Option<u64> = None;
        while k < movie.blocks.len() {
            let base = movie.blocks[k].start_ms;
            master(s, id::CLUSTER, |c| {
                uint(c, id::TIMESTAMP, base);
                while k < movie.blocks.len() && movie.blocks[k].start_ms - base <= CLUSTER_SPAN_MS {
                    let b = &movie.blocks[k];
                    let relative = (b.start_ms - base) as i16;
                    match (&b.alpha, b.duration_ms) {
                        (None, None) => {
                            let flags = if b.keyframe { 0x80 } else { 0 };
                            element(c, id::SIMPLE_BLOCK, &block_body(relative, flags, &b.data));
                        }
                        (alpha, duration) => master(c, id::BLOCK_GROUP, |g| {
                            element(g, id::BLOCK, &block_body(relative, 0, &b.data));
                            if let (false, Some(p)) = (b.keyframe, previous) {
                                sint(g, id::REFERENCE_BLOCK, p as i64 - b.start_ms as i64);
                            }
                            if let Some(d) = duration {
                                uint(g, id::BLOCK_DURATION, d);
                            }
                            if let Some(alpha) = alpha {
                                master(g, id::BLOCK_ADDITIONS, |a| {
                                    master(a, id::BLOCK_MORE, |m| {
                                        uint(m, id::BLOCK_ADD_ID, 1);
                                        element(m, id::BLOCK_ADDITIONAL, alpha);
                                    });
                                });
                            }
                        }),
                    }
                    previous = Some(b.start_ms);
                    k += 1;
                }
            });
        }
    });
    out
}

/// Why a file could not be read as WebM.
pub type ReadError = String;

struct Reader<'a> {
    data: &'a [u8],
    at: usize,
}

impl<'a> Reader<'a> {
    fn vint(&mut self, keep_marker: bool) -> Result<(u64, bool), ReadError> {
        let first = *self.data.get(self.at).ok_or("the file ends inside an element header")?;
        let len = first.leading_zeros() as usize + 1;
        if len > 8 || self.at + len > self.data.len() {
            return Err(format!("a bad element header at byte {}", self.at));
        }
        let mut v = if keep_marker {
            first as u64
        } else {
            (first as u64) & (0xFF >> len)
        };
        for i in 1..len {
            v = (v << 8) | self.data[self.at + i] as u64;
        }
        let unknown = !keep_marker && v == (1u64 << (7 * len)) - 1;
        self.at += len;
        Ok((v, unknown))
    }

    /// The next element: its ID and its body.
    fn next(&mut self) -> Result<Option<(u32, &'a [u8])>, ReadError> {
        if self.at >= self.data.len() {
            return Ok(None);
        }
        let (element, _) = self.vint(true)?;
        let (size, unknown) = self.vint(false)?;
        let end = if unknown {
            self.data.len()
        } else {
            self.at
                .checked_add(size as usize)
                .filter(|&e| e <= self.data.len())
                .ok_or_else(|| format!("element {element:#x} runs past the end of the file"))?
        };
        let body = &self.data[self.at..end];
        self.at = end;
        Ok(Some((element as u32, body)))
    }
}

fn children(data: &[u8]) -> Reader<'_> {
    Reader { data, at: 0 }
}

fn read_uint(b: &[u8]) -> u64 {
    b.iter().fold(0u64, |v, &x| (v << 8) | x as u64)
}

fn read_float(b: &[u8]) -> f64 {
    match b.len() {
        4 => f32::from_be_bytes(b.try_into().expect("4 bytes")) as f64,
        8 => f64::from_be_bytes(b.try_into().expect("8 bytes")),
        _ => 0.0,
    }
}

/// A block's track, relative timestamp, flags and frame.
fn read_block(b: &[u8]) -> Result<(u64, i16, u8, &[u8]), ReadError> {
    let mut r = children(b);
    let (track, _) = r.vint(false)?;
    let rest = &b[r.at..];
    if rest.len() < 3 {
        return Err("a block shorter than its header".into());
    }
    Ok((track, i16::from_be_bytes([rest[0], rest[1]]), rest[2], &rest[3..]))
}

/// Reads the first video track of a WebM (lacing unsupported: mien and
/// ffmpeg write none for video).
pub fn read(data: &[u8]) -> Result<Movie, ReadError> {
    let mut top = children(data);
    let (first, _) = top.next()?.ok_or("an empty file")?;
    if first != id::EBML {
        return Err("not an EBML file (no EBML header)".into());
    }
    let mut movie = Movie {
        width: 0,
        height: 0,
        codec: String::new(),
        alpha: false,
        duration_ms: 0.0,
        tracks: 0,
        audio: false,
        blocks: Vec::new(),
    };
    let mut scale_ns = 1_000_000u64;
    let mut video_track = None;
    while let Some((element, body)) = top.next()? {
        if element != id::SEGMENT {
            continue;
        }
        let mut seg = children(body);
        while let Some((element, body)) = seg.next()? {
            match element {
                id::INFO => {
                    let mut i = children(body);
                    let mut duration = 0.0;
                    while let Some((e, b)) = i.next()? {
                        match e {
                            id::TIMESTAMP_SCALE => scale_ns = read_uint(b).max(1),
                            id::DURATION => duration = read_float(b),
                            _ => {}
                        }
                    }
                    movie.duration_ms = duration * scale_ns as f64 / 1e6;
                }
                id::TRACKS => {
                    let mut t = children(body);
                    while let Some((e, b)) = t.next()? {
                        if e != id::TRACK_ENTRY {
                            continue;
                        }
                        movie.tracks += 1;
                        let (mut number, mut kind, mut codec) = (0, 0, String::new());
                        let (mut w, mut h, mut alpha) = (0, 0, false);
                        let mut f = children(b);
                        while let Some((e, b)) = f.next()? {
                            match e {
                                id::TRACK_NUMBER => number = read_uint(b),
                                id::TRACK_TYPE => kind = read_uint(b),
                                id::CODEC_ID => codec = String::from_utf8_lossy(b).into_owned(),
                                id::AUDIO => movie.audio = true,
                                id::VIDEO => {
                                    let mut v = children(b);
                                    while let Some((e, b)) = v.next()? {
                                        match e {
                                            id::PIXEL_WIDTH => w = read_uint(b) as u32,
                                            id::PIXEL_HEIGHT => h = read_uint(b) as u32,
                                            id::ALPHA_MODE => alpha = read_uint(b) == 1,
                                            _ => {}
                                        }
                                    }
                                }
                                _ => {}
                            }
                        }
                        if kind == 2 {
                            movie.audio = true;
                        }
                        if kind == 1 && video_track.is_none() {
                            video_track = Some(number);
                            (movie.width, movie.height, movie.alpha, movie.codec) = (w, h, alpha, codec);
                        }
                    }
                }
                id::CLUSTER => {
                    let mut c = children(body);
                    let mut base = 0u64;
                    while let Some((e, b)) = c.next()? {
                        let at = |relative: i16| -> u64 {
                            let ticks = (base as i64 + relative as i64).max(0) as u64;
                            ticks * scale_ns / 1_000_000
                        };
                        match e {
                            id::TIMESTAMP => base = read_uint(b),
                            id::SIMPLE_BLOCK => {
                                let (track, relative, flags, frame) = read_block(b)?;
                                if Some(track) == video_track {
                                    movie.blocks.push(Block {
                                        start_ms: at(relative),
                                        duration_ms: None,
                                        keyframe: flags & 0x80 != 0,
                                        data: frame.to_vec(),
                                        alpha: None,
                                    });
                                }
                            }
                            id::BLOCK_GROUP => {
                                let mut g = children(b);
                                let (mut block, mut alpha, mut referenced) = (None, None, false);
                                let mut duration = None;
                                while let Some((e, b)) = g.next()? {
                                    match e {
                                        id::BLOCK => block = Some(read_block(b)?),
                                        id::REFERENCE_BLOCK => referenced = true,
                                        id::BLOCK_DURATION => duration = Some(read_uint(b) * scale_ns / 1_000_000),
                                        id::BLOCK_ADDITIONS => {
                                            let mut a = children(b);
                                            while let Some((e, b)) = a.next()? {
                                                if e != id::BLOCK_MORE {
                                                    continue;
                                                }
                                                let (mut add_id, mut extra) = (1, None);
                                                let mut m = children(b);
                                                while let Some((e, b)) = m.next()? {
                                                    match e {
                                                        id::BLOCK_ADD_ID => add_id = read_uint(b),
                                                        id::BLOCK_ADDITIONAL => extra = Some(b.to_vec()),
                                                        _ => {}
                                                    }
                                                }
                                                if add_id == 1 {
                                                    alpha = extra;
                                                }
                                            }
                                        }
                                        _ => {}
                                    }
                                }
                                if let Some((track, relative, _, frame)) = block
                                    && Some(track) == video_track
                                {
                                    movie.blocks.push(Block {
                                        start_ms: at(relative),
                                        duration_ms: duration,
                                        keyframe: !referenced,
                                        data: frame.to_vec(),
                                        alpha,
                                    });
                                }
                            }
                            _ => {}
                        }
                    }
                }
                _ => {}
            }
        }
    }
    if video_track.is_none() {
        return Err("no video track".into());
    }
    Ok(movie)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_are_shortest_and_round_trip() {
        for (n, len) in [(0u64, 1), (126, 1), (127, 2), (16382, 2), (16383, 3), (1 << 30, 5)] {
            let mut out = Vec::new();
            put_size(&mut out, n);
            assert_eq!(out.len(), len, "size field for {n}");
            let mut r = Reader { data: &out, at: 0 };
            assert_eq!(r.vint(false).unwrap(), (n, false));
        }
        let mut out = Vec::new();
        sint(&mut out, id::REFERENCE_BLOCK, -40);
        assert_eq!(out, [0xFB, 0x81, 0xD8]);
        let mut out = Vec::new();
        sint(&mut out, id::REFERENCE_BLOCK, -200);
        assert_eq!(out, [0xFB, 0x82, 0xFF, 0x38]);
    }

    #[test]
    fn a_movie_reads_back_as_written() {
        let blocks: Vec<Block> = (0..70u64)
            .map(|i| Block {
                // Past one cluster's span, so two clusters are written.
                start_ms: i * 500,
                // Written with durations and without (a SimpleBlock).
                duration_ms: (i % 3 != 0).then_some(500 + i),
                keyframe: i % 20 == 0,
                data: vec![i as u8; 3 + i as usize],
                alpha: Some(vec![0xA0 ^ i as u8; 2]),
            })
            .collect();
        for alpha in [true, false] {
            let movie = Movie {
                width: 512,
                height: 300,
                codec: "V_VP9".into(),
                alpha,
                duration_ms: 35_000.0,
                tracks: 1,
                audio: false,
                blocks: blocks
                    .iter()
                    .cloned()
                    .map(|b| Block {
                        alpha: b.alpha.filter(|_| alpha),
                        ..b
                    })
                    .collect(),
            };
            let bytes = write(&movie, "mien test");
            assert_eq!(read(&bytes).unwrap(), movie);
            // Truncated inside an element: an error, not a panic.
            for cut in [1, 10, bytes.len() / 2, bytes.len() - 1] {
                assert!(read(&bytes[..cut]).is_err(), "cut at {cut}");
            }
        }
    }
}
