"""SSP export -> read back (ours and fmpy's independent reader, both validating against the SSP 1.0 schema) gives
the same system; ecos runs the exported archive unchanged and its Jacobi results equal the master's."""
import zipfile

import numpy as np
import pytest
from fmpy.ssp.ssd import read_ssd, read_ssv

from cosim.master.execution import SimulationConfig, simulate
from cosim.master.signals import Chirp, Step
from cosim.formats.signals_file import read_signals_file, write_signals_file
from cosim.formats.ssp import SspError, read_ssp, write_ssp
from cosim.master.system import Component, Connection, System
from tests.support.other_hosts import ecos_run

CTRL = {"q_des": 1.0, "law": 2, "k": 30.0, "b": 1.83, "wc": 120.0}
PLANT = {"J": 0.187, "mgl": 0.4, "seed": 5}


@pytest.fixture
def system(controller_fmu, plant_fmu):
    return System(components=(Component("ctrl", controller_fmu.path, CTRL), Component("plant", plant_fmu.path, PLANT)),
                  connections=(Connection("plant.q", "ctrl.q"), Connection("plant.qd", "ctrl.qd"),
                               Connection("ctrl.tau", "plant.tau_cmd", gain=0.8, offset=0.05)))


def test_our_reader_gives_back_the_same_system(system, tmp_path):
    path = write_ssp(system, tmp_path / "loop.ssp", stop_time=2.0)
    back = read_ssp(path, tmp_path / "fmus")
    assert [c.name for c in back.components] == ["ctrl", "plant"]
    assert [c.start_values for c in back.components] == [CTRL, PLANT]
    assert all(type(back.components[0].start_values[k]) is type(v) for k, v in CTRL.items())  # law stays Integer
    assert back.connections == system.connections
    for original, extracted in zip(system.components, back.components):
        assert extracted.fmu.read_bytes() == original.fmu.read_bytes()


def test_fmpys_reader_validates_and_reads_the_same_structure(system, tmp_path):
    path = write_ssp(system, tmp_path / "loop.ssp", stop_time=2.0)
    ssd = read_ssd(str(path), validate=True)
    assert [(e.name, e.source) for e in ssd.system.elements] == [("ctrl", "resources/PHDController.fmu"),
                                                                 ("plant", "resources/ArmPlant.fmu")]
    assert [(c.startElement, c.startConnector, c.endElement, c.endConnector) for c in ssd.system.connections] == \
        [("plant", "q", "ctrl", "q"), ("plant", "qd", "ctrl", "qd"), ("ctrl", "tau", "plant", "tau_cmd")]
    ssv = read_ssv(str(path), resource="resources/ctrl.ssv", validate=True)
    assert {p.name: (p.type, p.value) for p in ssv.parameters} == {
        "q_des": ("Real", "1.0"), "law": ("Integer", "2"), "k": ("Real", "30.0"), "b": ("Real", "1.83"),
        "wc": ("Real", "120.0")}
    with zipfile.ZipFile(path) as archive:  # fmpy reads ssd:LinearTransformation, the schema says ssc:
        assert b"<ssc:LinearTransformation factor=\"0.8\" offset=\"0.05\"" in archive.read("SystemStructure.ssd")


@pytest.mark.hosts
def test_ecos_runs_the_exported_ssp_and_agrees_with_jacobi(system, tmp_path):
    path = write_ssp(system, tmp_path / "loop.ssp", stop_time=1.0)
    master = simulate(system, SimulationConfig(stop_time=1.0, step=1e-3, algorithm="jacobi"))["plant.q"]
    q = ecos_run("plant.q", 1000, 1e-3, ssp=path)
    assert np.ptp(master) > 0.5 and np.max(np.abs(q - master)) < 1e-9


def test_signals_file_round_trip(tmp_path):
    signals = {"ctrl.q_des": Step(time=0.5, after=1.0),
               "plant.tau_dist": Chirp(amplitude=4.0, omega0=4.0, omega1=40.0, duration=10.0, sweep="exponential")}
    path = write_signals_file(tmp_path / "loop.signals.yaml", signals, record=("plant.q",))
    assert read_signals_file(path) == (signals, ("plant.q",))


@pytest.mark.parametrize("damage,message", [
    (lambda p: p.write_bytes(p.read_bytes()[:200]), "cannot be read as an SSP"),
    (lambda p: _replace(p, "SystemStructure.ssd", b"<ssd:Sys"), "is not well-formed XML"),
    (lambda p: _replace(p, "SystemStructure.ssd", _ssd(p).replace(b'kind="input"', b'kind="sideways"')),
     "is not valid SSP 1.0"),
    (lambda p: _replace(p, "SystemStructure.ssd", _ssd(p).replace(b'endElement="plant"', b'endElement="arm"')),
     "refers to component 'arm'"),
    (lambda p: _replace(p, "SystemStructure.ssd", _ssd(p).replace(b'name="plant" source', b'name="ctrl" source')),
     "component 'ctrl' is defined twice"),
    (lambda p: _replace(p, "resources/ArmPlant.fmu", b"not a zip"), "is not an FMU"),
])
def test_damaged_archives_give_one_line_errors(system, tmp_path, damage, message):
    path = write_ssp(system, tmp_path / "loop.ssp")
    damage(path)
    with pytest.raises(SspError, match=message) as caught:
        read_ssp(path, tmp_path / "fmus")
    assert "\n" not in str(caught.value)


def _ssd(path):
    with zipfile.ZipFile(path) as archive:
        return archive.read("SystemStructure.ssd")


def _replace(path, member, data):
    with zipfile.ZipFile(path) as archive:
        items = {name: archive.read(name) for name in archive.namelist()}
    items[member] = data
    with zipfile.ZipFile(path, "w") as archive:
        for name, content in items.items():
            archive.writestr(name, content)
