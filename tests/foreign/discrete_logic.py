"""FMU (a): Integer, Boolean and String inputs and outputs (no Real at all).

Each step from t to t+h (outputs change only in do_step, so an output sampled at t_k is
the state after the step that ended at t_k, whatever the inputs at t_k are -- both the
master that records before the step and fmpy that records after it see the same row):

    counter <- counter + inc                      (Integer)
    toggle  <- toggle XOR flag                    (Boolean: flips while flag is true)
    both    <- flag AND (counter is even)         (Boolean, with the new counter)
    label   <- word + "#" + str(counter)          (String, with the new counter)
"""
from pythonfmu import Boolean, DefaultExperiment, Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, String


class DiscreteLogic(Fmi2Slave):
    author = "prc-fmu tests"
    description = "Integer/Boolean/String inputs and outputs"
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=1.0, step_size=0.1)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.inc = 0
        self.flag = False
        self.word = ""
        self.counter = 0
        self.toggle = False
        self.both = False
        self.label = ""
        d = Fmi2Variability.discrete
        self.register_variable(Integer("inc", causality=Fmi2Causality.input, variability=d))
        self.register_variable(Boolean("flag", causality=Fmi2Causality.input, variability=d))
        self.register_variable(String("word", causality=Fmi2Causality.input, variability=d))
        self.register_variable(Integer("counter", causality=Fmi2Causality.output, variability=d))
        self.register_variable(Boolean("toggle", causality=Fmi2Causality.output, variability=d))
        self.register_variable(Boolean("both", causality=Fmi2Causality.output, variability=d))
        self.register_variable(String("label", causality=Fmi2Causality.output, variability=d))

    def do_step(self, current_time, step_size):
        self.counter += int(self.inc)
        self.toggle = bool(self.toggle) != bool(self.flag)
        self.both = bool(self.flag) and self.counter % 2 == 0
        self.label = f"{self.word}#{self.counter}"
        return True
