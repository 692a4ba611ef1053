"""MAVSDK's Gimbal plugin, as a ground station, against a skyframe MAVLink emulator.

Run by tests/mavlink_peers.rs from the venv that scripts/setup makes.
    python mavsdk_gimbal.py PORT FIRMWARE
It listens on 127.0.0.1:PORT, waits for the autopilot, waits for MAVSDK to discover a
gimbal (gimbal protocol v2: the manager's information, the device's attitude), takes
primary control, sets pitch and yaw once (a command) and then as a stream (messages),
reads the attitude back, and releases control. It prints one JSON object with every
step and what MAVSDK said; exit status 0 when every step passed.
"""

import json
import sys
import time

import mavsdk
from peer_steps import connect_to_autopilot, step, steps, wait_for
from mavsdk.plugins.gimbal import ControlMode, Gimbal, GimbalMode, SendMode

PORT = int(sys.argv[1])
log_lines = []


def on_log(level, message, file, line):
    log_lines.append(message)
    return True


mavsdk.log_subscribe(on_log)




def attitude_near(gimbal, gid, pitch, yaw):
    a = gimbal.get_attitude(gid).euler_angle_forward
    return abs(a.pitch_deg - pitch) <= 1.0 and abs(a.yaw_deg - yaw) <= 1.0


def main():
    sdk, system = connect_to_autopilot(PORT)
    if system is None:
        return
    gimbal = Gimbal(system)
    found = wait_for(lambda: gimbal.gimbal_list().gimbals, 15)
    if not step("gimbal_list", found, str([str(g) for g in gimbal.gimbal_list().gimbals])):
        return
    item = found[0]
    gid = item.gimbal_id
    step("manager_and_device", item.gimbal_manager_component_id == 1,
         f"manager {item.gimbal_manager_component_id} device {item.gimbal_device_id} "
         f"model {item.model_name!r}")
    try:
        gimbal.take_control(gid, ControlMode.PRIMARY)
        status = wait_for(lambda: gimbal.get_control_status(gid).control_mode == ControlMode.PRIMARY
                          and gimbal.get_control_status(gid), 5)
        step("take_control", status, str(gimbal.get_control_status(gid)))
    except Exception as e:
        step("take_control", False, str(e))
        return
    for name, (pitch, yaw), mode in [("set_once", (-45.0, 20.0), SendMode.ONCE),
                                     ("set_stream", (-15.0, -10.0), SendMode.STREAM)]:
        try:
            gimbal.set_angles(gid, 0.0, pitch, yaw, GimbalMode.YAW_FOLLOW, mode)
            ok = wait_for(lambda: attitude_near(gimbal, gid, pitch, yaw), 5)
            a = gimbal.get_attitude(gid).euler_angle_forward
            step(name, ok, f"asked {pitch} {yaw}, read {a.pitch_deg:.2f} {a.yaw_deg:.2f}")
        except Exception as e:
            step(name, False, str(e))
    try:
        gimbal.release_control(gid)
        released = wait_for(lambda: gimbal.get_control_status(gid).control_mode == ControlMode.NONE, 5)
        step("release_control", released, str(gimbal.get_control_status(gid)))
    except Exception as e:
        step("release_control", False, str(e))


main()
print(json.dumps({"steps": steps, "log": log_lines[-40:]}, indent=1))
sys.exit(0 if steps and all(s["ok"] for s in steps) else 1)
