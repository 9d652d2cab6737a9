"""The Rust RATFC (TFCMAC) controller on MuJoCo's simulation of the Panda.

Loads the shipped Panda URDF (crates/robot-dynamics/robots/panda.urdf) into
MuJoCo with the options that make MuJoCo's model the one `sim` simulates
(see `load_model`), runs `ratfc.Controller` at 1 kHz on it for the first
5 s of crates/sim/scenarios/panda.toml's trajectory, and prints the
tracking RMSE next to the same controller's in our own simulator
(`ratfc.run` on a 5 s copy of the scenario).

Run from the repository root, after the README's Python set-up:

    .venv/bin/python crates/python/examples/mujoco_panda.py [--controller tfcmac] [--duration 5]
"""

from __future__ import annotations

import argparse
import re
import tempfile
import time
import tomllib
from pathlib import Path

import mujoco
import numpy as np

import ratfc

ROOT = Path(__file__).resolve().parents[3]
SCENARIO = ROOT / "crates" / "sim" / "scenarios" / "panda.toml"
URDF = ROOT / "crates" / "robot-dynamics" / "robots" / "panda.urdf"

# MuJoCo's URDF compiler options (a <mujoco> extension element): the fixed
# hand is fused into panda_link7 as `sim` merges it, there are no meshes to
# load, and the URDF inertias are taken as they are (balanceinertia would
# change a non-physical one; ours are physical, and `sim` refuses the rest).
COMPILER = '<mujoco><compiler discardvisual="true" fusestatic="true" balanceinertia="false"/></mujoco>'


def scenario_table(path: Path = SCENARIO) -> dict:
    """The scenario file as a dict (panda.toml extends nothing)."""
    return tomllib.loads(path.read_text())


def load_model(urdf: Path = URDF, scenario: dict | None = None) -> mujoco.MjModel:
    """The URDF as a MuJoCo model with the plant of `sim`'s scenario:

    - timestep 1 ms and MuJoCo's RK4, as the scenario's `rk4`, one step per
      sample (`substeps = 1`), the torque held over the step;
    - gravity (0, 0, -9.81), `sim`'s URDF default;
    - no armature (MuJoCo would add it to the diagonal of M; `sim` has
      none), joint damping = the scenario's viscous friction `b` (the URDF's
      `damping`), no frictionloss (the scenario has no Coulomb friction);
    - no contacts and no joint-limit constraints (`sim` has neither; the
      reference stays inside the limits).
    """
    scenario = scenario if scenario is not None else scenario_table()
    text = re.sub(r"(<robot\b[^>]*>)", r"\1" + COMPILER, urdf.read_text(), count=1)
    model = mujoco.MjModel.from_xml_string(text)
    model.opt.timestep = scenario["sample_time"]
    model.opt.integrator = mujoco.mjtIntegrator.mjINT_RK4
    model.opt.gravity[:] = [0.0, 0.0, -9.81]
    model.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT | mujoco.mjtDisableBit.mjDSBL_LIMIT
    model.dof_armature[:] = 0.0
    model.dof_damping[:] = scenario["plant"]["friction"]["viscous"]["b"]
    model.dof_frictionloss[:] = 0.0
    return model


def closed_loop(controller: str = "tfcmac", duration: float = 5.0, scenario_path: Path = SCENARIO) -> dict:
    """`controller` of the scenario on MuJoCo for `duration` s at the
    scenario's sample time: at each sample t_k = k T_s (k = 0..N) the
    controller reads MuJoCo's q, q̇ and the scenario's reference, its
    torque (clipped to `faults.torque_limit`, as `sim` clips it) is applied
    through qfrc_applied for one step. Returns the per-joint position RMSE
    over the N + 1 samples, the error trace and the wall time."""
    scenario = scenario_table(scenario_path)
    model = load_model(scenario=scenario)
    data = mujoco.MjData(model)
    ctrl = ratfc.Controller.from_scenario(scenario_path, controller)
    ref = ratfc.Reference.from_scenario(scenario_path)
    ts = scenario["sample_time"]
    steps = round(duration / ts)
    limit = np.array(scenario["faults"]["torque_limit"])
    bound = scenario["faults"]["error_bound"]
    data.qpos[:] = scenario["initial_state"]["q"]
    data.qvel[:] = scenario["initial_state"]["dq"]
    errors = np.empty((steps + 1, model.nv))
    tau = np.zeros(model.nv)
    start = time.perf_counter()
    for k in range(steps + 1):
        t = k * ts
        q, qd = data.qpos.copy(), data.qvel.copy()
        q_des, qd_des, qdd_des = ref.sample(t)
        errors[k] = q_des - q
        if np.abs(errors[k]).max() > bound:
            raise RuntimeError(f"|e| > {bound} rad at t = {t:.3f} s on MuJoCo")
        if k == steps:
            break
        ctrl.update(t, q, qd, q_des, qd_des, qdd_des, out=tau)
        data.qfrc_applied[:] = np.clip(tau, -limit, limit)
        mujoco.mj_step(model, data)
    wall = time.perf_counter() - start
    return {"rmse_q": np.sqrt(np.mean(errors**2, axis=0)), "e": errors, "wall_s": wall}


def ours(controller: str = "tfcmac", duration: float = 5.0, scenario_path: Path = SCENARIO) -> dict:
    """The same controller in our own simulator, on a copy of the scenario
    cut to `duration` s."""
    with tempfile.TemporaryDirectory() as tmp:
        short = Path(tmp) / "panda-short.toml"
        short.write_text(f'extends = "{scenario_path.as_posix()}"\nduration = {duration}\n')
        return ratfc.run(short, controller)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--controller", default="tfcmac")
    parser.add_argument("--duration", type=float, default=5.0)
    args = parser.parse_args()
    mj = closed_loop(args.controller, args.duration)
    sim = ours(args.controller, args.duration)
    print(f"{args.controller} on the Panda, {args.duration} s at 1 kHz (MuJoCo {mujoco.__version__})")
    print(f"{'joint':>6} {'RMSE MuJoCo (rad)':>18} {'RMSE sim (rad)':>15} {'ratio':>7}")
    for j, (a, b) in enumerate(zip(mj["rmse_q"], sim["metrics"]["rmse_q"])):
        print(f"{j + 1:>6} {a:>18.6g} {b:>15.6g} {a / b:>7.4f}")
    print(f"closed loop on MuJoCo: {mj['wall_s']:.2f} s wall for {args.duration} s simulated")


if __name__ == "__main__":
    main()
