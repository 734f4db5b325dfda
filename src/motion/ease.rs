//! Easing curves by name (docs/timeline.md): `linear`, `quad|cubic|quart|quint|sine|
//! expo|circ` with `-in`, `-out` or `-in-out`, `step`, and
//! `bezier(x1, y1, x2, y2)`. The `keyframe` crate supplies linear, the
//! polynomial and sine curves and the Bézier; expo and circ, which it lacks,
//! are [`EasingFunction`]s here, and so is step (keyframe's `Step` jumps
//! halfway; ours holds the previous key until the arriving key's time).

use keyframe::EasingFunction;
use keyframe::functions as f;

/// A parsed easing curve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Ease {
    Linear,
    Step,
    Named(Family, Dir),
    Bezier([f32; 4]),
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Family {
    Quad,
    Cubic,
    Quart,
    Quint,
    Sine,
    Expo,
    Circ,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Dir {
    In,
    Out,
    InOut,
}

/// Every name [`Ease::parse`] takes, for hints.
pub fn names() -> Vec<String> {
    let mut v = vec!["linear".to_string(), "step".to_string()];
    for fam in ["quad", "cubic", "quart", "quint", "sine", "expo", "circ"] {
        for dir in ["in", "out", "in-out"] {
            v.push(format!("{fam}-{dir}"));
        }
    }
    v.push("bezier(x1, y1, x2, y2)".into());
    v
}

impl Ease {
    /// Parses a name; `None` if it is not one.
    pub fn parse(name: &str) -> Option<Ease> {
        let n = name.trim().to_ascii_lowercase();
        match n.as_str() {
            "linear" => return Some(Ease::Linear),
            "step" => return Some(Ease::Step),
            _ => {}
        }
        if let Some(args) = n.strip_prefix("bezier(").and_then(|r| r.strip_suffix(')')) {
            let v: Vec<f32> = args
                .split(',')
                .map(|a| a.trim().parse::<f32>())
                .collect::<Result<_, _>>()
                .ok()?;
            // x1 and x2 must lie in [0, 1] for the curve to be a function of time.
            if v.len() == 4
                && v.iter().all(|x| x.is_finite())
                && (0.0..=1.0).contains(&v[0])
                && (0.0..=1.0).contains(&v[2])
            {
                return Some(Ease::Bezier([v[0], v[1], v[2], v[3]]));
            }
            return None;
        }
        let (fam, dir) = n.split_once('-')?;
        let fam = match fam {
            "quad" => Family::Quad,
            "cubic" => Family::Cubic,
            "quart" => Family::Quart,
            "quint" => Family::Quint,
            "sine" => Family::Sine,
            "expo" => Family::Expo,
            "circ" => Family::Circ,
            _ => return None,
        };
        let dir = match dir {
            "in" => Dir::In,
            "out" => Dir::Out,
            "in-out" => Dir::InOut,
            _ => return None,
        };
        Some(Ease::Named(fam, dir))
    }

    /// The curve as a `keyframe` easing function.
    pub fn function(self) -> Box<dyn EasingFunction + Send + Sync> {
        use Dir::*;
        use Family::*;
        match self {
            Ease::Linear => Box::new(f::Linear),
            Ease::Step => Box::new(StepAtKey),
            Ease::Bezier([x1, y1, x2, y2]) => Box::new(f::BezierCurve::from(
                keyframe::mint::Vector2 { x: x1, y: y1 },
                keyframe::mint::Vector2 { x: x2, y: y2 },
            )),
            Ease::Named(fam, dir) => match (fam, dir) {
                (Quad, In) => Box::new(f::EaseInQuad),
                (Quad, Out) => Box::new(f::EaseOutQuad),
                (Quad, InOut) => Box::new(f::EaseInOutQuad),
                (Cubic, In) => Box::new(f::EaseInCubic),
                (Cubic, Out) => Box::new(f::EaseOutCubic),
                (Cubic, InOut) => Box::new(f::EaseInOutCubic),
                (Quart, In) => Box::new(f::EaseInQuart),
                (Quart, Out) => Box::new(f::EaseOutQuart),
                (Quart, InOut) => Box::new(f::EaseInOutQuart),
                (Quint, In) => Box::new(f::EaseInQuint),
                (Quint, Out) => Box::new(f::EaseOutQuint),
                (Quint, InOut) => Box::new(f::EaseInOutQuint),
                // keyframe's EaseIn/EaseOut/EaseInOut are the sine curves.
                (Sine, In) => Box::new(f::EaseIn),
                (Sine, Out) => Box::new(f::EaseOut),
                (Sine, InOut) => Box::new(f::EaseInOut),
                (Expo, d) => Box::new(ExpoCurve(d)),
                (Circ, d) => Box::new(CircCurve(d)),
            },
        }
    }
}

/// Holds 0 until the end, then 1: the arriving key takes over at its time.
struct StepAtKey;

impl EasingFunction for StepAtKey {
    fn y(&self, x: f64) -> f64 {
        if x >= 1.0 { 1.0 } else { 0.0 }
    }
}

/// Exponential easing (Penner), exact at 0 and 1.
struct ExpoCurve(Dir);

impl EasingFunction for ExpoCurve {
    fn y(&self, x: f64) -> f64 {
        let x = x.clamp(0.0, 1.0);
        if x == 0.0 || x == 1.0 {
            return x;
        }
        match self.0 {
            Dir::In => 2f64.powf(10.0 * x - 10.0),
            Dir::Out => 1.0 - 2f64.powf(-10.0 * x),
            Dir::InOut if x < 0.5 => 2f64.powf(20.0 * x - 10.0) / 2.0,
            Dir::InOut => (2.0 - 2f64.powf(-20.0 * x + 10.0)) / 2.0,
        }
    }
}

/// Circular easing (Penner).
struct CircCurve(Dir);

impl EasingFunction for CircCurve {
    fn y(&self, x: f64) -> f64 {
        let x = x.clamp(0.0, 1.0);
        match self.0 {
            Dir::In => 1.0 - (1.0 - x * x).sqrt(),
            Dir::Out => (1.0 - (x - 1.0) * (x - 1.0)).sqrt(),
            Dir::InOut if x < 0.5 => (1.0 - (1.0 - (2.0 * x).powi(2)).sqrt()) / 2.0,
            Dir::InOut => ((1.0 - (-2.0 * x + 2.0).powi(2)).sqrt() + 1.0) / 2.0,
        }
    }
}
