//! Synthetic camera footage with known truth: the portraits composited onto varied
//! backgrounds at moving boxes and scales, 1280x720, for measuring detection recall.
//!
//! Footage comes in sequences of 100 frames. Each has its own background (sky and
//! textured ground with a horizon, a street of lit windows, blurred foliage, or poles
//! against a gradient) and one or two heads (a crop of a portrait around its face, cut
//! out with an elliptical mask) that drift and bounce within their half of the frame
//! while their face height swings by a quarter around a base of 40 to 150 px.

use crate::assets::PORTRAITS;
use crate::compose::Rect;
use crate::sim::rng::Rng;
use crate::vision::{image_file, VisionError};
use opencv::core::{self, Mat, Point, Rect as CvRect, Scalar, Size, CV_8UC1, CV_8UC3};
use opencv::imgproc;
use opencv::prelude::*;
use std::path::Path;

/// Frames per sequence.
pub const SEQUENCE_LEN: usize = 100;

/// A head cut from a portrait: the crop and its face box within it.
pub struct Head {
    /// BGR crop around the face.
    pub image: Mat,
    /// The face box, in crop pixels.
    pub face: Rect,
}

/// Both portraits, cropped around their faces.
pub fn heads() -> Result<Vec<Head>, VisionError> {
    PORTRAITS
        .iter()
        .map(|p| {
            let img = image_file::decode(Path::new(p.name), p.bytes)?;
            let [fx, fy, fw, fh] = p.face;
            let crop = Rect::new(fx - 0.55 * fw, fy - 0.6 * fh, 2.1 * fw, 2.3 * fh)
                .clip(img.cols() as f64, img.rows() as f64)
                .expect("the face lies inside its portrait");
            let roi = CvRect::new(crop.x as i32, crop.y as i32, crop.w as i32, crop.h as i32);
            Ok(Head {
                image: Mat::roi(&img, roi)?.try_clone()?,
                face: Rect::new(fx - roi.x as f64, fy - roi.y as f64, fw, fh),
            })
        })
        .collect()
}

/// One frame and the true face boxes in it.
pub struct SynthFrame {
    /// BGR, 1280x720.
    pub image: Mat,
    /// True face boxes, full-resolution pixels.
    pub faces: Vec<Rect>,
    /// Index of the sequence the frame belongs to.
    pub sequence: usize,
}

struct Mover {
    head: usize,
    cx: f64,
    cy: f64,
    vx: f64,
    vy: f64,
    base_h: f64,
    phase: f64,
    /// The horizontal band the head stays in.
    band: (f64, f64),
}

/// A generator of synthetic frames.
pub struct Footage {
    heads: Vec<Head>,
    rng: Rng,
    width: i32,
    height: i32,
    background: Mat,
    movers: Vec<Mover>,
    frame: usize,
    sequence: usize,
}

fn fill_noise(m: &mut Mat, rng: &mut Rng, amp: f64) -> Result<(), VisionError> {
    let bytes = m.data_bytes_mut()?;
    for b in bytes.iter_mut() {
        let v = *b as f64 + amp * (rng.unit() - 0.5);
        *b = v.clamp(0.0, 255.0) as u8;
    }
    Ok(())
}

fn color(rng: &mut Rng, lo: f64, hi: f64) -> Scalar {
    Scalar::new(rng.range(lo, hi), rng.range(lo, hi), rng.range(lo, hi), 0.0)
}

fn background(kind: usize, w: i32, h: i32, rng: &mut Rng) -> Result<Mat, VisionError> {
    let mut m = Mat::new_rows_cols_with_default(h, w, CV_8UC3, Scalar::all(0.0))?;
    match kind {
        0 => {
            let horizon = rng.range(0.35, 0.7) * h as f64;
            for y in 0..h {
                let t = y as f64 / h as f64;
                let c = if (y as f64) < horizon {
                    Scalar::new(230.0 - 60.0 * t, 190.0 - 40.0 * t, 140.0 - 30.0 * t, 0.0)
                } else {
                    Scalar::new(60.0 + 30.0 * t, 110.0 + 20.0 * t, 90.0, 0.0)
                };
                imgproc::line(
                    &mut m,
                    Point::new(0, y),
                    Point::new(w, y),
                    c,
                    1,
                    imgproc::LINE_8,
                    0,
                )?;
            }
            fill_noise(&mut m, rng, 24.0)?;
        }
        1 => {
            m.set_to(&color(rng, 70.0, 140.0), &core::no_array())?;
            for _ in 0..14 {
                let bw = rng.range(80.0, 260.0) as i32;
                let bh = rng.range(120.0, 500.0) as i32;
                let x = rng.range(0.0, w as f64) as i32;
                let y = h - bh;
                let c = color(rng, 50.0, 200.0);
                imgproc::rectangle(&mut m, CvRect::new(x, y, bw, bh), c, -1, imgproc::LINE_8, 0)?;
                for wy in (y + 15..h - 20).step_by(40) {
                    for wx in (x + 10..x + bw - 20).step_by(35) {
                        let lit = color(rng, 150.0, 250.0);
                        imgproc::rectangle(
                            &mut m,
                            CvRect::new(wx, wy, 16, 20),
                            lit,
                            -1,
                            imgproc::LINE_8,
                            0,
                        )?;
                    }
                }
            }
            fill_noise(&mut m, rng, 10.0)?;
        }
        2 => {
            let mut small = Mat::new_rows_cols_with_default(
                h / 16,
                w / 16,
                CV_8UC3,
                Scalar::new(60.0, 120.0, 70.0, 0.0),
            )?;
            fill_noise(&mut small, rng, 160.0)?;
            imgproc::resize(
                &small,
                &mut m,
                Size::new(w, h),
                0.0,
                0.0,
                imgproc::INTER_CUBIC,
            )?;
            fill_noise(&mut m, rng, 30.0)?;
        }
        _ => {
            for x in 0..w {
                let t = x as f64 / w as f64;
                let c = Scalar::new(200.0 * t + 30.0, 150.0, 220.0 - 150.0 * t, 0.0);
                imgproc::line(
                    &mut m,
                    Point::new(x, 0),
                    Point::new(x, h),
                    c,
                    1,
                    imgproc::LINE_8,
                    0,
                )?;
            }
            for _ in 0..6 {
                let x = rng.range(0.0, w as f64) as i32;
                let pw = rng.range(6.0, 24.0) as i32;
                imgproc::rectangle(
                    &mut m,
                    CvRect::new(x, 0, pw, h),
                    color(rng, 20.0, 90.0),
                    -1,
                    imgproc::LINE_8,
                    0,
                )?;
            }
            let y = rng.range(0.5, 0.8) * h as f64;
            imgproc::line(
                &mut m,
                Point::new(0, y as i32),
                Point::new(w, y as i32 + 6),
                Scalar::all(40.0),
                4,
                imgproc::LINE_AA,
                0,
            )?;
            fill_noise(&mut m, rng, 16.0)?;
        }
    }
    Ok(m)
}

impl Footage {
    /// Footage seeded by `seed`, 1280x720.
    pub fn new(seed: u64) -> Result<Footage, VisionError> {
        let mut f = Footage {
            heads: heads()?,
            rng: Rng::new(seed),
            width: 1280,
            height: 720,
            background: Mat::default(),
            movers: Vec::new(),
            frame: 0,
            sequence: 0,
        };
        f.start_sequence()?;
        Ok(f)
    }

    fn start_sequence(&mut self) -> Result<(), VisionError> {
        let (w, h) = (self.width as f64, self.height as f64);
        self.background = background(self.sequence % 4, self.width, self.height, &mut self.rng)?;
        let count = if self.rng.unit() < 0.5 { 1 } else { 2 };
        self.movers = (0..count)
            .map(|i| {
                let band = if count == 1 {
                    (0.15 * w, 0.85 * w)
                } else if i == 0 {
                    (0.1 * w, 0.45 * w)
                } else {
                    (0.55 * w, 0.9 * w)
                };
                Mover {
                    head: (self.sequence + i) % self.heads.len(),
                    cx: self.rng.range(band.0, band.1),
                    cy: self.rng.range(0.3 * h, 0.6 * h),
                    vx: self.rng.range(-6.0, 6.0),
                    vy: self.rng.range(-3.0, 3.0),
                    base_h: self.rng.range(40.0, 150.0),
                    phase: self.rng.range(0.0, std::f64::consts::TAU),
                    band,
                }
            })
            .collect();
        Ok(())
    }

    /// The next frame.
    pub fn next_frame(&mut self) -> Result<SynthFrame, VisionError> {
        if self.frame > 0 && self.frame.is_multiple_of(SEQUENCE_LEN) {
            self.sequence += 1;
            self.start_sequence()?;
        }
        let t = (self.frame % SEQUENCE_LEN) as f64;
        self.frame += 1;
        let mut image = self.background.try_clone()?;
        let mut faces = Vec::new();
        for m in &mut self.movers {
            let head = &self.heads[m.head];
            // Grow by at most a quarter, never below the base: faces stay >= base_h.
            let face_h = m.base_h * (1.0 + 0.25 * (0.5 + 0.5 * (0.06 * t + m.phase).sin()));
            let k = face_h / head.face.h;
            let (cw, ch) = (head.image.cols() as f64 * k, head.image.rows() as f64 * k);
            let fc = head.face.center();
            let (ox, oy) = (m.cx - fc.x * k, m.cy - fc.y * k);
            let (ox, oy) = (
                ox.clamp(0.0, self.width as f64 - cw - 1.0),
                oy.clamp(0.0, self.height as f64 - ch - 1.0),
            );
            let mut scaled = Mat::default();
            imgproc::resize(
                &head.image,
                &mut scaled,
                Size::new(cw as i32, ch as i32),
                0.0,
                0.0,
                imgproc::INTER_AREA,
            )?;
            let mut mask = Mat::new_rows_cols_with_default(
                scaled.rows(),
                scaled.cols(),
                CV_8UC1,
                Scalar::all(0.0),
            )?;
            imgproc::ellipse(
                &mut mask,
                Point::new(scaled.cols() / 2, scaled.rows() / 2),
                Size::new(scaled.cols() / 2, scaled.rows() / 2),
                0.0,
                0.0,
                360.0,
                Scalar::all(255.0),
                -1,
                imgproc::LINE_AA,
                0,
            )?;
            let roi = CvRect::new(ox as i32, oy as i32, scaled.cols(), scaled.rows());
            let mut dst = Mat::roi_mut(&mut image, roi)?;
            scaled.copy_to_masked(&mut dst, &mask)?;
            faces.push(Rect::new(
                roi.x as f64 + head.face.x * k,
                roi.y as f64 + head.face.y * k,
                head.face.w * k,
                head.face.h * k,
            ));
            m.cx += m.vx;
            m.cy += m.vy;
            if m.cx < m.band.0 || m.cx > m.band.1 {
                m.vx = -m.vx;
            }
            if m.cy < 0.25 * self.height as f64 || m.cy > 0.65 * self.height as f64 {
                m.vy = -m.vy;
            }
        }
        Ok(SynthFrame {
            image,
            faces,
            sequence: self.sequence,
        })
    }
}
