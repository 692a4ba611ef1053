//! The pinhole camera at the drone's pose: turned by yaw and tilted down by a fixed
//! angle. A stabilised camera (`Mount::Gimbal`) stays level whatever the body does; one
//! fixed to the airframe (`Mount::Body`) pitches and rolls with it.

use crate::drone::{body_axes, CameraSpec, Mount, Pose};
use nalgebra::{Vector2, Vector3};

/// A point or direction in the world (east, north, up), m.
pub type V3 = Vector3<f64>;

/// A point or direction on the ground (east, north), m.
pub type V2 = Vector2<f64>;

/// A ground vector at height `z`.
pub(crate) fn lift(v: V2, z: f64) -> V3 {
    V3::new(v.x, v.y, z)
}

/// Nothing nearer than this (m) in front of the lens is drawn.
pub(crate) const NEAR: f64 = 0.05;

/// A camera in the world.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera {
    /// Image width, pixels.
    pub width: u32,
    /// Image height, pixels.
    pub height: u32,
    /// Focal length, pixels.
    pub focal: f64,
    /// Principal point, pixels.
    pub cx: f64,
    /// Principal point, pixels.
    pub cy: f64,
    /// The lens position.
    pub pos: V3,
    /// Unit vector to the image's right.
    pub right: V3,
    /// Unit vector to the image's top.
    pub up: V3,
    /// Unit vector out of the lens.
    pub forward: V3,
}

impl Camera {
    /// The camera of `spec` at `pose`, on a level body.
    pub fn new(spec: &CameraSpec, pose: Pose) -> Camera {
        Camera::mounted(spec, pose, 0.0, 0.0)
    }

    /// The camera of `spec` at `pose` on a body pitched `pitch_deg` (nose down positive)
    /// and rolled `roll_deg` (right side down positive): a body-mounted camera looks
    /// down by its tilt plus the pitch and its image turns with the roll; a gimbal's
    /// ignores both.
    pub fn mounted(spec: &CameraSpec, pose: Pose, pitch_deg: f64, roll_deg: f64) -> Camera {
        let (pitch, roll) = match spec.mount {
            Mount::Gimbal => (0.0, 0.0),
            Mount::Body => (pitch_deg, roll_deg),
        };
        let focal = (spec.width as f64 / 2.0) / (spec.hfov_deg.to_radians() / 2.0).tan();
        let (level, right) = body_axes(pose.yaw_deg);
        let (sin_tilt, cos_tilt) = (spec.tilt_deg + pitch).to_radians().sin_cos();
        let forward = lift(level * cos_tilt, -sin_tilt);
        let up = lift(level * sin_tilt, cos_tilt);
        let right = lift(right, 0.0);
        // Roll about the lens axis: the image's right side goes down.
        let (sin_roll, cos_roll) = roll.to_radians().sin_cos();
        let (right, up) = (
            right * cos_roll - up * sin_roll,
            up * cos_roll + right * sin_roll,
        );
        Camera {
            width: spec.width,
            height: spec.height,
            focal,
            cx: spec.width as f64 / 2.0,
            cy: spec.height as f64 / 2.0,
            pos: pose.position(),
            right,
            up,
            forward,
        }
    }

    /// The same camera at another resolution: the same lens position, axes and
    /// horizontal field of view (a still camera beside the video's).
    pub fn resized(&self, width: u32, height: u32) -> Camera {
        let (w, h) = (width.max(1), height.max(1));
        Camera {
            width: w,
            height: h,
            focal: self.focal * w as f64 / self.width.max(1) as f64,
            cx: w as f64 / 2.0,
            cy: h as f64 / 2.0,
            ..*self
        }
    }

    /// A world point in camera coordinates: (right, up, forward), metres.
    pub fn to_camera(&self, p: V3) -> V3 {
        let d = p - self.pos;
        V3::new(d.dot(&self.right), d.dot(&self.up), d.dot(&self.forward))
    }

    /// Camera coordinates to pixels (the point must be in front: z > 0).
    pub fn pixel(&self, c: V3) -> (f64, f64) {
        (
            self.cx + self.focal * c[0] / c[2],
            self.cy - self.focal * c[1] / c[2],
        )
    }

    /// Where a world point lands in the image, and its depth; `None` behind the lens.
    pub fn project(&self, p: V3) -> Option<(f64, f64, f64)> {
        let c = self.to_camera(p);
        (c[2] > NEAR).then(|| {
            let (u, v) = self.pixel(c);
            (u, v, c[2])
        })
    }

    /// The world direction (not normalised) through pixel (u, v).
    pub fn ray(&self, u: f64, v: f64) -> V3 {
        let xn = (u - self.cx) / self.focal;
        let yn = -(v - self.cy) / self.focal;
        self.forward + self.right * xn + self.up * yn
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cam(yaw: f64, tilt: f64) -> Camera {
        let spec = CameraSpec {
            tilt_deg: tilt,
            ..CameraSpec::default()
        };
        Camera::new(
            &spec,
            Pose {
                x: 0.0,
                y: 0.0,
                z: 1.5,
                yaw_deg: yaw,
            },
        )
    }

    #[test]
    fn a_point_straight_ahead_is_centred() {
        let c = cam(0.0, 0.0);
        let (u, v, d) = c.project(V3::new(0.0, 4.0, 1.5)).unwrap();
        assert!((u - 640.0).abs() < 1e-9 && (v - 360.0).abs() < 1e-9 && (d - 4.0).abs() < 1e-9);
        // Turned 90 degrees clockwise, the camera looks east.
        let c = cam(90.0, 0.0);
        let (u, v, _) = c.project(V3::new(4.0, 0.0, 1.5)).unwrap();
        assert!((u - 640.0).abs() < 1e-9 && (v - 360.0).abs() < 1e-9);
        assert!(
            c.project(V3::new(-4.0, 0.0, 1.5)).is_none(),
            "behind the lens"
        );
    }

    #[test]
    fn a_known_point_lands_on_the_expected_pixel() {
        // 1 m right and 0.5 m up at 4 m: u = 640 + f/4, v = 360 - f/8, f = 640 / tan 40.
        let c = cam(0.0, 0.0);
        let f = 640.0 / 40f64.to_radians().tan();
        let (u, v, _) = c.project(V3::new(1.0, 4.0, 2.0)).unwrap();
        assert!((u - (640.0 + f / 4.0)).abs() < 1.0 && (v - (360.0 - f / 8.0)).abs() < 1.0);
        // Tilted down 10 degrees, the horizon rises to f tan 10 above the centre.
        let c = cam(0.0, 10.0);
        let (_, v, _) = c.project(V3::new(0.0, 1e6, 1.5)).unwrap();
        assert!(
            (v - (360.0 - f * 10f64.to_radians().tan())).abs() < 1.0,
            "{v}"
        );
    }

    #[test]
    fn a_resized_camera_sees_the_same_point_at_the_same_fraction_of_the_image() {
        let c = cam(20.0, 8.0);
        let big = c.resized(4000, 2250);
        let p = V3::new(1.3, 6.0, 1.1);
        let (u, v, d) = c.project(p).unwrap();
        let (bu, bv, bd) = big.project(p).unwrap();
        assert!((u / 1280.0 - bu / 4000.0).abs() < 1e-9, "{u} {bu}");
        assert!((v / 720.0 - bv / 2250.0).abs() < 1e-9, "{v} {bv}");
        assert!((d - bd).abs() < 1e-12);
    }

    #[test]
    fn the_ray_through_a_pixel_hits_the_point_that_projects_there() {
        let c = cam(33.0, 8.0);
        let p = V3::new(2.0, 5.0, 0.7);
        let (u, v, _) = c.project(p).unwrap();
        let r = c.ray(u, v);
        let d = p - c.pos;
        let k = d[0] / r[0];
        assert!((d[1] - k * r[1]).abs() < 1e-9 && (d[2] - k * r[2]).abs() < 1e-9);
    }

    #[test]
    fn a_body_mounted_camera_pitches_and_rolls_with_the_body_and_a_gimbal_does_not() {
        let pose = Pose::new(0.0, 0.0, 1.5, 0.0);
        let horizon = |c: &Camera, x: f64| c.project(V3::new(x, 1e6, 1.5)).unwrap();
        let f = 640.0 / 40f64.to_radians().tan();
        for mount in Mount::ALL {
            let spec = CameraSpec {
                tilt_deg: 0.0,
                mount,
                ..CameraSpec::default()
            };
            // Nose down 10 degrees: the horizon rises by f tan 10 on a body mount.
            let (_, v, _) = horizon(&Camera::mounted(&spec, pose, 10.0, 0.0), 0.0);
            let want = match mount {
                Mount::Body => 360.0 - f * 10f64.to_radians().tan(),
                Mount::Gimbal => 360.0,
            };
            assert!((v - want).abs() < 1.0, "{mount:?}: {v} vs {want}");
            // Right side down 10 degrees: the horizon slopes, higher on the right.
            let c = Camera::mounted(&spec, pose, 0.0, 10.0);
            let (ul, vl, _) = horizon(&c, -2e5);
            let (ur, vr, _) = horizon(&c, 2e5);
            let slope = (vl - vr) / (ur - ul);
            let want = match mount {
                Mount::Body => 10f64.to_radians().tan(),
                Mount::Gimbal => 0.0,
            };
            assert!((slope - want).abs() < 1e-3, "{mount:?}: slope {slope}");
        }
    }
}
