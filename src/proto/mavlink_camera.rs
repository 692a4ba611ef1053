//! The MAVLink camera protocol's (v2) own values, both ends alike: the camera's
//! component id, MAV_CMD_IMAGE_START_CAPTURE's parameters read and clamped, a still's
//! `mftp://` file URL written and read back, the optics CAMERA_INFORMATION gives
//! (sensor size and focal length against the field of view), and a camera attitude as
//! the quaternion CAMERA_IMAGE_CAPTURED carries.

/// MAV_COMP_ID_CAMERA: the first camera's component id.
pub const CAMERA_COMPONENT: u8 = 100;

/// The longest file URL CAMERA_IMAGE_CAPTURED holds, bytes.
pub const FILE_URL_MAX: usize = 205;

/// What MAV_CMD_IMAGE_START_CAPTURE asks for.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CaptureRequest {
    /// Seconds between images (param 2), clamped to [0, 3600].
    pub interval_s: f32,
    /// Images to take (param 3); 0 means until stopped.
    pub count: u32,
    /// The capture's sequence number (param 4; 0 when not given): a command sent again
    /// with the same one must not take a second image.
    pub sequence: u32,
}

impl CaptureRequest {
    /// The request in a command's seven parameters; a value that is not finite is 0.
    pub fn of(p: &[f32; 7]) -> CaptureRequest {
        let whole = |v: f32, max: f32| {
            if v.is_finite() {
                v.clamp(0.0, max).round() as u32
            } else {
                0
            }
        };
        CaptureRequest {
            interval_s: if p[1].is_finite() {
                p[1].clamp(0.0, 3600.0)
            } else {
                0.0
            },
            count: whole(p[2], 1e6),
            sequence: whole(p[3], 1e9),
        }
    }

    /// One image now.
    pub fn single(&self) -> bool {
        self.count == 1
    }
}

/// A file on a component's MAVLink FTP server, as a URL names it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FileUrl {
    /// The component that serves it (`None`: the one the URL came from).
    pub component: Option<u8>,
    /// Its path there, from `/`.
    pub path: String,
}

impl FileUrl {
    /// `mftp://[;comp=N]/path`, the form camera definition URIs take on MAVLink FTP.
    pub fn write(&self) -> String {
        match self.component {
            Some(c) => format!("mftp://[;comp={c}]{}", self.path),
            None => format!("mftp://{}", self.path),
        }
    }

    /// Reads an `mftp://` URL: `None` for another scheme, a path not from `/`, a bad
    /// component, control characters, or more than `FILE_URL_MAX` bytes.
    pub fn parse(url: &str) -> Option<FileUrl> {
        if url.len() > FILE_URL_MAX || url.chars().any(char::is_control) {
            return None;
        }
        let rest = url.strip_prefix("mftp://")?;
        let (component, path) = match rest.strip_prefix("[;comp=") {
            Some(r) => {
                let (n, path) = r.split_once(']')?;
                (Some(n.parse::<u8>().ok().filter(|c| *c > 0)?), path)
            }
            None => (None, rest),
        };
        (path.starts_with('/') && path.len() > 1).then(|| FileUrl {
            component,
            path: path.to_string(),
        })
    }
}

/// The optics CAMERA_INFORMATION gives: a sensor of `SENSOR_WIDTH_MM` behind a lens
/// whose focal length makes the horizontal field of view, pixels square.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Optics {
    /// Focal length, mm.
    pub focal_mm: f32,
    /// Sensor width, mm.
    pub sensor_w_mm: f32,
    /// Sensor height, mm.
    pub sensor_h_mm: f32,
}

/// A 1/2.3-inch sensor's width, mm (the usual small-drone camera's).
pub const SENSOR_WIDTH_MM: f64 = 6.17;

impl Optics {
    /// The optics of an image `width` x `height` px seeing `hfov_deg` across.
    pub fn of(width: u32, height: u32, hfov_deg: f64) -> Optics {
        let w = width.max(1) as f64;
        let half = (hfov_deg.clamp(1.0, 179.0) / 2.0).to_radians();
        Optics {
            focal_mm: (SENSOR_WIDTH_MM / 2.0 / half.tan()) as f32,
            sensor_w_mm: SENSOR_WIDTH_MM as f32,
            sensor_h_mm: (SENSOR_WIDTH_MM * height as f64 / w) as f32,
        }
    }

    /// The horizontal field of view these optics see, degrees (`None` when a value is
    /// not positive and finite, as from a camera that does not know).
    pub fn hfov_deg(&self) -> Option<f64> {
        let (f, w) = (self.focal_mm as f64, self.sensor_w_mm as f64);
        (f.is_finite() && w.is_finite() && f > 0.0 && w > 0.0)
            .then(|| 2.0 * (w / 2.0 / f).atan().to_degrees())
    }
}

/// The quaternion (w, x, y, z; NED, zero rotation 1, 0, 0, 0) of roll, pitch (nose up
/// positive) and yaw (clockwise from north), degrees: MAVLink's order, yaw then pitch
/// then roll.
pub fn quaternion(roll_deg: f64, pitch_deg: f64, yaw_deg: f64) -> [f32; 4] {
    let (sr, cr) = (roll_deg.to_radians() / 2.0).sin_cos();
    let (sp, cp) = (pitch_deg.to_radians() / 2.0).sin_cos();
    let (sy, cy) = (yaw_deg.to_radians() / 2.0).sin_cos();
    [
        (cr * cp * cy + sr * sp * sy) as f32,
        (sr * cp * cy - cr * sp * sy) as f32,
        (cr * sp * cy + sr * cp * sy) as f32,
        (cr * cp * sy - sr * sp * cy) as f32,
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_capture_request_is_read_and_clamped() {
        let r = CaptureRequest::of(&[0.0, 0.0, 1.0, 7.0, 0.0, 0.0, 0.0]);
        assert_eq!((r.count, r.sequence, r.single()), (1, 7, true));
        let r = CaptureRequest::of(&[0.0, f32::NAN, -3.0, f32::INFINITY, 0.0, 0.0, 0.0]);
        assert_eq!((r.interval_s, r.count, r.sequence), (0.0, 0, 0));
        let r = CaptureRequest::of(&[0.0, 1e9, 1e12, 2.4, 0.0, 0.0, 0.0]);
        assert_eq!((r.interval_s, r.count, r.sequence), (3600.0, 1_000_000, 2));
    }

    #[test]
    fn a_file_url_round_trips_and_strangers_are_refused() {
        let u = FileUrl {
            component: Some(100),
            path: "/DCIM/IMG_0000.jpg".into(),
        };
        assert_eq!(u.write(), "mftp://[;comp=100]/DCIM/IMG_0000.jpg");
        assert_eq!(FileUrl::parse(&u.write()), Some(u));
        assert_eq!(
            FileUrl::parse("mftp:///a.jpg").map(|u| (u.component, u.path)),
            Some((None, "/a.jpg".to_string()))
        );
        for bad in [
            "http://x/a.jpg",
            "mftp://[;comp=0]/a",
            "mftp://[;comp=300]/a",
            "mftp://[;comp=100/a",
            "mftp://a.jpg",
            "mftp:///",
            "mftp:///a\n.jpg",
        ] {
            assert_eq!(FileUrl::parse(bad), None, "{bad}");
        }
        assert_eq!(
            FileUrl::parse(&format!("mftp:///{}", "a".repeat(200))),
            None
        );
    }

    #[test]
    fn the_optics_see_the_field_of_view_they_were_made_for() {
        let o = Optics::of(4000, 2250, 80.0);
        assert!((o.hfov_deg().unwrap() - 80.0).abs() < 1e-3);
        assert!((o.sensor_h_mm / o.sensor_w_mm - 2250.0 / 4000.0).abs() < 1e-6);
        assert!((o.focal_mm - 3.677).abs() < 0.01, "{}", o.focal_mm);
        let unknown = Optics { focal_mm: 0.0, ..o };
        assert_eq!(unknown.hfov_deg(), None);
    }

    #[test]
    fn the_quaternion_turns_as_its_angles_say() {
        let q = quaternion(0.0, 0.0, 0.0);
        assert_eq!(q, [1.0, 0.0, 0.0, 0.0]);
        // Yaw 90: a turn about down (z) by 90 degrees.
        let q = quaternion(0.0, 0.0, 90.0);
        let h = std::f32::consts::FRAC_1_SQRT_2;
        assert!((q[0] - h).abs() < 1e-6 && (q[3] - h).abs() < 1e-6);
        // Pitch -8 (looking down): about y by -8 degrees; always a unit quaternion.
        let q = quaternion(3.0, -8.0, 200.0);
        let n: f32 = q.iter().map(|v| v * v).sum();
        assert!((n - 1.0).abs() < 1e-5);
        let q = quaternion(0.0, -8.0, 0.0);
        assert!((q[2] - (-4f32).to_radians().sin()).abs() < 1e-6);
    }
}
