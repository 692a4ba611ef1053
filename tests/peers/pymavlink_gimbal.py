"""pymavlink as two ground stations on one network against a skyframe MAVLink emulator's
gimbal: the first (system 255, component 190) takes the gimbal; the second, a foreign
station (system 250), cannot take it, release it or point it while the first holds it,
and can once the first lets go.

Run by tests/mavlink_peers.rs from the venv that scripts/setup makes:
    python pymavlink_gimbal.py PORT FIRMWARE [none]
With `none` (an emulator started with --no-gimbal) it checks instead that there is no
gimbal: the manager's information is refused and no gimbal device sends a heartbeat.
It listens on udpin:127.0.0.1:PORT. Both stations speak through that one socket, each
with its own MAVLink identity (the protocol tells senders apart by system and component,
not by address). It prints one JSON object of the steps; exit status 0 when every step
passed.
"""

import json
import signal
import sys
import time

from pymavlink import mavutil

PORT = int(sys.argv[1])
mav = mavutil.mavlink
steps = []
OWNER = (255, 190)
FOREIGN = (250, 1)


def finish():
    print(json.dumps({"steps": steps}, indent=1))
    sys.exit(0 if steps and all(s["ok"] for s in steps) else 1)


def step(name, ok, detail):
    steps.append({"step": name, "ok": bool(ok), "detail": str(detail)})
    if not ok:
        finish()
    return ok


signal.signal(signal.SIGALRM, lambda *_: step("timeout", False, "no answer"))
signal.alarm(60)
conn = mavutil.mavlink_connection(f"udpin:127.0.0.1:{PORT}", source_system=OWNER[0],
                                  source_component=OWNER[1])
hb = conn.wait_heartbeat(timeout=15)
step("heartbeat", hb is not None, hb)


def as_station(who):
    conn.mav.srcSystem, conn.mav.srcComponent = who


def command(who, cmd, *params):
    as_station(who)
    p = list(params) + [0.0] * (7 - len(params))
    conn.mav.command_long_send(1, 1, cmd, 0, *p)
    end = time.monotonic() + 3
    while time.monotonic() < end:
        ack = conn.recv_match(type="COMMAND_ACK", blocking=True, timeout=0.5)
        if ack is not None and ack.command == cmd:
            return ack.result
    return None


def primary():
    end = time.monotonic() + 3
    while time.monotonic() < end:
        s = conn.recv_match(type="GIMBAL_MANAGER_STATUS", blocking=True, timeout=0.5)
        if s is not None:
            return (s.primary_control_sysid, s.primary_control_compid)
    return None


def pitch_now():
    end = time.monotonic() + 3
    while time.monotonic() < end:
        a = conn.recv_match(type="GIMBAL_DEVICE_ATTITUDE_STATUS", blocking=True, timeout=0.5)
        if a is not None:
            w, x, y, z = a.q
            import math
            return math.degrees(math.asin(max(-1.0, min(1.0, 2 * (w * y - z * x)))))
    return None


if len(sys.argv) > 3 and sys.argv[3] == "none":
    r = command(OWNER, mav.MAV_CMD_REQUEST_MESSAGE, 280)
    step("no_manager_information", r == mav.MAV_RESULT_UNSUPPORTED, r)
    end = time.monotonic() + 3
    seen = set()
    while time.monotonic() < end:
        m = conn.recv_match(type="HEARTBEAT", blocking=True, timeout=0.5)
        if m is not None:
            seen.add(m.get_srcComponent())
    step("no_gimbal_heartbeat", seen and 154 not in seen, sorted(seen))
    finish()

CONFIGURE = mav.MAV_CMD_DO_GIMBAL_MANAGER_CONFIGURE
PITCHYAW = mav.MAV_CMD_DO_GIMBAL_MANAGER_PITCHYAW
ACCEPTED, DENIED = mav.MAV_RESULT_ACCEPTED, mav.MAV_RESULT_DENIED

r = command(OWNER, CONFIGURE, -2, -2, -1, -1)
step("owner_takes_control", r == ACCEPTED, r)
step("status_names_the_owner", primary() == OWNER, primary())
r = command(FOREIGN, CONFIGURE, -2, -2, -1, -1)
step("foreign_take_denied", r == DENIED, r)
r = command(FOREIGN, CONFIGURE, -3, -3, -1, -1)
step("foreign_release_denied", r == DENIED, r)
before = pitch_now()
r = command(FOREIGN, PITCHYAW, -80.0, 0.0, float("nan"), float("nan"))
step("foreign_point_denied", r == DENIED, r)
as_station(FOREIGN)
conn.mav.gimbal_manager_set_pitchyaw_send(1, 1, 0, 0, -1.4, 0.0, float("nan"), float("nan"))
time.sleep(1.5)
after = pitch_now()
step("the_gimbal_did_not_move", before is not None and after is not None
     and abs(after - before) < 0.5, f"{before} -> {after}")
step("still_the_owners", primary() == OWNER, primary())
r = command(OWNER, PITCHYAW, -30.0, 0.0, float("nan"), float("nan"))
step("owner_points", r == ACCEPTED, r)
r = command(OWNER, CONFIGURE, -3, -3, -1, -1)
step("owner_releases", r == ACCEPTED, r)
r = command(FOREIGN, CONFIGURE, -2, -2, -1, -1)
step("foreign_takes_a_free_gimbal", r == ACCEPTED, r)
step("status_names_the_new_owner", primary() == FOREIGN, primary())
finish()
