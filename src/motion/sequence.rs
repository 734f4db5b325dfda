//! Timeline × time → FAP vector (docs/timeline.md): expression keys eased into each
//! other (the `keyframe` crate, with the arriving key's easing), visemes
//! owning the mouth while they sound, with attack and release ramps so that
//! neighbours blend (coarticulation), and automatic blinks.
//!
//! Pure: `at(t)` depends on `t` alone, so frames can be computed in any order.

use keyframe::Keyframe;

use crate::clip::Seconds;
use crate::motion::cue::VisemeCue;
use crate::motion::fap::{FAPS, Fap, FapVector, N_FAPS};
use crate::motion::timeline::Timeline;

/// Viseme ramps (docs/timeline.md defaults): full at the cue's start after ramping in
/// over `ATTACK` before it; fading over `RELEASE` after its end.
pub const ATTACK: Seconds = 0.06;
pub const RELEASE: Seconds = 0.08;

/// Blink shape, after Live2D's defaults: closing, shut, opening (s).
pub const BLINK_CLOSE: Seconds = 0.10;
pub const BLINK_SHUT: Seconds = 0.05;
pub const BLINK_OPEN: Seconds = 0.15;

/// FAPs a viseme owns while active: jaw, inner lips, WIDE and SNEER. The
/// smile stays with the expression.
pub fn viseme_owns(f: Fap) -> bool {
    f.group().viseme_owns()
}

/// A timeline ready to be sampled.
pub struct Sequence {
    /// Keyframe i carries the easing of key i + 1 (keyframe applies a key's
    /// easing on the way to the next; docs/timeline.md puts it on the arriving key).
    frames: Vec<Keyframe<[f32; N_FAPS]>>,
    sets_lids: Vec<bool>,
    visemes: Vec<VisemeCue>,
    /// `latest_end[i]`: the latest end among cues `0..=i` (cues are sorted
    /// by start, not by end), to find the first cue that can still be heard.
    latest_end: Vec<Seconds>,
    /// Blink start times.
    blinks: Vec<Seconds>,
    /// Loudness lip-flap, and the open mouth it blends toward.
    flap: Option<(crate::motion::audio::Flap, VisemeCue)>,
}

/// SplitMix64: a few lines of well-known, seedable randomness for blink
/// jitter (no crate needed, same numbers on every platform).
struct SplitMix(u64);

impl SplitMix {
    fn next_unit(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// Blink start times up to `until`: the first after 0.3–1.0 × `every`, then
/// intervals of 0.6–1.4 × `every`, drawn from `seed`.
pub fn blink_times(every: Seconds, seed: u64, until: Seconds) -> Vec<Seconds> {
    let mut rng = SplitMix(seed);
    let mut t = every * (0.3 + 0.7 * rng.next_unit());
    let mut out = Vec::new();
    while t < until {
        out.push(t);
        t += every * (0.6 + 0.8 * rng.next_unit());
    }
    out
}

/// How closed a blink that starts at `start` is at `t` (0 open, 1 shut).
pub fn blink_closure(start: Seconds, t: Seconds) -> f64 {
    let dt = t - start;
    let smooth = |x: f64| x * x * (3.0 - 2.0 * x);
    if dt < 0.0 {
        0.0
    } else if dt < BLINK_CLOSE {
        smooth(dt / BLINK_CLOSE)
    } else if dt < BLINK_CLOSE + BLINK_SHUT {
        1.0
    } else if dt < BLINK_CLOSE + BLINK_SHUT + BLINK_OPEN {
        1.0 - smooth((dt - BLINK_CLOSE - BLINK_SHUT) / BLINK_OPEN)
    } else {
        0.0
    }
}

/// Weight of a viseme cue at `t`: 0 → 1 over the attack before its start,
/// 1 until its end, 1 → 0 over the release (smoothstep ramps).
pub fn cue_weight(cue: &VisemeCue, t: Seconds) -> f64 {
    let smooth = |x: f64| {
        let x = x.clamp(0.0, 1.0);
        x * x * (3.0 - 2.0 * x)
    };
    if t < cue.at {
        smooth(1.0 - (cue.at - t) / ATTACK)
    } else if t <= cue.end {
        1.0
    } else {
        smooth(1.0 - (t - cue.end) / RELEASE)
    }
}

impl Sequence {
    pub fn new(tl: &Timeline) -> Sequence {
        let frames = tl
            .keys
            .iter()
            .enumerate()
            .map(|(i, k)| {
                let ease = tl
                    .keys
                    .get(i + 1)
                    .map_or(crate::motion::ease::Ease::Linear, |next| next.ease);
                Keyframe::new_dynamic(k.faps.0, k.at, ease.function())
            })
            .collect();
        let blinks = tl
            .blink
            .map_or_else(Vec::new, |b| blink_times(b.every, b.seed, tl.duration));
        Sequence {
            frames,
            sets_lids: tl.keys.iter().map(|k| k.sets_lids).collect(),
            visemes: tl.visemes.clone(),
            latest_end: tl
                .visemes
                .iter()
                .scan(f64::NEG_INFINITY, |m, c| {
                    *m = m.max(c.end);
                    Some(*m)
                })
                .collect(),
            blinks,
            flap: tl.flap.clone().map(|f| {
                let open = VisemeCue {
                    at: 0.0,
                    end: f64::INFINITY,
                    faps: tl.flap_mouth,
                    label: "loudness".into(),
                };
                (f, open)
            }),
        }
    }

    /// Index of the last key at or before `t`, if any.
    fn segment(&self, t: Seconds) -> Option<usize> {
        let n = self.frames.partition_point(|k| k.time() <= t);
        n.checked_sub(1)
    }

    /// The expression alone (keys only) at `t`.
    pub fn expression_at(&self, t: Seconds) -> FapVector {
        match self.segment(t) {
            None => self
                .frames
                .first()
                .map_or(FapVector::neutral(), |k| FapVector(k.value())),
            Some(i) if i + 1 >= self.frames.len() => FapVector(self.frames[i].value()),
            Some(i) => FapVector(self.frames[i].tween_to(&self.frames[i + 1], t)),
        }
    }

    /// Whether a key around `t` sets the lids itself (blinks keep off).
    fn lids_set_at(&self, t: Seconds) -> bool {
        match self.segment(t) {
            None => self.sets_lids.first().copied().unwrap_or(false),
            Some(i) => self.sets_lids[i] || self.sets_lids.get(i + 1).copied().unwrap_or(false),
        }
    }

    /// The cues that may have weight at `t`, as a range of `visemes`: those
    /// starting less than ATTACK later and not all ended more than RELEASE
    /// before (with a margin; the rest have weight exactly 0). Keeps a long
    /// lip-sync track from costing every cue on every frame, and keeps the
    /// sum in cue order, so the result is the same as over all cues.
    fn audible(&self, t: Seconds) -> std::ops::Range<usize> {
        const MARGIN: Seconds = 1e-6;
        let lo = self.latest_end.partition_point(|&e| t - e > RELEASE + MARGIN);
        let hi = self.visemes.partition_point(|c| c.at - t <= ATTACK + MARGIN);
        lo..hi.max(lo)
    }

    /// The full FAP vector at `t`.
    pub fn at(&self, t: Seconds) -> FapVector {
        let mut v = self.expression_at(t);
        // Visemes: a weighted blend of the active cues; the expression's own
        // mouth keeps whatever weight they leave.
        let mut active: Vec<(f64, &VisemeCue)> = self.visemes[self.audible(t)]
            .iter()
            .map(|c| (cue_weight(c, t), c))
            .filter(|(w, _)| *w > 0.0)
            .collect();
        if let Some((flap, open)) = &self.flap {
            let w = flap.at(t) as f64;
            if w > 0.0 {
                active.push((w, open));
            }
        }
        let total: f64 = active.iter().map(|(w, _)| w).sum();
        if total > 0.0 {
            let norm = total.max(1.0);
            let keep = (1.0 - total).max(0.0);
            for info in FAPS.iter().filter(|i| viseme_owns(i.fap)) {
                let mouth: f64 = active.iter().map(|(w, c)| w / norm * c.faps.get(info.fap) as f64).sum();
                v.set(info.fap, (mouth + keep * v.get(info.fap) as f64) as f32);
            }
        }
        // Blinks close the lids toward shut from wherever they are.
        if !self.blinks.is_empty() && !self.lids_set_at(t) {
            let i = self.blinks.partition_point(|&s| s <= t);
            let closure = i.checked_sub(1).map_or(0.0, |k| blink_closure(self.blinks[k], t));
            if closure > 0.0 {
                for f in Fap::all().filter(|f| f.group().is_lid()) {
                    v.set(f, v.get(f) * (1.0 - closure as f32));
                }
            }
        }
        v
    }
}
