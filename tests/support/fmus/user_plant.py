"""UserPlant: a third party's plant as a user would write it for plain `pythonfmu build` (no plumbing, no guards):
a joint J q'' = tau_cmd - b qd, explicit in time with a symplectic Euler step. Its one addition to pythonfmu's
XML: the outputs depend on no input (no direct feedthrough), which pythonfmu 0.7 does not write; without it every
output counts as depending on every input, and a closed loop is an algebraic loop in initialization."""
from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real


class UserPlant(Fmi2Slave):
    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.J, self.b, self.tau_cmd = 0.5, 0.2, 0.0
        self.q = self.qd = self.q_meas = self.qd_meas = 0.0
        self.register_variable(Real("J", causality=Fmi2Causality.parameter, variability=Fmi2Variability.fixed))
        self.register_variable(Real("b", causality=Fmi2Causality.parameter, variability=Fmi2Variability.fixed))
        self.register_variable(Real("tau_cmd", causality=Fmi2Causality.input, variability=Fmi2Variability.continuous))
        for name in ("q", "qd", "q_meas", "qd_meas"):
            self.register_variable(Real(name, causality=Fmi2Causality.output,
                                        variability=Fmi2Variability.continuous))

    def do_step(self, current_time, step_size):
        self.qd += step_size * (self.tau_cmd - self.b * self.qd) / self.J
        self.q += step_size * self.qd
        self.q_meas, self.qd_meas = self.q, self.qd
        return True

    def to_xml(self, model_options=None):
        from xml.etree.ElementTree import SubElement

        root = super().to_xml(model_options or {})
        names = [v.get("name") for v in root.find("ModelVariables")]
        structure = root.find("ModelStructure")
        for child in list(structure):
            structure.remove(child)
        for group in ("Outputs", "InitialUnknowns"):
            element = SubElement(structure, group)
            for name in ("q", "qd", "q_meas", "qd_meas"):
                SubElement(element, "Unknown", index=str(names.index(name) + 1), dependencies="")
        return root
