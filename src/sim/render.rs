//! A small software renderer: sky, textured ground with a horizon, flat-shaded boxes,
//! textured faces and ring boards, drawn far to near (painter's order) into a BGR frame.
//!
//! A small face is drawn from a mip chain of its portrait, several samples a pixel, as a
//! camera's pixel averages what falls on it: not an aliased scatter of the portrait's
//! texels.
//!
//! The camera is level in roll, so every image row of ground lies at one distance: the
//! ground is drawn row by row with a texture mip level and a haze factor per row, and
//! the texture coordinate advancing by a constant step per pixel.

use super::camera::{Camera, NEAR, V3};
use super::rng::Rng;
use super::world::{face_crop, Material, Quad, World};
use crate::assets::{PORTRAITS, PROFILE};
use crate::compose::Rect;
use crate::drone::Image;
use crate::vision::{image_file, VisionError};
use opencv::core::{Mat, Rect as CvRect};
use opencv::prelude::*;
use std::path::Path;

struct Texture {
    size: usize,
    texels: Vec<[u8; 3]>,
}

struct FaceTexture {
    width: usize,
    height: usize,
    bgr: Vec<u8>,
}

/// Ground texel size at mip level 0, m.
const TEXEL_M: f64 = 0.04;
const GROUND_LEVELS: usize = 9;
const SKY_HORIZON: [f64; 3] = [235.0, 215.0, 195.0];
const SKY_ZENITH: [f64; 3] = [205.0, 140.0, 80.0];
const HAZE: [f64; 3] = [150.0, 165.0, 150.0];
const SUN: [f64; 3] = [0.35, -0.55, 0.76];

/// Holds the textures; draws worlds through cameras.
pub struct Renderer {
    ground: Vec<Texture>,
    /// Each face's mip chain: the crop, then halved until it is a few texels.
    faces: Vec<Vec<FaceTexture>>,
}

fn ground_texture(seed: u64) -> Vec<Texture> {
    let n = 256usize;
    let mut rng = Rng::new(seed);
    // Two octaves of value noise on grids of 32 and 8 texels, plus fine grain.
    let lattice = |step: usize, rng: &mut Rng| -> Vec<f64> {
        let m = n / step;
        (0..m * m).map(|_| rng.unit()).collect()
    };
    let coarse = lattice(32, &mut rng);
    let mid = lattice(8, &mut rng);
    let sample = |grid: &[f64], step: usize, x: usize, y: usize| -> f64 {
        let m = n / step;
        let (gx, gy) = (x / step, y / step);
        let (fx, fy) = (
            (x % step) as f64 / step as f64,
            (y % step) as f64 / step as f64,
        );
        let at = |i: usize, j: usize| grid[(j % m) * m + (i % m)];
        let top = at(gx, gy) * (1.0 - fx) + at(gx + 1, gy) * fx;
        let bottom = at(gx, gy + 1) * (1.0 - fx) + at(gx + 1, gy + 1) * fx;
        top * (1.0 - fy) + bottom * fy
    };
    let mut base = Vec::with_capacity(n * n);
    for y in 0..n {
        for x in 0..n {
            let k =
                0.55 * sample(&coarse, 32, x, y) + 0.3 * sample(&mid, 8, x, y) + 0.15 * rng.unit();
            let g = [50.0 + 30.0 * k, 105.0 + 60.0 * k, 80.0 + 45.0 * k];
            base.push(g.map(|c: f64| c.clamp(0.0, 255.0) as u8));
        }
    }
    let mut levels = vec![Texture {
        size: n,
        texels: base,
    }];
    while levels.len() < GROUND_LEVELS {
        let prev = levels.last().expect("level 0 exists");
        let s = prev.size / 2;
        let mut texels = Vec::with_capacity(s * s);
        for y in 0..s {
            for x in 0..s {
                let mut acc = [0u32; 3];
                for (dx, dy) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
                    let t = prev.texels[(2 * y + dy) * prev.size + 2 * x + dx];
                    for c in 0..3 {
                        acc[c] += t[c] as u32;
                    }
                }
                texels.push(acc.map(|a| (a / 4) as u8));
            }
        }
        levels.push(Texture { size: s, texels });
    }
    levels
}

fn face_textures() -> Result<Vec<Vec<FaceTexture>>, VisionError> {
    let mut faces = PORTRAITS
        .iter()
        .map(|p| {
            let img = image_file::decode(Path::new(p.name), p.bytes)?;
            let c = face_crop(p.face)
                .clip(img.cols() as f64, img.rows() as f64)
                .expect("the face crop overlaps its portrait");
            texture(&img, c)
        })
        .collect::<Result<Vec<_>, _>>()?;
    let profile = profile_texture()?;
    let mirrored = profile.mirrored();
    faces.extend([profile, mirrored]);
    Ok(faces.into_iter().map(mip_chain).collect())
}

/// The texture, then each half of the one before, down to 4 texels on its short side.
fn mip_chain(full: FaceTexture) -> Vec<FaceTexture> {
    let mut chain = vec![full];
    loop {
        let last = chain.last().expect("the chain starts with the crop");
        if last.width.min(last.height) < 8 {
            return chain;
        }
        let half = last.halved();
        chain.push(half);
    }
}

fn texture(img: &Mat, c: Rect) -> Result<FaceTexture, VisionError> {
    let roi = CvRect::new(c.x as i32, c.y as i32, c.w as i32, c.h as i32);
    let crop = Mat::roi(img, roi)?.try_clone()?;
    Ok(FaceTexture {
        width: crop.cols() as usize,
        height: crop.rows() as usize,
        bgr: crop.data_bytes()?.to_vec(),
    })
}

/// The cameraman's head, side-on, tinted from grey to skin (a grey face has no hue for
/// the tracker to follow).
fn profile_texture() -> Result<FaceTexture, VisionError> {
    let img = image_file::decode(Path::new("cameraman.png"), PROFILE.bytes)?;
    let [x, y, w, h] = PROFILE.crop;
    let mut t = texture(&img, Rect::new(x, y, w, h))?;
    for px in t.bgr.chunks_exact_mut(3) {
        let g = px[1] as f64;
        px.copy_from_slice(&SKIN_TINT.map(|k| (g * k).min(255.0) as u8));
    }
    Ok(t)
}

/// Grey to skin, per channel (BGR).
const SKIN_TINT: [f64; 3] = [0.72, 0.88, 1.15];

impl FaceTexture {
    /// Half the size, each texel the mean of the 2x2 it covers (an odd last row or
    /// column is dropped).
    fn halved(&self) -> FaceTexture {
        let (width, height) = (self.width / 2, self.height / 2);
        let mut bgr = Vec::with_capacity(width * height * 3);
        let at = |x: usize, y: usize, c: usize| self.bgr[(y * self.width + x) * 3 + c] as u32;
        for y in 0..height {
            for x in 0..width {
                for c in 0..3 {
                    let sum = at(2 * x, 2 * y, c)
                        + at(2 * x + 1, 2 * y, c)
                        + at(2 * x, 2 * y + 1, c)
                        + at(2 * x + 1, 2 * y + 1, c);
                    bgr.push(((sum + 2) / 4) as u8);
                }
            }
        }
        FaceTexture { width, height, bgr }
    }

    /// The texture flipped left to right.
    fn mirrored(&self) -> FaceTexture {
        let mut bgr = Vec::with_capacity(self.bgr.len());
        for row in self.bgr.chunks_exact(self.width * 3) {
            for px in row.chunks_exact(3).rev() {
                bgr.extend_from_slice(px);
            }
        }
        FaceTexture {
            width: self.width,
            height: self.height,
            bgr,
        }
    }
}

fn lerp3(a: [f64; 3], b: [f64; 3], k: f64) -> [f64; 3] {
    [0, 1, 2].map(|i| a[i] + (b[i] - a[i]) * k)
}

/// Keeps the part of a polygon (camera coordinates) in front of the near plane.
fn clip_near(poly: &[V3]) -> Vec<V3> {
    let mut out = Vec::with_capacity(poly.len() + 2);
    for i in 0..poly.len() {
        let a = poly[i];
        let b = poly[(i + 1) % poly.len()];
        let (ina, inb) = (a[2] > NEAR, b[2] > NEAR);
        if ina {
            out.push(a);
        }
        if ina != inb {
            let k = (NEAR - a[2]) / (b[2] - a[2]);
            let cut = a + (b - a) * k;
            out.push(V3::new(cut.x, cut.y, NEAR));
        }
    }
    out
}

/// Calls `span(y, x0, x1)` for each pixel row the convex polygon covers (pixel centres).
fn scan(poly: &[(f64, f64)], w: u32, h: u32, mut span: impl FnMut(usize, usize, usize)) {
    if poly.len() < 3 {
        return;
    }
    let ymin = poly.iter().map(|p| p.1).fold(f64::INFINITY, f64::min);
    let ymax = poly.iter().map(|p| p.1).fold(f64::NEG_INFINITY, f64::max);
    let y0 = (ymin - 0.5).ceil().max(0.0) as i64;
    let y1 = ((ymax - 0.5).floor() as i64).min(h as i64 - 1);
    for y in y0..=y1 {
        let yc = y as f64 + 0.5;
        let (mut xl, mut xr) = (f64::INFINITY, f64::NEG_INFINITY);
        for i in 0..poly.len() {
            let (a, b) = (poly[i], poly[(i + 1) % poly.len()]);
            if (a.1 <= yc && b.1 > yc) || (b.1 <= yc && a.1 > yc) {
                let x = a.0 + (yc - a.1) / (b.1 - a.1) * (b.0 - a.0);
                xl = xl.min(x);
                xr = xr.max(x);
            }
        }
        if xl > xr {
            continue;
        }
        let x0 = (xl - 0.5).ceil().max(0.0) as i64;
        let x1 = ((xr - 0.5).floor() as i64).min(w as i64 - 1);
        if x0 <= x1 {
            span(y as usize, x0 as usize, x1 as usize);
        }
    }
}

/// Fractional bits of the ground loop's fixed-point texel coordinates.
const FRACTION_BITS: u32 = 32;

/// `v` texels, modulo a wrapping texture's `size` (a power of two), in fixed point with
/// `FRACTION_BITS` fraction bits, rounded down. The ground loop steps in these with
/// integer adds, and the texel is the integer part masked: a negative step is the same
/// step plus whole textures.
fn fixed_point(v: f64, size: f64) -> i64 {
    (v.rem_euclid(size) * (1u64 << FRACTION_BITS) as f64) as i64
}

impl Renderer {
    /// Builds the textures (the ground from a fixed seed: every run sees the same field).
    pub fn new() -> Result<Renderer, VisionError> {
        Ok(Renderer {
            ground: ground_texture(0x5eed),
            faces: face_textures()?,
        })
    }

    /// Draws `world` as `cam` sees it into `img` (which must be the camera's size).
    pub fn render(&self, cam: &Camera, world: &World, img: &mut Image) {
        debug_assert_eq!((img.width, img.height), (cam.width, cam.height));
        self.sky_and_ground(cam, img);
        let mut order: Vec<(f64, &Quad)> = world
            .quads
            .iter()
            .filter(|q| q.seen_from(cam.pos))
            .map(|q| ((q.center() - cam.pos).norm_squared(), q))
            .collect();
        order.sort_by(|a, b| b.0.total_cmp(&a.0));
        for (_, q) in order {
            self.quad(cam, q, img);
        }
    }

    fn sky_and_ground(&self, cam: &Camera, img: &mut Image) {
        let w = img.width as usize;
        let row_bytes = w * 3;
        for y in 0..img.height as usize {
            let yc = y as f64 + 0.5;
            let left = cam.ray(0.5, yc);
            let row = &mut img.bgr[y * row_bytes..(y + 1) * row_bytes];
            if left[2] >= -1e-6 {
                let mid = cam.ray(cam.cx, yc);
                let elev = (mid[2] / mid[0].hypot(mid[1])).atan().max(0.0);
                let k = (elev / 0.9).min(1.0).sqrt();
                let c = lerp3(SKY_HORIZON, SKY_ZENITH, k).map(|v| v as u8);
                for px in row.chunks_exact_mut(3) {
                    px.copy_from_slice(&c);
                }
                continue;
            }
            // The ground: ray parameter to the plane z = 0 is the same along the row.
            let t = -cam.pos[2] / left[2];
            let dist = t * left.norm();
            let footprint = dist / cam.focal / TEXEL_M;
            let level = (footprint.max(1.0).log2().floor() as usize).min(GROUND_LEVELS - 1);
            let tex = &self.ground[level];
            let scale = 1.0 / (TEXEL_M * (1u32 << level) as f64);
            let mask = tex.size as i64 - 1;
            let haze = 1.0 - (-dist / 90.0).exp();
            let keep = ((1.0 - haze) * 256.0) as u32;
            let add = HAZE.map(|c| (c * haze * 256.0) as u32);
            let step = t / cam.focal;
            // Texel coordinates in fixed point (the texture wraps, so only the position
            // modulo its size matters): the loop steps with integer adds.
            let size = tex.size as f64;
            let mut gx = fixed_point((cam.pos[0] + t * left[0]) * scale, size);
            let mut gy = fixed_point((cam.pos[1] + t * left[1]) * scale, size);
            let dx = fixed_point(step * cam.right[0] * scale, size);
            let dy = fixed_point(step * cam.right[1] * scale, size);
            let side = mask + 1;
            for px in row.chunks_exact_mut(3) {
                let ix = (gx >> FRACTION_BITS) & mask;
                let iy = (gy >> FRACTION_BITS) & mask;
                let texel = tex.texels[(iy * side + ix) as usize];
                for c in 0..3 {
                    px[c] = ((texel[c] as u32 * keep + add[c]) >> 8) as u8;
                }
                gx = gx.wrapping_add(dx);
                gy = gy.wrapping_add(dy);
            }
        }
    }

    fn quad(&self, cam: &Camera, q: &Quad, img: &mut Image) {
        let corners = q.corners().map(|p| cam.to_camera(p));
        let clipped = clip_near(&corners);
        if clipped.len() < 3 {
            return;
        }
        let poly: Vec<(f64, f64)> = clipped.iter().map(|c| cam.pixel(*c)).collect();
        let (w, h) = (img.width, img.height);
        let row_bytes = w as usize * 3;
        match q.material {
            Material::Flat(color) => {
                let n = q.normal();
                let nl = n.norm().max(1e-12);
                let light = 0.55 + 0.45 * (n.dot(&V3::from(SUN)) / nl).max(0.0);
                let c = color.map(|v| (v as f64 * light).min(255.0) as u8);
                scan(&poly, w, h, |y, x0, x1| {
                    let row = &mut img.bgr[y * row_bytes..(y + 1) * row_bytes];
                    for px in row[x0 * 3..(x1 + 1) * 3].chunks_exact_mut(3) {
                        px.copy_from_slice(&c);
                    }
                });
            }
            Material::Face(_) | Material::Rings(_) => {
                let (level, n_axis) = self.sampling(cam, q.material, &corners);
                let n = q.normal();
                let origin_rel = q.origin - cam.pos;
                let num = origin_rel.dot(&n);
                let (eu, ev) = (q.edge_u, q.edge_v);
                let (uu, vv) = (eu.norm_squared(), ev.norm_squared());
                let samples = (n_axis * n_axis) as u32;
                scan(&poly, w, h, |y, x0, x1| {
                    let row = &mut img.bgr[y * row_bytes..(y + 1) * row_bytes];
                    for x in x0..=x1 {
                        let (mut sum, mut inside) = ([0u32; 3], 0u32);
                        for i in 0..n_axis {
                            for j in 0..n_axis {
                                let (dx, dy) = (
                                    (i as f64 + 0.5) / n_axis as f64,
                                    (j as f64 + 0.5) / n_axis as f64,
                                );
                                let r = cam.ray(x as f64 + dx, y as f64 + dy);
                                let den = r.dot(&n);
                                if den.abs() < 1e-12 {
                                    continue;
                                }
                                let rel = r * (num / den) - origin_rel;
                                let (s, t) = (rel.dot(&eu) / uu, rel.dot(&ev) / vv);
                                if let Some(c) = self.texel(q.material, level, s, t) {
                                    for k in 0..3 {
                                        sum[k] += c[k] as u32;
                                    }
                                    inside += 1;
                                }
                            }
                        }
                        if inside == 0 {
                            continue;
                        }
                        // The samples that missed the surface see what is behind it.
                        let px = &mut row[x * 3..x * 3 + 3];
                        for k in 0..3 {
                            let behind = px[k] as u32 * (samples - inside);
                            px[k] = ((sum[k] + behind + samples / 2) / samples) as u8;
                        }
                    }
                });
            }
        }
    }

    /// How a textured quad is sampled (corners in camera coordinates): the mip level,
    /// and the samples per pixel along each axis. A face whose crop packs more than a
    /// texel into a pixel is drawn from the finest level whose texels are still no
    /// larger than a pixel, 2x2 samples a pixel: with the level's own 2x2 averages that
    /// is the mean of what falls on the pixel, as a camera's pixel takes it, not one
    /// texel picked from it. Ring boards, and a face cut by the near plane, are sampled
    /// once a pixel from the full texture.
    fn sampling(&self, cam: &Camera, m: Material, corners: &[V3; 4]) -> (usize, usize) {
        let Material::Face(i) = m else {
            return (0, 1);
        };
        if corners.iter().any(|c| c[2] <= NEAR) {
            return (0, 1);
        }
        let chain = self.face_chain(i);
        let [o, u, _, v] = corners.map(|c| cam.pixel(c));
        let along = |a: (f64, f64), b: (f64, f64)| (a.0 - b.0).hypot(a.1 - b.1).max(1e-9);
        // Texels a pixel, along the edge that packs the most.
        let ratio = (chain[0].width as f64 / along(o, u)).max(chain[0].height as f64 / along(o, v));
        if ratio <= 1.0 {
            return (0, 1);
        }
        ((ratio.log2().floor() as usize).min(chain.len() - 1), 2)
    }

    fn face_chain(&self, i: usize) -> &[FaceTexture] {
        &self.faces[i.min(self.faces.len() - 1)]
    }

    fn texel(&self, m: Material, level: usize, s: f64, t: f64) -> Option<[u8; 3]> {
        if !(0.0..=1.0).contains(&s) || !(0.0..=1.0).contains(&t) {
            return None;
        }
        match m {
            Material::Face(i) => {
                let (ds, dt) = (s - 0.5, t - 0.5);
                if ds * ds + dt * dt > 0.25 {
                    return None;
                }
                // `sampling` picked the level within this face's chain.
                let f = &self.face_chain(i)[level];
                let x = ((s * f.width as f64) as usize).min(f.width - 1);
                let y = ((t * f.height as f64) as usize).min(f.height - 1);
                let o = (y * f.width + x) * 3;
                Some([f.bgr[o], f.bgr[o + 1], f.bgr[o + 2]])
            }
            Material::Rings(n) => {
                // Board side = 2.3 radii: the rings fill radius 1/2.3 of the board.
                let r = ((s - 0.5).hypot(t - 0.5)) * 2.3;
                if r > 1.0 {
                    return Some([235, 235, 235]);
                }
                let ring = (r * n as f64 * 2.0).floor() as u32;
                Some(if ring.is_multiple_of(2) {
                    [25, 25, 25]
                } else {
                    [235, 235, 235]
                })
            }
            Material::Flat(c) => Some(c),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::{fixed_point, mip_chain, FaceTexture, FRACTION_BITS};

    #[test]
    fn a_face_s_mip_chain_halves_to_the_means_of_its_2x2_texels() {
        // A 20x16 checker of black and white texels: every level down is mid grey (the
        // rounded mean of two blacks and two whites), and the chain stops once the short
        // side is under 8 texels.
        let (width, height) = (20, 16);
        let bgr = (0..width * height)
            .flat_map(|i| {
                let v = if (i % width + i / width) % 2 == 0 {
                    0
                } else {
                    255
                };
                [v; 3]
            })
            .collect();
        let chain = mip_chain(FaceTexture { width, height, bgr });
        let sizes: Vec<_> = chain.iter().map(|t| (t.width, t.height)).collect();
        assert_eq!(sizes, [(20, 16), (10, 8), (5, 4)]);
        assert!(chain[1].bgr.iter().all(|&v| v == 128), "{:?}", chain[1].bgr);
        assert!(chain[2].bgr.iter().all(|&v| v == 128));
    }

    #[test]
    fn the_ground_loops_fixed_point_steps_land_on_the_float_texels() {
        // A row of 1280 steps, as the ground loop takes them, against the float sums
        // floored: the same texel everywhere except within 1e-6 of a texel's edge.
        let mask = 255i64;
        for (start, step) in [
            (3.25, 0.731),
            (250.5, 1.9),
            (0.0, 0.0137),
            (17.0, 255.99),
            (-40.3, -0.61),
            (1e6 + 0.3, -3.7),
        ] {
            let (mut fx, dfx) = (fixed_point(start, 256.0), fixed_point(step, 256.0));
            let mut x = start;
            for _ in 0..1280 {
                let texel = (fx >> FRACTION_BITS) & mask;
                let edge = (x - x.round()).abs() < 1e-6;
                if !edge {
                    assert_eq!(texel, (x.floor() as i64) & mask, "{start} + n x {step}");
                }
                fx = fx.wrapping_add(dfx);
                x += step;
            }
        }
    }
}
