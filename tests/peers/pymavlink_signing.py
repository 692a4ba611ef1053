"""pymavlink against a signing MAVLink emulator: with the key, or as a foreign peer
without it.

Run by tests/mavlink_peers.rs from the venv that scripts/setup makes:
    python pymavlink_signing.py PORT KEY_HEX|none
It waits for the vehicle's heartbeat, then sends DO_SET_MODE (GUIDED) and ARM as
pymavlink's mavutil helpers do, signed with KEY_HEX (or unsigned), and reports what
came back: the COMMAND_ACKs, and whether the heartbeat ever showed the vehicle armed or
in GUIDED. One JSON object.
"""

import json
import sys
import time

from pymavlink import mavutil

PORT = int(sys.argv[1])
KEY = None if sys.argv[2] == "none" else bytes.fromhex(sys.argv[2])
mav = mavutil.mavlink

conn = mavutil.mavlink_connection(f"udpin:127.0.0.1:{PORT}", source_system=255,
                                  source_component=190)
hb = conn.wait_heartbeat(timeout=15)
if KEY is not None:
    conn.setup_signing(KEY, sign_outgoing=True)
acks = []
armed = False
guided = False


def listen(seconds):
    global armed, guided
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        m = conn.recv_match(blocking=True, timeout=0.2)
        if m is None:
            continue
        t = m.get_type()
        if t == "COMMAND_ACK":
            acks.append({"command": m.command, "result": m.result})
        elif t == "HEARTBEAT" and m.type != mav.MAV_TYPE_GCS:
            armed |= bool(m.base_mode & mav.MAV_MODE_FLAG_SAFETY_ARMED)
            guided |= m.custom_mode == 4


conn.set_mode("GUIDED")
listen(1.5)
conn.arducopter_arm()
listen(2.5)
print(json.dumps({"heartbeat": hb is not None, "acks": acks, "armed": armed,
                  "guided": guided}))
