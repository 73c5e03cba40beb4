"""A small, general FMI 2.0 co-simulation master on fmpy's FMU2Slave (Jacobi scheme).

At every communication point t_k: read all outputs, set every connected input, record
(outputs at t_k, inputs as set at t_k), then fmi2DoStep(t_k, h) on every component. One
exchange also happens in initialization mode, so FMUs initialize with connected inputs. Communication points are computed as
t_k = start + k*h (no accumulation). This is the reference the Rust master is compared
with, and the loop the controller tests run the two FMUs in.

Usage from a test or script:

    from fmpy_master import Component, cosimulate
    res = cosimulate(
        [Component("ArmPlant", plant_unpacked), Component("PrcController", ctrl_unpacked, {"rob": 1e5})],
        [("ArmPlant.y1", "PrcController.y1"), ("ArmPlant.y2", "PrcController.y2"),
         ("PrcController.u1", "ArmPlant.u1"), ("PrcController.u2", "ArmPlant.u2")],
        step=0.05, stop=60.0,
        record=["ArmPlant.y1", "ArmPlant.y2", "PrcController.u1", "PrcController.u2",
                "PrcController.r1", "PrcController.r2"])
    res["time"], res["ArmPlant.y1"], ...
"""
import numpy as np
from fmpy.fmi2 import FMU2Slave


class Component:
    """One FMU instance of the system: a name, an extracted FMU (conftest.Unpacked or any
    object with .dir and .md) and start values."""

    def __init__(self, name, unpacked, params=None):
        self.name = name
        self.unpacked = unpacked
        self.params = dict(params or {})
        self.slave = None

    def var(self, variable):
        v = {x.name: x for x in self.unpacked.md.modelVariables}.get(variable)
        if v is None:
            raise KeyError(f"{self.name} has no variable {variable!r}")
        return v


def _set(slave, var, value):
    vr = [var.valueReference]
    if var.type == "Real":
        slave.setReal(vr, [float(value)])
    elif var.type == "Integer":
        slave.setInteger(vr, [int(value)])
    elif var.type == "Boolean":
        slave.setBoolean(vr, [bool(value)])
    else:
        slave.setString(vr, [str(value)])


def _get(slave, var):
    vr = [var.valueReference]
    if var.type == "Real":
        return slave.getReal(vr)[0]
    if var.type == "Integer":
        return slave.getInteger(vr)[0]
    if var.type == "Boolean":
        return slave.getBoolean(vr)[0]
    return slave.getString(vr)[0]


def cosimulate(components, connections, step, stop, record, start=0.0, logger=None):
    """Run the system from `start` to `stop` with communication step `step`.

    Returns a dict: "time" and every name in `record` -> numpy array with one entry per
    communication point (including the start and the stop)."""
    by_name = {c.name: c for c in components}

    def resolve(path):
        comp, _, variable = path.partition(".")
        return by_name[comp], by_name[comp].var(variable)

    links = [(resolve(src), resolve(dst)) for src, dst in connections]
    recs = [resolve(p) for p in record]
    n_steps = int(round((stop - start) / step))
    for c in components:
        md = c.unpacked.md
        c.slave = FMU2Slave(guid=md.guid, unzipDirectory=c.unpacked.dir,
                            modelIdentifier=md.coSimulation.modelIdentifier, instanceName=c.name)
        if logger is None:
            c.slave.instantiate()
        else:
            c.slave.instantiate(callbacks=logger)
        for name, value in c.params.items():
            _set(c.slave, c.var(name), value)
        c.slave.setupExperiment(startTime=start, stopTime=stop)
        c.slave.enterInitializationMode()

    def exchange():
        values = [_get(sc.slave, sv) for (sc, sv), _ in links]
        for value, (_, (dc, dv)) in zip(values, links):
            _set(dc.slave, dv, value)

    # initial values through the connections, so every FMU initializes with them
    exchange()
    for c in components:
        c.slave.exitInitializationMode()
    out = {p: np.empty(n_steps + 1) for p in record}
    out["time"] = start + step * np.arange(n_steps + 1)
    try:
        for k in range(n_steps + 1):
            exchange()
            # outputs at t_k and inputs as set at t_k
            for path, (c, v) in zip(record, recs):
                out[path][k] = _get(c.slave, v)
            if k == n_steps:
                break
            t = start + k * step
            for c in components:
                c.slave.doStep(currentCommunicationPoint=t, communicationStepSize=step)
    finally:
        for c in components:
            try:
                c.slave.terminate()
            except Exception:
                pass
            c.slave.freeInstance()
    return out


# The arm + controller loop of docs/interface.md: plant outputs to the controller, its moves back.
LOOP = [("ArmPlant.y1", "PrcController.y1"), ("ArmPlant.y2", "PrcController.y2"),
        ("PrcController.u1", "ArmPlant.u1"), ("PrcController.u2", "ArmPlant.u2")]
DEMO_RECORD = ["ArmPlant.y1", "ArmPlant.y2", "PrcController.u1", "PrcController.u2",
               "PrcController.r1", "PrcController.r2", "PrcController.mu1", "PrcController.mu2",
               "PrcController.qp_status"]


def arm_loop(plant, controller, periods=3, controller_params=None, plant_params=None, step=0.05):
    """The default system: ArmPlant + PrcController for `periods` 20 s periods."""
    return cosimulate([Component("ArmPlant", plant, plant_params), Component("PrcController", controller, controller_params)],
                      LOOP, step=step, stop=20.0 * periods, record=DEMO_RECORD)
