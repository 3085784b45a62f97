"""What write_ssp writes runs in FMPy's simulate_ssp (an independent SSP host): the standard loop, and a chain of
two FMUs written here (plain pythonfmu, one Integer variable declared an Enumeration afterwards) coupled by an
Integer and an Enumeration connection, with a String parameter. Only the connectors in use are declared, each of
the type SSP 1.0 spells; the reader reads back every value the writer wrote.

FMPy 0.3.32 applies no ParameterBinding by itself (the values are passed as its ParameterSet here) and cannot set
or get String variables, so the String parameter reaches the FMU in this master only (checked through its
length)."""
import io
import zipfile

import numpy as np
import pytest
from lxml import etree

from cosim.fmus.standard_loop import standard_closed_loop
from cosim.formats.ssp import read_ssp, write_ssp
from cosim.formats.ssp.namespaces import NS
from cosim.master.execution import SimulationConfig, simulate
from cosim.master.system import Component, Connection, System
from tests.support.plain_fmus import build_plain_fmu

COUNTER = '''
from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real, String


class ModeCounter(Fmi2Slave):
    """count = start_count + mode * (steps taken); mode_out = mode (an Enumeration); label_length = len(label)."""

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.start_count, self.mode, self.label = 0, 1, ""
        self.count, self.mode_out, self.label_length, self.z_back = 0, 1, 0.0, 0.0
        fixed = dict(causality=Fmi2Causality.parameter, variability=Fmi2Variability.fixed)
        self.register_variable(Integer("start_count", **fixed))
        self.register_variable(Integer("mode", **fixed))
        self.register_variable(String("label", **fixed))
        discrete = dict(causality=Fmi2Causality.output, variability=Fmi2Variability.discrete)
        self.register_variable(Integer("count", **discrete))
        self.register_variable(Integer("mode_out", **discrete))
        self.register_variable(Real("label_length", causality=Fmi2Causality.output))
        self.register_variable(Real("z_back", causality=Fmi2Causality.input))

    def exit_initialization_mode(self):
        self.count, self.mode_out, self.label_length = self.start_count, self.mode, float(len(self.label))

    def do_step(self, current_time, step_size):
        self.count += self.mode
        return True
'''
SINK = '''
from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real


class ModeSink(Fmi2Slave):
    """z = 10 n + m over each step, from the inputs at its start; a Real input that nothing drives."""

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.n, self.m, self.z, self.spare = 0, 1, 0.0, 0.0
        discrete = dict(causality=Fmi2Causality.input, variability=Fmi2Variability.discrete)
        self.register_variable(Integer("n", **discrete))
        self.register_variable(Integer("m", **discrete))
        self.register_variable(Real("spare", causality=Fmi2Causality.input))
        self.register_variable(Real("z", causality=Fmi2Causality.output))

    def do_step(self, current_time, step_size):
        self.z = 10.0 * self.n + self.m
        return True
'''
MODE = (b'<TypeDefinitions><SimpleType name="Mode"><Enumeration><Item name="slow" value="1"/>'
        b'<Item name="fast" value="2"/></Enumeration></SimpleType></TypeDefinitions>')


def with_enumerations(fmu, names) -> None:
    """Declare the Integer variables `names` of the FMU as Enumerations of type Mode (slow = 1, fast = 2)."""
    with zipfile.ZipFile(fmu) as archive:
        members = {n: archive.read(n) for n in archive.namelist()}
    xml = members["modelDescription.xml"].replace(b"\t<LogCategories>", MODE + b"\n\t<LogCategories>", 1)
    for name in names:
        head = f'<ScalarVariable name="{name}"'.encode()
        start = xml.index(head)
        end = xml.index(b"</ScalarVariable>", start)
        body = xml[start:end].replace(b"<Integer", b'<Enumeration declaredType="Mode"', 1)
        xml = xml[:start] + body + xml[end:]
    members["modelDescription.xml"] = xml
    with zipfile.ZipFile(fmu, "w", zipfile.ZIP_DEFLATED) as archive:
        for n, data in members.items():
            archive.writestr(n, data)


@pytest.fixture(scope="module")
def chain(tmp_path_factory, controller_fmu, plant_fmu):
    # the project's FMUs are built first: a plain pythonfmu FMU run in this process puts its own copy of pythonfmu
    # (without the builder's binaries) first on sys.path
    folder = tmp_path_factory.mktemp("chain")
    counter = build_plain_fmu(folder, "mode_counter_ssp", COUNTER)
    sink = build_plain_fmu(folder, "mode_sink_ssp", SINK)
    with_enumerations(counter, ["mode", "mode_out"])
    with_enumerations(sink, ["m"])
    system = System(components=(Component("counter", counter, {"start_count": 3, "mode": 2, "label": "hello"}),
                                Component("sink", sink)),
                    connections=(Connection("counter.count", "sink.n"), Connection("counter.mode_out", "sink.m"),
                                 Connection("sink.z", "counter.z_back")),
                    record=("counter.count", "counter.label_length", "sink.z"))
    path = write_ssp(system, folder / "chain.ssp", name="chain", stop_time=0.01)
    return system, path


def ssd(path) -> etree._Element:
    with zipfile.ZipFile(path) as archive:
        return etree.fromstring(archive.read("SystemStructure.ssd"))


def fmpy_parameters(path):
    """The SSP's own ParameterBindings as the ParameterSet FMPy takes (names component.variable; an Enumeration's
    item name turned into its value through the SSD's ssd:Enumerations; Strings left out: FMPy cannot set them)."""
    from fmpy.ssp.ssd import Parameter, ParameterSet, read_ssd

    items = {(e.get("name"), i.get("name")): i.get("value")
             for e in ssd(path).findall("ssd:Enumerations/ssc:Enumeration", NS) for i in e.findall("ssc:Item", NS)}
    with zipfile.ZipFile(path) as archive:
        kinds = {}
        for member in archive.namelist():
            if member.endswith(".ssv"):
                root = etree.fromstring(archive.read(member))
                for p in root.findall("ssv:Parameters/ssv:Parameter", NS):
                    kinds[(member, p.get("name"))] = p[0]
    merged = ParameterSet(name="all")
    for element in read_ssd(str(path)).system.elements:
        for binding in element.parameterBindings:
            for values in binding.parameterValues:
                for p in values.parameters:
                    typed = kinds[(binding.source, p.name)]
                    if p.type == "String":
                        continue
                    q = Parameter(name=f"{element.name}.{p.name}")
                    q.type = p.type
                    q.value = items[(typed.get("name"), p.value)] if p.type == "Enumeration" else p.value
                    merged.parameters.append(q)
    return merged


def test_only_the_connectors_in_use_are_declared_each_of_its_ssp_type(chain):
    _, path = chain
    root = ssd(path)
    declared = {(c.getparent().getparent().get("name"), c.get("name")): (c.get("kind"), etree.QName(c[0]).localname,
                                                                         c[0].get("name"))
                for c in root.iter("{*}Connector")}
    assert declared == {("counter", "start_count"): ("parameter", "Integer", None),
                        ("counter", "mode"): ("parameter", "Enumeration", "Mode"),
                        ("counter", "label"): ("parameter", "String", None),
                        ("counter", "count"): ("output", "Integer", None),
                        ("counter", "mode_out"): ("output", "Enumeration", "Mode"),
                        ("counter", "z_back"): ("input", "Real", None),
                        ("sink", "n"): ("input", "Integer", None),
                        ("sink", "m"): ("input", "Enumeration", "Mode"),
                        ("sink", "z"): ("output", "Real", None)}  # not label_length, nor spare (an input)
    items = [(i.get("name"), i.get("value")) for i in root.findall("ssd:Enumerations/ssc:Enumeration/ssc:Item", NS)]
    assert items == [("slow", "1"), ("fast", "2")]
    with zipfile.ZipFile(path) as archive:
        ssv = etree.fromstring(archive.read("resources/counter.ssv"))
    values = {p.get("name"): (etree.QName(p[0]).localname, p[0].get("value")) for p in ssv.iter("{*}Parameter")}
    assert values == {"start_count": ("Integer", "3"), "mode": ("Enumeration", "fast"), "label": ("String", "hello")}


def test_the_reader_reads_back_every_value_the_writer_wrote(chain, tmp_path):
    system, path = chain
    again = read_ssp(path, tmp_path)
    assert {c.name: c.start_values for c in again.components} == {c.name: c.start_values for c in system.components}
    assert again.connections == system.connections


def test_the_chain_runs_in_fmpy_as_in_this_master_and_its_closed_form(chain, tmp_path):
    from fmpy.ssp.simulation import simulate_ssp

    system, path = chain
    h, n = 1e-3, 10
    ours = simulate(system, SimulationConfig(stop_time=n * h, step=h, algorithm="jacobi", progress=False))
    k = np.arange(n + 1)
    count = 3 + 2 * k                                   # start_count + mode * steps
    assert list(ours["counter.count"]) == list(count)
    assert list(ours["sink.z"][1:]) == list(10.0 * count[:-1] + 2)   # 10 n + m from the inputs at each step's start
    assert set(ours["counter.label_length"]) == {5.0}   # the String parameter "hello" reached the FMU
    theirs = simulate_ssp(str(path), stop_time=n * h, step_size=h, parameter_set=fmpy_parameters(path))
    # FMPy records each step's results at the step's start time, and feeds the first step the connectors' 0
    assert list(theirs["counter.count"]) == list(count[1:])
    assert list(theirs["sink.z"][1:]) == list(ours["sink.z"][2:])


def test_the_standard_loop_runs_in_fmpy_as_in_this_master(controller_fmu, plant_fmu, tmp_path):
    from fmpy.ssp.simulation import simulate_ssp

    system = standard_closed_loop(controller_fmu.path, plant_fmu.path, ctrl={"q_des": 1.0, "law": 1},
                                  plant={"sea_delay": 0.0})  # a delay of one step is at the mercy of the time's rounding
    path = write_ssp(system, tmp_path / "loop.ssp", stop_time=2.0)
    h, n = 1e-3, 2000
    ours = simulate(replace_record(system, ("plant.q_meas", "ctrl.tau")),
                    SimulationConfig(stop_time=n * h, step=h, algorithm="jacobi", progress=False))
    theirs = simulate_ssp(str(path), stop_time=n * h, step_size=h, parameter_set=fmpy_parameters(path))
    # FMPy records each step's results at the step's start time (its row k is this master's row k + 1), and feeds
    # the first step its connectors' 0 rather than the outputs after initialization (ctrl.tau = k q_des at t = 0):
    # its response may start a step late, so it agrees within what 1 ms of lag moves (ours moves 0.01 in 1 ms)
    q, q_ours = theirs["plant.q_meas"][:n], ours["plant.q_meas"][1:]   # its time adds up h: one row more
    assert np.max(np.abs(q - q_ours)) < 1.5 * np.max(np.abs(np.diff(ours["plant.q_meas"])))
    assert abs(q[-1] - q_ours[-1]) < 1e-3
    assert abs(ours["plant.q_meas"][-1] - 1.0) < 0.05 and np.max(ours["plant.q_meas"]) > 1.2   # PHD overshoots


def replace_record(system, record):
    from dataclasses import replace

    return replace(system, record=record)
