//! The frame math every room shares: headings, the body axes of a heading, and velocities
//! between the world (east, north) and the body (forward, right).

use nalgebra::Vector2;

/// Standard gravity, m/s².
pub const G: f64 = 9.81;

/// A heading in [0, 360) degrees (`rem_euclid` alone gives 360.0 for a tiny negative).
pub fn heading_deg(deg: f64) -> f64 {
    let w = deg.rem_euclid(360.0);
    if w >= 360.0 {
        0.0
    } else {
        w
    }
}

/// Forward and right unit vectors (east, north) of a heading in degrees.
pub fn body_axes(yaw_deg: f64) -> (Vector2<f64>, Vector2<f64>) {
    let (s, c) = yaw_deg.to_radians().sin_cos();
    (Vector2::new(s, c), Vector2::new(c, -s))
}

/// The (forward, right) parts of a world (east, north) velocity at `yaw_deg`.
pub fn body_velocity(world: Vector2<f64>, yaw_deg: f64) -> Vector2<f64> {
    let (fwd, right) = body_axes(yaw_deg);
    Vector2::new(world.dot(&fwd), world.dot(&right))
}

/// The world (east, north) velocity of a (forward, right) one at `yaw_deg`.
pub fn world_velocity(body: Vector2<f64>, yaw_deg: f64) -> Vector2<f64> {
    let (fwd, right) = body_axes(yaw_deg);
    fwd * body.x + right * body.y
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn body_and_world_velocity_round_trip() {
        for yaw in [0.0, 33.0, 90.0, 200.0] {
            let b = body_velocity(Vector2::new(0.3, -1.2), yaw);
            let w = world_velocity(b, yaw);
            assert!((w - Vector2::new(0.3, -1.2)).norm() < 1e-9, "{yaw}: {w}");
        }
        // Facing east, moving east is forward.
        let b = body_velocity(Vector2::new(1.0, 0.0), 90.0);
        assert!((b - Vector2::new(1.0, 0.0)).norm() < 1e-9, "{b}");
        // Facing north, right is east.
        let (fwd, right) = body_axes(0.0);
        assert!((fwd - Vector2::new(0.0, 1.0)).norm() < 1e-12);
        assert!((right - Vector2::new(1.0, 0.0)).norm() < 1e-12);
    }

    #[test]
    fn headings_wrap_into_range() {
        assert_eq!(heading_deg(-1e-14), 0.0);
        assert_eq!(heading_deg(360.0), 0.0);
        assert!((heading_deg(-90.0) - 270.0).abs() < 1e-12);
        assert!((heading_deg(725.0) - 5.0).abs() < 1e-12);
    }
}
