"""A vehicle built on MAVSDK's autopilot-side plugins, for the ground station to fly.

Run by tests/mavlink_peers.rs from the venv that scripts/setup makes:
    python mavsdk_vehicle.py GCS_PORT SECONDS
MAVSDK (configured as an autopilot) handles the command protocol (ActionServer: arm,
take off, land, flight modes), encodes the telemetry (TelemetryServer), answers the
parameter protocol (ParamServer), and hands over the raw setpoints (MavlinkDirect).
A point-mass model here flies them: it climbs to MIS_TAKEOFF_ALT on take-off, flies
SET_POSITION_TARGET_LOCAL_NED velocities in OFFBOARD, and descends on land. It sends
to udp 127.0.0.1:GCS_PORT, stops once it has landed and disarmed after a flight (or
after SECONDS), and prints one JSON object of what happened.
"""

import json
import math
import sys
import threading
import time

from mavsdk import Configuration, ComponentType, Mavsdk
from mavsdk.plugins.action_server import ActionServer, AllowableFlightModes, FlightMode
from mavsdk.plugins.mavlink_direct_server import MavlinkDirectServer
from mavsdk.plugins.param_server import ParamServer
from mavsdk.plugins import telemetry_server as ts

GCS_PORT = int(sys.argv[1])
SECONDS = float(sys.argv[2])
HOME = (47.397742, 8.545594, 488.0)
TAKEOFF_ALT = 1.5

lock = threading.Lock()
state = {"armed": False, "mode": FlightMode.HOLD, "x": 0.0, "y": 0.0, "z": 0.0,
         "v": [0.0, 0.0, 0.0], "yaw": 0.0, "yaw_rate": 0.0, "climbing_to": None,
         "landing": False, "flown": False, "sp_at": 0.0}
log = {"events": [], "setpoints": 0, "setpoints_moving": 0, "max_alt": 0.0, "modes": []}


def event(what):
    log["events"].append({"t": round(time.monotonic() - started, 2), "what": what})


sdk = Mavsdk(Configuration.create_with_component_type(ComponentType.AUTOPILOT))
sdk.add_any_connection(f"udpout://127.0.0.1:{GCS_PORT}")
server = sdk.server_component()
action = ActionServer(server)
telemetry = ts.TelemetryServer(server)
params = ParamServer(server)
direct = MavlinkDirectServer(server)
params.provide_param_float("MIS_TAKEOFF_ALT", TAKEOFF_ALT)
action.set_armable(True, True)
action.set_disarmable(True, True)
action.set_allow_takeoff(True)
action.set_allowable_flight_modes(AllowableFlightModes(
    can_auto_mode=True, can_guided_mode=True, can_stabilize_mode=True,
    can_auto_rtl_mode=False, can_auto_takeoff_mode=True, can_auto_land_mode=True,
    can_auto_loiter_mode=True))
started = time.monotonic()
# Modes to announce, set from the main loop (MAVSDK is not called from its callbacks).
announce = []


def on_arm(result, arm_disarm, _ud):
    with lock:
        state["armed"] = bool(arm_disarm.arm)
    event("armed" if arm_disarm.arm else "disarmed")


def on_takeoff(result, takeoff, _ud):
    with lock:
        state["climbing_to"] = TAKEOFF_ALT
        state["mode"] = FlightMode.TAKEOFF
        state["flown"] = True
        announce.append(FlightMode.TAKEOFF)
    event("takeoff")


def on_land(result, land, _ud):
    with lock:
        state["landing"] = True
        state["climbing_to"] = None
        state["mode"] = FlightMode.LAND
        announce.append(FlightMode.LAND)
    event("land")


def on_mode(result, mode, _ud):
    with lock:
        state["mode"] = FlightMode(mode)
        if state["mode"] == FlightMode.LAND and state["z"] > 0.0:
            state["landing"] = True
            state["climbing_to"] = None
    log["modes"].append(FlightMode(mode).name)
    event(f"mode {FlightMode(mode).name}")


def on_setpoint(message, _ud):
    f = json.loads(message.fields_json)
    with lock:
        log["setpoints"] += 1
        if state["mode"] != FlightMode.OFFBOARD:
            return
        # BODY_NED velocities: forward, right, down; yaw rate rad/s.
        c, s = math.cos(state["yaw"]), math.sin(state["yaw"])
        fwd, right, down = f.get("vx", 0.0), f.get("vy", 0.0), f.get("vz", 0.0)
        state["v"] = [fwd * c - right * s, fwd * s + right * c, -down]
        state["yaw_rate"] = f.get("yaw_rate", 0.0)
        state["sp_at"] = time.monotonic()
        if abs(fwd) + abs(right) + abs(down) + abs(state["yaw_rate"]) > 1e-3:
            log["setpoints_moving"] += 1


action.subscribe_arm_disarm(on_arm)
action.subscribe_takeoff(on_takeoff)
action.subscribe_land(on_land)
action.subscribe_flight_mode_change(on_mode)
direct.subscribe_message("SET_POSITION_TARGET_LOCAL_NED", on_setpoint)

dt = 0.05
landed_after_flight = None
while time.monotonic() - started < SECONDS:
    with lock:
        st = dict(state)
        if st["climbing_to"] is not None:
            state["v"] = [0.0, 0.0, 1.0 if state["z"] < st["climbing_to"] else 0.0]
            if state["z"] >= st["climbing_to"]:
                state["climbing_to"] = None
                state["mode"] = FlightMode.HOLD
                announce.append(FlightMode.HOLD)
        elif state["landing"]:
            state["v"] = [0.0, 0.0, -0.8]
        elif state["mode"] != FlightMode.OFFBOARD or time.monotonic() - state["sp_at"] > 0.5:
            state["v"] = [0.0, 0.0, 0.0]
            state["yaw_rate"] = 0.0
        state["x"] += state["v"][0] * dt
        state["y"] += state["v"][1] * dt
        state["z"] = max(0.0, state["z"] + state["v"][2] * dt)
        state["yaw"] += state["yaw_rate"] * dt
        if state["landing"] and state["z"] <= 0.0:
            state["landing"] = False
            state["armed"] = False
            announce.append("disarm")
            event("touchdown, disarmed")
            landed_after_flight = time.monotonic()
        log["max_alt"] = max(log["max_alt"], state["z"])
        st = dict(state)
        todo, announce[:] = list(announce), []
    for a in todo:
        if a == "disarm":
            action.set_armed_state(False)
        else:
            action.set_flight_mode(a)
    on_ground = st["z"] <= 0.01 and st["climbing_to"] is None
    lat = HOME[0] + st["y"] / 111_320.0
    lon = HOME[1] + st["x"] / (111_320.0 * math.cos(math.radians(HOME[0])))
    telemetry.publish_position(
        ts.Position(lat, lon, HOME[2] + st["z"], st["z"]),
        ts.VelocityNed(st["v"][1], st["v"][0], -st["v"][2]),
        ts.Heading(math.degrees(st["yaw"]) % 360.0))
    telemetry.publish_home(ts.Position(HOME[0], HOME[1], HOME[2], 0.0))
    battery = ts.Battery(15.8, 0.87)
    telemetry.publish_battery(battery)
    telemetry.publish_sys_status(battery, True, True, True, True, True)
    landed = ts.LandedState.ON_GROUND if on_ground else (
        ts.LandedState.TAKING_OFF if st["climbing_to"] is not None else
        ts.LandedState.LANDING if st["landing"] else ts.LandedState.IN_AIR)
    telemetry.publish_extended_sys_state(ts.VtolState.MC, landed)
    telemetry.publish_attitude(ts.EulerAngle(0.0, 0.0, math.degrees(st["yaw"]), 0),
                               ts.AngularVelocityBody(0.0, 0.0, st["yaw_rate"]))
    if landed_after_flight and time.monotonic() - landed_after_flight > 1.0:
        break
    time.sleep(dt)

print(json.dumps(log, indent=1))
