//! Undoing a body-mounted camera's tilt on an observation: the subjects and lines of a
//! frame taken with the body pitched and rolled, moved to where a level camera at the
//! same place would have seen them.
//!
//! The camera is a pinhole of focal length `f` at the image centre. A body pitched nose
//! down by `p` and rolled right side down by `r` turns the camera down by `p` about its
//! right axis, then by `r` about its lens axis (the simulator's model; on a real airframe
//! the roll axis is the body's, off the lens axis by the camera's own tilt). A pixel's
//! ray is turned back by that rotation and projected again: a homography, so lines stay
//! lines. Boxes become the bounding box of their four corners.

use crate::compose::{Layout, Point, Rect, Segment};
use crate::finder::CameraModel;
use nalgebra::{Matrix3, Vector3};

/// The map from a tilted frame's pixels to a level frame's.
#[derive(Debug, Clone, Copy)]
pub struct Detilt {
    /// Level-camera coordinates of a tilted camera's (right, up, forward) axes.
    rotation: Matrix3<f64>,
    focal: f64,
    cx: f64,
    cy: f64,
}

impl Detilt {
    /// The map for `camera` on a body pitched `pitch_deg` (nose down positive) and rolled
    /// `roll_deg` (right side down positive).
    pub fn new(camera: &CameraModel, pitch_deg: f64, roll_deg: f64) -> Detilt {
        let (sp, cp) = pitch_deg.to_radians().sin_cos();
        let (sr, cr) = roll_deg.to_radians().sin_cos();
        // Columns: the tilted camera's right, up and forward in the level camera's axes.
        let rotation = Matrix3::new(
            cr,
            sr,
            0.0, //
            -sr * cp,
            cr * cp,
            -sp, //
            -sr * sp,
            cr * sp,
            cp,
        );
        Detilt {
            rotation,
            focal: camera.focal,
            cx: camera.width / 2.0,
            cy: camera.height / 2.0,
        }
    }

    /// Where the level camera sees the point that the tilted one sees at (x, y).
    pub fn point(&self, p: Point) -> Point {
        let ray = Vector3::new(
            (p.x - self.cx) / self.focal,
            -(p.y - self.cy) / self.focal,
            1.0,
        );
        let c = self.rotation * ray;
        // A tilt of less than 90 degrees keeps every pixel of the frame in front.
        let z = c.z.max(1e-6);
        Point {
            x: self.cx + self.focal * c.x / z,
            y: self.cy - self.focal * c.y / z,
        }
    }

    fn rect(&self, r: Rect) -> Rect {
        let corners = [
            (r.x, r.y),
            (r.x + r.w, r.y),
            (r.x, r.y + r.h),
            (r.x + r.w, r.y + r.h),
        ]
        .map(|(x, y)| self.point(Point { x, y }));
        let (mut x0, mut y0) = (f64::INFINITY, f64::INFINITY);
        let (mut x1, mut y1) = (f64::NEG_INFINITY, f64::NEG_INFINITY);
        for c in corners {
            x0 = x0.min(c.x);
            y0 = y0.min(c.y);
            x1 = x1.max(c.x);
            y1 = y1.max(c.y);
        }
        Rect::new(x0, y0, x1 - x0, y1 - y0)
    }

    fn segment(&self, s: Segment) -> Segment {
        let a = self.point(Point { x: s.x1, y: s.y1 });
        let b = self.point(Point { x: s.x2, y: s.y2 });
        Segment::new(a.x, a.y, b.x, b.y)
    }

    /// `layout` as the level camera would have seen it. What falls outside the frame
    /// stays outside: the scorer clips as it does for any frame.
    pub fn layout(&self, layout: &Layout) -> Layout {
        let mut out = layout.clone();
        for s in &mut out.subjects {
            s.bbox = self.rect(s.bbox);
            s.face = s.face.map(|f| self.rect(f));
            s.anchor = s.anchor.map(|a| self.point(a));
        }
        for l in &mut out.lines {
            *l = self.segment(*l);
        }
        out
    }
}
