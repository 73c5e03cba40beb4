"""The closed loop ArmPlant + PrcController in a 20-line fmpy master (FMU2Slave), with the
semantics of `cosim run systems/arm_prc.toml`: one exchange in initialization mode, then
at every t_k: exchange outputs -> inputs, record, doStep(t_k, h) on both FMUs."""
import tempfile

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

from common import FMU_DIR, RESULTS, period_rms, savefig

LOOP = [("ArmPlant", "y1", "PrcController", "y1"), ("ArmPlant", "y2", "PrcController", "y2"),
        ("PrcController", "u1", "ArmPlant", "u1"), ("PrcController", "u2", "ArmPlant", "u2")]
RECORD = [("ArmPlant", "y1"), ("ArmPlant", "y2"), ("PrcController", "u1"), ("PrcController", "u2"),
          ("PrcController", "r1"), ("PrcController", "r2")]


def simulate(params=None, stop=60.0, h=0.05):
    """params: {"Component.variable": Real value}. Returns {"time", "Component.var": array}."""
    # The FMUs are unpacked into a folder removed afterwards (fmpy's extract() alone would
    # leave a folder in the temp dir on every call).
    with tempfile.TemporaryDirectory(prefix="closed_loop_fmpy-") as unpacked:
        return _simulate(unpacked, params, stop, h)


def _simulate(unpacked, params, stop, h):
    fmus, vr = {}, {}
    for name in ("ArmPlant", "PrcController"):                  # --- the 20-line master
        md = read_model_description(str(FMU_DIR / f"{name}.fmu"))
        vr.update({f"{name}.{v.name}": v.valueReference for v in md.modelVariables})
        unzipdir = extract(str(FMU_DIR / f"{name}.fmu"), unzipdir=f"{unpacked}/{name}")
        fmus[name] = FMU2Slave(guid=md.guid, unzipDirectory=unzipdir,
                               modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
        fmus[name].instantiate()
    for path, value in (params or {}).items():
        fmus[path.split(".")[0]].setReal([vr[path]], [float(value)])
    exchange = lambda: [fmus[b].setReal([vr[f"{b}.{bv}"]], fmus[a].getReal([vr[f"{a}.{av}"]]))
                        for a, av, b, bv in LOOP]
    for f in fmus.values():
        f.setupExperiment(startTime=0.0, stopTime=stop)
        f.enterInitializationMode()
    exchange()                                                   # initialize with connected inputs
    for f in fmus.values():
        f.exitInitializationMode()
    n = int(round(stop / h))
    out = {f"{c}.{v}": np.empty(n + 1) for c, v in RECORD}
    for k in range(n + 1):
        exchange()
        for c, v in RECORD:
            out[f"{c}.{v}"][k] = fmus[c].getReal([vr[f"{c}.{v}"]])[0]
        if k < n:
            for f in fmus.values():
                f.doStep(currentCommunicationPoint=k * h, communicationStepSize=h)
    for f in fmus.values():
        f.terminate()
        f.freeInstance()
    out["time"] = h * np.arange(n + 1)
    return out


def main(out_dir):
    res = simulate()
    fig, ax = plt.subplots(figsize=(8, 4.5))
    ax.plot(res["time"], res["ArmPlant.y1"] - res["PrcController.r1"], color="tab:blue", label="e1 = y1 - r1")
    ax.plot(res["time"], res["ArmPlant.y2"] - res["PrcController.r2"], color="tab:orange", label="e2 = y2 - r2")
    ax.set(xlabel="t [s]", ylabel="tracking error [deg]", title="Closed loop, 20-line fmpy master (Table 1)")
    ax.grid(True)
    ax.legend()
    res["png"] = savefig(fig, out_dir, "closed_loop_fmpy.png")
    plt.close(fig)
    res["rms_last_period"] = (period_rms(res, 1, 2), period_rms(res, 2, 2))
    return res


if __name__ == "__main__":
    print("last-period RMS e1, e2 [deg]:", main(RESULTS)["rms_last_period"])
