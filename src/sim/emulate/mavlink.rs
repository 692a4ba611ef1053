//! The MAVLink vehicle emulator, as SITL behaves: it sends to UDP 14550 on its address
//! and answers whoever talks back. ArduPilot or PX4 mode numbers; arm, take off and land
//! through COMMAND_LONG, each answered with COMMAND_ACK; body-frame velocity setpoints
//! flown only in GUIDED/OFFBOARD and dropped to a hover after 3 s without one; video as
//! H.264 over RTP to UDP 5600.

use super::drone::Drone;
use super::EmulatorError;
use super::{run_loop, Command, CommandSink, EmulatorOptions};
use crate::config::profiles::Rates;
use crate::drone::{FlightState, Stick};
use crate::proto::mavlink::common::*;
use crate::proto::mavlink::{Autopilot, FORCE_DISARM, GCS_PORT, VIDEO_PORT};
use crate::proto::rtp::Packetizer;
use mavlink::{Connectable, MavConnection, MavHeader, UdpConfig, UdpMode};
use parking_lot::Mutex;
use std::net::{SocketAddr, UdpSocket};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{mpsc, Arc};
use std::time::Duration;

type Conn = Arc<mavlink::Connection<MavMessage>>;

struct State {
    autopilot: Autopilot,
    armed: bool,
    custom_mode: u32,
}

fn header() -> MavHeader {
    MavHeader {
        system_id: 1,
        component_id: 1,
        sequence: 0,
    }
}

fn ack(conn: &Conn, command: MavCmd, ok: bool) {
    let result = if ok {
        MavResult::MAV_RESULT_ACCEPTED
    } else {
        MavResult::MAV_RESULT_DENIED
    };
    let _ = conn.send(
        &header(),
        &MavMessage::COMMAND_ACK(COMMAND_ACK_DATA { command, result }),
    );
}

fn recv_thread(
    conn: Conn,
    tx: CommandSink,
    state: Arc<Mutex<State>>,
    flight: Arc<Mutex<FlightState>>,
    rates: Rates,
    stop: Arc<AtomicBool>,
) {
    while !stop.load(Ordering::SeqCst) {
        let Ok((_, msg)) = conn.recv() else {
            continue;
        };
        let mut st = state.lock();
        let fs = *flight.lock();
        let c = match msg {
            MavMessage::HEARTBEAT(_) => Command::KeepAlive,
            MavMessage::COMMAND_LONG(c) => match c.command {
                MavCmd::MAV_CMD_DO_SET_MODE => {
                    st.custom_mode = c.param2 as u32;
                    ack(&conn, c.command, true);
                    Command::KeepAlive
                }
                MavCmd::MAV_CMD_COMPONENT_ARM_DISARM => {
                    if c.param1 >= 0.5 {
                        let ok = fs == FlightState::Landed;
                        st.armed |= ok;
                        ack(&conn, c.command, ok);
                        Command::KeepAlive
                    } else if c.param2 == FORCE_DISARM {
                        st.armed = false;
                        ack(&conn, c.command, true);
                        Command::Emergency
                    } else {
                        let ok = fs == FlightState::Landed;
                        if ok {
                            st.armed = false;
                        }
                        ack(&conn, c.command, ok);
                        Command::KeepAlive
                    }
                }
                MavCmd::MAV_CMD_NAV_TAKEOFF => {
                    let ok = st.armed
                        && fs == FlightState::Landed
                        && st.custom_mode == st.autopilot.velocity_mode();
                    ack(&conn, c.command, ok);
                    if ok {
                        Command::TakeOff
                    } else {
                        Command::KeepAlive
                    }
                }
                MavCmd::MAV_CMD_NAV_LAND => {
                    let ok = fs != FlightState::Landed;
                    ack(&conn, c.command, ok);
                    if ok {
                        st.custom_mode = st.autopilot.land_mode();
                        Command::Land
                    } else {
                        Command::KeepAlive
                    }
                }
                other => {
                    let _ = conn.send(
                        &header(),
                        &MavMessage::COMMAND_ACK(COMMAND_ACK_DATA {
                            command: other,
                            result: MavResult::MAV_RESULT_UNSUPPORTED,
                        }),
                    );
                    Command::KeepAlive
                }
            },
            MavMessage::SET_POSITION_TARGET_LOCAL_NED(sp) => {
                if st.custom_mode != st.autopilot.velocity_mode()
                    || sp.type_mask.bits() != crate::proto::mavlink::VELOCITY_YAW_RATE
                {
                    continue;
                }
                let k = |v: f32, full: f64| (v as f64 / full).clamp(-1.0, 1.0);
                Command::Stick(Stick {
                    pitch: k(sp.vx, rates.speed_m_s),
                    roll: k(sp.vy, rates.speed_m_s),
                    throttle: k(-sp.vz, rates.climb_m_s),
                    yaw: k(sp.yaw_rate, rates.yaw_rate_deg_s.to_radians()),
                })
            }
            _ => continue,
        };
        if !tx.send(c) {
            return;
        }
    }
}

/// Serves until `stop`, speaking as `autopilot`; `ready` is told once bound.
pub fn serve(
    opts: &EmulatorOptions,
    autopilot: Autopilot,
    stop: Arc<AtomicBool>,
    ready: Option<mpsc::Sender<()>>,
) -> Result<(), EmulatorError> {
    let gcs = SocketAddr::new(opts.bind, GCS_PORT);
    let addr = SocketAddr::new(opts.bind, 0);
    let sock = UdpSocket::bind(addr).map_err(|source| EmulatorError::Bind {
        what: "MAVLink on",
        addr,
        source,
    })?;
    sock.connect(gcs)?;
    let conn: Conn = Arc::new(
        UdpConfig::from_socket(sock, UdpMode::Udpout)
            .map_err(|e| EmulatorError::Mavlink(e.to_string()))?
            .read_timeout(Duration::from_millis(100))
            .connect::<MavMessage>()
            .map_err(|e| EmulatorError::Mavlink(e.to_string()))?,
    );
    let video = UdpSocket::bind(SocketAddr::new(opts.bind, 0))?;
    let video_to = SocketAddr::new(opts.bind, VIDEO_PORT);
    let air = crate::config::settings::Airframe::default();
    let rates = Rates {
        speed_m_s: air.top_speed(),
        climb_m_s: air.max_climb,
        yaw_rate_deg_s: air.max_yaw_rate_deg,
    };
    let state = Arc::new(Mutex::new(State {
        autopilot,
        armed: false,
        custom_mode: 0,
    }));
    let flight = Arc::new(Mutex::new(FlightState::Landed));
    let (tx, rx) = mpsc::channel();
    let tx = CommandSink::new(tx, opts.command_log.clone());
    {
        let (c, s, f, st) = (conn.clone(), state.clone(), flight.clone(), stop.clone());
        std::thread::spawn(move || recv_thread(c, tx, s, f, rates, st));
    }
    let mut drone = Drone::new(
        opts.scene.clone(),
        None,
        opts.seed,
        3.0,
        opts.faults.clone(),
    )?;
    if let Some(r) = ready {
        let _ = r.send(());
    }
    let mut rtp = Packetizer::new(0x5eed_0001);
    let mut ticks = 0u64;
    let mut was = FlightState::Landed;
    run_loop(
        &mut drone,
        &rx,
        &stop,
        opts.frame_log.as_ref(),
        |drone: &mut Drone, frame| {
            ticks += 1;
            let t = drone.telemetry();
            *flight.lock() = t.state;
            let mut st = state.lock();
            if t.state == FlightState::Landed && was != FlightState::Landed {
                // Landed (or cut): the autopilot disarms itself.
                st.armed = false;
            }
            was = t.state;
            let silent = drone.silent();
            let send = |m: MavMessage| {
                if !silent {
                    let _ = conn.send(&header(), &m);
                }
            };
            if ticks.is_multiple_of(30) {
                let mut base = MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
                    | MavModeFlag::MAV_MODE_FLAG_GUIDED_ENABLED;
                if st.armed {
                    base |= MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED;
                }
                send(MavMessage::HEARTBEAT(HEARTBEAT_DATA {
                    custom_mode: st.custom_mode,
                    mavtype: MavType::MAV_TYPE_QUADROTOR,
                    autopilot: st.autopilot.mav(),
                    base_mode: base,
                    system_status: if st.armed {
                        MavState::MAV_STATE_ACTIVE
                    } else {
                        MavState::MAV_STATE_STANDBY
                    },
                    mavlink_version: 3,
                }));
            }
            if ticks.is_multiple_of(15) {
                send(MavMessage::SYS_STATUS(SYS_STATUS_DATA {
                    voltage_battery: (14_800.0 + t.battery * 20.0) as u16,
                    current_battery: -1,
                    battery_remaining: t.battery.round().clamp(0.0, 100.0) as i8,
                    ..Default::default()
                }));
                send(MavMessage::EXTENDED_SYS_STATE(EXTENDED_SYS_STATE_DATA {
                    landed_state: match t.state {
                        FlightState::Landed | FlightState::Emergency => {
                            MavLandedState::MAV_LANDED_STATE_ON_GROUND
                        }
                        FlightState::TakingOff => MavLandedState::MAV_LANDED_STATE_TAKEOFF,
                        FlightState::Flying => MavLandedState::MAV_LANDED_STATE_IN_AIR,
                        FlightState::Landing => MavLandedState::MAV_LANDED_STATE_LANDING,
                    },
                    ..Default::default()
                }));
            }
            if ticks.is_multiple_of(3) {
                let ms = drone.ms();
                let yaw = t.yaw_deg.to_radians();
                send(MavMessage::ATTITUDE(ATTITUDE_DATA {
                    time_boot_ms: ms,
                    roll: t.roll_deg.to_radians() as f32,
                    pitch: t.pitch_deg.to_radians() as f32,
                    yaw: (if yaw > std::f64::consts::PI {
                        yaw - 2.0 * std::f64::consts::PI
                    } else {
                        yaw
                    }) as f32,
                    ..Default::default()
                }));
                let v = t.velocity;
                let fix = geo_of(t.position.unwrap_or([0.0, 0.0, t.altitude]));
                send(MavMessage::GLOBAL_POSITION_INT(GLOBAL_POSITION_INT_DATA {
                    time_boot_ms: ms,
                    lat: (fix.lat_deg * 1e7).round() as i32,
                    lon: (fix.lon_deg * 1e7).round() as i32,
                    alt: (fix.alt_m * 1000.0).round() as i32,
                    relative_alt: (t.altitude * 1000.0) as i32,
                    vx: (v[1] * 100.0) as i16,
                    vy: (v[0] * 100.0) as i16,
                    vz: (-v[2] * 100.0) as i16,
                    hdg: (t.yaw_deg * 100.0) as u16,
                }));
                if let Some(p) = t.position {
                    send(MavMessage::LOCAL_POSITION_NED(LOCAL_POSITION_NED_DATA {
                        time_boot_ms: ms,
                        x: p[1] as f32,
                        y: p[0] as f32,
                        z: -p[2] as f32,
                        vx: v[1] as f32,
                        vy: v[0] as f32,
                        vz: -v[2] as f32,
                    }));
                }
            }
            drop(st);
            if let Some(f) = frame.filter(|_| !silent) {
                let ts = (f.t_ms as u64 * 90) as u32;
                for p in rtp.packetize(&f.h264, ts) {
                    let _ = video.send_to(&p, video_to);
                }
            }
            Ok(())
        },
    )
}

/// Where the emulated vehicle's take-off point is: PX4 SITL's default home (Zürich).
pub const HOME: crate::drone::GeoFix = crate::drone::GeoFix {
    lat_deg: 47.397_742,
    lon_deg: 8.545_594,
    alt_m: 488.0,
};

/// The fix of a point (east, north, up) m from `HOME`, on a sphere of the WGS 84
/// equatorial radius (metres of error over a flight volume's few tens of metres).
pub fn geo_of(p: [f64; 3]) -> crate::drone::GeoFix {
    const R: f64 = 6_378_137.0;
    let lat = HOME.lat_deg + (p[1] / R).to_degrees();
    let lon = HOME.lon_deg + (p[0] / (R * HOME.lat_deg.to_radians().cos())).to_degrees();
    crate::drone::GeoFix {
        lat_deg: lat,
        lon_deg: lon,
        alt_m: HOME.alt_m + p[2],
    }
}
