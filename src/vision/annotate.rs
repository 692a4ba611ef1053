//! Drawing what the scorer saw over a copy of the frame (`score --annotate`).

use super::VisionError;
use crate::compose::{Score, Segment, Subject};
use opencv::core::{Mat, Point, Rect as CvRect, Scalar};
use opencv::imgproc;
use opencv::prelude::*;

fn bgr(b: f64, g: f64, r: f64) -> Scalar {
    Scalar::new(b, g, r, 0.0)
}

fn pt(x: f64, y: f64) -> Point {
    Point::new(x.round() as i32, y.round() as i32)
}

fn rect(r: &crate::compose::Rect) -> CvRect {
    CvRect::new(
        r.x.round() as i32,
        r.y.round() as i32,
        r.w.round() as i32,
        r.h.round() as i32,
    )
}

fn term(name: &str, v: Option<f64>) -> String {
    match v {
        Some(v) => format!("{name} {v:.3}"),
        None => format!("{name} -"),
    }
}

/// A copy of `frame` with the thirds grid, face and body boxes, anchors, merged lines and
/// the subjects' mass centroid drawn on it, and the score breakdown in a band below the
/// picture, so that the legend never hides a subject.
pub fn annotate(
    frame: &Mat,
    subjects: &[Subject],
    lines: &[Segment],
    score: &Score,
    style: &str,
) -> Result<Mat, VisionError> {
    let mut out = frame.try_clone()?;
    let (w, h) = (frame.cols() as f64, frame.rows() as f64);
    let thick = ((w.max(h) / 640.0).round() as i32).max(1);
    let grid = bgr(255.0, 255.0, 255.0);
    for k in [1.0, 2.0] {
        imgproc::line(
            &mut out,
            pt(w * k / 3.0, 0.0),
            pt(w * k / 3.0, h),
            grid,
            1,
            imgproc::LINE_AA,
            0,
        )?;
        imgproc::line(
            &mut out,
            pt(0.0, h * k / 3.0),
            pt(w, h * k / 3.0),
            grid,
            1,
            imgproc::LINE_AA,
            0,
        )?;
    }
    for l in lines {
        imgproc::line(
            &mut out,
            pt(l.x1, l.y1),
            pt(l.x2, l.y2),
            bgr(255.0, 255.0, 0.0),
            thick,
            imgproc::LINE_AA,
            0,
        )?;
    }
    let (mut mx, mut my, mut mm) = (0.0, 0.0, 0.0);
    for s in subjects {
        imgproc::rectangle(
            &mut out,
            rect(&s.bbox),
            bgr(0.0, 200.0, 0.0),
            thick,
            imgproc::LINE_8,
            0,
        )?;
        if let Some(f) = &s.face {
            imgproc::rectangle(
                &mut out,
                rect(f),
                bgr(0.0, 220.0, 255.0),
                thick,
                imgproc::LINE_8,
                0,
            )?;
        }
        let a = s.anchor_or_center();
        imgproc::circle(
            &mut out,
            pt(a.x, a.y),
            3 * thick + 2,
            bgr(0.0, 0.0, 255.0),
            -1,
            imgproc::LINE_AA,
            0,
        )?;
        if let Some(c) = s.bbox.clip(w, h) {
            let m = c.area() * s.weight;
            mx += m * c.center().x;
            my += m * c.center().y;
            mm += m;
        }
    }
    if mm > 0.0 {
        let (cx, cy) = (mx / mm, my / mm);
        let arm = 8.0 * thick as f64;
        let magenta = bgr(255.0, 0.0, 255.0);
        imgproc::line(
            &mut out,
            pt(cx - arm, cy),
            pt(cx + arm, cy),
            magenta,
            thick,
            imgproc::LINE_AA,
            0,
        )?;
        imgproc::line(
            &mut out,
            pt(cx, cy - arm),
            pt(cx, cy + arm),
            magenta,
            thick,
            imgproc::LINE_AA,
            0,
        )?;
    }
    let text = [
        format!("E {:.3}  ({style})", score.e),
        term("E_RT", score.e_rt),
        format!(
            "  {}  {}",
            term("point", score.e_point),
            term("line", score.e_line)
        ),
        term("E_VB", score.e_vb),
        term("E_RS", score.e_rs),
    ];
    let font = 0.5 * thick as f64;
    let line_h = (20 * thick) as f64;
    let band_h = (line_h * text.len() as f64 + 10.0) as i32;
    let mut framed = Mat::default();
    opencv::core::copy_make_border(
        &out,
        &mut framed,
        0,
        band_h,
        0,
        0,
        opencv::core::BORDER_CONSTANT,
        bgr(0.0, 0.0, 0.0),
    )?;
    let mut out = framed;
    for (i, t) in text.iter().enumerate() {
        imgproc::put_text(
            &mut out,
            t,
            pt(6.0, h + line_h * (i as f64 + 1.0)),
            imgproc::FONT_HERSHEY_SIMPLEX,
            font,
            bgr(255.0, 255.0, 255.0),
            thick,
            imgproc::LINE_AA,
            false,
        )?;
    }
    Ok(out)
}
