"""FMU (c): a fixed-step FMU. Built with `pythonfmu build --no-variable-step`, which is how
pythonfmu 0.7 sets canHandleVariableCommunicationStepSize="false" (there is no class
attribute for it; FmuBuilder.build_FMU(..., canHandleVariableCommunicationStepSize=False)
is the same from Python).

It also enforces it: a step of any other size than the first one fails (do_step returns
False, which pythonfmu reports as fmi2Discard, with an error logged), so a master that
ignored the flag and took a short last step would fail at run time (exit 1) instead of
refusing up front (exit 2).

    y <- y + h * u,   n <- n + 1
"""
from pythonfmu import DefaultExperiment, Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real
from pythonfmu.enums import Fmi2Status


class FixedStep(Fmi2Slave):
    author = "prc-fmu tests"
    description = "fixed communication step size"
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=1.0, step_size=0.1)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.u = 1.0
        self.y = 0.0
        self.n = 0
        self.h = None
        self.register_variable(Real("u", causality=Fmi2Causality.input, variability=Fmi2Variability.continuous))
        self.register_variable(Real("y", causality=Fmi2Causality.output, variability=Fmi2Variability.continuous))
        self.register_variable(Integer("n", causality=Fmi2Causality.output, variability=Fmi2Variability.discrete))

    def do_step(self, current_time, step_size):
        if self.h is None:
            self.h = step_size
        elif abs(step_size - self.h) > 1e-12 * self.h:
            self.log(f"step size {step_size!r} differs from {self.h!r}", Fmi2Status.error)
            return False
        self.y += step_size * self.u
        self.n += 1
        return True
