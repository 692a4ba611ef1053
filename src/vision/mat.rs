//! Between our `Image` and OpenCV's `Mat`.

use super::VisionError;
use crate::compose::Rect;
use crate::drone::Image;
use opencv::core::{Mat, Rect as CvRect};
use opencv::prelude::*;

/// The part of `r` inside `frame`, in whole pixels and at least 1x1; `None` when none
/// of it is inside.
pub(crate) fn roi_in(frame: &Mat, r: Rect) -> Option<CvRect> {
    let c = r.clip(frame.cols() as f64, frame.rows() as f64)?;
    Some(CvRect::new(
        c.x as i32,
        c.y as i32,
        (c.w as i32).max(1),
        (c.h as i32).max(1),
    ))
}

/// An OpenCV matrix over a copy of the pixels.
pub fn to_mat(image: &Image) -> Result<Mat, VisionError> {
    let flat = Mat::from_slice(&image.bgr)?;
    let shaped = flat.reshape(3, image.height as i32)?;
    Ok(shaped.try_clone()?)
}

/// The pixels of an 8-bit, 3-channel BGR Mat (a decoded photo or recorded frame).
pub fn from_mat(mat: &Mat) -> Result<Image, VisionError> {
    if mat.typ() != opencv::core::CV_8UC3 || mat.cols() <= 0 || mat.rows() <= 0 {
        return Err(VisionError::Image {
            path: "frame".into(),
            why: format!(
                "expected an 8-bit colour image, got type {} of {}x{}",
                mat.typ(),
                mat.cols(),
                mat.rows()
            ),
        });
    }
    let owned;
    let m = if mat.is_continuous() {
        mat
    } else {
        owned = mat.try_clone()?;
        &owned
    };
    Ok(Image {
        width: m.cols() as u32,
        height: m.rows() as u32,
        bgr: m.data_bytes()?.to_vec(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_image_survives_the_round_trip() {
        let mut image = Image::new(4, 3);
        for (i, b) in image.bgr.iter_mut().enumerate() {
            *b = i as u8;
        }
        let mat = to_mat(&image).unwrap();
        assert_eq!((mat.cols(), mat.rows(), mat.channels()), (4, 3, 3));
        assert_eq!(from_mat(&mat).unwrap(), image);
    }

    #[test]
    fn a_grey_mat_is_refused_with_its_type() {
        let grey = Mat::new_rows_cols_with_default(2, 2, opencv::core::CV_8UC1, 0.into()).unwrap();
        let e = from_mat(&grey).unwrap_err().to_string();
        assert!(e.contains("8-bit colour"), "{e}");
    }
}
