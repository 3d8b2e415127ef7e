"""A franky-sim MuJoCo server with a cube on the floor, for the franky adapter's tests.

Run as its own process (the simulator's 1 kHz loop and the client must not share a GIL):

    python franky_sim_server.py --cube X Y

X, Y: m, the cube's centre in the robot's base frame (franky's frame: x forward). It prints
``robot HOST`` (the loopback address the robot server bound; franky-sim takes the first
free one) and ``query PORT`` (a localhost listener answering "cube" with the cube's
[x, y, z] in m and "hand" with the hand body's [x, y, z] (m) and 3x3 rotation, the
physics' own state, in the base frame), then serves until SIGTERM or SIGINT.

One defect of franky-sim 1.0.4 is corrected here, in the simulator rather than the adapter,
because a real robot does not have it: the reported O_T_EE is the pose of the *commanded*
joints, since the robot's kinematics() returns pinocchio's frame placement by reference and
the next call (for the commanded joints) overwrites it. Returning a copy makes O_T_EE the
measured pose, as libfranka reports it on a real arm.
"""

from __future__ import annotations

import argparse
import signal
import sys
import threading
import xml.etree.ElementTree as ET
from multiprocessing.connection import Listener
from types import FrameType

import franky_sim
import numpy as np
import pinocchio as pin
from franky_sim.mujoco_simulator import MujocoSimulator

AUTHKEY = b"trajgen-franky-sim"
CUBE_HALF = 0.02  # m, a 4 cm cube
CUBE_MASS = 0.1  # kg

_kinematics = franky_sim.BaseRobot.kinematics


def _measured_kinematics(self: franky_sim.BaseRobot, q: np.ndarray) -> pin.SE3:
    return pin.SE3(_kinematics(self, q))


franky_sim.BaseRobot.kinematics = _measured_kinematics  # type: ignore[method-assign]


def _add_cube(sim: MujocoSimulator, x: float, y: float) -> None:
    body = ET.SubElement(sim.worldbody, "body", name="cube", pos=f"{x} {y} {CUBE_HALF}")
    ET.SubElement(body, "freejoint", name="cube_joint")
    ET.SubElement(
        body,
        "geom",
        type="box",
        size=f"{CUBE_HALF} {CUBE_HALF} {CUBE_HALF}",
        mass=str(CUBE_MASS),
        friction="1.5 0.02 0.001",
        condim="4",
        rgba="0.8 0.2 0.2 1",
    )


def _serve_queries(listener: Listener, sim: MujocoSimulator) -> None:
    while True:
        try:
            conn = listener.accept()
        except OSError:
            return
        with conn:
            while True:
                try:
                    request = conn.recv()
                except (EOFError, OSError):
                    break
                data, model = sim.data, sim.model
                if request == "cube":
                    body = model.body("cube").id
                    conn.send([float(v) for v in data.xpos[body]])
                elif request == "hand":
                    body = model.body("robot0_hand").id
                    conn.send(([float(v) for v in data.xpos[body]], data.xmat[body].tolist()))
                else:
                    conn.send(None)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cube", nargs=2, type=float, default=(0.5, 0.25), metavar=("X", "Y"))
    args = parser.parse_args()

    def _stop(_sig: int, _frame: FrameType | None) -> None:
        raise KeyboardInterrupt

    signal.signal(signal.SIGTERM, _stop)
    with MujocoSimulator() as sim:
        sim.add_robot()
        _add_cube(sim, *args.cube)
        with franky_sim.SimulationServer(sim) as server:
            robot = sim.robots[0]
            listener = Listener(("127.0.0.1", 0), authkey=AUTHKEY)
            threading.Thread(target=_serve_queries, args=(listener, sim), daemon=True).start()
            print(f"robot {robot.hostname}", flush=True)
            print(f"query {listener.address[1]}", flush=True)
            try:
                server.run_forever()
            except KeyboardInterrupt:
                pass
            finally:
                listener.close()
    sys.exit(0)


if __name__ == "__main__":
    main()
