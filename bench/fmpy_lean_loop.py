"""The leanest fmpy master of the default system, the Python baseline of bench/cosim_vs_fmpy.py.

ArmPlant.fmu + PrcController.fmu (target/fmu/), FMU defaults (Table 1), one hour of 72 000
steps of h = 0.05. fmpy loads and instantiates the FMUs (fmpy.fmi2.FMU2Slave); the loop then
calls the FMUs' C functions through fmpy's ctypes bindings directly, with preallocated
buffers, and does per communication point t_k exactly what tests/fmpy_master.py does:

    get the 6 Real outputs: plant y1, y2; controller u1, u2, r1, r2   (2 fmi2GetReal)
    set the 4 inputs: plant u1, u2 <- controller u1, u2;
                      controller y1, y2 <- plant y1, y2               (2 fmi2SetReal)
    record time and the 6 outputs into preallocated numpy arrays
    fmi2DoStep(t_k, h) on both, t_k = k*h                               (2 fmi2DoStep)

with one exchange in initialization mode first (as fmpy_master and cosim do), then writes a
CSV and prints the wall time of the loop. Value references come from the model descriptions.

Usage: python bench/fmpy_lean_loop.py [--fmu-dir DIR] [--stop-time T] [--step H] [--out CSV]
"""
import argparse
import pathlib
import tempfile
import time

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave, fmi2Real, fmi2ValueReference

ROOT = pathlib.Path(__file__).resolve().parent.parent
PLANT_IN, PLANT_OUT = ["u1", "u2"], ["y1", "y2"]
CTRL_IN, CTRL_OUT = ["y1", "y2"], ["u1", "u2", "r1", "r2"]
COLUMNS = ["time", "ArmPlant.y1", "ArmPlant.y2", "PrcController.u1", "PrcController.u2",
           "PrcController.r1", "PrcController.r2"]


class Lean:
    """An instantiated FMU and its raw fmi2 functions (fmpy's ctypes function objects, without
    fmpy's per-call wrapper, so the status is checked here)."""

    def __init__(self, fmu, tmp, inputs, outputs):
        self.md = read_model_description(str(fmu))
        vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.slave = FMU2Slave(guid=self.md.guid, unzipDirectory=extract(str(fmu), unzipdir=tmp),
                               modelIdentifier=self.md.coSimulation.modelIdentifier,
                               instanceName=self.md.coSimulation.modelIdentifier)
        self.slave.instantiate()
        self.c = self.slave.component
        fn = self.slave._functions
        self.get_real, self.set_real, self.do_step = fn["fmi2GetReal"], fn["fmi2SetReal"], fn["fmi2DoStep"]
        self.in_vr = (fmi2ValueReference * len(inputs))(*[vr[n] for n in inputs])
        self.out_vr = (fmi2ValueReference * len(outputs))(*[vr[n] for n in outputs])
        self.n_in, self.n_out = len(inputs), len(outputs)
        self.out = (fmi2Real * len(outputs))()  # the outputs, read into here every step
        self.out_np = np.ctypeslib.as_array(self.out)  # a numpy view of the same memory

    def free(self):
        self.slave.terminate()
        self.slave.freeInstance()


def check(status, what):
    if status > 1:  # fmi2OK = 0, fmi2Warning = 1
        raise RuntimeError(f"{what} returned status {status}")


def lean_loop(fmu_dir, stop=3600.0, h=0.05, start=0.0):
    """Run the default system; returns ({column: array}, wall time of the loop in s)."""
    fmu_dir = pathlib.Path(fmu_dir)
    with tempfile.TemporaryDirectory() as tmp:
        plant = Lean(fmu_dir / "ArmPlant.fmu", f"{tmp}/p", PLANT_IN, PLANT_OUT)
        ctrl = Lean(fmu_dir / "PrcController.fmu", f"{tmp}/c", CTRL_IN, CTRL_OUT)
        try:
            return _run(plant, ctrl, start, stop, h)
        finally:
            plant.free()
            ctrl.free()


def _run(plant, ctrl, start, stop, h):
    n = int(round((stop - start) / h))
    for f in (plant, ctrl):
        f.slave.setupExperiment(startTime=start, stopTime=stop)
        f.slave.enterInitializationMode()
    pg, ps, pd, pc = plant.get_real, plant.set_real, plant.do_step, plant.c
    cg, cs, cd, cc = ctrl.get_real, ctrl.set_real, ctrl.do_step, ctrl.c
    pvr, pin, py, pyn = plant.out_vr, plant.in_vr, plant.out, plant.out_np
    cvr, cin, cu, cun = ctrl.out_vr, ctrl.in_vr, ctrl.out, ctrl.out_np

    def exchange():
        # all outputs first, then all inputs (Jacobi): the controller's first two outputs are
        # u1, u2, so its output buffer is the plant's input buffer as it is (nvr = 2)
        check(pg(pc, pvr, 2, py), "ArmPlant fmi2GetReal")
        check(cg(cc, cvr, 4, cu), "PrcController fmi2GetReal")
        check(ps(pc, pin, 2, cu), "ArmPlant fmi2SetReal")
        check(cs(cc, cin, 2, py), "PrcController fmi2SetReal")

    exchange()  # in initialization mode
    for f in (plant, ctrl):
        f.slave.exitInitializationMode()

    times = start + h * np.arange(n + 1)
    rec = np.empty((n + 1, 6))
    t0 = time.perf_counter()
    for k in range(n + 1):
        exchange()
        rec[k, :2] = pyn
        rec[k, 2:] = cun
        if k == n:
            break
        t = times[k]
        check(pd(pc, t, h, 1), f"ArmPlant fmi2DoStep at t = {t}")
        check(cd(cc, t, h, 1), f"PrcController fmi2DoStep at t = {t}")
    wall = time.perf_counter() - t0
    data = {"time": times}
    for j, name in enumerate(COLUMNS[1:]):
        data[name] = rec[:, j]
    return data, wall


def write_csv(path, data):
    np.savetxt(path, np.column_stack([data[c] for c in COLUMNS]), delimiter=",", fmt="%.17g",
               header=",".join(COLUMNS), comments="")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--fmu-dir", default=ROOT / "target" / "fmu", type=pathlib.Path)
    ap.add_argument("--stop-time", default=3600.0, type=float)
    ap.add_argument("--step", default=0.05, type=float)
    ap.add_argument("--out", default=ROOT / "results" / "fmpy_lean_loop.csv", type=pathlib.Path)
    a = ap.parse_args()
    t0 = time.perf_counter()
    data, loop = lean_loop(a.fmu_dir, a.stop_time, a.step)
    a.out.parent.mkdir(parents=True, exist_ok=True)
    write_csv(a.out, data)
    total = time.perf_counter() - t0
    print(f"{len(data['time']) - 1} steps of h = {a.step}: loop {loop * 1e3:.0f} ms, "
          f"end to end (load, loop, CSV) {total * 1e3:.0f} ms -> {a.out}")


if __name__ == "__main__":
    main()
