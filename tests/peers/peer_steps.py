"""What the MAVSDK peer scripts here share: the list of steps each prints, every step
passed or failed with what the peer said, and a wait for a condition to hold."""

import time

steps = []


def step(name, ok, detail):
    """Notes a step; returns whether it passed."""
    steps.append({"step": name, "ok": bool(ok), "detail": detail})
    return ok


def wait_for(what, timeout_s, every_s=0.1):
    """`what()` once it is truthy, polled every `every_s` for at most `timeout_s`; else
    its last value."""
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        value = what()
        if value:
            return value
        time.sleep(every_s)
    return what()
