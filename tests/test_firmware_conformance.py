"""Every entry of the releases' own numbers (tests/data/firmware_conformance.json) against the
library's ``named``, ``parse`` and ``emit`` for klipper, klipper-0.13, kalico and
kalico-bleeding-edge, to 1e-9.

The JSON was made by running each release's own code at its pinned commit (copied from
``shared/reference``; test data, not part of the package).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import shapedesign as sd
from shapedesign.firmware import FirmwareConfigError, FirmwareLimitError
from shapedesign.firmware.klipper_defs import executed_table

DATA = json.loads((Path(__file__).parent / "data" / "firmware_conformance.json").read_text())
TARGET = {
    "klipper-master": "klipper",
    "klipper-0.13": "klipper-0.13",
    "kalico-main": "kalico",
    "kalico-bleeding-edge-v2": "kalico-bleeding-edge",
}
TOL = 1e-9


def section(kind: str, f: float, z: float, axis: str = "x") -> str:
    return (
        f"[input_shaper]\nshaper_type_{axis}: {kind}\nshaper_freq_{axis}: {f!r}\n"
        f"damping_ratio_{axis}: {z!r}\n"
    )


def assert_executes(shaper: sd.Shaper, entry: dict) -> None:
    """``shaper`` (ΣA = 1, first at 0) runs as the release's pulse table ``entry['exec']``."""
    a, t = executed_table(shaper.amplitudes, shaper.times)
    ref_a, ref_t = np.array(entry["exec"]["a"]), np.array(entry["exec"]["t"])
    if np.any(np.diff(ref_t) == 0):  # pulses at one time run as their sum
        ref_t, where = np.unique(ref_t, return_inverse=True)
        ref_a = np.bincount(where, weights=ref_a)
    assert a.size == ref_a.size
    np.testing.assert_allclose(a, ref_a, rtol=0, atol=TOL)
    np.testing.assert_allclose(t, ref_t, rtol=0, atol=TOL)


def named_cases():
    for release, target in TARGET.items():
        for kind, cases in DATA["named"]["releases"][release]["cases"].items():
            yield pytest.param(target, release, kind, cases, id=f"{target}-{kind}")


@pytest.mark.parametrize("target, release, kind, cases", list(named_cases()))
def test_named_types_as_each_release_computes_and_executes_them(target, release, kind, cases):
    t = sd.firmware.get_target(target)
    assert len(cases) == 30
    for case in cases:
        f, z = case["f"], case["dr"]
        if "refused" in case:
            with pytest.raises(ValueError, match="damping_ratio"):
                sd.firmware.named(target, kind, f, z)
            with pytest.raises(FirmwareConfigError):
                sd.firmware.parse(section(kind, f, z), target)
            continue
        a, times = t.pulses(kind, f, z, {})
        np.testing.assert_allclose(a, case["A"], rtol=0, atol=TOL)
        np.testing.assert_allclose(times, case["T"], rtol=0, atol=TOL)
        shaper = sd.firmware.named(target, kind, f, z)
        assert_executes(shaper, case)
        assert_executes(sd.firmware.parse(section(kind, f, z), target), case)


@pytest.mark.parametrize("target, release, kind, cases", list(named_cases()))
def test_emit_of_each_named_shaper_reads_back_as_the_release_runs_it(target, release, kind, cases):
    for case in cases[::3] if "refused" not in cases[-1] else cases[::4]:
        if "refused" in case:
            continue
        text = sd.firmware.emit(sd.firmware.named(target, kind, case["f"], case["dr"]), target)
        assert f"shaper_type_x: {kind}\n" in text
        assert_executes(sd.firmware.parse(text, target), case)


@pytest.mark.parametrize("release", list(TARGET))
def test_limits_probes_and_name_case(release):
    target = TARGET[release]
    rel = DATA["named"]["releases"][release]
    for kind, limit in rel["limits"].items():
        for probe in limit["probes"]:
            z = probe.get("damping_ratio", 0.1)
            f = probe.get("shaper_freq", 40.0)
            text = section(kind, f, z)
            command = (
                f"SET_INPUT_SHAPER SHAPER_TYPE_X={kind.upper()} SHAPER_FREQ_X={f!r} "
                f"DAMPING_RATIO_X={z!r}"
            )
            for where, body in (("config", text), ("gcode", command)):
                if where not in probe:
                    continue
                if probe[where]["accepted"]:
                    shaper = sd.firmware.parse(body, target)
                    assert shaper.n_impulses == (1 if f == 0 else len(rel["cases"][kind][0]["A"]))
                else:
                    with pytest.raises(FirmwareConfigError):
                        sd.firmware.parse(body, target)
    for probe, outcome in rel["name_case"].items():
        body = (
            section("MZV", 40.0, 0.1)
            if probe.startswith("config")
            else "SET_INPUT_SHAPER SHAPER_TYPE_X=MZV SHAPER_FREQ_X=40 DAMPING_RATIO_X=0.1"
        )
        if outcome["accepted"]:
            assert sd.firmware.parse(body, target).isclose(
                sd.firmware.named(target, "mzv", 40, 0.1)
            )
        else:
            with pytest.raises(FirmwareConfigError, match="case-sensitive"):
                sd.firmware.parse(body, target)


MASTER = DATA["parameterised"]["releases"]["klipper-master"]


@pytest.mark.parametrize("case", MASTER["cases"], ids=[c["config"] for c in MASTER["cases"]])
def test_parameterised_config_strings_on_master(case):
    for result in case.get("results", [{"f": 40.0, "dr": 0.1}]):
        text = section(case["config"], result["f"], result["dr"])
        if not case["accepted"]:
            with pytest.raises(FirmwareConfigError):
                sd.firmware.parse(text, "klipper")
            continue
        assert_executes(sd.firmware.parse(text, "klipper"), result)
        # Written back by emit in master's own form, read back the same.
        shaper = sd.firmware.parse(text, "klipper")
        assert_executes(sd.firmware.parse(sd.firmware.emit(shaper, "klipper"), "klipper"), result)


def test_parameterised_named_calls_and_equivalences():
    by_config = {c["config"]: c for c in MASTER["cases"]}
    for eq in MASTER["equivalences"]:
        a = sd.firmware.parse(section(eq["a"], 62.4, 0.1), "klipper")
        b = sd.firmware.parse(section(eq["b"], 62.4, 0.1), "klipper")
        assert a.isclose(b, atol=1e-12) == eq["identical_A_T"]
    for config, params in (
        ("mzv(n=5, t=1.5)", {"n": 5, "t": 1.5}),
        ("mzv(n=5, tau=1.0)", {"n": 5, "tau": 1.0}),
        ("ei(v_tol=0.1)", {"v_tol": 0.1}),
    ):
        kind = config.split("(")[0]
        for result in by_config[config]["results"]:
            assert_executes(
                sd.firmware.named("klipper", kind, result["f"], result["dr"], **params), result
            )


@pytest.mark.parametrize("probe", MASTER["gcode_probes"], ids=lambda p: p["SHAPER_TYPE_X"])
def test_parameterised_gcode_probes_on_master(probe):
    kind = probe["SHAPER_TYPE_X"]
    command = f"SET_INPUT_SHAPER SHAPER_TYPE_X={kind} SHAPER_FREQ_X=40 DAMPING_RATIO_X=0.1"
    if probe.get("exec_rejected"):
        with pytest.raises(FirmwareConfigError, match="at most 10"):
            sd.firmware.parse(command, "klipper")
        from shapedesign.firmware.klipper_defs import mzv_pulses

        a, t = mzv_pulses(40.0, 0.1, n=11, t=0.75)  # what the Python side builds before C refuses
        np.testing.assert_allclose(a, probe["A"], rtol=0, atol=TOL)
        np.testing.assert_allclose(t, probe["T"], rtol=0, atol=TOL)
        return
    assert_executes(sd.firmware.parse(command, "klipper"), probe)


def test_mzv_validity_grid_on_master():
    grid = MASTER["mzv_t_validity_grid_0.01"]
    for n, spans in grid.items():
        for span in spans:
            ts = np.round(np.arange(span["t_from"], span["t_to"] + 1e-9, 0.01), 2)
            for t in ts:
                text = section(f"mzv(n={n}, t={t:.2f})", 40.0, 0.1)
                if span["outcome"] == "accepted":
                    assert sd.firmware.parse(text, "klipper").n_impulses == int(n)
                else:
                    with pytest.raises(FirmwareConfigError):
                        sd.firmware.parse(text, "klipper")


@pytest.mark.parametrize("release", [r for r in TARGET if r != "klipper-master"])
def test_parameters_are_refused_where_the_release_has_none(release):
    for probe in DATA["parameterised"]["releases"][release]["probes"]:
        assert not probe["accepted"]
        with pytest.raises(FirmwareConfigError) as refused:
            sd.firmware.parse(section(probe["config"], 40.0, 0.1), TARGET[release])
        if "(" in probe["config"]:  # the message says where parameterised types load
            assert "parameterised types load on klipper, master, only" in str(refused.value)
    with pytest.raises(ValueError, match="no shaper parameters"):
        sd.firmware.named(TARGET[release], "mzv", 40, 0.1, n=4)


@pytest.mark.parametrize("release", list(TARGET))
def test_custom_lists(release):
    target, data = TARGET[release], DATA["custom"]["releases"][release]
    if not data["supported"]:
        with pytest.raises(FirmwareConfigError):
            sd.firmware.parse(section("custom", 40.0, 0.1), target)
        return
    assert sd.firmware.get_target(target).max_impulses == data["pulse_capacity_c"] == 5
    for case in data["cases"]:
        values = {k: str(case[k]).replace("\n", "\n  ") for k in ("shaper_a_x", "shaper_t_x")}
        text = "[input_shaper]\nshaper_type_x: custom\n" + "".join(
            f"{k}: {v}\n" for k, v in values.items() if case[k] is not None
        )  # a value on several lines continues on indented lines, as in a config file
        if case.get("accepted_python") and case.get("accepted_c"):
            assert_executes(sd.firmware.parse(text, target), case)
        else:
            with pytest.raises(FirmwareConfigError):
                sd.firmware.parse(text, target)
    for probe in data["gcode_probes"]:
        words = " ".join(f"{k}={v}" for k, v in probe["params"].items())
        if probe["accepted"]:
            shaper = sd.firmware.parse(f"SET_INPUT_SHAPER {words}", target)
            a, t = executed_table(shaper.amplitudes, shaper.times)
            ref_a, ref_t = executed_table(probe["A"], probe["T"])
            np.testing.assert_allclose(a, ref_a, rtol=0, atol=TOL)
            np.testing.assert_allclose(t, ref_t, rtol=0, atol=TOL)
        else:
            with pytest.raises(FirmwareConfigError):
                sd.firmware.parse(f"SET_INPUT_SHAPER {words}", target)


def test_six_custom_pulses_are_refused_by_every_klipper_release():
    six = sd.Shaper.from_impulses([0.1, 0.2, 0.1, 0.3, 0.2, 0.1], np.arange(6) * 0.004)
    five = sd.Shaper.from_impulses(np.full(5, 0.2), np.arange(5) * 0.004)
    text = sd.firmware.emit(five, "kalico-bleeding-edge")
    assert sd.firmware.parse(text, "kalico-bleeding-edge").isclose(five, atol=1e-15)
    for target in ("kalico-bleeding-edge", "kalico", "klipper", "klipper-0.13"):
        with pytest.raises(FirmwareLimitError):
            sd.firmware.emit(six, target)
