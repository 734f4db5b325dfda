//! The iBUG 300-W 68-point `.pts` layout (dlib's and most landmark tools'),
//! read and mapped onto mien's 66 points, the missing ones estimated and
//! marked derived (docs/points.md, "Importing iBUG 68-point `.pts` files").

use std::path::Path;

use glam::Vec2;

use super::{Axes, Landmarks, N_POINTS, estimate_forehead};
use crate::error::{Error, Place, Result};

/// Parses an iBUG `.pts` file into its 68 points (0-based as in the layout).
pub fn parse_pts(text: &str, file: &Path) -> Result<Vec<Vec2>> {
    let text = crate::input::strip_bom(text);
    let at = |line: usize| Place::new(file, format!("line {line}"));
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim()))
        .filter(|(_, l)| !l.is_empty());
    let mut n_points = None;
    let mut opened = false;
    for (no, line) in lines.by_ref() {
        if let Some(v) = line.strip_prefix("version:") {
            if v.trim().parse::<f32>().is_err() {
                return Err(Error::bad(
                    at(no),
                    format!("bad version {}", crate::error::quote(v.trim())),
                    "the header starts `version: 1`",
                ));
            }
        } else if let Some(n) = line.strip_prefix("n_points:") {
            n_points = Some(n.trim().parse::<usize>().map_err(|_| {
                Error::bad(
                    at(no),
                    format!("bad n_points {}", crate::error::quote(n.trim())),
                    "write `n_points: 68`",
                )
            })?);
        } else if line == "{" {
            opened = true;
            break;
        } else {
            return Err(Error::bad(
                at(no),
                format!("unexpected header line {}", crate::error::quote(line)),
                "a .pts file starts with `version: 1`, `n_points: 68`, `{`",
            ));
        }
    }
    if !opened {
        return Err(Error::bad(
            Place::new(file, "header"),
            "no `{` opening the point list",
            "this does not look like an iBUG .pts file",
        ));
    }
    let n_points = n_points.ok_or_else(|| {
        Error::bad(
            Place::new(file, "header"),
            "no `n_points:` line",
            "write `n_points: 68`",
        )
    })?;
    let mut pts = Vec::new();
    let mut closed = false;
    for (no, line) in lines.by_ref() {
        if line == "}" {
            closed = true;
            break;
        }
        let mut it = line.split_whitespace().map(str::parse::<f32>);
        match (it.next(), it.next(), it.next()) {
            (Some(Ok(x)), Some(Ok(y)), None) if x.is_finite() && y.is_finite() => pts.push(Vec2::new(x, y)),
            // Two numbers, one too large for a coordinate (f32 reads 1e308 as
            // infinity): say so, not that the line is not `x y`.
            (Some(Ok(_)), Some(Ok(_)), None) => {
                return Err(Error::bad(
                    at(no),
                    format!("coordinate too large: {}", crate::error::quote(line)),
                    "each point is in pixels of the picture",
                ));
            }
            _ => {
                return Err(Error::bad(
                    at(no),
                    format!("expected `x y`, found {}", crate::error::quote(line)),
                    "each point line holds two numbers",
                ));
            }
        }
    }
    if !closed {
        return Err(Error::bad(
            Place::new(file, "end"),
            "the point list is not closed by `}` (file cut short?)",
            "",
        ));
    }
    if let Some((no, line)) = lines.next() {
        return Err(Error::bad(
            at(no),
            format!("text after the closing `}}`: {}", crate::error::quote(line)),
            "",
        ));
    }
    if pts.len() != n_points {
        return Err(Error::bad(
            Place::new(file, "header"),
            format!("n_points says {n_points} but the file lists {} points", pts.len()),
            "fix the header or the point list",
        ));
    }
    if n_points != 68 {
        return Err(Error::Unsupported {
            place: Place::new(file, "header"),
            what: format!("{n_points} points; mien imports the iBUG 68-point layout"),
            hint: "use a 68-point landmark model (e.g. dlib's shape_predictor_68) or mien's FDP JSON".into(),
        });
    }
    Ok(pts)
}

/// Points resampled at equal arc length along a polyline, ends included.
pub(crate) fn resample(line: &[Vec2], n: usize) -> Vec<Vec2> {
    let lengths: Vec<f32> = line.windows(2).map(|w| w[0].distance(w[1])).collect();
    let total: f32 = lengths.iter().sum();
    (0..n)
        .map(|k| {
            if k == n - 1 {
                return *line.last().unwrap();
            }
            let mut target = total * k as f32 / (n - 1) as f32;
            for (i, len) in lengths.iter().enumerate() {
                if target <= *len && *len > 0.0 {
                    return line[i].lerp(line[i + 1], target / len);
                }
                target -= len;
            }
            *line.last().unwrap()
        })
        .collect()
}

/// The 68 points as an iBUG `.pts` file (`version: 1`, 0-based order),
/// in the same pixel convention mien reads them with.
pub fn to_pts(p: &[Vec2; 68]) -> String {
    let mut s = String::from("version: 1\nn_points: 68\n{\n");
    for q in p {
        s += &format!("{:.3} {:.3}\n", q.x, q.y);
    }
    s + "}\n"
}

/// Default brow thickness as a fraction of the brow–eye gap (docs/points.md).
pub const BROW_THICKNESS: f32 = 0.18;

/// iBUG 68 (0-based) → 2D-FDP, as docs/points.md gives it. Derived points are marked.
pub fn from_ibug(p: &[Vec2]) -> Landmarks {
    assert_eq!(p.len(), 68, "from_ibug takes the 68 points parse_pts returns");
    let mut l = Landmarks::new([Vec2::ZERO; N_POINTS], [false; N_POINTS]);
    // Contour: each half resampled so that iBUG 8 (the chin) lands on FDP 9.
    for (k, q) in resample(&p[0..=8], 8).into_iter().enumerate() {
        l.set(2 + k as u8, q);
    }
    for (k, q) in resample(&p[8..=16], 8).into_iter().enumerate() {
        l.set(9 + k as u8, q);
    }
    let direct: [(usize, u8); 35] = [
        (17, 17),
        (19, 18),
        (21, 19),
        (22, 24),
        (24, 23),
        (26, 22),
        (36, 27),
        (37, 28),
        (38, 29),
        (39, 30),
        (40, 31),
        (41, 32),
        (42, 33),
        (43, 34),
        (44, 35),
        (45, 36),
        (46, 37),
        (47, 38),
        (27, 39),
        (29, 40),
        (30, 41),
        (31, 42),
        (32, 43),
        (33, 44),
        (34, 45),
        (35, 46),
        (50, 52),
        (51, 53),
        (52, 54),
        (58, 60),
        (57, 61),
        (56, 62),
        (63, 56),
        (62, 57),
        (61, 58),
    ];
    for (i, id) in direct {
        l.set(id, p[i]);
    }
    for (i, id) in [(65, 64), (66, 65), (67, 66)] {
        l.set(id, p[i]);
    }
    l.set(51, p[48]);
    l.set(59, p[48]);
    l.set(55, p[54]);
    l.set(63, p[54]);
    // Irises: the centroid of each eye.
    l.set(47, l.mean(27..=32));
    l.set(48, l.mean(33..=38));
    let axes = Axes::from_landmarks(&l);
    // Lower brow edge: the upper edge offset toward the eye by an estimated
    // thickness (the iBUG brow is a single line).
    let right_gap = l.mean([17, 18, 19]).distance((l.get(28) + l.get(29)) * 0.5);
    let left_gap = l.mean([22, 23, 24]).distance((l.get(34) + l.get(35)) * 0.5);
    l.set(20, l.get(19) - axes.up * BROW_THICKNESS * right_gap);
    l.set(21, l.get(18) - axes.up * BROW_THICKNESS * right_gap);
    l.set(25, l.get(24) - axes.up * BROW_THICKNESS * left_gap);
    l.set(26, l.get(23) - axes.up * BROW_THICKNESS * left_gap);
    // Cheeks: below each eye's centre, at the height of the nose wings, but
    // kept within the middle 30–70 % of the way from the wing to the face's
    // contour at that height. On a frontal face that is where the eye's
    // centre is; on a turned head the far eye's centre comes near the nose
    // wing, and a cheek there would fold the first time the mouth moved.
    for (cheek, eye, wing, side) in [(49, l.get(47), l.get(42), 2..=9), (50, l.get(48), l.get(46), 9..=16)] {
        let below = eye + axes.up * (wing - eye).dot(axes.up);
        let mut at = below;
        if let Some(edge) = contour_at(&l, side, wing, axes.up) {
            let (h, w_at) = (axes.horizontal, wing.dot(axes.horizontal));
            let span = edge.dot(h) - w_at;
            let t = ((below.dot(h) - w_at) / span).clamp(0.3, 0.7);
            if span.abs() > 1.0 {
                at = below + h * (w_at + span * t - below.dot(h));
            }
        }
        l.set(cheek, at);
    }
    estimate_forehead(&mut l);
    for id in [1, 20, 21, 25, 26, 47, 48, 49, 50] {
        l.derived[id as usize - 1] = true;
    }
    l
}

/// Where the contour points `ids` (in order) cross the line through `at`
/// across the face (perpendicular to `up`), if they do.
fn contour_at(l: &Landmarks, ids: std::ops::RangeInclusive<u8>, at: Vec2, up: Vec2) -> Option<Vec2> {
    let h = at.dot(up);
    let pts: Vec<Vec2> = ids.map(|id| l.get(id)).collect();
    pts.windows(2).find_map(|w| {
        let (a, b) = (w[0].dot(up) - h, w[1].dot(up) - h);
        (a * b <= 0.0 && a != b).then(|| w[0] + (w[1] - w[0]) * (a / (a - b)))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn resample_keeps_ends_and_spaces_evenly() {
        let line = [Vec2::new(0.0, 0.0), Vec2::new(1.0, 0.0), Vec2::new(4.0, 0.0)];
        let r = resample(&line, 5);
        let xs: Vec<f32> = r.iter().map(|p| p.x).collect();
        assert_eq!(xs, vec![0.0, 1.0, 2.0, 3.0, 4.0]);
    }
}
