//! What a frame of an animation stores after the one before it: the
//! rectangle that changed, drawn over what is on screen (pixels that did
//! not change left transparent) when every changed pixel is opaque, else
//! replacing the rectangle. APNG and animated WebP both work this way.

use image::RgbaImage;

/// A rectangle: x, y, width, height.
pub type Rect = (u32, u32, u32, u32);

/// Whether pixel `a` may stand for `b`: the same alpha, and each colour
/// at most `tolerance` apart.
fn same(a: &[u8; 4], b: &[u8; 4], tolerance: u8) -> bool {
    // `&` not `&&`: no branch a channel, so that a row's pixels are
    // compared in vector instructions.
    (a[3] == b[3])
        & (a[0].abs_diff(b[0]) <= tolerance)
        & (a[1].abs_diff(b[1]) <= tolerance)
        & (a[2].abs_diff(b[2]) <= tolerance)
}

/// The bounding box of the pixels of `b` that `a` may not stand for.
pub fn changed_rect(a: &RgbaImage, b: &RgbaImage, tolerance: u8) -> Option<Rect> {
    changed_rect_by(a, b, |p, q| !same(p, q, tolerance))
}

/// The bounding box of the pixels where `differs(pixel of a, pixel of b)`
/// (RGBA bytes): rows whose bytes are equal are skipped whole (one slice
/// compare), and in the others the scan stops at the first differing
/// pixel from either end.
pub fn changed_rect_by(a: &RgbaImage, b: &RgbaImage, differs: impl Fn(&[u8; 4], &[u8; 4]) -> bool) -> Option<Rect> {
    changed_rect_within(a, b, differs, (0, 0, a.width(), a.height()))
}

/// [`changed_rect_by`], looking only inside `within` (a box known to hold
/// every pixel where the two frames differ, such as the renderer's).
pub fn changed_rect_within(
    a: &RgbaImage,
    b: &RgbaImage,
    differs: impl Fn(&[u8; 4], &[u8; 4]) -> bool,
    within: Rect,
) -> Option<Rect> {
    span_box(a, b, within, |ra, rb| {
        let (pa, pb): (&[[u8; 4]], &[[u8; 4]]) = (bytemuck::cast_slice(ra), bytemuck::cast_slice(rb));
        let differs = |x: &usize| differs(&pa[*x], &pb[*x]);
        let first = (0..pa.len()).find(differs)?;
        let last = (first..pa.len()).rev().find(differs).expect("a pixel differs");
        Some((first, last + 1))
    })
}

/// The bounding box of what `span` finds in the rows of `within`: given a
/// row's bytes in `a` and in `b` there (only rows whose bytes differ: the
/// others are skipped whole, by one slice compare), the first pixel it
/// finds and one past the last, counted from `within`'s left edge.
pub fn span_box(
    a: &RgbaImage,
    b: &RgbaImage,
    (wx, wy, ww, wh): Rect,
    span: impl Fn(&[u8], &[u8]) -> Option<(usize, usize)>,
) -> Option<Rect> {
    let stride = a.width() as usize * 4;
    let cols = wx as usize * 4..(wx + ww) as usize * 4;
    let (mut x0, mut y0, mut x1, mut y1) = (usize::MAX, usize::MAX, 0, 0);
    for y in wy as usize..(wy + wh) as usize {
        let (ra, rb) = (
            &a.as_raw()[y * stride..][cols.clone()],
            &b.as_raw()[y * stride..][cols.clone()],
        );
        if ra == rb {
            continue;
        }
        let Some((first, end)) = span(ra, rb) else {
            continue;
        };
        x0 = x0.min(wx as usize + first);
        x1 = x1.max(wx as usize + end);
        y0 = y0.min(y);
        y1 = y1.max(y + 1);
    }
    (x1 > x0).then(|| (x0 as u32, y0 as u32, (x1 - x0) as u32, (y1 - y0) as u32))
}

/// Which unchanged pixels of a part drawn over the screen are stored
/// transparent.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Clear {
    /// Every one, as (0, 0, 0, 0): for exact coding, where a run of
    /// transparent pixels costs almost nothing.
    Pixels,
    /// Those in 8 × 8 blocks (from the part's corner) where nothing
    /// changed, and translucent ones (drawn over themselves they would
    /// mix); their colour is kept, so that lossy coding sees no edge where
    /// the block ends and what it codes around them stays smooth.
    Blocks,
}

/// One stored frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Part {
    pub rect: Rect,
    /// The rectangle's RGBA pixels, row by row.
    pub data: Vec<u8>,
    /// Draw over what is there (unchanged pixels stored transparent), or
    /// replace the rectangle.
    pub over: bool,
}

impl Part {
    /// A part that changes nothing: one transparent pixel drawn over.
    pub fn nothing() -> Part {
        Part {
            rect: (0, 0, 1, 1),
            data: vec![0; 4],
            over: true,
        }
    }

    /// Draws the part on `screen` as a decoder does: drawn over, opaque
    /// pixels replace what is there and transparent ones keep it (a part
    /// drawn over stores no other); else the rectangle is replaced.
    pub fn draw(&self, screen: &mut RgbaImage) {
        let (x0, y0, rw) = (self.rect.0 as usize, self.rect.1 as usize, self.rect.2 as usize);
        let w = screen.width() as usize;
        for (y, src) in self.data.chunks_exact(rw * 4).enumerate() {
            let at = ((y0 + y) * w + x0) * 4;
            let dst = &mut screen.as_mut()[at..at + rw * 4];
            if !self.over {
                dst.copy_from_slice(src);
                continue;
            }
            for (d, p) in dst.chunks_exact_mut(4).zip(src.chunks_exact(4)) {
                if p[3] == 255 {
                    d.copy_from_slice(p);
                }
            }
        }
    }
}

/// The part that turns `screen` (none: nothing shown yet) into `cur`: the
/// rectangle of the pixels that `screen` may not stand for (each colour
/// more than `tolerance` off, or another alpha), its corner on even
/// coordinates if `even` (WebP stores offsets halved). None when
/// nothing changed.
pub fn part(screen: Option<&RgbaImage>, cur: &RgbaImage, even: bool, clear: Clear, tolerance: u8) -> Option<Part> {
    let whole = (0, 0, cur.width(), cur.height());
    part_within(screen, cur, even, clear, tolerance, Some(whole))
}

/// [`part`], the changes looked for only in `within` (a box holding every
/// pixel where `cur` differs from `screen`; None: nothing does).
pub fn part_within(
    screen: Option<&RgbaImage>,
    cur: &RgbaImage,
    even: bool,
    clear: Clear,
    tolerance: u8,
    within: Option<Rect>,
) -> Option<Part> {
    let (w, h) = cur.dimensions();
    let rect = match screen {
        None => (0, 0, w, h),
        Some(p) => {
            let (x, y, rw, rh) = changed_rect_within(p, cur, |p, q| !same(p, q, tolerance), within?)?;
            if even {
                (x & !1, y & !1, rw + (x & 1), rh + (y & 1))
            } else {
                (x, y, rw, rh)
            }
        }
    };
    let (x0, y0, rw, rh) = (rect.0 as usize, rect.1 as usize, rect.2 as usize, rect.3 as usize);
    fn row_of(img: &RgbaImage, (x0, y, rw): (usize, usize, usize)) -> &[u8] {
        let at = (y * img.width() as usize + x0) * 4;
        &img.as_raw()[at..at + rw * 4]
    }
    let row = |img, y: usize| row_of(img, (x0, y0 + y, rw));
    // Which pixels of the rectangle `screen` may stand for.
    let mut unchanged = vec![false; rw * rh];
    if let Some(s) = screen {
        for (y, flags) in unchanged.chunks_exact_mut(rw).enumerate() {
            let (a, b) = (row(s, y), row(cur, y));
            if a == b {
                flags.fill(true);
            } else {
                let (a, b): (&[[u8; 4]], &[[u8; 4]]) = (bytemuck::cast_slice(a), bytemuck::cast_slice(b));
                for ((f, a), b) in flags.iter_mut().zip(a).zip(b) {
                    *f = same(a, b, tolerance);
                }
            }
        }
    }
    // Unchanged pixels may be left transparent only if what does change
    // is opaque (drawn over, a translucent pixel would mix).
    let over = screen.is_some()
        && (0..rh).all(|y| {
            let r = row(cur, y);
            (0..rw).all(|x| unchanged[y * rw + x] || r[4 * x + 3] == 255)
        });
    // Blocks: which 8 × 8 blocks hold a change.
    let bw = rw.div_ceil(8);
    let mut moved = vec![false; if clear == Clear::Blocks { bw * rh.div_ceil(8) } else { 0 }];
    if over && clear == Clear::Blocks {
        for (k, _) in unchanged.iter().enumerate().filter(|(_, u)| !**u) {
            moved[(k / rw) / 8 * bw + (k % rw) / 8] = true;
        }
    }
    let mut data = Vec::with_capacity(rw * rh * 4);
    for y in 0..rh {
        let r = row(cur, y);
        if !over {
            data.extend_from_slice(r);
            continue;
        }
        for (x, p) in r.chunks_exact(4).enumerate() {
            if !unchanged[y * rw + x] {
                data.extend_from_slice(p);
                continue;
            }
            match clear {
                Clear::Pixels => data.extend_from_slice(&[0; 4]),
                Clear::Blocks => {
                    let a = if moved[y / 8 * bw + x / 8] && p[3] == 255 {
                        255
                    } else {
                        0
                    };
                    data.extend_from_slice(&[p[0], p[1], p[2], a]);
                }
            }
        }
    }
    Some(Part { rect, data, over })
}

#[cfg(test)]
mod tests {
    use super::*;
    use image::Rgba;

    fn frames() -> Vec<RgbaImage> {
        let base = RgbaImage::from_fn(40, 30, |x, y| {
            Rgba([x as u8 * 5, y as u8 * 7, 90, if x < 3 { 0 } else { 255 }])
        });
        let mut moved = base.clone();
        for (x, y) in [(13, 9), (21, 17), (14, 10)] {
            moved.put_pixel(x, y, Rgba([1, 2, 3, 255]));
        }
        let mut cleared = moved.clone();
        cleared.put_pixel(30, 20, Rgba([0, 0, 0, 0]));
        let mut translucent = cleared.clone();
        translucent.put_pixel(5, 5, Rgba([9, 9, 9, 128]));
        vec![base, moved, cleared, translucent]
    }

    #[test]
    fn parts_drawn_in_turn_make_every_frame() {
        let f = frames();
        for clear in [Clear::Pixels, Clear::Blocks] {
            for even in [false, true] {
                let mut screen = RgbaImage::new(40, 30);
                for i in 0..f.len() {
                    let p = part(i.checked_sub(1).map(|j| &f[j]), &f[i], even, clear, 0).unwrap();
                    if even {
                        assert_eq!((p.rect.0 % 2, p.rect.1 % 2), (0, 0));
                    }
                    if p.over {
                        assert!(p.data.chunks_exact(4).all(|q| q[3] == 0 || q[3] == 255));
                    }
                    p.draw(&mut screen);
                    assert_eq!(screen, f[i], "frame {i}, {clear:?}, even {even}");
                }
            }
        }
    }

    #[test]
    fn a_part_holds_the_change_and_draws_over_only_when_it_is_opaque() {
        let f = frames();
        let p = part(Some(&f[0]), &f[1], false, Clear::Pixels, 0).unwrap();
        assert_eq!(p.rect, (13, 9, 9, 9));
        assert!(p.over);
        // Only the three changed pixels are stored opaque.
        assert_eq!(p.data.chunks_exact(4).filter(|q| q[3] == 255).count(), 3);
        let even = part(Some(&f[0]), &f[1], true, Clear::Pixels, 0).unwrap();
        assert_eq!(even.rect, (12, 8, 10, 10));
        // A pixel that turns transparent: the rectangle is replaced.
        assert!(!part(Some(&f[1]), &f[2], false, Clear::Pixels, 0).unwrap().over);
        // Blocks: the unchanged opaque pixels in a changed block are kept.
        let b = part(Some(&f[0]), &f[1], false, Clear::Blocks, 0).unwrap();
        assert!(b.data.chunks_exact(4).filter(|q| q[3] == 255).count() > 3);
        assert_eq!(part(Some(&f[0]), &f[0], false, Clear::Pixels, 0), None);
    }

    #[test]
    fn within_the_tolerance_a_pixel_is_not_stored_and_never_drifts_further() {
        let (w, h) = (24, 16);
        let shade = |v: u8| RgbaImage::from_pixel(w, h, Rgba([v, 100, 50, 255]));
        let mut screen = shade(100);
        // Creeping up by 1 a frame: stored only once it is 3 off what is shown.
        let mut stored = Vec::new();
        for v in 101..=110u8 {
            match part(Some(&screen), &shade(v), true, Clear::Blocks, 2) {
                None => {}
                Some(p) => {
                    p.draw(&mut screen);
                    stored.push(v);
                }
            }
            assert!(screen.get_pixel(5, 5)[0].abs_diff(v) <= 2);
        }
        assert_eq!(stored, vec![103, 106, 109]);
        // Another alpha is a change, however small.
        let mut a = screen.clone();
        a.put_pixel(3, 3, Rgba([109, 100, 50, 254]));
        assert_eq!(
            part(Some(&screen), &a, false, Clear::Blocks, 2).unwrap().rect,
            (3, 3, 1, 1)
        );
    }
}
