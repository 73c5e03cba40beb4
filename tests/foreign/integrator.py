"""FMU (b): a discrete-time integrator with a TUNABLE gain; variable steps allowed.

    x(start) = x0                       (x0: fixed parameter, set with --start-value)
    x <- x + h * gain * u               (each step from t to t+h, u held at its value at t)
    t_end <- t + h,  last_h <- h        (what the master passed to fmi2DoStep)

gain is a parameter of variability tunable: a master may change it between steps.
Outputs change only in do_step (no direct feedthrough).
"""
from pythonfmu import DefaultExperiment, Fmi2Causality, Fmi2Slave, Fmi2Variability, Real


class Integrator(Fmi2Slave):
    author = "prc-fmu tests"
    description = "x += h * gain * u, gain tunable"
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=2.0, step_size=0.1)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.u = 0.0
        self.gain = 1.0
        self.x0 = 0.0
        self.x = 0.0
        self.t_end = 0.0
        self.last_h = 0.0
        self.register_variable(Real("u", causality=Fmi2Causality.input, variability=Fmi2Variability.continuous))
        self.register_variable(Real("gain", causality=Fmi2Causality.parameter, variability=Fmi2Variability.tunable))
        self.register_variable(Real("x0", causality=Fmi2Causality.parameter, variability=Fmi2Variability.fixed))
        self.register_variable(Real("x", causality=Fmi2Causality.output, variability=Fmi2Variability.continuous))
        self.register_variable(Real("t_end", causality=Fmi2Causality.output, variability=Fmi2Variability.discrete))
        self.register_variable(Real("last_h", causality=Fmi2Causality.output, variability=Fmi2Variability.discrete))

    def exit_initialization_mode(self):
        self.x = self.x0
        self.t_end = 0.0

    def do_step(self, current_time, step_size):
        self.x += step_size * self.gain * self.u
        self.t_end = current_time + step_size
        self.last_h = step_size
        return True
