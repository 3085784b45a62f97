"""A plain pythonfmu FMU with outputs of every FMI 2.0 numeric type, for tests of recording and result files.

`TypedOutputs` (direct feedthrough, declared in mixed type order so that fmpy's grouping by type shows): after k
steps and with inputs u (Real), n (Integer), b (Boolean)

    count (Integer)     = 3k - 7 + n        negative at first
    y (Real)            = 0.5k + u
    on (Boolean)        = (k odd) != b
    mode (Enumeration)  = 1 + k mod 3       items off = 1, on = 2, boost = 3 (TypeDefinitions added to the XML)
    pos,x (Real)        = -0.1k             a name with a comma
    big (Integer)       = 2**31 - 1 - k     the largest 32-bit Integer at first

and a Real parameter named `time` (a variable of the FMU, not the simulation time). pythonfmu 0.7.0 has no
Enumeration variable: `mode` is registered as an Integer and turned into an Enumeration in to_xml (FMI 2.0 reads
and writes Enumerations with fmi2GetInteger / fmi2SetInteger).
"""
from __future__ import annotations

from pathlib import Path

from tests.support.plain_fmus import build_plain_fmu

SCRIPT = '''
from xml.etree.ElementTree import Element

from pythonfmu import Boolean, Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real

OUT, IN = Fmi2Causality.output, Fmi2Causality.input
DISCRETE, CONTINUOUS = Fmi2Variability.discrete, Fmi2Variability.continuous


class TypedOutputs(Fmi2Slave):
    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.k, self.u, self.n, self.b, self.t_param = 0, 0.0, 0, False, 0.5
        self.register_variable(Integer("count", causality=OUT, variability=DISCRETE,
                                       getter=lambda: 3 * self.k - 7 + self.n))
        self.register_variable(Real("y", causality=OUT, variability=CONTINUOUS, getter=lambda: 0.5 * self.k + self.u))
        self.register_variable(Boolean("on", causality=OUT, variability=DISCRETE,
                                       getter=lambda: (self.k % 2 == 1) != self.b))
        self.register_variable(Integer("mode", causality=OUT, variability=DISCRETE, getter=lambda: 1 + self.k % 3))
        self.register_variable(Real("pos,x", causality=OUT, variability=CONTINUOUS, getter=lambda: -0.1 * self.k))
        self.register_variable(Integer("big", causality=OUT, variability=DISCRETE,
                                       getter=lambda: 2 ** 31 - 1 - self.k))
        self.register_variable(Real("u", causality=IN, variability=CONTINUOUS))
        self.register_variable(Integer("n", causality=IN, variability=DISCRETE))
        self.register_variable(Boolean("b", causality=IN, variability=DISCRETE))
        self.register_variable(Real("time", causality=Fmi2Causality.parameter, variability=Fmi2Variability.tunable,
                                    getter=lambda: self.t_param, setter=lambda v: setattr(self, "t_param", v)))

    def do_step(self, current_time, step_size):
        self.k += 1
        return True

    def to_xml(self, model_options=dict()):
        root = super().to_xml(model_options)
        types = Element("TypeDefinitions")
        simple = Element("SimpleType", {"name": "Mode"})
        items = Element("Enumeration")
        for value, name in enumerate(("off", "on", "boost"), start=1):
            items.append(Element("Item", {"name": name, "value": str(value)}))
        simple.append(items)
        types.append(simple)
        children = list(root)
        after = next(i for i, c in enumerate(children) if c.tag not in ("ModelExchange", "CoSimulation",
                                                                         "UnitDefinitions"))
        root.insert(after, types)
        for variable in root.find("ModelVariables"):
            if variable.get("name") == "mode":
                (integer,) = list(variable)
                integer.tag = "Enumeration"
                integer.set("declaredType", "Mode")
        return root
'''

# what TypedOutputs gives after k steps with inputs u, n, b (the closed forms above)
COLUMNS = ("y", "pos,x", "count", "mode", "big", "on")  # fmpy's default order: Reals, Integers, Booleans


def expected(k: int, u: float = 0.0, n: int = 0, b: bool = False) -> dict:
    return {"y": 0.5 * k + u, "pos,x": -0.1 * k, "count": 3 * k - 7 + n, "mode": 1 + k % 3,
            "big": 2 ** 31 - 1 - k, "on": (k % 2 == 1) != b}


def build_typed_fmu(folder: Path, script_name: str) -> Path:
    """TypedOutputs.fmu built into `folder` from a script named `script_name` (unique in the session)."""
    return build_plain_fmu(folder, script_name, SCRIPT)
