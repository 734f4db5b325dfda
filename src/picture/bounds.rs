//! [`Bounds`]: a rectangle of pixels, the area a frame is drawn in when only
//! part of it changed since a frame already drawn.

use glam::Vec2;

/// The pixels with `x0 ≤ x < x1` and `y0 ≤ y < y1`. Empty when either
/// range is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Bounds {
    pub x0: u32,
    pub y0: u32,
    pub x1: u32,
    pub y1: u32,
}

impl Bounds {
    /// No pixel.
    pub const EMPTY: Bounds = Bounds {
        x0: 0,
        y0: 0,
        x1: 0,
        y1: 0,
    };

    /// Every pixel of a `width` × `height` picture.
    pub fn whole(width: u32, height: u32) -> Bounds {
        Bounds {
            x0: 0,
            y0: 0,
            x1: width,
            y1: height,
        }
    }

    /// The pixel box of `pts` grown by `pad` (outward to whole pixels),
    /// within a `width` × `height` picture.
    pub fn of_points(pts: &[Vec2], pad: f32, width: u32, height: u32) -> Bounds {
        let (mut lo, mut hi) = (Vec2::splat(f32::INFINITY), Vec2::splat(f32::NEG_INFINITY));
        for p in pts {
            lo = lo.min(*p);
            hi = hi.max(*p);
        }
        Bounds {
            x0: (lo.x - pad).floor().max(0.0) as u32,
            y0: (lo.y - pad).floor().max(0.0) as u32,
            x1: ((hi.x + pad).ceil().max(0.0) as u32).min(width),
            y1: ((hi.y + pad).ceil().max(0.0) as u32).min(height),
        }
    }

    /// Whether it holds no pixel.
    pub fn is_empty(self) -> bool {
        self.x0 >= self.x1 || self.y0 >= self.y1
    }

    /// How many pixels it holds.
    pub fn area(self) -> u64 {
        if self.is_empty() {
            return 0;
        }
        u64::from(self.x1 - self.x0) * u64::from(self.y1 - self.y0)
    }

    /// The smallest box holding both.
    pub fn union(self, other: Bounds) -> Bounds {
        match (self.is_empty(), other.is_empty()) {
            (true, _) => other,
            (_, true) => self,
            _ => Bounds {
                x0: self.x0.min(other.x0),
                y0: self.y0.min(other.y0),
                x1: self.x1.max(other.x1),
                y1: self.y1.max(other.y1),
            },
        }
    }

    /// The pixels in both.
    pub fn meet(self, other: Bounds) -> Bounds {
        let b = Bounds {
            x0: self.x0.max(other.x0),
            y0: self.y0.max(other.y0),
            x1: self.x1.min(other.x1),
            y1: self.y1.min(other.y1),
        };
        if b.is_empty() { Bounds::EMPTY } else { b }
    }

    /// Whether pixel (x, y) is inside.
    pub fn contains(self, x: u32, y: u32) -> bool {
        (self.x0..self.x1).contains(&x) && (self.y0..self.y1).contains(&y)
    }

    /// As (x, y, width, height), None if empty (the encoders' rectangles).
    pub fn rect(self) -> Option<(u32, u32, u32, u32)> {
        (!self.is_empty()).then(|| (self.x0, self.y0, self.x1 - self.x0, self.y1 - self.y0))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn union_and_meet_treat_an_empty_box_as_no_pixels() {
        let a = Bounds {
            x0: 2,
            y0: 3,
            x1: 5,
            y1: 9,
        };
        let b = Bounds {
            x0: 4,
            y0: 0,
            x1: 8,
            y1: 4,
        };
        let far = Bounds {
            x0: 100,
            y0: 100,
            x1: 100,
            y1: 120,
        };
        assert_eq!(a.union(Bounds::EMPTY), a);
        assert_eq!(Bounds::EMPTY.union(a), a);
        assert_eq!(a.union(far), a, "an empty box adds nothing, wherever it is");
        assert_eq!(
            a.union(b),
            Bounds {
                x0: 2,
                y0: 0,
                x1: 8,
                y1: 9
            }
        );
        assert_eq!(
            a.meet(b),
            Bounds {
                x0: 4,
                y0: 3,
                x1: 5,
                y1: 4
            }
        );
        assert_eq!(a.meet(far), Bounds::EMPTY);
        assert_eq!((a.area(), far.area(), a.meet(b).area()), (18, 0, 1));
        assert!(a.contains(2, 3) && a.contains(4, 8) && !a.contains(5, 3) && !a.contains(2, 9));
        assert_eq!(a.rect(), Some((2, 3, 3, 6)));
        assert_eq!(far.rect(), None);
    }

    #[test]
    fn a_point_box_holds_every_pixel_the_points_touch() {
        let b = Bounds::of_points(&[Vec2::new(3.2, 4.9), Vec2::new(7.5, 1.1)], 1.0, 100, 6);
        assert_eq!(
            b,
            Bounds {
                x0: 2,
                y0: 0,
                x1: 9,
                y1: 6
            }
        );
    }
}
