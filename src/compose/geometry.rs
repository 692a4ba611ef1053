//! Pixel-space geometry: points, boxes and line segments (origin top-left, y down).

use serde::{Deserialize, Serialize};

/// A point in pixels.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Point {
    /// Horizontal position, pixels from the left edge.
    pub x: f64,
    /// Vertical position, pixels from the top edge.
    pub y: f64,
}

impl Point {
    /// A point at (x, y).
    pub const fn new(x: f64, y: f64) -> Self {
        Self { x, y }
    }

    /// Euclidean distance to another point.
    pub fn distance(self, other: Point) -> f64 {
        (self.x - other.x).hypot(self.y - other.y)
    }
}

/// An axis-aligned box in pixels: top-left corner and size.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Rect {
    /// Left edge.
    pub x: f64,
    /// Top edge.
    pub y: f64,
    /// Width.
    pub w: f64,
    /// Height.
    pub h: f64,
}

impl Rect {
    /// A box with top-left corner (x, y) and size w x h.
    pub const fn new(x: f64, y: f64, w: f64, h: f64) -> Self {
        Self { x, y, w, h }
    }

    /// The box's area (0 for a degenerate box).
    pub fn area(&self) -> f64 {
        self.w.max(0.0) * self.h.max(0.0)
    }

    /// The box's centre.
    pub fn center(&self) -> Point {
        Point::new(self.x + self.w / 2.0, self.y + self.h / 2.0)
    }

    /// The part of this box inside `0..width` x `0..height`, or `None` when nothing of it is.
    pub fn clip(&self, width: f64, height: f64) -> Option<Rect> {
        let x0 = self.x.max(0.0);
        let y0 = self.y.max(0.0);
        let x1 = (self.x + self.w).min(width);
        let y1 = (self.y + self.h).min(height);
        (x1 > x0 && y1 > y0).then(|| Rect::new(x0, y0, x1 - x0, y1 - y0))
    }

    /// The box as `[x, y, w, h]`.
    pub fn to_array(self) -> [f64; 4] {
        [self.x, self.y, self.w, self.h]
    }

    /// Intersection over union with another box (0 when either is empty).
    pub fn iou(&self, other: &Rect) -> f64 {
        let x0 = self.x.max(other.x);
        let y0 = self.y.max(other.y);
        let x1 = (self.x + self.w).min(other.x + other.w);
        let y1 = (self.y + self.h).min(other.y + other.h);
        let inter = (x1 - x0).max(0.0) * (y1 - y0).max(0.0);
        let union = self.area() + other.area() - inter;
        if union > 0.0 {
            inter / union
        } else {
            0.0
        }
    }
}

/// A line segment in pixels.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Segment {
    /// First end, x.
    pub x1: f64,
    /// First end, y.
    pub y1: f64,
    /// Second end, x.
    pub x2: f64,
    /// Second end, y.
    pub y2: f64,
}

impl Segment {
    /// A segment from (x1, y1) to (x2, y2).
    pub const fn new(x1: f64, y1: f64, x2: f64, y2: f64) -> Self {
        Self { x1, y1, x2, y2 }
    }

    /// Angle from the horizontal in pixel space, in degrees in [0, 90].
    pub fn angle_deg(&self) -> f64 {
        (self.y2 - self.y1)
            .abs()
            .atan2((self.x2 - self.x1).abs())
            .to_degrees()
    }

    /// Length in pixels.
    pub fn length(&self) -> f64 {
        (self.x2 - self.x1).hypot(self.y2 - self.y1)
    }

    /// The segment as `[x1, y1, x2, y2]`.
    pub fn to_array(self) -> [f64; 4] {
        [self.x1, self.y1, self.x2, self.y2]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clip_keeps_the_inside_part() {
        let r = Rect::new(-10.0, 50.0, 40.0, 100.0)
            .clip(100.0, 100.0)
            .unwrap();
        assert_eq!(r, Rect::new(0.0, 50.0, 30.0, 50.0));
        assert!(Rect::new(120.0, 0.0, 10.0, 10.0)
            .clip(100.0, 100.0)
            .is_none());
        assert!(Rect::new(100.0, 0.0, 10.0, 10.0)
            .clip(100.0, 100.0)
            .is_none());
    }

    #[test]
    fn angle_is_folded_into_the_first_quadrant() {
        assert!((Segment::new(0.0, 0.0, 10.0, 0.0).angle_deg()).abs() < 1e-12);
        assert!((Segment::new(10.0, 0.0, 0.0, 10.0).angle_deg() - 45.0).abs() < 1e-12);
        assert!((Segment::new(0.0, 10.0, 0.0, 0.0).angle_deg() - 90.0).abs() < 1e-12);
    }

    #[test]
    fn iou_of_identical_and_disjoint_boxes() {
        let a = Rect::new(0.0, 0.0, 10.0, 10.0);
        assert!((a.iou(&a) - 1.0).abs() < 1e-12);
        assert_eq!(a.iou(&Rect::new(20.0, 20.0, 5.0, 5.0)), 0.0);
        assert!((a.iou(&Rect::new(5.0, 0.0, 10.0, 10.0)) - 50.0 / 150.0).abs() < 1e-12);
    }
}
