"""Property-based tests of the file readers: damaged SSP archives and scenario files of any shape give a one-line
error (exit code 2 from the CLI), never a traceback."""
import random
import zipfile

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from cosim.cli import main
from cosim.master.execution import PartialResultError, SimulationConfig, simulate
import cosim.checks  # noqa: F401 - registers kind: system with the loader
from cosim.experiments.loader import KINDS, load_scenario
from cosim.errors import ScenarioError
from cosim.fmus.standard_loop import standard_closed_loop
from cosim.errors import ConfigurationError
from cosim.formats.ssp import SspError, read_ssp, write_ssp

SETTINGS = settings(max_examples=40, deadline=None, derandomize=True,  # the same examples on every CI run
                    suppress_health_check=[HealthCheck.function_scoped_fixture])


@pytest.fixture(scope="module")
def valid_ssp(controller_fmu, plant_fmu, tmp_path_factory):
    path = tmp_path_factory.mktemp("ssp") / "loop.ssp"
    write_ssp(standard_closed_loop(controller_fmu.path, plant_fmu.path, {"q_des": 1.0}, {}), path, stop_time=0.05)
    with zipfile.ZipFile(path) as archive:
        return {name: archive.read(name) for name in archive.namelist()}


def write_members(path, members):
    with zipfile.ZipFile(path, "w") as archive:
        for name, data in members.items():
            archive.writestr(name, data)


def mutate(members: dict, how: str, rnd: random.Random) -> dict | bytes:
    members = dict(members)
    ssd = members["SystemStructure.ssd"]
    if how == "truncate":
        whole = b"".join(members.values())
        return whole[: rnd.randrange(len(whole))]
    if how == "flip":
        data = bytearray(ssd)
        for _ in range(rnd.randint(1, 8)):
            data[rnd.randrange(len(data))] = rnd.randrange(256)
        members["SystemStructure.ssd"] = bytes(data)
    elif how == "drop component":
        start = ssd.index(b"<ssd:Component", rnd.choice([0, ssd.index(b"<ssd:Component") + 1]))
        members["SystemStructure.ssd"] = ssd[:start] + ssd[ssd.index(b"</ssd:Component>", start) + 16:]
    elif how == "duplicate component":
        start = ssd.index(b"<ssd:Component")
        block = ssd[start:ssd.index(b"</ssd:Component>", start) + 16]
        members["SystemStructure.ssd"] = ssd.replace(block, block + block, 1)
    elif how == "unknown connector":
        members["SystemStructure.ssd"] = ssd.replace(b'endConnector="q"', b'endConnector="angle"')
    elif how == "fmu not a zip":
        members["resources/ArmPlant.fmu"] = bytes(rnd.randrange(256) for _ in range(64))
    elif how == "guid mismatch":
        members["resources/ArmPlant.fmu"] = members["resources/PHDController.fmu"]
    elif how == "other platform":
        members["resources/ArmPlant.fmu"] = _only_win64(members["resources/ArmPlant.fmu"])
    elif how == "drop ssv":
        del members["resources/ctrl.ssv"]
    return members


def _only_win64(fmu: bytes) -> bytes:
    import io

    source, target = zipfile.ZipFile(io.BytesIO(fmu)), io.BytesIO()
    with zipfile.ZipFile(target, "w") as archive:
        for name in source.namelist():
            if not name.startswith("binaries/linux64"):
                archive.writestr(name, source.read(name))
    return target.getvalue()


HOW = ["truncate", "flip", "drop component", "duplicate component", "unknown connector", "fmu not a zip",
       "guid mismatch", "other platform", "drop ssv"]


MUST_FAIL = {"truncate", "drop component", "duplicate component", "unknown connector", "fmu not a zip",
             "guid mismatch", "other platform", "drop ssv"}


@SETTINGS
@given(how=st.sampled_from(HOW), seed=st.integers(0, 2 ** 32 - 1))
def test_damaged_ssp_is_refused_in_one_line(valid_ssp, tmp_path, how, seed):
    """Reading and running a damaged archive either works (a harmless flip) or fails with a one-line error."""
    damaged = mutate(valid_ssp, how, random.Random(seed))
    path = tmp_path / f"damaged_{seed}.ssp"
    if isinstance(damaged, bytes):
        path.write_bytes(damaged)
    else:
        write_members(path, damaged)
    try:
        simulate(read_ssp(path, tmp_path / f"fmus_{seed}"), SimulationConfig(stop_time=0.002, step=0.001,
                                                                            progress=False))
    except (SspError, ConfigurationError, PartialResultError) as error:
        assert "\n" not in str(error), str(error)
    else:
        assert how not in MUST_FAIL, how


@pytest.mark.parametrize("how,message", [
    ("truncate", "cannot be read as an SSP"), ("duplicate component", "is defined twice"),
    ("unknown connector", "component 'ctrl' declares no connector 'angle'"), ("fmu not a zip", "is not an FMU"),
    ("guid mismatch", "the FMU was replaced"), ("other platform", "has no binary for linux64 (it has: win64)"),
    ("drop ssv", "has no resources/ctrl.ssv"),
])
def test_cli_exits_2_with_one_line(valid_ssp, tmp_path, capsys, how, message):
    damaged = mutate(valid_ssp, how, random.Random(1))
    path = tmp_path / "damaged.ssp"
    path.write_bytes(damaged) if isinstance(damaged, bytes) else write_members(path, damaged)
    code = main(["simulate", str(path), "--step", "0.01", "--quiet", "--out", str(tmp_path / "r.csv")])
    err = capsys.readouterr().err
    assert code == 2 and message in err and err.count("\n") == 1, err
    assert not (tmp_path / "r.csv").exists()


values = st.recursive(st.none() | st.booleans() | st.integers(-10, 10) | st.floats(allow_nan=True) |
                      st.text(max_size=5), lambda inner: st.lists(inner, max_size=3) |
                      st.dictionaries(st.text(max_size=5), inner, max_size=3), max_leaves=8)


@SETTINGS
@given(kind=st.sampled_from(sorted(KINDS) + ["bogus"]), data=st.data())
def test_scenario_files_of_any_shape_load_or_are_refused_in_one_line(tmp_path, kind, data):
    keys = list(KINDS[kind].required if kind in KINDS else ("name",)) + ["simulation", "plant", "controller"]
    document = {"kind": kind, **{k: data.draw(values) for k in data.draw(st.lists(st.sampled_from(keys),
                                                                                  unique=True))}}
    path = tmp_path / "scenario.yaml"
    path.write_text(yaml.safe_dump(document))
    try:
        load_scenario(path)
    except ScenarioError as error:
        assert "\n" not in str(error) and str(path) in str(error), str(error)


@pytest.mark.parametrize("text,message", [
    ("kind: step\nname: x\ninertias: [-1.0]\ntarget: 1.0\nnominal_inertia: 1.0\n"
     "simulation: {step: 0.001, stop_time: 1.0}\ncases: [{name: a, pd: {k: 1.0, b: 1.0}, phd: {match_pd: true}}]\n",
     "inertias[0].value: must be > 0"),
    ("kind: hysteresis\nname: x\namplitude: 1.0\nomega: 1.0\nsamples_per_period: 4\nsettings: []\n",
     "samples_per_period: must be >= 8"),
    ("kind: step\nname: x\ninertias: [1.0]\ntarget: 1.0\nnominal_inertia: 1.0\n"
     "simulation: {step: 0.001, stop_time: 1.0, algorithm: rk4}\ncases: []\n", "simulation.algorithm: must be one of"),
])
def test_cli_run_refuses_bad_values_with_exit_2(tmp_path, capsys, text, message):
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    code = main(["run", str(path), "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err
    assert code == 2 and message in err and err.count("\n") == 1, err
