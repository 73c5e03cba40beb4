"""The test helpers' log recorders and fmpy's native logger proxy.

fmpy.logging.addLoggerProxy keeps the Python logger it was last given in one global of a
native library, and every proxied FMU instance in the process logs through it (fmpy's own
default callbacks are proxied when fmpy.fmi2 is imported). A recorder whose ctypes
callback is freed while the proxy still points at it makes the next message of any such
instance call freed memory. tests/fmu_helpers.py keeps every
LogRecorder alive for the process; this checks, in a process of its own, that a recorder
dropped by its test no longer takes the process down (with recorders freed as before, the
same script died with a segmentation fault in every run).
"""
import subprocess
import sys
import textwrap

from conftest import ROOT, fmu_path

SCRIPT = textwrap.dedent("""
    import gc, sys
    sys.path.insert(0, {tests!r})
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave
    from fmu_helpers import LogRecorder

    held = LogRecorder()
    del held
    gc.collect()
    junk = [bytearray(64) for _ in range(20000)]  # the freed memory is handed out again
    fmu = {fmu!r}
    md = read_model_description(fmu)
    unzipped = extract(fmu, unzipdir={unzip!r})
    vr = md.modelVariables[0].valueReference
    for _ in range(200):
        # fmpy's default callbacks: their messages go through the proxy's global logger
        s = FMU2Slave(guid=md.guid, unzipDirectory=unzipped,
                      modelIdentifier=md.coSimulation.modelIdentifier, instanceName="x")
        s.instantiate(loggingOn=True)
        try:
            s.setReal([vr], [float("nan")])  # refused, with an error message
        except Exception:
            pass
        s.freeInstance()
    print("ok")
""")


def run(tmp_path):
    script = tmp_path / "proxy.py"
    script.write_text(SCRIPT.format(tests=str(ROOT / "tests"), fmu=str(fmu_path("ArmPlant")),
                                    unzip=str(tmp_path / "unzipped")))
    return subprocess.run([sys.executable, str(script)], capture_output=True, text=True,
                          timeout=120)


def test_a_dropped_recorder_leaves_fmu_messages_safe(tmp_path):
    r = run(tmp_path)
    assert r.returncode == 0 and r.stdout.strip() == "ok", (r.returncode, r.stderr[-2000:])

