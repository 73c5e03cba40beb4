"""Small helpers shared by the fmpy tests: a thin slave wrapper and the analytic model."""
import numpy as np
from fmpy.fmi2 import FMU2Slave

# docs/interface.md §2 / paper eq. 23, typed in here independently of models/arm.toml.
ARM = {
    (0, 0): ([0.16, 14.51, 578.2, 1.392e4, 2.26e5, 2.58e6, 2.09e7, 1.17e8, 4.21e8, 7.6e8],
             [5.25e-5, 0.01463, 0.91, 31.2, 714.1, 1.19e4, 1.45e5, 1.4e6, 1.01e7, 5.7e7, 2.3e8, 5.9e8, 7.6e8]),
    (0, 1): ([-0.022, -3.24, -88.3, -1347, -1.06e4, -4.52e4, 0, 0],
             [5.25e-5, 0.014, 0.72, 20, 363, 4645, 4.3e4, 2.9e5, 1.4e6, 4.18e6, 6.323e6]),
    (1, 0): ([-0.16, -8.7, -194, -2498, -1.78e4, -6.64e4, 0, 0],
             [5.25e-5, 0.014, 0.67, 17.9, 316, 3963, 3.6e4, 2.42e5, 1.1e6, 3.5e6, 5.3e6]),
    (1, 1): ([0.027, 4.95, 264, 7394, 1.3e5, 1.69e6, 1.5e7, 9.4e7, 3.8e8, 7.6e8],
             [5.25e-5, 0.014, 0.9, 31, 714.1, 1.19e4, 1.48e5, 1.4e6, 1.04e7, 5.7e7, 2.3e8, 5.9e8, 7.6e8]),
}
Y_START = (-40.019487185716294, 95.07413519068092)


def step_response(i, j, t):
    """Unit-step response of G_ij at times t (0 for t < 0), from partial fractions.

    The polynomials are frequency-scaled by 16 (s = 16 s') before rooting, which only
    improves the conditioning of np.roots; poles and residues are scaled back exactly.
    Poles of the identified model are distinct, so G(s) = sum r_k / (s - p_k) and the
    step response is sum (r_k / p_k) (exp(p_k t) - 1).
    """
    num, den = (np.array(c, dtype=float) for c in ARM[(i, j)])
    n = len(den) - 1
    w = 16.0
    den_s = den * w ** np.arange(n, -1, -1)
    num_p = np.concatenate([np.zeros(n + 1 - len(num)), num]) * w ** np.arange(n, -1, -1)
    num_s, den_s = num_p / den_s[0], den_s / den_s[0]
    poles = np.roots(den_s)
    assert np.min(np.abs(poles[:, None] - poles[None, :]) + np.eye(n) * 1e9) > 1e-6, "poles not distinct"
    dden = np.polyder(den_s)
    res = np.polyval(num_s, poles) / np.polyval(dden, poles)
    # back to seconds: G(s) = sum (w r') / (s - w p')
    p, r = w * poles, w * res
    t = np.asarray(t, dtype=float)
    tt = np.maximum(t, 0.0)
    y = np.real(np.sum((r / p)[None, :] * (np.exp(np.outer(tt, p)) - 1.0), axis=1))
    return np.where(t >= 0.0, y, 0.0)


def dc_gain():
    """G(0) of the 2x2 model."""
    return np.array([[ARM[(i, j)][0][-1] / ARM[(i, j)][1][-1] for j in range(2)] for i in range(2)])


class Slave:
    """An FMU2Slave instance with name-based access."""

    def __init__(self, unpacked, name="inst", logger=None, **kwargs):
        self.u = unpacked
        md = unpacked.md
        self.fmu = FMU2Slave(guid=md.guid, unzipDirectory=unpacked.dir,
                             modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name, **kwargs)
        if logger is None:
            self.fmu.instantiate()
        else:
            self.fmu.instantiate(callbacks=logger)
        self.t = 0.0

    def set(self, **values):
        for name, value in values.items():
            var = self.u.var[name]
            vr = [var.valueReference]
            if var.type == "Real":
                self.fmu.setReal(vr, [float(value)])
            elif var.type == "Integer":
                self.fmu.setInteger(vr, [int(value)])
            elif var.type == "Boolean":
                self.fmu.setBoolean(vr, [bool(value)])
            else:
                self.fmu.setString(vr, [str(value)])

    def get(self, *names):
        out = []
        for name in names:
            var = self.u.var[name]
            vr = [var.valueReference]
            if var.type == "Real":
                out.append(self.fmu.getReal(vr)[0])
            elif var.type == "Integer":
                out.append(self.fmu.getInteger(vr)[0])
            elif var.type == "Boolean":
                out.append(self.fmu.getBoolean(vr)[0])
            else:
                out.append(self.fmu.getString(vr)[0])
        return out if len(out) > 1 else out[0]

    def init(self, start=0.0, stop=None, **params):
        self.set(**params)
        self.fmu.setupExperiment(startTime=start, stopTime=stop)
        self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()
        self.t = start

    def step(self, h):
        self.fmu.doStep(currentCommunicationPoint=self.t, communicationStepSize=h)
        self.t += h

    def free(self):
        self.fmu.terminate()
        self.fmu.freeInstance()


def refused_at_initialization(unpacked, params):
    """Instantiate, set `params`, initialize: fmi2ExitInitializationMode must fail.
    Returns the logged error messages and the whole log as text."""
    from fmpy.fmi1 import FMICallException
    rec = LogRecorder()
    s = Slave(unpacked, "bad", logger=rec.callbacks)
    s.set(**params)
    s.fmu.setupExperiment(startTime=0.0)
    s.fmu.enterInitializationMode()
    try:
        s.fmu.exitInitializationMode()
    except FMICallException:
        pass
    else:
        raise AssertionError(f"initialization with {params} succeeded")
    finally:
        s.fmu.freeInstance()
    return [m for status, _, m in rec.messages if status == 3], rec.text()


def run_plant(slave, inputs, h, n, outputs=("y1", "y2")):
    """Step `slave` n times with step h; `inputs(t)` returns a dict of input values held
    over [t, t+h]. Returns times and an (n+1) x len(outputs) array of outputs."""
    ts, ys = [slave.t], [slave.get(*outputs)]
    for k in range(n):
        t = slave.t
        slave.set(**inputs(t))
        slave.step(h)
        ts.append(slave.t)
        ys.append(slave.get(*outputs))
    return np.array(ts), np.array(ys)


# fmpy's native logger proxy (fmpy.logging.addLoggerProxy) keeps the Python logger of the
# callbacks it was last given in one global, and every proxied instance in the process,
# fmpy's default callbacks' included, logs through it: a recorder whose callback was freed
# while the proxy still pointed at it made the next FMU message call freed memory (a
# segmentation fault in tests/test_logger_proxy.py's script). Every recorder is therefore
# kept for the whole session.
_LIVE_RECORDERS = []


class LogRecorder:
    """An fmpy logger callback that keeps the messages (alive for the whole process, see
    _LIVE_RECORDERS)."""

    def __init__(self):
        _LIVE_RECORDERS.append(self)
        self.messages = []
        from fmpy.fmi2 import fmi2CallbackLoggerTYPE, fmi2CallbackFunctions, fmi2CallbackAllocateMemoryTYPE, \
            fmi2CallbackFreeMemoryTYPE, fmi2StepFinishedTYPE

        def log(env, name, status, category, message):
            self.messages.append((status, category.decode(), message.decode()))

        self._logger = fmi2CallbackLoggerTYPE(log)
        self.callbacks = fmi2CallbackFunctions()
        self.callbacks.logger = self._logger
        self.callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(0)
        self.callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(0)
        self.callbacks.stepFinished = fmi2StepFinishedTYPE(0)
        # fmpy's native proxy formats the printf-style message ("%s", msg) before Python
        from fmpy.logging import addLoggerProxy
        from ctypes import byref
        addLoggerProxy(byref(self.callbacks))

    def text(self):
        return "\n".join(m for _, _, m in self.messages)
