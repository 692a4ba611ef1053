"""pymavlink, ArduPilot's own Python MAVLink library, as a ground station against a
skyframe emulator, through its mavutil helpers.

Run by tests/mavlink_peers.rs from the venv that scripts/setup makes:
    python pymavlink_gcs.py PORT px4|ardupilot HOLD_S
It listens on udpin:127.0.0.1:PORT, reads the flight mode, armed state, battery,
position, home and landed state, sets the take-off altitude parameter, arms
(arducopter_arm, motors_armed_wait), takes off to that altitude, lands, and disarms
(motors_disarmed_wait), then listens on until HOLD_S seconds have passed since the
first heartbeat. It prints one JSON object of the steps and the longest gap between
the vehicle's heartbeats; exit status 0 when every step passed.
"""

import json
import math
import signal
import sys
import time

from pymavlink import mavutil

PORT = int(sys.argv[1])
FIRMWARE = sys.argv[2]
HOLD_S = float(sys.argv[3])
TAKEOFF_ALT = 3.0
mav = mavutil.mavlink

steps = []
heartbeats = []


def step(name, ok, detail):
    steps.append({"step": name, "ok": bool(ok), "detail": str(detail)})
    if not ok:
        finish()
    return ok


def finish():
    gaps = [b - a for a, b in zip(heartbeats, heartbeats[1:])]
    print(json.dumps({"steps": steps, "heartbeats": len(heartbeats),
                      "longest_heartbeat_gap_s": max(gaps) if gaps else None}, indent=1))
    sys.exit(0 if steps and all(s["ok"] for s in steps) else 1)


def on_alarm(signum, frame):
    step("timeout", False, "a helper never returned")


signal.signal(signal.SIGALRM, on_alarm)

conn = mavutil.mavlink_connection(f"udpin:127.0.0.1:{PORT}", source_system=255,
                                  source_component=190)
latest = {}


def note(_conn, m):
    """Every message mavutil reads, its helpers' included: heartbeats timed, the newest kept."""
    t = m.get_type()
    if t == "HEARTBEAT" and m.type != mav.MAV_TYPE_GCS:
        heartbeats.append(time.monotonic())
    if t != "BAD_DATA":
        latest[t] = m


conn.message_hooks.append(note)


def pump(timeout=0.1):
    """Reads for `timeout` seconds (the hook notes what comes)."""
    end = time.monotonic() + timeout
    while True:
        m = conn.recv_match(blocking=True, timeout=max(0.0, end - time.monotonic()))
        if m is None or time.monotonic() >= end:
            return


def wait_for(pred, timeout_s):
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        pump(0.1)
        v = pred()
        if v:
            return v
    return pred()


def ack_of(command, timeout_s=3.0):
    """The result of the COMMAND_ACK for `command`."""
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        m = conn.recv_match(type="COMMAND_ACK", blocking=True, timeout=0.2)
        if m is not None and m.command == command:
            return m.result
    return None


def heartbeat_gcs():
    conn.mav.heartbeat_send(mav.MAV_TYPE_GCS, mav.MAV_AUTOPILOT_INVALID, 0, 0, 0)


hb = conn.wait_heartbeat(timeout=15)
step("heartbeat", hb is not None, "from system %s" % (hb.get_srcSystem() if hb else None))
heartbeat_gcs()
boot = {"px4": "LOITER", "ardupilot": "STABILIZE"}[FIRMWARE]
step("flight_mode", conn.flightmode == boot, conn.flightmode)
want_autopilot = mav.MAV_AUTOPILOT_PX4 if FIRMWARE == "px4" else mav.MAV_AUTOPILOT_ARDUPILOTMEGA
step("autopilot", hb.autopilot == want_autopilot, hb.autopilot)
step("armed_reads_false", not conn.motors_armed(), conn.motors_armed())

wait_for(lambda: all(k in latest for k in ("SYS_STATUS", "BATTERY_STATUS", "GLOBAL_POSITION_INT",
                                             "EXTENDED_SYS_STATE")), 5)
step("battery", 0 < latest["SYS_STATUS"].battery_remaining <= 100
     and latest["BATTERY_STATUS"].battery_remaining == latest["SYS_STATUS"].battery_remaining,
     "%s %% %s mV" % (latest["SYS_STATUS"].battery_remaining, latest["SYS_STATUS"].voltage_battery))
g = latest["GLOBAL_POSITION_INT"]
step("position", abs(g.lat) > 1e7 and abs(g.lon) > 1e6, "%s %s rel %s mm" % (g.lat, g.lon, g.relative_alt))
conn.mav.command_long_send(conn.target_system, conn.target_component, mav.MAV_CMD_REQUEST_MESSAGE,
                           0, mav.MAVLINK_MSG_ID_HOME_POSITION, 0, 0, 0, 0, 0, 0)
result = ack_of(mav.MAV_CMD_REQUEST_MESSAGE)
home = wait_for(lambda: latest.get("HOME_POSITION"), 3)
step("home", result == mav.MAV_RESULT_ACCEPTED and home and abs(home.latitude - g.lat) < 1000,
     "ack %s, %s" % (result, home and (home.latitude, home.longitude, home.altitude)))
step("landed_state", latest["EXTENDED_SYS_STATE"].landed_state == mav.MAV_LANDED_STATE_ON_GROUND,
     latest["EXTENDED_SYS_STATE"].landed_state)

# The take-off height: PX4's MIS_TAKEOFF_ALT (m); ArduCopter's PILOT_TKOFF_ALT (cm).
param, value = ("MIS_TAKEOFF_ALT", TAKEOFF_ALT) if FIRMWARE == "px4" else ("PILOT_TKOFF_ALT", TAKEOFF_ALT * 100)
conn.param_set_send(param, value)
echo = wait_for(lambda: latest.get("PARAM_VALUE") if latest.get("PARAM_VALUE") is not None
                and latest["PARAM_VALUE"].param_id == param else None, 3)
latest.pop("PARAM_VALUE", None)
conn.param_fetch_one(param)
read = wait_for(lambda: latest.get("PARAM_VALUE"), 3)
step("set_takeoff_altitude", echo and read and abs(read.param_value - value) < 1e-3,
     "%s = %s" % (param, read and read.param_value))

if FIRMWARE == "ardupilot":
    conn.set_mode("GUIDED")
    result = ack_of(mav.MAV_CMD_DO_SET_MODE)
    wait_for(lambda: conn.flightmode == "GUIDED", 3)
    step("guided", result == mav.MAV_RESULT_ACCEPTED and conn.flightmode == "GUIDED",
         "ack %s, mode %s" % (result, conn.flightmode))

signal.alarm(10)
conn.arducopter_arm()
result = ack_of(mav.MAV_CMD_COMPONENT_ARM_DISARM)
conn.motors_armed_wait()
signal.alarm(0)
step("arm", result == mav.MAV_RESULT_ACCEPTED and conn.motors_armed(), "ack %s" % result)

# PX4 climbs to MIS_TAKEOFF_ALT when param 7 is NaN; ArduCopter takes param 7 in metres.
alt7 = float("nan") if FIRMWARE == "px4" else TAKEOFF_ALT
conn.mav.command_long_send(conn.target_system, conn.target_component, mav.MAV_CMD_NAV_TAKEOFF,
                           0, 0, 0, 0, float("nan"), 0, 0, alt7)
result = ack_of(mav.MAV_CMD_NAV_TAKEOFF)
step("takeoff", result == mav.MAV_RESULT_ACCEPTED, "ack %s" % result)


def relative_alt():
    g = latest.get("GLOBAL_POSITION_INT")
    return g.relative_alt / 1000.0 if g else float("nan")


up = wait_for(lambda: abs(relative_alt() - TAKEOFF_ALT) < 0.2
              and latest["EXTENDED_SYS_STATE"].landed_state == mav.MAV_LANDED_STATE_IN_AIR, 25)
step("at_takeoff_altitude", up, "rel alt %.2f m, mode %s" % (relative_alt(), conn.flightmode))

if FIRMWARE == "ardupilot":
    conn.set_mode("LAND")
    result = ack_of(mav.MAV_CMD_DO_SET_MODE)
else:
    conn.mav.command_long_send(conn.target_system, conn.target_component, mav.MAV_CMD_NAV_LAND,
                               0, 0, 0, 0, float("nan"), 0, 0, 0)
    result = ack_of(mav.MAV_CMD_NAV_LAND)
step("land", result == mav.MAV_RESULT_ACCEPTED, "ack %s, mode %s" % (result, conn.flightmode))
down = wait_for(lambda: latest["EXTENDED_SYS_STATE"].landed_state == mav.MAV_LANDED_STATE_ON_GROUND, 25)
step("landed", down, "rel alt %.2f m" % relative_alt())

signal.alarm(10)
if conn.motors_armed():
    conn.arducopter_disarm()
conn.motors_disarmed_wait()
signal.alarm(0)
step("disarm", not conn.motors_armed(), "armed %s" % conn.motors_armed())
flown = time.monotonic() - heartbeats[0]
while time.monotonic() - heartbeats[0] < HOLD_S:
    pump(0.5)
step("connected", time.monotonic() - heartbeats[-1] < 1.5,
     "flown in %.1f s, heartbeats for %.1f s" % (flown, heartbeats[-1] - heartbeats[0]))
finish()
