//! The learned face detector: YuNet on OpenCV DNN (`net.rs`), frame by frame.
//!
//! A forward pass costs about 5 ms at 320x192, 9 ms at 480x288, 16 ms at 640x384 and
//! 61 ms at 1280x736 on one core, so no frame runs it on the whole frame at full size
//! (and no frame runs more than one of the first two):
//! - the global pass: the frame scaled to at most `global_width` wide;
//! - tiles: the frame at `tile_scale` cut into overlapping `tile` windows, one window a
//!   pass, for faces too small for the global pass (a person far away);
//! - each followed face: a window three faces wide around it, scaled to fit a square
//!   `local_input` px wide (the face then a third of that; upscaled when it is small),
//!   on every frame without a global pass or a tile (on those, the wider pass finds it
//!   again, or its window waits a frame).
//!
//! Each of the three keeps its own network and always feeds it the same input size: a
//! network given a new size reallocates its layers, which costs more than the pass.
//!
//! Only detections whose landmarks sit as a face's do count (`Detection::plausible`). A
//! global pass or a tile reports faces from `look_score`: those from `min_score` are
//! faces; those under it get a second look on the next frame (one a frame, the best), in
//! their window upscaled, which must find them with `min_score`: a small face scores low
//! at its own size and higher seen larger, a false one does not.
//!
//! While nothing is followed, the global pass and the next tile take turns, one a frame:
//! a near face is found on the first frame, a far one within a round of the tiles. While
//! following, one of them runs every `full_every` frames, for newcomers. A face the
//! global pass or a tile finds with at least `min_score` becomes a followed face; a
//! followed face is kept while its window finds it with at least `keep_score`, and is
//! dropped after `lost_after` misses in a row (twice as many when it was last seen
//! side-on: a head turning away scores lower for a while).

pub mod net;

use super::face::{Face, Landmarks};
use super::faces::on_face;
use super::mat::roi_in;
use super::VisionError;
use crate::compose::{Point, Rect};
use net::{Detection, YunetNet};
use opencv::core::{Mat, Rect as CvRect, Size};
use opencv::imgproc;
use opencv::prelude::*;
use std::path::Path;

/// How YuNet is run.
#[derive(Debug, Clone, PartialEq)]
pub struct YunetParams {
    /// A new face needs at least this score.
    pub min_score: f64,
    /// A global pass or a tile reports faces from this score; one under `min_score` gets
    /// a second look, in a window around it upscaled (`local_input`), which must find it
    /// with `min_score`.
    pub look_score: f64,
    /// A followed face is kept when its window finds it with at least this score.
    pub keep_score: f64,
    /// Faces shorter than this (full resolution, px) are not reported: under it the
    /// network's faces were as often the background beside a head as the head (on the
    /// labelled car park, every detection under 10 px).
    pub min_face_px: f64,
    /// Non-maximum suppression: detections overlapping a better one by more than this
    /// IoU are dropped.
    pub nms_iou: f64,
    /// The global pass runs on the frame scaled to at most this width, px.
    pub global_width: i32,
    /// Tiles are cut from the frame scaled by this.
    pub tile_scale: f64,
    /// A tile's size, px (width, height; multiples of 32).
    pub tile: (i32, i32),
    /// A followed face's window is scaled to fit a square this wide, px (a multiple of
    /// 32).
    pub local_input: i32,
    /// While following, a global pass or a tile every this many frames.
    pub full_every: u64,
    /// Misses in a row before a followed face is dropped.
    pub lost_after: u32,
}

impl Default for YunetParams {
    fn default() -> Self {
        YunetParams {
            min_score: 0.8,
            look_score: 0.4,
            keep_score: 0.5,
            min_face_px: 10.0,
            nms_iou: 0.3,
            global_width: 480,
            tile_scale: 1.0,
            tile: (480, 288),
            local_input: 192,
            full_every: 5,
            lost_after: 3,
        }
    }
}

/// A face followed from frame to frame.
#[derive(Debug, Clone)]
struct Followed {
    face: Face,
    missed: u32,
}

/// YuNet's faces of a stream.
pub(crate) struct YunetFaces {
    /// The networks of the global pass, the tiles and the windows around followed faces.
    nets: [YunetNet; 3],
    params: YunetParams,
    followed: Vec<Followed>,
    /// Faces a wider pass found under `min_score`, for a second look on the next frame.
    candidates: Vec<Detection>,
    /// Full passes (global or tile) so far: even ones are global while searching.
    passes: u64,
    /// The next tile of the round.
    next_tile: usize,
    frames: u64,
    /// Global passes, tiles, and windows around followed faces, so far.
    pub calls: (u64, u64, u64),
}

/// Where a pass ran: the frame scaled by `scale`, and the part of that scaled frame fed
/// to the network `net` at its input size `input`.
struct View {
    net: usize,
    input: (i32, i32),
    scale: f64,
    roi: CvRect,
}

/// Second looks at candidates a frame takes, at most (each costs a window pass).
const LOOKS_A_FRAME: usize = 1;

/// The networks, by what they look at.
const GLOBAL: usize = 0;
const TILE: usize = 1;
const LOCAL: usize = 2;

impl YunetFaces {
    /// Loads the model at `model`.
    pub fn new(model: &Path, params: YunetParams) -> Result<YunetFaces, VisionError> {
        let mut nets = [
            YunetNet::load(model)?,
            YunetNet::load(model)?,
            YunetNet::load(model)?,
        ];
        // A network's first pass at a size sets up its layers: done here, not on a frame.
        let blank = |w: i32, h: i32| {
            Mat::new_rows_cols_with_default(
                h,
                w,
                opencv::core::CV_8UC3,
                opencv::core::Scalar::all(0.0),
            )
        };
        let (tw, th) = params.tile;
        nets[TILE].detect(&blank(tw, th)?, params.tile, 1.0, params.nms_iou)?;
        let n = params.local_input;
        nets[LOCAL].detect(&blank(n, n)?, (n, n), 1.0, params.nms_iou)?;
        Ok(YunetFaces {
            nets,
            params,
            followed: Vec::new(),
            candidates: Vec::new(),
            passes: 0,
            next_tile: 0,
            frames: 0,
            calls: (0, 0, 0),
        })
    }

    /// Forgets every followed face.
    pub fn reset(&mut self) {
        self.followed.clear();
        self.candidates.clear();
        self.passes = 0;
    }

    /// Every face of a still image: the global pass and every tile, and a second look
    /// at each face they found under `min_score`.
    pub fn still(&mut self, bgr: &Mat) -> Result<Vec<Face>, VisionError> {
        let mut found = self.global(bgr)?;
        for i in 0..self.tiles_of(bgr).len() {
            found.extend(self.tile(bgr, i)?);
        }
        let mut faces = Vec::new();
        for d in net::suppress(found, self.params.nms_iou) {
            if d.score >= self.params.min_score {
                faces.push(d);
            } else if let Some(again) = self.second_look(bgr, &d)? {
                faces.push(again);
            }
        }
        Ok(net::suppress(faces, self.params.nms_iou)
            .into_iter()
            .map(face_of)
            .collect())
    }

    /// The second look at a face a wider pass found under `min_score`: its window,
    /// upscaled, must find it with `min_score`.
    fn second_look(&mut self, bgr: &Mat, d: &Detection) -> Result<Option<Detection>, VisionError> {
        self.around(bgr, &face_of(*d), self.params.min_score)
    }

    /// The faces of the next frame of a stream, and whether a global pass or a tile ran
    /// on it.
    pub fn next(&mut self, bgr: &Mat) -> Result<(Vec<Face>, bool), VisionError> {
        self.frames += 1;
        // Last frame's candidates first, best first, at most `LOOKS_A_FRAME` of them.
        let mut candidates = std::mem::take(&mut self.candidates);
        candidates.sort_by(|a, b| b.score.total_cmp(&a.score));
        for c in candidates.iter().take(LOOKS_A_FRAME) {
            if let Some(d) = self.second_look(bgr, c)? {
                let face = face_of(d);
                if !self
                    .followed
                    .iter()
                    .any(|f| on_face(&face.rect, &f.face.rect))
                {
                    self.followed.push(Followed { face, missed: 0 });
                }
            }
        }
        let searching = self.followed.is_empty();
        let due = searching || self.frames.is_multiple_of(self.params.full_every.max(1));
        // The wider pass first: a followed face it finds again needs no window of its own.
        let mut refound = vec![false; self.followed.len()];
        if due {
            let tiles = self.tiles_of(bgr).len();
            let global_turn = tiles == 0 || self.passes.is_multiple_of(2);
            self.passes += 1;
            let found = if global_turn {
                self.global(bgr)?
            } else {
                let i = self.next_tile % tiles;
                self.next_tile = (i + 1) % tiles;
                self.tile(bgr, i)?
            };
            for d in found {
                let face = face_of(d);
                let on = self
                    .followed
                    .iter()
                    .position(|f| on_face(&face.rect, &f.face.rect));
                match on {
                    Some(i) if i < refound.len() && d.score >= self.params.keep_score => {
                        self.followed[i].face = face;
                        refound[i] = true;
                    }
                    Some(_) => {}
                    None if d.score >= self.params.min_score => {
                        self.followed.push(Followed { face, missed: 0 })
                    }
                    None => self.candidates.push(d),
                }
            }
        }
        let mut kept = Vec::with_capacity(self.followed.len());
        for (i, mut f) in std::mem::take(&mut self.followed).into_iter().enumerate() {
            // Newcomers (past `refound`) were found on this very frame; a face the wider
            // pass did not see again waits for the next frame's window (one network pass
            // of the wider kind a frame, at most).
            if refound.get(i).copied().unwrap_or(true) {
                f.missed = 0;
            } else if !due {
                let keep = self.params.keep_score;
                match self.around(bgr, &f.face, keep)? {
                    Some(d) => {
                        f.face = face_of(d);
                        f.missed = 0;
                    }
                    None => f.missed += 1,
                }
            }
            let allowed = if f.face.side_on() {
                2 * self.params.lost_after
            } else {
                self.params.lost_after
            };
            if f.missed < allowed {
                kept.push(f);
            }
        }
        self.followed = kept;
        Ok((self.faces(), due))
    }

    fn faces(&self) -> Vec<Face> {
        self.followed.iter().map(|f| f.face).collect()
    }

    /// The network on `view` of `bgr`, its detections in `bgr`'s pixels.
    fn run(&mut self, bgr: &Mat, view: View, min: f64) -> Result<Vec<Detection>, VisionError> {
        // The window in `bgr`'s pixels, scaled.
        let src = clip(
            CvRect::new(
                (view.roi.x as f64 / view.scale).floor() as i32,
                (view.roi.y as f64 / view.scale).floor() as i32,
                (view.roi.width as f64 / view.scale).ceil() as i32,
                (view.roi.height as f64 / view.scale).ceil() as i32,
            ),
            bgr.cols(),
            bgr.rows(),
        );
        let size = Size::new(
            ((src.width as f64) * view.scale)
                .round()
                .clamp(1.0, view.input.0 as f64) as i32,
            ((src.height as f64) * view.scale)
                .round()
                .clamp(1.0, view.input.1 as f64) as i32,
        );
        let window = Mat::roi(bgr, src)?;
        let scaled = if size.width == src.width && size.height == src.height {
            window.try_clone()?
        } else {
            let how = if view.scale < 1.0 {
                imgproc::INTER_AREA
            } else {
                imgproc::INTER_LINEAR
            };
            let mut out = Mat::default();
            imgproc::resize(&window, &mut out, size, 0.0, 0.0, how)?;
            out
        };
        let (sx, sy) = (
            size.width as f64 / src.width as f64,
            size.height as f64 / src.height as f64,
        );
        let nms = self.params.nms_iou;
        Ok(self.nets[view.net]
            .detect(&scaled, view.input, min, nms)?
            .into_iter()
            .filter(Detection::plausible)
            .map(|d| unscale(d, sx, sy, src.x as f64, src.y as f64))
            .filter(|d| d.rect.h >= self.params.min_face_px)
            .collect())
    }

    /// The global pass.
    fn global(&mut self, bgr: &Mat) -> Result<Vec<Detection>, VisionError> {
        self.calls.0 += 1;
        let scale = self.global_scale(bgr);
        let (w, h) = (
            (bgr.cols() as f64 * scale).round() as i32,
            (bgr.rows() as f64 * scale).round() as i32,
        );
        let view = View {
            net: GLOBAL,
            input: (w, h),
            scale,
            roi: CvRect::new(0, 0, w, h),
        };
        self.run(bgr, view, self.params.look_score)
    }

    fn global_scale(&self, bgr: &Mat) -> f64 {
        (self.params.global_width as f64 / bgr.cols().max(1) as f64).min(1.0)
    }

    /// The tiles of `bgr`, in the frame scaled by `tile_scale`: none when the global pass
    /// already sees the frame at that scale.
    fn tiles_of(&self, bgr: &Mat) -> Vec<CvRect> {
        let s = self.params.tile_scale;
        if self.global_scale(bgr) >= s {
            return Vec::new();
        }
        let (w, h) = (
            (bgr.cols() as f64 * s).round() as i32,
            (bgr.rows() as f64 * s).round() as i32,
        );
        let (tw, th) = self.params.tile;
        let starts = |size: i32, tile: i32| -> Vec<i32> {
            if size <= tile {
                return vec![0];
            }
            // Tiles overlap by at least a sixth of a tile, so a face on a seam is whole
            // in one of them.
            let step = tile - tile / 6;
            let n = ((size - tile) as f64 / step as f64).ceil() as i32 + 1;
            (0..n).map(|i| (size - tile) * i / (n - 1).max(1)).collect()
        };
        let mut tiles = Vec::new();
        for y in starts(h, th) {
            for x in starts(w, tw) {
                tiles.push(CvRect::new(x, y, tw.min(w), th.min(h)));
            }
        }
        tiles
    }

    /// Tile `i`: the faces wholly inside it (a face the tile cuts is another tile's, or
    /// the global pass's) and small enough that the global pass may miss them (a third of
    /// the tile's height at most).
    fn tile(&mut self, bgr: &Mat, i: usize) -> Result<Vec<Detection>, VisionError> {
        self.calls.1 += 1;
        let roi = self.tiles_of(bgr)[i];
        let s = self.params.tile_scale;
        let view = View {
            net: TILE,
            input: self.params.tile,
            scale: s,
            roi,
        };
        let found = self.run(bgr, view, self.params.look_score)?;
        let (x0, y0) = (roi.x as f64 / s, roi.y as f64 / s);
        let (x1, y1) = (x0 + roi.width as f64 / s, y0 + roi.height as f64 / s);
        let (fw, fh) = (bgr.cols() as f64, bgr.rows() as f64);
        let margin = 2.0;
        let inside = |r: &Rect| {
            (r.x > x0 + margin || x0 <= 0.0)
                && (r.y > y0 + margin || y0 <= 0.0)
                && (r.x + r.w < x1 - margin || x1 >= fw - 1.0)
                && (r.y + r.h < y1 - margin || y1 >= fh - 1.0)
        };
        let tall = (y1 - y0) / 3.0;
        Ok(found
            .into_iter()
            .filter(|d| d.rect.h <= tall && inside(&d.rect))
            .collect())
    }

    /// `face` looked for again around where it was, with at least score `min`.
    fn around(
        &mut self,
        bgr: &Mat,
        face: &Face,
        min: f64,
    ) -> Result<Option<Detection>, VisionError> {
        let r = face.rect;
        let side = 3.0 * r.w.max(r.h);
        let c = r.center();
        let win = Rect::new(c.x - side / 2.0, c.y - side / 2.0, side, side);
        let Some(src) = roi_in(bgr, win) else {
            return Ok(None);
        };
        self.calls.2 += 1;
        let n = self.params.local_input;
        let scale = (n as f64 / side).min(4.0);
        let roi = CvRect::new(
            (src.x as f64 * scale).round() as i32,
            (src.y as f64 * scale).round() as i32,
            (src.width as f64 * scale).round() as i32,
            (src.height as f64 * scale).round() as i32,
        );
        let view = View {
            net: LOCAL,
            input: (n, n),
            scale,
            roi,
        };
        let found = self.run(bgr, view, min)?;
        Ok(found
            .into_iter()
            .filter(|d| {
                let ratio = d.rect.h / r.h.max(1.0);
                (0.6..=1.6).contains(&ratio) && d.rect.center().distance(c) < r.h
            })
            .min_by(|a, b| {
                a.rect
                    .center()
                    .distance(c)
                    .total_cmp(&b.rect.center().distance(c))
            }))
    }
}

/// `r` within a `w` x `h` image.
fn clip(r: CvRect, w: i32, h: i32) -> CvRect {
    let x = r.x.clamp(0, (w - 1).max(0));
    let y = r.y.clamp(0, (h - 1).max(0));
    CvRect::new(x, y, r.width.min(w - x).max(1), r.height.min(h - y).max(1))
}

/// A detection on a window scaled by (`sx`, `sy`) whose corner is at (`dx`, `dy`) of the
/// frame, in the frame's pixels.
fn unscale(d: Detection, sx: f64, sy: f64, dx: f64, dy: f64) -> Detection {
    let p = |q: Point| Point::new(q.x / sx + dx, q.y / sy + dy);
    Detection {
        rect: Rect::new(
            d.rect.x / sx + dx,
            d.rect.y / sy + dy,
            d.rect.w / sx,
            d.rect.h / sy,
        ),
        score: d.score,
        landmarks: d.landmarks.map(p),
    }
}

fn face_of(d: Detection) -> Face {
    Face {
        rect: d.rect,
        landmarks: Some(Landmarks {
            eyes: [d.landmarks[0], d.landmarks[1]],
            nose: d.landmarks[2],
        }),
    }
}
