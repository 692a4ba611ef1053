"""MAVSDK's Camera and Ftp plugins, as a ground station's, against a skyframe emulator's
camera.

Run by tests/mavlink_peers.rs from the venv that scripts/setup makes:
    python mavsdk_camera.py PORT camera|none OUT_DIR PHOTOS
It listens on 127.0.0.1:PORT and waits for the autopilot. With `camera` it waits for
MAVSDK to find a camera (its CAMERA_INFORMATION), takes PHOTOS photos one after
another, each time waiting for its capture information and downloading the file it
names with the Ftp plugin (by burst reads, the last one by plain reads) into OUT_DIR,
timed from the trigger to the file on disk; then lists the camera's folders and asks
for a file that is not there. With `none` it checks that MAVSDK finds no camera and
that a photo cannot be taken. It prints one JSON object; exit status 0 when every
step passed.
"""

import json
import os
import sys
import threading
import time

from peer_steps import connect_to_autopilot, step, steps, wait_for
from mavsdk.plugins.camera import Camera, CameraError
from mavsdk.plugins.ftp import Ftp, FtpError, FtpResult

PORT = int(sys.argv[1])
MODE = sys.argv[2]
OUT_DIR = sys.argv[3]
PHOTOS = int(sys.argv[4])
CAMERA_COMPONENT = 100

report = {"steps": steps, "captures": [], "downloads": [], "listing": []}




def remote_path(url):
    """The path on the FTP server of an mftp://[;comp=N]/path URL."""
    rest = url[len("mftp://"):] if url.startswith("mftp://") else None
    if rest is None:
        return None
    if rest.startswith("[;comp="):
        rest = rest.split("]", 1)[1]
    return rest


def download(ftp, path, burst, timeout_s=30.0):
    """Downloads `path` into OUT_DIR; the final result."""
    done = threading.Event()
    final = {}

    def on_progress(result, progress, _):
        if result != FtpResult.NEXT:
            final["result"] = result
            done.set()

    ftp.download_async(path, OUT_DIR, burst, on_progress)
    if not done.wait(timeout_s):
        return None
    return final["result"]


def with_camera(system):
    camera = Camera(system)
    found = wait_for(lambda: [c for c in camera.camera_list().cameras
                              if c.component_id == CAMERA_COMPONENT], 20)
    if not step("camera_found", found, "none in 20 s" if not found else "component 100"):
        return
    info = found[0]
    report["information"] = {
        "vendor": info.vendor_name, "model": info.model_name,
        "focal_length_mm": info.focal_length_mm,
        "sensor_mm": [info.horizontal_sensor_size_mm, info.vertical_sensor_size_mm],
        "resolution": [info.horizontal_resolution_px, info.vertical_resolution_px],
    }
    captures = []
    lock = threading.Lock()

    def on_capture(c, _):
        with lock:
            captures.append((time.monotonic(), c))

    camera.subscribe_capture_info(on_capture)
    ftp = Ftp(system)
    ftp.set_target_compid(CAMERA_COMPONENT)
    for i in range(PHOTOS):
        triggered = time.monotonic()
        try:
            camera.take_photo(CAMERA_COMPONENT)
            step(f"take_photo_{i}", True, "success")
        except CameraError as e:
            step(f"take_photo_{i}", False, str(e))
            return
        got = wait_for(lambda: [c for c in list(captures) if c[1].index == i], 10, 0.05)
        if not step(f"capture_info_{i}", got, "none in 10 s" if not got else "received"):
            return
        at, c = got[0]
        report["captures"].append({
            "index": c.index, "success": c.is_success, "file_url": c.file_url,
            "component": c.component_id, "lat": c.position.latitude_deg,
            "lon": c.position.longitude_deg,
            "relative_alt_m": c.position.relative_altitude_m,
            "time_utc_us": c.time_utc_us,
            "pitch_deg": c.attitude_euler_angle.pitch_deg,
            "yaw_deg": c.attitude_euler_angle.yaw_deg,
            "capture_info_s": at - triggered,
        })
        path = remote_path(c.file_url)
        burst = i < PHOTOS - 1
        result = download(ftp, path, burst) if path else None
        on_disk = time.monotonic()
        local = os.path.join(OUT_DIR, os.path.basename(path or ""))
        ok = result == FtpResult.SUCCESS and os.path.isfile(local)
        step(f"download_{i}", ok, f"{path}: {result}")
        report["downloads"].append({
            "path": path, "local": local, "burst": burst,
            "bytes": os.path.getsize(local) if ok else None,
            "trigger_to_disk_s": on_disk - triggered,
        })
    try:
        root = ftp.list_directory("/")
        names = [(e.name, int(e.entry_type)) for e in root.entries]
        step("list_root", ("DCIM", 2) in names, str(names))
        dcim = ftp.list_directory("/DCIM")
        report["listing"] = [{"name": e.name, "bytes": e.size_bytes} for e in dcim.entries]
        step("list_dcim", len(dcim.entries) == PHOTOS, str(report["listing"]))
    except FtpError as e:
        step("list", False, str(e))
    missing = download(ftp, "/DCIM/IMG_9999.jpg", True, 10)
    step("missing_file_refused", missing == FtpResult.FILE_DOES_NOT_EXIST, str(missing))


def without_camera(system):
    camera = Camera(system)
    # MAVSDK asks every component it hears for CAMERA_INFORMATION: give it time.
    time.sleep(8.0)
    cameras = camera.camera_list().cameras
    step("no_camera_found", not cameras, str([c.component_id for c in cameras]))
    try:
        camera.take_photo(CAMERA_COMPONENT)
        step("take_photo_refused", False, "a photo was taken")
    except CameraError as e:
        step("take_photo_refused", True, str(e))


def main():
    os.makedirs(OUT_DIR, exist_ok=True)
    sdk, system = connect_to_autopilot(PORT)
    if system is None:
        return
    if MODE == "camera":
        with_camera(system)
    else:
        without_camera(system)


try:
    main()
finally:
    print(json.dumps(report))
    sys.stdout.flush()
    os._exit(0 if steps and all(s["ok"] for s in steps) else 1)
