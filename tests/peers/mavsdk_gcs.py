"""MAVSDK, the PX4 project's SDK, as a ground station against a skyframe emulator.

Run by tests/mavlink_peers.rs from the venv that scripts/setup makes. 
    python mavsdk_gcs.py PORT px4|ardupilot HOLD_S
It listens on 127.0.0.1:PORT, waits for the autopilot, reads what a GCS shows (flight
mode, armed, battery, position, home, landed state), sets a take-off altitude, arms,
takes off to that altitude, lands and disarms, then stays connected until HOLD_S
seconds have passed since it connected. It prints one JSON object: every step and
what MAVSDK said, and the heartbeat timeouts MAVSDK logged. Exit status 0 when every
step passed and no heartbeat timed out.
"""

import json
import math
import sys
import time

import mavsdk
from peer_steps import connect_to_autopilot, step, steps, wait_for
from mavsdk.plugins.action import Action
from mavsdk.plugins.param import Param
from mavsdk.plugins.telemetry import Telemetry, LandedState, FlightMode

PORT = int(sys.argv[1])
FIRMWARE = sys.argv[2]
HOLD_S = float(sys.argv[3])
TAKEOFF_ALT = 3.0

log_lines = []


def on_log(level, message, file, line):
    log_lines.append(message)
    return True


mavsdk.log_subscribe(on_log)





def main():
    started = time.monotonic()
    sdk, system = connect_to_autopilot(PORT)
    if system is None:
        return
    telemetry = Telemetry(system)
    action = Action(system)
    # Let the streams start.
    time.sleep(2.0)

    # What each firmware boots in: PX4 Hold, ArduCopter STABILIZE.
    boot = FlightMode.HOLD if FIRMWARE == "px4" else FlightMode.STABILIZED
    mode = wait_for(lambda: telemetry.flight_mode() == boot, 5)
    step("flight_mode", mode, str(telemetry.flight_mode()))
    armed = telemetry.armed()
    step("armed_reads_false", armed is False, str(armed))
    battery = wait_for(lambda: not math.isnan(telemetry.battery().remaining_percent)
                       and telemetry.battery(), 5)
    step("battery", battery and 0 < battery.remaining_percent <= 100,
         f"{telemetry.battery().remaining_percent} % {telemetry.battery().voltage_v} V")
    pos = telemetry.position()
    step("position", abs(pos.latitude_deg) > 1 and abs(pos.longitude_deg) > 1
         and not math.isnan(pos.relative_altitude_m),
         f"{pos.latitude_deg} {pos.longitude_deg} rel {pos.relative_altitude_m}")
    home = wait_for(lambda: abs(telemetry.home().latitude_deg) > 1 and telemetry.home(), 5)
    h = telemetry.home()
    step("home", home, f"{h.latitude_deg} {h.longitude_deg} {h.absolute_altitude_m}")
    landed = telemetry.landed_state()
    step("landed_state", landed == LandedState.ON_GROUND, str(landed))

    try:
        action.set_takeoff_altitude(TAKEOFF_ALT)
        got = action.get_takeoff_altitude()
        step("set_takeoff_altitude", abs(got - TAKEOFF_ALT) < 0.01, f"{got}")
    except Exception as e:
        step("set_takeoff_altitude", False, str(e))

    try:
        action.arm()
        armed = wait_for(lambda: telemetry.armed(), 2.0)
        step("arm", armed, f"armed {telemetry.armed()}")
    except Exception as e:
        step("arm", False, str(e))
        return

    try:
        action.takeoff()
        step("takeoff", True, "accepted")
    except Exception as e:
        step("takeoff", False, str(e))
        return
    alt = wait_for(lambda: abs(telemetry.position().relative_altitude_m - TAKEOFF_ALT) < 0.2
                   and telemetry.landed_state() == LandedState.IN_AIR, 25)
    step("at_takeoff_altitude", alt,
         f"rel alt {telemetry.position().relative_altitude_m:.2f} m, mode {telemetry.flight_mode()}")
    step("in_air", telemetry.landed_state() == LandedState.IN_AIR, str(telemetry.landed_state()))

    try:
        action.land()
        step("land", True, "accepted")
    except Exception as e:
        step("land", False, str(e))
        return
    down = wait_for(lambda: telemetry.landed_state() == LandedState.ON_GROUND, 25)
    step("landed", down, f"{telemetry.landed_state()} rel alt {telemetry.position().relative_altitude_m:.2f}")
    try:
        if telemetry.armed():
            action.disarm()
        disarmed = wait_for(lambda: not telemetry.armed(), 5)
        step("disarm", disarmed, f"armed {telemetry.armed()}")
    except Exception as e:
        step("disarm", False, str(e))
    flown = time.monotonic() - started
    while time.monotonic() - started < HOLD_S:
        time.sleep(0.5)
    step("connected", telemetry.flight_mode() != FlightMode.UNKNOWN,
         f"flown in {flown:.1f} s, connected {time.monotonic() - started:.1f} s")


main()
timeouts = [l for l in log_lines if "timed out" in l.lower()]
print(json.dumps({"steps": steps, "heartbeat_timeouts": len(timeouts),
                  "log": log_lines[-40:]}, indent=1))
sys.exit(0 if steps and all(s["ok"] for s in steps) and not timeouts else 1)
