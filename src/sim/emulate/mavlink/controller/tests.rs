//! The emulated autopilot against each firmware's rules.

use super::*;
use crate::proto::mavlink::FORCE_DISARM;

const LIMITS: Limits = Limits {
    speed_m_s: 5.0,
    climb_m_s: 1.0,
    yaw_rate_deg_s: 90.0,
};

fn tel(state: FlightState, altitude: f64, battery: f64) -> Telemetry {
    Telemetry {
        state,
        altitude,
        battery,
        position: Some([0.0, 0.0, altitude]),
        ..super::super::idle_telemetry()
    }
}

fn long(command: MavCmd, p: [f32; 7]) -> MavMessage {
    crate::proto::mavlink::command_long(command, p, (1, 1), 0)
}

fn result_of(out: &[Out], command: MavCmd) -> Option<MavResult> {
    out.iter().find_map(|o| match o {
        Out::Send(MavMessage::COMMAND_ACK(a)) if a.command == command => Some(a.result),
        _ => None,
    })
}

fn said(out: &[Out]) -> Vec<String> {
    out.iter()
        .filter_map(|o| match o {
            Out::Send(MavMessage::STATUSTEXT(t)) => Some(params::name_of(&t.text[..])),
            _ => None,
        })
        .collect()
}

fn drone(out: &[Out]) -> Vec<Command> {
    out.iter()
        .filter_map(|o| match o {
            Out::Drone(c) => Some(c.clone()),
            _ => None,
        })
        .collect()
}

fn setpoint(vx: f32) -> MavMessage {
    #[allow(deprecated)]
    let frame = MavFrame::MAV_FRAME_BODY_NED;
    MavMessage::SET_POSITION_TARGET_LOCAL_NED(SET_POSITION_TARGET_LOCAL_NED_DATA {
        vx,
        type_mask: crate::proto::mavlink::velocity_mask(),
        coordinate_frame: frame,
        ..Default::default()
    })
}

const ARM: [f32; 7] = [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
use super::super::params;

fn offboard() -> MavMessage {
    long(
        MavCmd::MAV_CMD_DO_SET_MODE,
        [1.0, 6.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    )
}

#[test]
fn px4_offboard_wants_a_setpoint_stream_first_and_falls_to_hold_when_it_stops() {
    let mut c = Controller::new(Autopilot::Px4, LIMITS, super::super::HOME);
    let ground = tel(FlightState::Landed, 0.0, 90.0);
    let air = tel(FlightState::Flying, 2.5, 90.0);
    assert_eq!(
        result_of(
            &c.handle(
                &long(MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, ARM),
                0.0,
                &ground
            ),
            MavCmd::MAV_CMD_COMPONENT_ARM_DISARM
        ),
        Some(MavResult::MAV_RESULT_ACCEPTED)
    );
    let out = c.handle(&offboard(), 1.0, &air);
    assert_eq!(
        result_of(&out, MavCmd::MAV_CMD_DO_SET_MODE),
        Some(MavResult::MAV_RESULT_DENIED)
    );
    assert!(said(&out)[0].contains("Offboard"), "{:?}", said(&out));
    assert_eq!(c.mode(), Mode::Hold);
    // A stream at 10 Hz, not flown outside OFFBOARD; after 0.5 s of it OFFBOARD is
    // still refused, after more than a second it is taken.
    for i in 0..=5 {
        let out = c.handle(&setpoint(2.5), 1.0 + 0.1 * i as f64, &air);
        assert!(drone(&out).is_empty());
    }
    let out = c.handle(&offboard(), 1.55, &air);
    assert_eq!(
        result_of(&out, MavCmd::MAV_CMD_DO_SET_MODE),
        Some(MavResult::MAV_RESULT_DENIED)
    );
    for i in 6..=12 {
        c.handle(&setpoint(2.5), 1.0 + 0.1 * i as f64, &air);
    }
    let out = c.handle(&offboard(), 2.25, &air);
    assert_eq!(
        result_of(&out, MavCmd::MAV_CMD_DO_SET_MODE),
        Some(MavResult::MAV_RESULT_ACCEPTED)
    );
    assert_eq!(c.mode(), Mode::External);
    let out = c.handle(&setpoint(2.5), 2.3, &air);
    match drone(&out).as_slice() {
        [Command::Stick(s)] => assert!((s.pitch - 0.5).abs() < 1e-6, "{s:?}"),
        other => panic!("{other:?}"),
    }
    // 0.4 s without a setpoint is within COM_OF_LOSS_T; 0.6 s is not.
    assert!(c.tick(2.7, &air).is_empty());
    assert_eq!(c.mode(), Mode::External);
    let out = c.tick(2.9, &air);
    assert_eq!(c.mode(), Mode::Hold);
    assert_eq!(drone(&out), vec![Command::Stick(Stick::HOVER)]);
    assert!(
        said(&out)[0].contains("offboard setpoints lost"),
        "{:?}",
        said(&out)
    );
    assert!(c.armed(), "it holds, armed");
}

#[test]
fn px4_takes_off_from_any_mode_to_mis_takeoff_alt_then_holds() {
    let mut c = Controller::new(Autopilot::Px4, LIMITS, super::super::HOME);
    let ground = tel(FlightState::Landed, 0.0, 90.0);
    let posctl = long(
        MavCmd::MAV_CMD_DO_SET_MODE,
        [1.0, 3.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    );
    c.handle(&posctl, 0.0, &ground);
    assert_eq!(c.mode(), Mode::Position);
    let up = long(
        MavCmd::MAV_CMD_NAV_TAKEOFF,
        [0.0, 0.0, 0.0, f32::NAN, f32::NAN, f32::NAN, f32::NAN],
    );
    let out = c.handle(&up, 0.1, &ground);
    assert_eq!(
        result_of(&out, MavCmd::MAV_CMD_NAV_TAKEOFF),
        Some(MavResult::MAV_RESULT_DENIED),
        "disarmed"
    );
    c.handle(
        &long(MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, ARM),
        0.2,
        &ground,
    );
    let out = c.handle(&up, 0.3, &ground);
    assert_eq!(
        result_of(&out, MavCmd::MAV_CMD_NAV_TAKEOFF),
        Some(MavResult::MAV_RESULT_ACCEPTED)
    );
    assert_eq!(drone(&out), vec![Command::TakeOff]);
    assert_eq!(c.mode(), Mode::Takeoff);
    match drone(&c.tick(2.0, &tel(FlightState::Flying, 1.0, 90.0))).as_slice() {
        [Command::Stick(s)] => assert!(s.throttle > 0.5, "climbing: {s:?}"),
        other => panic!("{other:?}"),
    }
    let out = c.tick(3.0, &tel(FlightState::Flying, 2.45, 90.0));
    assert_eq!(c.mode(), Mode::Hold, "MIS_TAKEOFF_ALT 2.5 reached");
    assert!(said(&out)[0].contains("Takeoff complete"));
    // Landing, touchdown, and COM_DISARM_LAND (2 s) later it disarms itself.
    let land = long(MavCmd::MAV_CMD_NAV_LAND, [0.0; 7]);
    let out = c.handle(&land, 4.0, &tel(FlightState::Flying, 2.5, 90.0));
    assert_eq!(drone(&out), vec![Command::Land]);
    c.tick(8.0, &ground);
    assert!(c.armed());
    c.tick(10.1, &ground);
    assert!(!c.armed());
}

#[test]
fn ardupilot_takes_off_only_in_guided_and_armed_and_guided_setpoints_time_out() {
    let mut c = Controller::new(Autopilot::ArduPilot, LIMITS, super::super::HOME);
    assert_eq!(c.mode(), Mode::Manual, "boots in STABILIZE");
    let ground = tel(FlightState::Landed, 0.0, 90.0);
    let up = long(
        MavCmd::MAV_CMD_NAV_TAKEOFF,
        [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 3.0],
    );
    let out = c.handle(&up, 0.0, &ground);
    assert_eq!(
        result_of(&out, MavCmd::MAV_CMD_NAV_TAKEOFF),
        Some(MavResult::MAV_RESULT_FAILED)
    );
    c.handle(
        &long(MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, ARM),
        0.1,
        &ground,
    );
    assert!(c.armed());
    let out = c.handle(&up, 0.2, &ground);
    assert_eq!(
        result_of(&out, MavCmd::MAV_CMD_NAV_TAKEOFF),
        Some(MavResult::MAV_RESULT_FAILED),
        "not in GUIDED"
    );
    assert!(said(&out)[0].contains("GUIDED"));
    let guided = long(
        MavCmd::MAV_CMD_DO_SET_MODE,
        [1.0, 4.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    );
    c.handle(&guided, 0.3, &ground);
    let out = c.handle(&up, 0.4, &ground);
    assert_eq!(
        result_of(&out, MavCmd::MAV_CMD_NAV_TAKEOFF),
        Some(MavResult::MAV_RESULT_ACCEPTED)
    );
    assert_eq!(drone(&out), vec![Command::TakeOff]);
    c.tick(3.0, &tel(FlightState::Flying, 2.95, 90.0));
    assert_eq!(c.mode(), Mode::External, "ArduCopter stays in GUIDED");
    let air = tel(FlightState::Flying, 3.0, 90.0);
    assert_eq!(drone(&c.handle(&setpoint(1.0), 4.0, &air)).len(), 1);
    assert!(drone(&c.tick(6.9, &air)).is_empty(), "within GUID_TIMEOUT");
    assert_eq!(
        drone(&c.tick(7.1, &air)),
        vec![Command::Stick(Stick::HOVER)]
    );
    assert_eq!(c.mode(), Mode::External);
    // LAND disarms at touchdown.
    let land = long(
        MavCmd::MAV_CMD_DO_SET_MODE,
        [1.0, 9.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    );
    assert_eq!(drone(&c.handle(&land, 8.0, &air)), vec![Command::Land]);
    c.tick(12.0, &ground);
    assert!(!c.armed());
}

#[test]
fn arming_is_refused_on_a_low_battery_and_lapses_without_a_take_off() {
    let mut c = Controller::new(Autopilot::Px4, LIMITS, super::super::HOME);
    let arm = long(MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, ARM);
    let out = c.handle(&arm, 0.0, &tel(FlightState::Landed, 0.0, 10.0));
    assert_eq!(
        result_of(&out, MavCmd::MAV_CMD_COMPONENT_ARM_DISARM),
        Some(MavResult::MAV_RESULT_DENIED)
    );
    assert!(said(&out)[0].contains("low battery"));
    assert!(!c.armed());
    let ground = tel(FlightState::Landed, 0.0, 90.0);
    c.handle(&arm, 1.0, &ground);
    assert!(c.armed());
    c.tick(10.9, &ground);
    assert!(c.armed());
    c.tick(11.1, &ground);
    assert!(!c.armed(), "COM_DISARM_PRFLT: 10 s without a take-off");
}

#[test]
fn disarming_in_the_air_needs_force_and_force_cuts_the_motors() {
    let mut c = Controller::new(Autopilot::ArduPilot, LIMITS, super::super::HOME);
    c.handle(
        &long(MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, ARM),
        0.0,
        &tel(FlightState::Landed, 0.0, 90.0),
    );
    let air = tel(FlightState::Flying, 2.0, 90.0);
    let disarm = long(MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, [0.0; 7]);
    let out = c.handle(&disarm, 1.0, &air);
    assert_eq!(
        result_of(&out, MavCmd::MAV_CMD_COMPONENT_ARM_DISARM),
        Some(MavResult::MAV_RESULT_FAILED)
    );
    assert!(c.armed());
    let force = long(
        MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
        [0.0, FORCE_DISARM, 0.0, 0.0, 0.0, 0.0, 0.0],
    );
    let out = c.handle(&force, 1.1, &air);
    assert_eq!(drone(&out), vec![Command::Emergency]);
    assert!(!c.armed());
}

#[test]
fn messages_are_requested_intervals_set_and_parameters_set_over_the_protocol() {
    let mut c = Controller::new(Autopilot::Px4, LIMITS, super::super::HOME);
    let ground = tel(FlightState::Landed, 0.0, 90.0);
    let home = long(
        MavCmd::MAV_CMD_REQUEST_MESSAGE,
        [242.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    );
    let out = c.handle(&home, 0.0, &ground);
    assert_eq!(
        result_of(&out, MavCmd::MAV_CMD_REQUEST_MESSAGE),
        Some(MavResult::MAV_RESULT_ACCEPTED)
    );
    assert!(out
        .iter()
        .any(|o| matches!(o, Out::Send(MavMessage::HOME_POSITION(h)) if h.altitude == 488_000)));
    let odd = long(
        MavCmd::MAV_CMD_REQUEST_MESSAGE,
        [9999.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    );
    assert_eq!(
        result_of(
            &c.handle(&odd, 0.0, &ground),
            MavCmd::MAV_CMD_REQUEST_MESSAGE
        ),
        Some(MavResult::MAV_RESULT_UNSUPPORTED)
    );
    // Attitude at 50 Hz asked for: capped at the 30 Hz the simulator steps.
    let fast = long(
        MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL,
        [30.0, 20_000.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    );
    assert_eq!(
        result_of(
            &c.handle(&fast, 0.0, &ground),
            MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL
        ),
        Some(MavResult::MAV_RESULT_ACCEPTED)
    );
    let attitudes = (0..100)
        .flat_map(|i| c.stream(i as f64 * 0.01, &ground))
        .filter(|m| matches!(m, MavMessage::ATTITUDE(_)))
        .count();
    assert!((29..=31).contains(&attitudes), "{attitudes} in 1 s");
    let set = MavMessage::PARAM_SET(PARAM_SET_DATA {
        param_value: 4.0,
        target_system: 1,
        target_component: 1,
        param_id: "MIS_TAKEOFF_ALT".into(),
        param_type: MavParamType::MAV_PARAM_TYPE_REAL32,
    });
    let out = c.handle(&set, 0.0, &ground);
    assert!(matches!(&out[..], [Out::Send(MavMessage::PARAM_VALUE(v))] if v.param_value == 4.0));
    assert_eq!(c.param("MIS_TAKEOFF_ALT"), Some(4.0));
    let unknown = MavMessage::PARAM_SET(PARAM_SET_DATA {
        param_id: "NOT_A_PARAM".into(),
        ..Default::default()
    });
    assert!(c.handle(&unknown, 0.0, &ground).is_empty());
}

#[test]
fn the_pilot_switching_to_hold_ends_the_setpoints() {
    let mut c = Controller::new(Autopilot::ArduPilot, LIMITS, super::super::HOME);
    let ground = tel(FlightState::Landed, 0.0, 90.0);
    c.handle(
        &long(
            MavCmd::MAV_CMD_DO_SET_MODE,
            [1.0, 4.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        ),
        0.0,
        &ground,
    );
    c.handle(
        &long(MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, ARM),
        0.0,
        &ground,
    );
    let air = tel(FlightState::Flying, 2.0, 90.0);
    assert!(c.pilot_hold().is_empty(), "on the ground: nothing");
    assert_eq!(c.mode(), Mode::External);
    c.tick(1.0, &air);
    let out = c.pilot_hold();
    assert_eq!(c.mode(), Mode::Hold);
    assert!(said(&out)[0].contains("LOITER"));
    assert!(
        drone(&c.handle(&setpoint(1.0), 1.1, &air)).is_empty(),
        "setpoints no longer flown"
    );
}
