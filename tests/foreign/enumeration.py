"""FMU (d): an Enumeration input and output.

pythonfmu 0.7 has no Enumeration variable type and writes no <TypeDefinitions>, so this
script adds both itself: an Integer subclass that writes <Enumeration declaredType=...>
(fmi2Get/SetInteger reach it as an Integer, which is what FMI 2.0 uses for enumerations)
and a to_xml that inserts the type definition where the schema wants it.

    next_level <- level mod 3 + 1     (Low -> Mid -> High -> Low)
    high_steps <- high_steps + (level == High)
"""
from xml.etree.ElementTree import Element, SubElement

from pythonfmu import DefaultExperiment, Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer
from pythonfmu.variables import ScalarVariable

LEVELS = {"Low": 1, "Mid": 2, "High": 3}


class Enumeration(Integer):
    def __init__(self, name, declared_type, **kwargs):
        super().__init__(name, **kwargs)
        self.declared_type = declared_type

    def to_xml(self):
        node = ScalarVariable.to_xml(self)
        attrib = {"declaredType": self.declared_type}
        if self.start is not None:
            attrib["start"] = str(self.start)
        SubElement(node, "Enumeration", attrib)
        return node


class EnumLevels(Fmi2Slave):
    author = "prc-fmu tests"
    description = "Enumeration input and output"
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=1.0, step_size=0.125)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.level = LEVELS["Low"]
        self.next_level = LEVELS["Mid"]
        self.high_steps = 0
        d = Fmi2Variability.discrete
        self.register_variable(Enumeration("level", "Level", causality=Fmi2Causality.input, variability=d))
        self.register_variable(Enumeration("next_level", "Level", causality=Fmi2Causality.output, variability=d))
        self.register_variable(Integer("high_steps", causality=Fmi2Causality.output, variability=d))

    def to_xml(self, model_options=dict()):
        root = super().to_xml(model_options)
        types = Element("TypeDefinitions")
        simple = SubElement(types, "SimpleType", {"name": "Level"})
        enum = SubElement(simple, "Enumeration")
        for name, value in LEVELS.items():
            SubElement(enum, "Item", {"name": name, "value": str(value)})
        # after <CoSimulation>, before <LogCategories> (fmi2ModelDescription.xsd order)
        root.insert(list(root).index(root.find("CoSimulation")) + 1, types)
        return root

    def do_step(self, current_time, step_size):
        self.high_steps += int(self.level == LEVELS["High"])
        self.next_level = self.level % 3 + 1
        return True
