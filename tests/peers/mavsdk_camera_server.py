"""A camera built on MAVSDK's server-side plugins, beside an autopilot, for the ground
station to trigger and download from.

Run by tests/station_camera.rs from the venv that scripts/setup makes:
    python mavsdk_camera_server.py STATION_PORT VEHICLE_PORT JPEG SECONDS
MAVSDK (configured as a camera, system 1, component 100) answers the camera protocol
(CameraServer: CAMERA_INFORMATION, MAV_CMD_IMAGE_START_CAPTURE, CAMERA_IMAGE_CAPTURED)
and serves JPEG over MAVLink FTP (FtpServer, its root a folder holding only that file).
The station locks onto one address, as a ground station does with a vehicle, so this
script is also the vehicle's router: the autopilot (`skyframe emulate --no-camera`)
sends to VEHICLE_PORT, and everything it sends goes on to the station from one socket,
together with what MAVSDK's camera sends (over MAVSDK's raw connection); everything the
station sends goes to the autopilot and into MAVSDK. It stops once the station has
been silent for 3 s after talking (or after SECONDS), and prints one JSON object of
what happened.
"""

import json
import os
import select
import shutil
import socket
import sys
import tempfile
import threading
import time

from mavsdk import ComponentType, Configuration, Mavsdk
from mavsdk.plugins.camera_server import CameraFeedback, CameraServer, CaptureInfo, Information
from mavsdk.plugins.ftp_server import FtpServer

from peer_steps import step, steps

STATION_PORT = int(sys.argv[1])
VEHICLE_PORT = int(sys.argv[2])
JPEG = sys.argv[3]
SECONDS = float(sys.argv[4])
NAME = "still.jpg"

station = ("127.0.0.1", STATION_PORT)
up = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
up.bind(("127.0.0.1", VEHICLE_PORT))
down = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
down.bind(("127.0.0.1", 0))

root = tempfile.mkdtemp(prefix="mavsdk-camera-")
shutil.copy(JPEG, os.path.join(root, NAME))

config = Configuration.create_with_component_type(ComponentType.CAMERA)
config.system_id = 1
sdk = Mavsdk(config)
sdk.add_any_connection("raw://")
sdk.subscribe_raw_bytes_to_be_sent(lambda data: down.sendto(data, station))
server = sdk.server_component_by_type(ComponentType.CAMERA)
camera = CameraServer(server)
ftp = FtpServer(server)
ftp.set_root_dir(root)
camera.set_information(Information(
    vendor_name="MAVSDK", model_name="CameraServer", firmware_version="1.0",
    focal_length_mm=3.6, horizontal_sensor_size_mm=6.17, vertical_sensor_size_mm=3.47,
    horizontal_resolution_px=4000, vertical_resolution_px=2250))

lock = threading.Lock()
asked = []
log = {"photos": [], "from_station": 0, "from_vehicle": 0, "served": os.path.getsize(JPEG)}


def on_take_photo(index, _ud):
    with lock:
        asked.append(int(index))


camera.subscribe_take_photo(on_take_photo)

started = time.monotonic()
vehicle = None
last_station = None
while time.monotonic() - started < SECONDS:
    ready, _, _ = select.select([up, down], [], [], 0.02)
    for sock in ready:
        data, source = sock.recvfrom(65536)
        if sock is up:
            vehicle = source
            log["from_vehicle"] += 1
            down.sendto(data, station)
        else:
            log["from_station"] += 1
            last_station = time.monotonic()
            if vehicle is not None:
                up.sendto(data, vehicle)
            sdk.pass_received_raw_bytes(data)
    with lock:
        todo, asked[:] = list(asked), []
    for index in todo:
        info = CaptureInfo(time_utc_us=int(time.time() * 1e6), is_success=True,
                           index=index, file_url=f"mftp://[;comp=100]/{NAME}")
        camera.respond_take_photo(CameraFeedback.OK, info)
        log["photos"].append({"index": index, "file_url": info.file_url,
                              "t": round(time.monotonic() - started, 2)})
    if last_station is not None and log["photos"] and time.monotonic() - last_station > 3.0:
        break

step("the station asked for a photo", log["photos"], log["photos"])
step("the station was heard", log["from_station"] > 0, log["from_station"])
log["steps"] = steps
print(json.dumps(log, indent=1))
sys.stdout.flush()
os._exit(0)
