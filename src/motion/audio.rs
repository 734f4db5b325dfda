//! Loudness lip-flap: a WAV recording → how far the mouth opens over time, for
//! people who have audio but no viseme script (`--audio speech.wav`).
//!
//! RMS over 20 ms windows every 10 ms, smoothed (fast attack, slower
//! release), a noise gate under the quiet floor, and a scale set by the loud
//! end of the speech (95th percentile), so a soft and a loud recording move
//! the mouth alike.

use std::path::Path;

use crate::clip::Seconds;
use crate::error::{Error, Place, Result};

/// Window and hop of the loudness measure (s).
pub const WINDOW: Seconds = 0.020;
pub const HOP: Seconds = 0.010;
/// One-pole smoothing time constants (s): the mouth opens faster than it closes.
pub const ATTACK: Seconds = 0.015;
pub const RELEASE: Seconds = 0.060;

/// Mouth openness 0..1 every [`HOP`] seconds from `start`.
#[derive(Debug, Clone, PartialEq)]
pub struct Flap {
    pub start: Seconds,
    pub weights: Vec<f32>,
}

impl Flap {
    /// Openness at `t` (linear between samples, 0 outside).
    pub fn at(&self, t: Seconds) -> f32 {
        let x = (t - self.start) / HOP;
        if x < 0.0 || self.weights.is_empty() {
            return 0.0;
        }
        let k = x.floor() as usize;
        let f = (x - k as f64) as f32;
        match (self.weights.get(k), self.weights.get(k + 1)) {
            (Some(a), Some(b)) => a + (b - a) * f,
            (Some(a), None) => *a * (1.0 - f),
            _ => 0.0,
        }
    }
    /// When the recording ends.
    pub fn end(&self) -> Seconds {
        self.start + self.weights.len() as f64 * HOP
    }
}

/// Lowest and highest sample rates read (speech below 8 kHz is not
/// recorded; 384 kHz is the highest rate audio interfaces offer).
pub const MIN_RATE: u32 = 8_000;
pub const MAX_RATE: u32 = 384_000;

/// Mean square loudness per hop, accumulated one sample at a time so that a
/// recording of any length takes memory for its hops only (100 a second).
///
/// Hop `k` is centred on sample `b(k) = round(k × rate × HOP)`, computed
/// from `k` alone, so no rounding accumulates (a 22 050 Hz recording stays
/// in step at the end of an hour); its window runs from `b(k − 1)` to
/// `b(k + 1)` (`WINDOW` = 2 × `HOP`).
struct Loudness {
    rate: u64,
    /// Sum of squares of the samples in [b(k), b(k + 1)) for each block k.
    blocks: Vec<f64>,
    sum: f64,
    /// Sample position, and where the current block ends.
    pos: u64,
    end: u64,
}

impl Loudness {
    fn new(rate: u32) -> Self {
        let mut l = Loudness {
            rate: u64::from(rate),
            blocks: Vec::new(),
            sum: 0.0,
            pos: 0,
            end: 0,
        };
        l.end = l.boundary(1);
        l
    }
    /// b(k) = round(k × rate / 100), in integers.
    fn boundary(&self, k: usize) -> u64 {
        let per_hop = (1.0 / HOP).round() as u64;
        (2 * k as u64 * self.rate + per_hop) / (2 * per_hop)
    }
    fn push(&mut self, x: f32) {
        if self.pos == self.end {
            self.blocks.push(self.sum);
            self.sum = 0.0;
            self.end = self.boundary(self.blocks.len() + 1);
        }
        self.sum += f64::from(x) * f64::from(x);
        self.pos += 1;
    }
    /// RMS per hop.
    fn finish(mut self) -> Vec<f32> {
        if self.pos > self.boundary(self.blocks.len()) {
            self.blocks.push(self.sum);
        }
        let len = self.pos;
        (0..self.blocks.len())
            .map(|k| {
                let lo = if k == 0 { 0 } else { self.boundary(k - 1) };
                let hi = self.boundary(k + 1).min(len);
                let s = self.blocks[k] + if k == 0 { 0.0 } else { self.blocks[k - 1] };
                (s / (hi - lo).max(1) as f64).sqrt() as f32
            })
            .collect()
    }
}

/// The openness curve of mono samples at `rate` Hz (at least 1).
pub fn envelope(samples: &[f32], rate: u32, start: Seconds) -> Flap {
    let mut l = Loudness::new(rate.max(1));
    for &x in samples {
        l.push(x);
    }
    shape(l.finish(), start)
}

/// Smoothing, gate and scale of the RMS curve.
fn shape(mut rms: Vec<f32>, start: Seconds) -> Flap {
    // Smoothing.
    let (a_up, a_down) = ((-HOP / ATTACK).exp() as f32, (-HOP / RELEASE).exp() as f32);
    let mut level = 0.0f32;
    for r in rms.iter_mut() {
        let a = if *r > level { a_up } else { a_down };
        level = a * level + (1.0 - a) * *r;
        *r = level;
    }
    // Gate and scale from the recording's own quiet floor and loud end.
    let mut sorted = rms.clone();
    sorted.sort_by(f32::total_cmp);
    let pct = |p: f64| {
        sorted
            .get(((sorted.len() as f64 - 1.0) * p) as usize)
            .copied()
            .unwrap_or(0.0)
    };
    let peak = pct(1.0);
    let gate = (pct(0.10) * 2.0).max(peak * 0.05).max(1e-4);
    let loud = pct(0.95).max(gate * 1.5);
    let weights = rms
        .iter()
        .map(|r| ((r - gate) / (loud - gate)).clamp(0.0, 1.0).powf(0.8))
        .collect();
    Flap { start, weights }
}

/// Reads a WAV file (any channel count, integer or float samples), streamed:
/// memory grows with its length in hops, not samples. Its rate must lie in
/// [`MIN_RATE`] … [`MAX_RATE`], and it is read within `limits.media_bytes`.
pub fn load_wav(path: &Path, offset: Seconds, limits: &crate::limits::Limits) -> Result<Flap> {
    let bad = |e: hound::Error| match e {
        hound::Error::IoError(io) => Error::io(path, "cannot read the audio file", io),
        other => Error::bad(
            Place::new(path, ""),
            format!("not a readable WAV file: {other}"),
            "give a PCM or float .wav (export one from your audio editor)",
        ),
    };
    let file = crate::input::open_media(path, "the audio file", limits)?;
    let mut reader = hound::WavReader::new(file).map_err(bad)?;
    let spec = reader.spec();
    if !(MIN_RATE..=MAX_RATE).contains(&spec.sample_rate) {
        return Err(Error::bad(
            Place::new(path, "header"),
            format!("a sample rate of {} Hz", spec.sample_rate),
            format!("mien reads {MIN_RATE}–{MAX_RATE} Hz recordings; export it at 44100 or 48000 Hz"),
        ));
    }
    let channels = usize::from(spec.channels.max(1));
    let mut loud = Loudness::new(spec.sample_rate);
    let (mut acc, mut n) = (0.0f32, 0usize);
    let mut take = |x: f32| {
        acc += x;
        n += 1;
        if n == channels {
            loud.push(acc / channels as f32);
            acc = 0.0;
            n = 0;
        }
    };
    match spec.sample_format {
        hound::SampleFormat::Float => {
            for s in reader.samples::<f32>() {
                take(s.map_err(bad)?);
            }
        }
        hound::SampleFormat::Int => {
            let scale = 1.0 / (1u64 << (spec.bits_per_sample.clamp(1, 32) - 1)) as f32;
            for s in reader.samples::<i32>() {
                take(s.map_err(bad)? as f32 * scale);
            }
        }
    }
    if loud.pos == 0 {
        return Err(Error::bad(Place::new(path, ""), "holds no audio", ""));
    }
    Ok(shape(loud.finish(), offset))
}
