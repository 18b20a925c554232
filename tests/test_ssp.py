"""The SSP sources: generated from the declarations, read back, checked for wrong names."""
import shutil
import xml.etree.ElementTree as ET

import pytest

from umpcosim import ssp
from umpcosim.runner import SSP_DIR, case_names, case_parameters, distribute


def test_committed_ssp_sources_are_up_to_date(tmp_path):
    """ssp/SystemStructure.ssd and ssp/parameters/*.ssv are what `build_fmu.py --ssp-only` writes."""
    for path in ssp.write_ssp_sources(tmp_path):
        committed = SSP_DIR / path.relative_to(tmp_path)
        assert committed.read_text() == path.read_text(), f"{committed} is stale: run python build_fmu.py --ssp-only"


def test_read_ssd_gives_components_connections_bindings_and_experiment():
    system = ssp.read_ssd(SSP_DIR)
    assert list(system.components) == ["cable", "rotor", "platform"]
    assert system.step_size == 0.05 and system.stop_time == 600.0
    assert system.components["platform"].parameters["net_buoyancy"] == 1000.0
    assert system.components["cable"].parameters["segments"] == 20
    assert len(system.connections) == 27
    units = {c.start: system.components[c.start[0]].connectors[c.start[1]][2] for c in system.connections}
    assert units[("cable", "fairlead_force_next.x")] == "N"


def test_every_case_names_only_known_parameters():
    system = ssp.read_ssd(SSP_DIR)
    assert {"paper_n1000_u0514", "paper_n1200_u0514", "paper_n1400_u0514", "paper_n1000_u0257",
            "paper_n1000_u0386", "physical_drag"} <= set(case_names())
    for case in case_names():
        distribute(system, case_parameters(case), case)
    spread = distribute(system, {"current_speed": 0.386}, "test")
    assert set(spread) == {"platform", "cable", "rotor"}


def _edited(tmp_path, old, new):
    folder = tmp_path / "ssp"
    shutil.copytree(SSP_DIR, folder)
    ssd = folder / "SystemStructure.ssd"
    text = ssd.read_text()
    assert old in text
    ssd.write_text(text.replace(old, new, 1))
    return folder


def test_unknown_connector_is_an_error_naming_it(tmp_path):
    folder = _edited(tmp_path, 'startConnector="fairlead_force_next.x"', 'startConnector="fairlead_farce_next.x"')
    with pytest.raises(ssp.SSPError, match="fairlead_farce_next.x"):
        ssp.read_ssd(folder)


def test_unit_mismatch_between_connected_connectors_is_an_error(tmp_path):
    folder = _edited(tmp_path, '<ssd:Connector name="cable_force.x" kind="input">\n            <ssc:Real unit="N" />',
                     '<ssd:Connector name="cable_force.x" kind="input">\n            <ssc:Real unit="N.m" />')
    with pytest.raises(ssp.SSPError, match="unit mismatch"):
        ssp.read_ssd(folder)


def test_unknown_parameter_in_a_binding_is_an_error(tmp_path):
    folder = tmp_path / "ssp"
    shutil.copytree(SSP_DIR, folder)
    ssv = folder / "parameters" / "rotor.ssv"
    ssv.write_text(ssv.read_text().replace('name="mean_thrust"', 'name="mean_thrusst"'))
    with pytest.raises(ssp.SSPError, match="mean_thrusst"):
        ssp.read_ssd(folder)


def test_ssd_is_namespaced_xml_with_units():
    root = ET.parse(SSP_DIR / "SystemStructure.ssd").getroot()
    assert root.tag == f"{{{ssp.NS['ssd']}}}SystemStructureDescription"
    assert root.find(ssp.q("ssd", "Units")) is not None


def test_ssd_and_every_ssv_validate_against_the_ssp_schemas():
    from fmpy.ssp.ssd import validate_tree
    from lxml import etree
    validate_tree(etree.parse(str(SSP_DIR / "SystemStructure.ssd")).getroot(), "SystemStructureDescription.xsd")
    files = sorted((SSP_DIR / "parameters").glob("*.ssv")) + sorted((SSP_DIR / "cases").glob("*.ssv"))
    assert len(files) >= 9
    for f in files:
        validate_tree(etree.parse(str(f)).getroot(), "SystemStructureParameterValues.xsd")


def test_type_mismatch_and_wrong_direction_are_errors(tmp_path):
    folder = _edited(tmp_path, '<ssd:Connector name="cable_force.x" kind="input">\n            <ssc:Real unit="N" />',
                     '<ssd:Connector name="cable_force.x" kind="input">\n            <ssc:Integer />')
    with pytest.raises(ssp.SSPError, match="type mismatch"):
        ssp.read_ssd(folder)
    folder = _edited(tmp_path / "b", 'startElement="cable" startConnector="fairlead_force_next.x" endElement="platform" '
                     'endConnector="cable_force.x"', 'startElement="platform" startConnector="cable_force.x" '
                     'endElement="cable" endConnector="fairlead_force_next.x"')
    with pytest.raises(ssp.SSPError, match="from an output"):
        ssp.read_ssd(folder)


def test_linear_transformation_is_applied_by_the_master(tmp_path):
    """A LinearTransformation on a connection scales what the destination gets: doubling the
    rotor force (its three components: it acts along the turning shaft) is the same as doubling
    the mean thrust (no ripple)."""
    import numpy as np
    from umpcosim.master import Simulation, load_system
    from umpcosim.runner import ensure_built
    fmu_dir = ensure_built()
    folder = tmp_path / "ssp"
    shutil.copytree(SSP_DIR, folder)
    ssd = folder / "SystemStructure.ssd"
    text = ssd.read_text()
    for axis in "xyz":
        old = (f'<ssd:Connection startElement="rotor" startConnector="force_next.{axis}" endElement="platform" '
               f'endConnector="rotor_force.{axis}" />')
        assert old in text
        text = text.replace(old, old[:-3] + '><ssc:LinearTransformation factor="2.0" offset="0.0" /></ssd:Connection>')
    ssd.write_text(text)
    flat = {"rotor": {"thrust_ripple": 0.0}}
    scaled = Simulation(load_system(folder, fmu_dir=fmu_dir), flat).run(stop_time=5.0, progress=False)
    doubled = Simulation(load_system(SSP_DIR, fmu_dir=fmu_dir),
                         {"rotor": {"thrust_ripple": 0.0, "mean_thrust": 362.0}}).run(stop_time=5.0, progress=False)
    assert scaled["data"][-1, 0] == pytest.approx(doubled["data"][-1, 0], abs=1e-9)
    assert np.abs(scaled["data"][-1, 0]) > 0.1


def test_committed_fmu_documentation_is_up_to_date(build_fmu):
    """docs/fmus/*.md is what `build_fmu.py --ssp-only` writes from the declarations and kernels."""
    for model in build_fmu.SCRIPTS:
        committed = SSP_DIR.parent / "docs" / "fmus" / f"{model}.md"
        assert committed.read_text() == build_fmu.markdown_documentation(model), \
            f"{committed} is stale: run python build_fmu.py --ssp-only"


def test_committed_input_start_values_are_up_to_date():
    """umpcosim/physics/input_starts.py is what `build_fmu.py --ssp-only` derives (umpcosim/start_values.py):
    the default system settled at t0 by the FMUs' own classes. The declarations use it for every
    input, the Turbine's (the Rotor's connectors) too."""
    from umpcosim import paths, start_values
    from umpcosim.physics import interface
    committed = paths.PACKAGE / start_values.MODULE
    starts = start_values.input_starts()
    assert committed.read_text() == start_values.module_text(starts), \
        f"{committed} is stale: run python build_fmu.py --ssp-only"
    for model, variables in interface.COMPONENTS.items():
        source = starts["Rotor" if model == "Turbine" else model]
        for v in (v for v in variables if v.causality == "input"):
            base, _, axis = v.name.rpartition(".")
            assert v.start == source[base]["xyz".index(axis)], f"{model}.{v.name}"
    # what they are: the platform at its initial pose and at rest, the line straight and slack
    # (its wet weight and drag at the fairlead), the rotor's mean loads along x at travel 0
    p = interface.parameters(interface.PLATFORM)
    assert starts["Cable"]["fairlead"] == tuple(p[f"initial.{a}"] for a in "xyz")
    assert starts["Cable"]["fairlead_velocity"] == starts["Cable"]["fairlead_acceleration"] == (0.0, 0.0, 0.0)
    assert starts["Rotor"] == {"shaft_axis": (1.0, 0.0, 0.0), "hub_velocity": (0.0, 0.0, 0.0),
                               "angular_velocity": (0.0, 0.0, 0.0)}
    r = interface.parameters(interface.ROTOR)
    assert starts["Platform"]["rotor_force"] == (r["mean_thrust"], 0.0, 0.0)
    assert starts["Platform"]["rotor_moment"] == (r["mean_torque"], 0.0, 0.0)
    fx, fy, fz = starts["Platform"]["cable_force"]
    assert fx > 0.0 and -10.0 < fy < 0.0 and fz == 0.0    # downstream and down, a few newtons
