//! The preview's pixels: the frame box-filtered down to the preview's size, and the
//! overlay (thirds grid, boxes, anchors, lines, target) drawn into it. Pure pixel work,
//! no terminal.

use crate::compose::{Layout, Rect};
use crate::drone::Image;

/// An RGB picture, row-major.
#[derive(Debug, Clone, PartialEq)]
pub struct Rgb {
    /// Width, px.
    pub width: u32,
    /// Height, px.
    pub height: u32,
    /// `width * height * 3` bytes, R G B.
    pub data: Vec<u8>,
}

/// What an overlay pixel shows (the ASCII preview draws each with its own character).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mark {
    /// The rule-of-thirds grid.
    Grid,
    /// A body box.
    Body,
    /// A face box.
    Face,
    /// A merged line.
    Line,
    /// A subject's anchor.
    Anchor,
    /// The style's target point.
    Target,
}

/// Overlay marks over a picture: one per pixel, or none.
#[derive(Debug, Clone, PartialEq)]
pub struct Marks {
    /// Width, px.
    pub width: u32,
    /// Height, px.
    pub height: u32,
    /// `width * height` entries.
    pub marks: Vec<Option<Mark>>,
}

/// The largest `w x h` with the frame's aspect that fits in `max_w x max_h` pixels, where
/// a pixel is `pixel_aspect` times as tall as wide.
pub fn fit(frame_w: u32, frame_h: u32, max_w: u32, max_h: u32, pixel_aspect: f64) -> (u32, u32) {
    if frame_w == 0 || frame_h == 0 || max_w == 0 || max_h == 0 {
        return (0, 0);
    }
    let aspect = frame_w as f64 / frame_h as f64 * pixel_aspect;
    let w = (max_w as f64).min(max_h as f64 * aspect).floor().max(1.0);
    let h = (w / aspect).round().clamp(1.0, max_h as f64);
    (w as u32, h as u32)
}

/// The frame box-filtered to `w x h` (BGR in, RGB out).
pub(crate) fn downscale(img: &Image, w: u32, h: u32) -> Rgb {
    let (sw, sh) = (img.width as usize, img.height as usize);
    let mut data = vec![0u8; (w * h * 3) as usize];
    if sw == 0 || sh == 0 || img.bgr.len() < sw * sh * 3 {
        return Rgb {
            width: w,
            height: h,
            data,
        };
    }
    for y in 0..h as usize {
        let y0 = y * sh / h as usize;
        let y1 = ((y + 1) * sh / h as usize).max(y0 + 1).min(sh);
        for x in 0..w as usize {
            let x0 = x * sw / w as usize;
            let x1 = ((x + 1) * sw / w as usize).max(x0 + 1).min(sw);
            // Sample a sparse grid of the block: enough for a preview, cheap for big blocks.
            let sy = ((y1 - y0) / 4).max(1);
            let sx = ((x1 - x0) / 4).max(1);
            let (mut b, mut g, mut r, mut n) = (0u32, 0u32, 0u32, 0u32);
            for yy in (y0..y1).step_by(sy) {
                let row = yy * sw * 3;
                for xx in (x0..x1).step_by(sx) {
                    let i = row + xx * 3;
                    b += img.bgr[i] as u32;
                    g += img.bgr[i + 1] as u32;
                    r += img.bgr[i + 2] as u32;
                    n += 1;
                }
            }
            let o = (y * w as usize + x) * 3;
            data[o] = (r / n) as u8;
            data[o + 1] = (g / n) as u8;
            data[o + 2] = (b / n) as u8;
        }
    }
    Rgb {
        width: w,
        height: h,
        data,
    }
}

/// Where the style wants the main subject: the image centre for centred styles, else the
/// power point of the thirds nearest the heaviest subject's anchor. In frame pixels.
pub fn target(layout: &Layout, centred: bool) -> Option<(f64, f64)> {
    let (w, h) = (layout.width, layout.height);
    if centred {
        return Some((w / 2.0, h / 2.0));
    }
    let main = layout.subjects.iter().max_by(|a, b| {
        (a.weight * a.bbox.w * a.bbox.h).total_cmp(&(b.weight * b.bbox.w * b.bbox.h))
    })?;
    let a = main.anchor.unwrap_or_else(|| main.bbox.center());
    let points = [1.0, 2.0].into_iter().flat_map(|i| {
        [1.0, 2.0]
            .into_iter()
            .map(move |j| (w * i / 3.0, h * j / 3.0))
    });
    points.min_by(|p, q| {
        let d = |p: &(f64, f64)| (p.0 - a.x).powi(2) + (p.1 - a.y).powi(2);
        d(p).total_cmp(&d(q))
    })
}

/// What the overlay draws, in frame pixels.
#[derive(Debug, Clone, Copy, Default)]
pub struct Overlay<'a> {
    /// The newest observation's geometry.
    pub layout: Option<&'a Layout>,
    /// Coaching: where the subjects would sit after the advised move.
    pub advised: Option<&'a Layout>,
    /// The style centres its subject.
    pub centred: bool,
}

/// Draws `over` (in frame pixels) as marks over a `w x h` picture.
pub fn marks(over: Overlay, frame_w: u32, frame_h: u32, w: u32, h: u32) -> Marks {
    let (layout, centred) = (over.layout, over.centred);
    let mut m = Marks {
        width: w,
        height: h,
        marks: vec![None; (w * h) as usize],
    };
    if w == 0 || h == 0 {
        return m;
    }
    let (kx, ky) = (
        w as f64 / frame_w.max(1) as f64,
        h as f64 / frame_h.max(1) as f64,
    );
    for i in 1..3 {
        let x = (w as f64 * i as f64 / 3.0) as i64;
        let y = (h as f64 * i as f64 / 3.0) as i64;
        m.segment(x, 0, x, h as i64 - 1, Mark::Grid);
        m.segment(0, y, w as i64 - 1, y, Mark::Grid);
    }
    let Some(layout) = layout else {
        return m;
    };
    for l in &layout.lines {
        m.segment(
            (l.x1 * kx) as i64,
            (l.y1 * ky) as i64,
            (l.x2 * kx) as i64,
            (l.y2 * ky) as i64,
            Mark::Line,
        );
    }
    for s in &layout.subjects {
        m.rect(&s.bbox, kx, ky, Mark::Body);
        if let Some(f) = &s.face {
            m.rect(f, kx, ky, Mark::Face);
        }
        let a = s.anchor.unwrap_or_else(|| s.bbox.center());
        m.cross((a.x * kx) as i64, (a.y * ky) as i64, 1, Mark::Anchor);
    }
    if let Some((x, y)) = target(layout, centred) {
        m.cross((x * kx) as i64, (y * ky) as i64, 2, Mark::Target);
    }
    if let Some(after) = over.advised {
        m.advice(layout, after, kx, ky);
    }
    m
}

impl Marks {
    /// Coaching: an arrow from each subject's anchor to where the advised move would put
    /// it, and its face box there.
    fn advice(&mut self, now: &Layout, after: &Layout, kx: f64, ky: f64) {
        for (s, a) in now.subjects.iter().zip(&after.subjects) {
            let (p, q) = (s.anchor_or_center(), a.anchor_or_center());
            let (x0, y0, x1, y1) = (p.x * kx, p.y * ky, q.x * kx, q.y * ky);
            self.segment(x0 as i64, y0 as i64, x1 as i64, y1 as i64, Mark::Target);
            let len = (x1 - x0).hypot(y1 - y0);
            if len >= 3.0 {
                let head = (len * 0.3).clamp(2.0, 6.0);
                let back = (y0 - y1).atan2(x0 - x1);
                for turn in [-0.5_f64, 0.5] {
                    let (hx, hy) = (
                        x1 + head * (back + turn).cos(),
                        y1 + head * (back + turn).sin(),
                    );
                    self.segment(x1 as i64, y1 as i64, hx as i64, hy as i64, Mark::Target);
                }
            }
            if let Some(f) = &a.face {
                self.rect(f, kx, ky, Mark::Target);
            }
        }
    }

    fn set(&mut self, x: i64, y: i64, mark: Mark) {
        if x >= 0 && y >= 0 && (x as u32) < self.width && (y as u32) < self.height {
            self.marks[(y as u32 * self.width + x as u32) as usize] = Some(mark);
        }
    }

    fn segment(&mut self, x0: i64, y0: i64, x1: i64, y1: i64, mark: Mark) {
        // Bresenham, clipped by `set`; bounded so a wild segment cannot spin.
        let (dx, dy) = ((x1 - x0).abs(), -(y1 - y0).abs());
        let (sx, sy) = (if x0 < x1 { 1 } else { -1 }, if y0 < y1 { 1 } else { -1 });
        let (mut x, mut y, mut err) = (x0, y0, dx + dy);
        let limit = (dx - dy + 1).min(20_000);
        for _ in 0..limit {
            self.set(x, y, mark);
            if x == x1 && y == y1 {
                break;
            }
            let e2 = 2 * err;
            if e2 >= dy {
                err += dy;
                x += sx;
            }
            if e2 <= dx {
                err += dx;
                y += sy;
            }
        }
    }

    fn rect(&mut self, r: &Rect, kx: f64, ky: f64, mark: Mark) {
        let (x0, y0) = ((r.x * kx) as i64, (r.y * ky) as i64);
        let (x1, y1) = (((r.x + r.w) * kx) as i64, ((r.y + r.h) * ky) as i64);
        self.segment(x0, y0, x1, y0, mark);
        self.segment(x0, y1, x1, y1, mark);
        self.segment(x0, y0, x0, y1, mark);
        self.segment(x1, y0, x1, y1, mark);
    }

    fn cross(&mut self, x: i64, y: i64, r: i64, mark: Mark) {
        for d in -r..=r {
            self.set(x + d, y, mark);
            self.set(x, y + d, mark);
        }
    }

    /// Paints the marks into `rgb` (same size) in the given colours.
    pub fn paint(&self, rgb: &mut Rgb, color: impl Fn(Mark) -> [u8; 3]) {
        for (i, m) in self.marks.iter().enumerate() {
            if let Some(m) = m {
                let c = color(*m);
                rgb.data[i * 3..i * 3 + 3].copy_from_slice(&c);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::compose::{Point, Subject};

    #[test]
    fn fit_keeps_the_aspect() {
        // 16:9 into 80 columns x 40 half-block rows (square pixels).
        assert_eq!(fit(1280, 720, 80, 40, 1.0), (71, 40));
        assert_eq!(fit(1280, 720, 40, 40, 1.0), (40, 23));
        // ASCII cells are twice as tall as wide.
        assert_eq!(fit(1280, 720, 80, 40, 2.0), (80, 23));
        assert_eq!(fit(0, 720, 80, 40, 1.0), (0, 0));
    }

    #[test]
    fn downscale_averages_and_swaps_to_rgb() {
        let mut img = Image::new(4, 2);
        for p in img.bgr.chunks_mut(3) {
            p.copy_from_slice(&[10, 20, 30]);
        }
        let small = downscale(&img, 2, 1);
        assert_eq!(small.data, vec![30, 20, 10, 30, 20, 10]);
    }

    #[test]
    fn the_target_is_the_power_point_nearest_the_anchor() {
        let layout = Layout {
            width: 900.0,
            height: 600.0,
            subjects: vec![Subject {
                anchor: Some(Point::new(700.0, 150.0)),
                ..Subject::boxed(Rect {
                    x: 650.0,
                    y: 100.0,
                    w: 100.0,
                    h: 300.0,
                })
            }],
            lines: vec![],
        };
        assert_eq!(target(&layout, false), Some((600.0, 200.0)));
        assert_eq!(target(&layout, true), Some((450.0, 300.0)));
        let over = Overlay {
            layout: Some(&layout),
            ..Overlay::default()
        };
        let m = marks(over, 900, 600, 90, 60);
        // The grid at a third, the body box's top edge, the target cross.
        assert_eq!(m.marks[20 * 90 + 5], Some(Mark::Grid));
        assert_eq!(m.marks[10 * 90 + 70], Some(Mark::Body));
        assert_eq!(m.marks[20 * 90 + 60], Some(Mark::Target));
    }
}
