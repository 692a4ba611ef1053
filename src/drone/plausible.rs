//! What a small multirotor can physically report: a telemetry sample outside these
//! ranges is not believed (the flight core drops it and counts it), whichever link it
//! came by. The links check their own wire formats first, in their own units; this is
//! the last check before the core acts on a sample.

use super::Telemetry;

/// Largest horizontal speed believed, m/s (racing quads aside, camera drones stay under 25).
pub const MAX_SPEED_M_S: f64 = 40.0;
/// Largest climb or descent rate believed, m/s (a free fall from 100 m reaches 44).
pub(crate) const MAX_CLIMB_M_S: f64 = 50.0;
/// Altitude above the take-off point believed, m.
pub(crate) const ALTITUDE_M: (f64, f64) = (-100.0, 1000.0);
/// Roll and pitch believed, degrees (a flip goes all the way round).
pub(crate) const MAX_TILT_DEG: f64 = 180.0;
/// Distance from the local origin believed, m.
pub(crate) const MAX_POSITION_M: f64 = 10_000.0;

/// Why a sample is not believed: the quantity, the value and the range, in words.
pub fn implausible(t: &Telemetry) -> Option<String> {
    let check = |what: &str, v: f64, lo: f64, hi: f64| {
        (!(v.is_finite() && (lo..=hi).contains(&v)))
            .then(|| format!("{what} {v} is outside {lo}..{hi}"))
    };
    let horizontal = t.velocity[0].hypot(t.velocity[1]);
    let mut checks = vec![
        check("altitude (m)", t.altitude, ALTITUDE_M.0, ALTITUDE_M.1),
        check("roll (deg)", t.roll_deg, -MAX_TILT_DEG, MAX_TILT_DEG),
        check("pitch (deg)", t.pitch_deg, -MAX_TILT_DEG, MAX_TILT_DEG),
        check("heading (deg)", t.yaw_deg, 0.0, 360.0),
        check("speed (m/s)", horizontal, 0.0, MAX_SPEED_M_S),
        check("climb (m/s)", t.velocity[2], -MAX_CLIMB_M_S, MAX_CLIMB_M_S),
        check("battery (%)", t.battery, 0.0, 100.0),
    ];
    if let Some(p) = t.position {
        for (axis, v) in ["east", "north", "up"].into_iter().zip(p) {
            checks.push(check(
                &format!("position {axis} (m)"),
                v,
                -MAX_POSITION_M,
                MAX_POSITION_M,
            ));
        }
    }
    checks.into_iter().flatten().next()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::drone::{FlightState, LinkHealth};

    fn sample() -> Telemetry {
        Telemetry {
            t: 0.0,
            state: FlightState::Flying,
            altitude: 1.5,
            roll_deg: 2.0,
            pitch_deg: -3.0,
            yaw_deg: 350.0,
            velocity: [1.0, -2.0, 0.3],
            battery: 80.0,
            position: Some([3.0, 4.0, 1.5]),
            gps: None,
            vehicle: None,
            health: LinkHealth::default(),
        }
    }

    #[test]
    fn a_flying_sample_is_believed_and_each_absurd_value_is_named() {
        assert_eq!(implausible(&sample()), None);
        type Spoil = fn(&mut Telemetry);
        let cases: [(Spoil, &str); 6] = [
            (|t| t.velocity[0] = 1e306, "speed"),
            (|t| t.velocity[2] = -1000.0, "climb"),
            (|t| t.altitude = f64::NAN, "altitude"),
            (|t| t.battery = 250.0, "battery"),
            (|t| t.roll_deg = 400.0, "roll"),
            (|t| t.position = Some([0.0, 9.4e304, 0.0]), "position north"),
        ];
        for (spoil, what) in cases {
            let mut t = sample();
            spoil(&mut t);
            let why = implausible(&t).unwrap_or_default();
            assert!(why.starts_with(what), "{what}: {why:?}");
        }
    }
}
