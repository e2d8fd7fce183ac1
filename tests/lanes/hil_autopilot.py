"""An autopilot on the bench's HIL endpoint: plain pymavlink, no project imports.

Usage: ``hil_autopilot.py PORT GAIN BIAS_DEG SECONDS``. Connects to ``tcp:127.0.0.1:PORT`` (the
bench listens, as PX4's simulator does), and answers every HIL_STATE_QUATERNION (the end of a
bench step) with HIL_ACTUATOR_CONTROLS stamped with that step's ``time_usec``: elevator on
channel 1 (PX4 fixed-wing order), normalised by 20 deg, ``eta = BIAS - GAIN * q`` where q is
the pitch rate of the step's first HIL_SENSOR (deg/s). Stops when it finds the bench closed the
link (pymavlink notices only when it next sends), on SIGTERM (the test's word that the run is
over), or after SECONDS; prints ``{"answered": N}``.
"""

import json
import math
import signal
import sys
import time

from pymavlink import mavutil

FULL_SCALE_DEG = 20.0


def main() -> None:
    port, gain, bias, seconds = (
        int(sys.argv[1]),
        float(sys.argv[2]),
        float(sys.argv[3]),
        float(sys.argv[4]),
    )
    stopped: list[int] = []
    signal.signal(signal.SIGTERM, lambda signum, _frame: stopped.append(signum))
    deadline = time.monotonic() + 20.0
    while True:
        try:
            conn = mavutil.mavlink_connection(
                f"tcp:127.0.0.1:{port}", source_system=1, source_component=1, retries=0
            )
            break
        except OSError:
            if time.monotonic() > deadline:
                raise
            time.sleep(0.1)
    answered = 0
    q_dps = 0.0
    end = time.monotonic() + seconds
    while time.monotonic() < end and not stopped:
        try:
            message = conn.recv_match(
                type=["HIL_SENSOR", "HIL_STATE_QUATERNION"], blocking=True, timeout=0.5
            )
        except ConnectionError:  # the bench closed the simulator link: the run is over
            break
        if message is None:
            continue
        if message.get_type() == "HIL_SENSOR":
            if message.id == 0:
                q_dps = math.degrees(message.ygyro)
            continue
        eta_deg = bias - gain * q_dps
        controls = [0.0] * 16
        controls[1] = max(-1.0, min(1.0, eta_deg / FULL_SCALE_DEG))
        conn.mav.hil_actuator_controls_send(message.time_usec, controls, 0, 1)
        answered += 1
    conn.close()
    print(json.dumps({"answered": answered}), flush=True)


if __name__ == "__main__":
    main()
