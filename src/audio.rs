//! Loudness lip-flap: a WAV recording → how far the mouth opens over time, for
//! people who have audio but no viseme script (`--audio speech.wav`).
//!
//! RMS over 20 ms windows every 10 ms, smoothed (fast attack, slower
//! release), a noise gate under the quiet floor, and a scale set by the loud
//! end of the speech (95th percentile), so a soft and a loud recording move
//! the mouth alike.

use std::path::Path;

use crate::error::{Error, Place, Result};
use crate::timeline::Seconds;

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

/// The openness curve of mono samples at `rate` Hz.
pub fn envelope(samples: &[f32], rate: u32, start: Seconds) -> Flap {
    let win = ((rate as f64 * WINDOW) as usize).max(1);
    let hop = ((rate as f64 * HOP) as usize).max(1);
    let mut rms = Vec::new();
    let mut i = 0;
    while i < samples.len() {
        let lo = i.saturating_sub(win / 2);
        let hi = (i + win / 2).min(samples.len()).max(lo + 1);
        let s: f64 = samples[lo..hi].iter().map(|x| (*x as f64) * (*x as f64)).sum();
        rms.push((s / (hi - lo) as f64).sqrt() as f32);
        i += hop;
    }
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

/// Reads a WAV file (any channel count, integer or float samples).
pub fn load_wav(path: &Path, offset: Seconds) -> Result<Flap> {
    let bad = |e: hound::Error| {
        Error::bad(
            Place::new(path, ""),
            format!("not a readable WAV file: {e}"),
            "give a PCM or float .wav (export one from your audio editor)",
        )
    };
    let mut reader = hound::WavReader::open(path).map_err(|e| match e {
        hound::Error::IoError(io) => Error::io(path, "cannot read the audio file", io),
        other => bad(other),
    })?;
    let spec = reader.spec();
    let channels = spec.channels.max(1) as usize;
    let mono: Vec<f32> = match spec.sample_format {
        hound::SampleFormat::Float => {
            let s: Vec<f32> = reader
                .samples::<f32>()
                .collect::<std::result::Result<_, _>>()
                .map_err(bad)?;
            s.chunks(channels)
                .map(|c| c.iter().sum::<f32>() / c.len() as f32)
                .collect()
        }
        hound::SampleFormat::Int => {
            let scale = 1.0 / (1u64 << (spec.bits_per_sample.clamp(1, 32) - 1)) as f32;
            let s: Vec<i32> = reader
                .samples::<i32>()
                .collect::<std::result::Result<_, _>>()
                .map_err(bad)?;
            s.chunks(channels)
                .map(|c| c.iter().map(|&x| x as f32 * scale).sum::<f32>() / c.len() as f32)
                .collect()
        }
    };
    if mono.is_empty() || spec.sample_rate == 0 {
        return Err(Error::bad(Place::new(path, ""), "holds no audio", ""));
    }
    Ok(envelope(&mono, spec.sample_rate, offset))
}
