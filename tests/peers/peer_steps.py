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


def connect_to_autopilot(port):
    """MAVSDK as a ground station listening on 127.0.0.1:`port`, and the first autopilot
    it hears within 15 s (None if none), each noted as a step. The Mavsdk object is
    returned too: the connection lives as long as it does."""
    import mavsdk
    from mavsdk import Configuration, ComponentType, Mavsdk

    sdk = Mavsdk(Configuration.create_with_component_type(ComponentType.GROUND_STATION))
    result = sdk.add_any_connection(f"udpin://127.0.0.1:{port}")
    step("connect", result == mavsdk.ConnectionResult.SUCCESS, str(result))
    system = sdk.first_autopilot(15.0)
    step("autopilot", system is not None, "found" if system else "none in 15 s")
    return sdk, system
