"""The SSP sources: generated from the declarations, read back, checked for wrong names."""
import math
import shutil
import xml.etree.ElementTree as ET
from pathlib import Path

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
    """umpcosim/packed/input_starts.py is what `build_fmu.py --ssp-only` derives (umpcosim/start_values.py):
    the default system settled at t0 by the FMUs' own classes. The declarations use it for every
    input, the Turbine's (the Rotor's connectors) too."""
    from umpcosim import paths, start_values
    from umpcosim.packed import interface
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
    for g in range(2, interface.ATTACHMENTS + 1):     # connected to no output: no line at those groups
        assert starts["Platform"][f"cable_force{g}"] == (0.0, 0.0, 0.0)
    fx, fy, fz = starts["Platform"]["cable_force"]
    assert fx > 0.0 and -10.0 < fy < 0.0 and fz == 0.0    # downstream and down, a few newtons


# -- the SSV reader on every spelling the SSP standard allows ----------------
# The SSP 1.0 schemas type ssv:Real/@value as xs:double, ssv:Integer as xs:int, ssv:Boolean as
# xs:boolean and ssv:String as xs:string (XML Schema 1.0 part 2; whitespace collapses for all but
# the string). Each spelling with its value, or None for one the standard refuses, written from
# the schema datatypes, not from the reader.
SPELLINGS = {
    "Real": [("1", 1.0), ("1.0", 1.0), ("1.", 1.0), (".5", 0.5), ("-.5", -0.5), ("+2.5", 2.5), ("1e3", 1000.0),
             ("1E+03", 1000.0), ("2.5e-3", 0.0025), ("007.50", 7.5), ("-0", -0.0), ("0", 0.0), (" 1.5\t\n", 1.5),
             ("1.7976931348623157e308", 1.7976931348623157e308), ("INF", math.inf), ("-INF", -math.inf),
             ("NaN", math.nan),
             ("+INF", None),            # XML Schema 1.1 only; SSP 1.0's schemas are 1.0
             ("inf", None), ("Infinity", None), ("nan", None), ("NAN", None), ("1,5", None), ("0x10", None),
             ("1e", None), ("e3", None), ("", None), (" ", None), ("1 2", None), ("1_000", None), ("\u0661", None),
             ("\uff11", None)],
    "Integer": [("20", 20), ("+020", 20), ("-007", -7), ("0", 0), ("-0", 0), (" 5 ", 5), ("2147483647", 2**31 - 1),
                ("-2147483648", -2**31), ("2147483648", None), ("-2147483649", None), ("1e1", None), ("1.0", None),
                ("20.", None), ("", None), ("+", None), ("0x14", None), ("\u0662\u0660", None)],
    "Boolean": [("true", True), ("false", False), ("1", True), ("0", False), (" true ", True), ("True", None),
                ("TRUE", None), ("yes", None), ("01", None), ("", None)],
    "String": [("", ""), (" a  b ", " a  b "), ("ü 💥", "ü 💥"), ("1e3", "1e3")],
}


def _ssv(tmp_path, type_, text):
    from xml.sax.saxutils import quoteattr
    f = tmp_path / "p.ssv"
    f.write_text('<?xml version="1.0" encoding="UTF-8"?>\n'
                 '<ssv:ParameterSet xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues" '
                 'version="1.0" name="t"><ssv:Parameters><ssv:Parameter name="p">'
                 f'<ssv:{type_} value={quoteattr(text)} /></ssv:Parameter></ssv:Parameters></ssv:ParameterSet>',
                 encoding="utf-8")
    return f


@pytest.mark.parametrize("type_, text, expected", [(t, s, v) for t, cases in SPELLINGS.items() for s, v in cases])
def test_ssv_reader_takes_every_spelling_the_standard_allows_and_no_other(tmp_path, type_, text, expected):
    import math as _math
    f = _ssv(tmp_path, type_, text)
    if expected is None:
        with pytest.raises(ssp.SSPError, match=f"is not a {type_}"):
            ssp.read_ssv(f)
        return
    value = ssp.read_ssv(f)["p"]
    assert type(value) is type(expected)
    if isinstance(expected, float) and _math.isnan(expected):
        assert _math.isnan(value)
    else:
        assert value == expected and _math.copysign(1, value) == _math.copysign(1, expected) \
            if isinstance(expected, float) else value == expected


def test_the_spellings_agree_with_the_ssp_schema_validator(tmp_path):
    """The table above against the SSP schema itself (libxml2's XML Schema 1.0), but for the one
    place libxml2 is laxer than the standard: it takes "1e" (an exponent without digits)."""
    from fmpy.ssp.ssd import validate_tree
    from lxml import etree
    for type_, cases in SPELLINGS.items():
        for text, expected in cases:
            try:
                validate_tree(etree.parse(str(_ssv(tmp_path, type_, text))).getroot(),
                              "SystemStructureParameterValues.xsd")
                valid = True
            except Exception:
                valid = False
            assert valid == (expected is not None or (type_, text) == ("Real", "1e")), (type_, text)


@pytest.mark.parametrize("text", ["NaN", "INF", "-INF"])
def test_a_non_finite_real_is_read_and_then_refused_by_every_physical_parameters_range(tmp_path, text):
    """NaN and the infinities are xs:doubles, so the SSV reader takes them; no physical parameter
    can be one: each Real parameter's declared check refuses it, by name."""
    from umpcosim.packed import interface
    value = ssp.read_ssv(_ssv(tmp_path, "Real", text))["p"]
    for model, variables in interface.COMPONENTS.items():
        for v in variables:
            if v.causality == "parameter" and v.type == "Real":
                msg = v.check(value)
                assert msg and f"parameter {v.name} = " in msg and "outside the allowed range" in msg, (model, v.name)


# -- what the mutation tool (mutmut, docs/testing.md) found no test for ---------------------------
@pytest.mark.parametrize("read, text, message", [
    (ssp.xs_double, None, "None is not an xs:double"), (ssp.xs_double, "1,5", "'1,5' is not an xs:double"),
    (ssp.xs_int, None, "None is not an xs:int"), (ssp.xs_int, "0x14", "'0x14' is not an xs:int"),
    (ssp.xs_int, "2147483648", "'2147483648' is outside xs:int's range"),
    (ssp.xs_boolean, None, "None is not an xs:boolean"), (ssp.xs_boolean, "yes", "'yes' is not an xs:boolean"),
    # XML collapses space, tab, CR and LF only: a form feed, vertical tab or no-break space is part of the text
    (ssp.xs_double, "\f1", "'\\x0c1' is not an xs:double"), (ssp.xs_double, "1\xa0", "'1\\xa0' is not an xs:double"),
    (ssp.xs_int, "\v5", "'\\x0b5' is not an xs:int"), (ssp.xs_boolean, "\ftrue", "'\\x0ctrue' is not an xs:boolean")])
def test_the_xs_readers_refuse_with_the_text_named(read, text, message):
    with pytest.raises(ValueError) as e:
        read(text)
    assert str(e.value) == message


def test_an_undeclared_value_is_written_with_the_ssv_type_of_its_python_type_and_read_back(tmp_path):
    values = {"b": True, "i": 3, "s": "a b", "r": 2.5}
    tree = ssp.ssv_tree(values)
    root = tree.getroot()
    assert root.get("name") == "parameters" and root.find(ssp.q("ssv", "Units")) is None
    kinds = {p.get("name"): [(c.tag, c.get("value")) for c in p] for p in root.iter(ssp.q("ssv", "Parameter"))}
    assert kinds == {"b": [(ssp.q("ssv", "Boolean"), "true")], "i": [(ssp.q("ssv", "Integer"), "3")],
                     "s": [(ssp.q("ssv", "String"), "a b")], "r": [(ssp.q("ssv", "Real"), "2.5")]}
    tree.write(tmp_path / "p.ssv", encoding="UTF-8", xml_declaration=True)
    back = ssp.read_ssv(tmp_path / "p.ssv")
    assert back == values and [type(v) for v in back.values()] == [bool, int, str, float]


def _ssv_body(tmp_path, parameters: str):
    f = tmp_path / "p.ssv"
    f.write_text('<ssv:ParameterSet xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues" '
                 f'version="1.0" name="t"><ssv:Parameters>{parameters}</ssv:Parameters></ssv:ParameterSet>')
    return f


@pytest.mark.parametrize("parameters, message", [
    ('<ssv:Parameter name="p"><ssv:Real /></ssv:Parameter>', "<Real >: missing value"),
    ('<ssv:Parameter name="p"><ssv:Real value="1,5" /></ssv:Parameter>', "<Real value='1,5'>: '1,5' is not a Real"),
    ('<ssv:Parameter><ssv:Real value="1" /></ssv:Parameter>',
     "<Parameter >: a parameter needs a name and one typed value"),
    ('<ssv:Parameter name="p"><ssv:Real value="1" /><ssv:Real value="2" /></ssv:Parameter>',
     "<Parameter name='p'>: a parameter needs a name and one typed value"),
    ('<ssv:Parameter name="p" />', "<Parameter name='p'>: a parameter needs a name and one typed value"),
    # a typed value outside the SSV namespace is none of the standard's
    ('<ssv:Parameter name="p"><Real xmlns="" value="1" /></ssv:Parameter>',
     "<Parameter name='p'>: a parameter needs a name and one typed value")])
def test_a_bad_parameter_is_refused_with_the_file_and_the_element_named(tmp_path, parameters, message):
    f = _ssv_body(tmp_path, parameters)
    with pytest.raises(ssp.SSPError) as e:
        ssp.read_ssv(f)
    assert str(e.value) == f"{f}: {message}"


def test_a_parameter_set_that_is_not_xml_is_refused_with_the_file_named(tmp_path):
    f = tmp_path / "p.ssv"
    f.write_text("not xml")
    with pytest.raises(ssp.SSPError) as e:
        ssp.read_ssv(f)
    assert str(e.value).startswith(f"{f}: cannot read parameter set: syntax error")


def test_a_vector_connection_is_its_three_components_in_order():
    assert ssp._vec("s", "d") == [("s.x", "d.x"), ("s.y", "d.y"), ("s.z", "d.z")]


def test_write_ssp_sources_returns_every_file_it_writes_and_writes_again_over_them(tmp_path):
    expected = [tmp_path / "SystemStructure.ssd", *[tmp_path / "parameters" / f"{i}.ssv" for i in ssp.INSTANCES]]
    for name in ssp.VARIANTS:
        base = tmp_path / "variants" / name
        expected += [base / "SystemStructure.ssd", *[base / "parameters" / f"{i}.ssv" for i in ssp.instances(name)]]
    first = ssp.write_ssp_sources(tmp_path)
    assert first == expected and all(p.is_file() for p in first)
    texts = [p.read_text() for p in first]
    assert ssp.write_ssp_sources(tmp_path) == expected and [p.read_text() for p in expected] == texts
    assert sorted(p for p in tmp_path.rglob("*") if p.is_file()) == sorted(expected)


def test_resolve_takes_the_source_as_written_when_it_exists(tmp_path):
    (tmp_path / "resources" / "parameters").mkdir(parents=True)
    (tmp_path / "parameters").mkdir()
    (tmp_path / "parameters" / "a.ssv").write_text("")
    assert ssp.resolve(tmp_path, "resources/parameters/a.ssv") == tmp_path / "parameters" / "a.ssv"
    (tmp_path / "resources" / "parameters" / "a.ssv").write_text("")
    assert ssp.resolve(tmp_path, "resources/parameters/a.ssv") == tmp_path / "resources" / "parameters" / "a.ssv"
    assert ssp.resolve(tmp_path, "resources/b.ssv") == tmp_path / "resources" / "b.ssv"


_NS = ('xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription" '
       'xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon" '
       'xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues" '
       'xmlns:osp="https://opensimulationplatform.com/SSP/1.0"')
_A = ('<ssd:Component name="a" source="a.fmu"><ssd:Connectors>'
      '<ssd:Connector name="y" kind="output"><ssc:Real unit="N" /></ssd:Connector>'
      '<ssd:Connector name="z" kind="output"><ssc:Real unit="N" /></ssd:Connector>'
      '<ssd:Connector name="k" kind="output"><ssc:Integer /></ssd:Connector>'
      '<ssd:Connector name="p" kind="parameter"><ssc:Real unit="m" /></ssd:Connector>'
      '<ssd:Connector name="n" kind="parameter"><ssc:Integer /></ssd:Connector>'
      '<ssd:Connector name="flag" kind="parameter"><ssc:Boolean /></ssd:Connector>'
      '<ssd:Connector name="label" kind="parameter"><ssc:String /></ssd:Connector>'
      '</ssd:Connectors>{bindings}</ssd:Component>')
_B = ('<ssd:Component name="b"><ssd:Connectors>'
      '<ssd:Connector name="u" kind="input"><ssc:Real unit="N" /></ssd:Connector>'
      '<ssd:Connector name="m" kind="input"><ssc:Real unit="m" /></ssd:Connector>'
      '<ssd:Connector name="w" kind="input" />'
      '</ssd:Connectors></ssd:Component>'
      '<ssd:Component name="e" />')     # no connectors declared: any name is taken, untyped


def _ssd(tmp_path, connections="", bindings="", experiment="", elements=None):
    """A hand-written SSD: a (outputs y, z [N], k [Integer], parameters p [m], n [Integer], flag [Boolean],
    label [String]), b (inputs u [N], m [m], w untyped) and e (no connectors declared), after an element
    that is not a component, with the connections, a's bindings and the experiment given."""
    f = tmp_path / "SystemStructure.ssd"
    comps = elements if elements is not None else _A.format(bindings=bindings) + _B
    f.write_text(f'<ssd:SystemStructureDescription {_NS} version="1.0" name="s"><ssd:System name="s">'
                 f'<ssd:Elements><ssd:Other name="x" />{comps}</ssd:Elements>'
                 f'<ssd:Connections>{connections}</ssd:Connections></ssd:System>{experiment}'
                 '</ssd:SystemStructureDescription>')
    return f


def _con(a, ac, b, bc, inner=""):
    return (f'<ssd:Connection startElement="{a}" startConnector="{ac}" endElement="{b}" endConnector="{bc}">'
            f'{inner}</ssd:Connection>')


def test_a_hand_written_ssd_is_read_as_written(tmp_path):
    def value(name, kind, text):
        return f'<ssv:Parameter name="{name}"><ssv:{kind} value="{text}" /></ssv:Parameter>'
    inline = ('<ssd:ParameterBinding prefix="a."><ssd:ParameterValues><ssv:ParameterSet version="1.0" name="i">'
              '<ssv:Parameters>' + value("a.p", "Real", "2.5") + value("a.n", "Integer", "7")
              + value("a.label", "String", "x y") + value("flag", "Boolean", "true")    # no prefix: taken as named
              + '</ssv:Parameters></ssv:ParameterSet></ssd:ParameterValues></ssd:ParameterBinding>'
              '<ssd:ParameterBinding />')
    lin = '<ssc:LinearTransformation factor="2" offset="-1" />'
    f = _ssd(tmp_path, _con("a", "y", "b", "u", lin) + _con("a", "y", "b", "w")
             + _con("a", "y", "b", "u", '<ssc:LinearTransformation />') + _con("a", "y", "e", "in")
             + _con("e", "out", "b", "u"), inline)
    system = ssp.read_ssd(f)
    assert list(system.components) == ["a", "b", "e"] and system.path == f
    a, b, e = (system.components[n] for n in "abe")
    assert (a.name, b.name, e.name) == ("a", "b", "e") and (a.source, b.source) == ("a.fmu", "")
    assert a.parameters == {"p": 2.5, "n": 7, "label": "x y", "flag": True} and b.parameters == {}
    assert a.connectors == {"y": ("output", "Real", "N"), "z": ("output", "Real", "N"), "k": ("output", "Integer", ""),
                            "p": ("parameter", "Real", "m"), "n": ("parameter", "Integer", ""),
                            "flag": ("parameter", "Boolean", ""), "label": ("parameter", "String", "")}
    assert b.connectors["w"] == ("input", "Real", "") and e.connectors == {}
    assert [(c.start, c.end, c.factor, c.offset) for c in system.connections] == [
        (("a", "y"), ("b", "u"), 2.0, -1.0), (("a", "y"), ("b", "w"), 1.0, 0.0), (("a", "y"), ("b", "u"), 1.0, 0.0),
        (("a", "y"), ("e", "in"), 1.0, 0.0), (("e", "out"), ("b", "u"), 1.0, 0.0)]
    assert (system.start_time, system.stop_time, system.step_size) == (0.0, 600.0, None)


def test_an_ssd_experiment_is_read_with_the_defaults_for_what_it_leaves_out(tmp_path):
    exp = ('<ssd:DefaultExperiment stopTime="12.5"><ssd:Annotations><ssc:Annotation type="x">'
           '<osp:Algorithm><osp:FixedStepAlgorithm baseStepSize="0.25" /></osp:Algorithm>'
           '</ssc:Annotation></ssd:Annotations></ssd:DefaultExperiment>')
    system = ssp.read_ssd(_ssd(tmp_path, experiment=exp))
    assert (system.start_time, system.stop_time, system.step_size) == (ssp.START_TIME, 12.5, 0.25)
    system = ssp.read_ssd(_ssd(tmp_path, experiment='<ssd:DefaultExperiment startTime="3" />'))
    assert (system.start_time, system.stop_time, system.step_size) == (3.0, ssp.STOP_TIME, None)


@pytest.mark.parametrize("connections, bindings, experiment, message", [
    (_con("c", "y", "b", "u"), "", "", "<Connection startElement='c' startConnector='y' endElement='b' "
     "endConnector='u'>: unknown component 'c'"),
    (_con("a", "y", "c", "u"), "", "", "<Connection startElement='a' startConnector='y' endElement='c' "
     "endConnector='u'>: unknown component 'c'"),
    (_con("a", "q", "b", "u"), "", "", "<Connection startElement='a' startConnector='q' endElement='b' "
     "endConnector='u'>: component 'a' has no connector 'q'"),
    (_con("a", "y", "b", "z"), "", "", "<Connection startElement='a' startConnector='y' endElement='b' "
     "endConnector='z'>: component 'b' has no connector 'z'"),
    (_con("a", "k", "b", "u"), "", "", "<Connection startElement='a' startConnector='k' endElement='b' "
     "endConnector='u'>: type mismatch, a.k is Integer but b.u is Real"),
    (_con("a", "p", "b", "m"), "", "", "<Connection startElement='a' startConnector='p' endElement='b' "
     "endConnector='m'>: a connection runs from an output (a.p is parameter) to an input (b.m is input)"),
    (_con("b", "u", "b", "m"), "", "", "<Connection startElement='b' startConnector='u' endElement='b' "
     "endConnector='m'>: a connection runs from an output (b.u is input) to an input (b.m is input)"),
    (_con("a", "y", "a", "k"), "", "", "<Connection startElement='a' startConnector='y' endElement='a' "
     "endConnector='k'>: type mismatch, a.y is Real but a.k is Integer"),
    (_con("a", "k", "b", "w"), "", "", "<Connection startElement='a' startConnector='k' endElement='b' "
     "endConnector='w'>: type mismatch, a.k is Integer but b.w is Real"),
    (_con("a", "y", "a", "z"), "", "", "<Connection startElement='a' startConnector='y' endElement='a' "
     "endConnector='z'>: a connection runs from an output (a.y is output) to an input (a.z is output)"),
    (_con("e", "out", "a", "k"), "", "", "<Connection startElement='e' startConnector='out' endElement='a' "
     "endConnector='k'>: a connection runs from an output (e.out is ) to an input (a.k is output)"),
    (_con("a", "p", "e", "in"), "", "", "<Connection startElement='a' startConnector='p' endElement='e' "
     "endConnector='in'>: a connection runs from an output (a.p is parameter) to an input (e.in is )"),
    ("", '<ssd:ParameterBinding><ssd:ParameterValues><ssv:ParameterSet version="1.0" name="i"><ssv:Parameters>'
     '<ssv:Parameter name="XXXXp"><ssv:Real value="1" /></ssv:Parameter></ssv:Parameters></ssv:ParameterSet>'
     '</ssd:ParameterValues></ssd:ParameterBinding>', "",
     "<ParameterBinding >: parameter 'XXXXp' is not a connector of component 'a'"),
    (_con("a", "y", "a", "p"), "", "", "<Connection startElement='a' startConnector='y' endElement='a' "
     "endConnector='p'>: unit mismatch, a.y is in N but a.p in m"),
    (_con("a", "y", "b", "m"), "", "", "<Connection startElement='a' startConnector='y' endElement='b' "
     "endConnector='m'>: unit mismatch, a.y is in N but b.m in m"),
    ("", '<ssd:ParameterBinding><ssd:ParameterValues><ssv:ParameterSet version="1.0" name="i"><ssv:Parameters>'
     '<ssv:Parameter name="q"><ssv:Real value="1" /></ssv:Parameter></ssv:Parameters></ssv:ParameterSet>'
     '</ssd:ParameterValues></ssd:ParameterBinding>', "",
     "<ParameterBinding >: parameter 'q' is not a connector of component 'a'"),
    ("", '<ssd:ParameterBinding><ssd:ParameterValues><ssv:ParameterSet version="1.0" name="i"><ssv:Parameters>'
     '<ssv:Parameter name="p"><ssv:Real value="x" /></ssv:Parameter></ssv:Parameters></ssv:ParameterSet>'
     '</ssd:ParameterValues></ssd:ParameterBinding>', "", "<Real value='x'>: 'x' is not a Real"),
    # inline values are read as an SSV's: a name and one typed value each
    ("", '<ssd:ParameterBinding><ssd:ParameterValues><ssv:ParameterSet version="1.0" name="i"><ssv:Parameters>'
     '<ssv:Parameter name="p" /></ssv:Parameters></ssv:ParameterSet>'
     '</ssd:ParameterValues></ssd:ParameterBinding>', "", "<Parameter name='p'>: a parameter needs a name and one typed value"),
    ("", '<ssd:ParameterBinding><ssd:ParameterValues><ssv:ParameterSet version="1.0" name="i"><ssv:Parameters>'
     '<ssv:Parameter><ssv:Real value="1" /></ssv:Parameter></ssv:Parameters></ssv:ParameterSet>'
     '</ssd:ParameterValues></ssd:ParameterBinding>', "", "<Parameter >: a parameter needs a name and one typed value"),
    ("", "", '<ssd:DefaultExperiment><osp:FixedStepAlgorithm baseStepSize="-1" /></ssd:DefaultExperiment>',
     "step size -1.0 must be positive"),
    ("", "", '<ssd:DefaultExperiment><osp:FixedStepAlgorithm baseStepSize="INF" /></ssd:DefaultExperiment>',
     "step size inf must be positive"),
    ("", "", '<ssd:DefaultExperiment><osp:FixedStepAlgorithm baseStepSize="0" /></ssd:DefaultExperiment>',
     "step size 0.0 must be positive")])
def test_a_bad_ssd_is_refused_with_the_file_and_the_element_named(tmp_path, connections, bindings, experiment,
                                                                   message):
    f = _ssd(tmp_path, connections, bindings, experiment)
    with pytest.raises(ssp.SSPError) as e:
        ssp.read_ssd(f)
    assert str(e.value) == f"{f}: {message}"


def test_an_ssd_without_a_system_or_that_is_not_xml_is_refused_with_the_file_named(tmp_path):
    f = tmp_path / "SystemStructure.ssd"
    f.write_text(f"<ssd:SystemStructureDescription {_NS} />")
    with pytest.raises(ssp.SSPError) as e:
        ssp.read_ssd(tmp_path)
    assert str(e.value) == f"{f}: no <ssd:System>"
    f.write_text("<")
    with pytest.raises(ssp.SSPError) as e:
        ssp.read_ssd(f)
    assert str(e.value).startswith(f"{f}: cannot read system structure: ")


def test_an_ssd_without_elements_or_connections_is_an_empty_system(tmp_path):
    f = tmp_path / "s.ssd"
    f.write_text(f'<ssd:SystemStructureDescription {_NS}><ssd:System name="s" /></ssd:SystemStructureDescription>')
    system = ssp.read_ssd(f)
    assert system.components == {} and system.connections == [] and system.step_size is None


@pytest.mark.parametrize("variant", [None, *ssp.VARIANTS])
def test_the_systems_instances_and_connections_are_the_committed_ssds(variant):
    """instances() and connections() (which the start values and the checks use) against the
    committed SSD of the system or variant: its components' models and its connections."""
    system = ssp.read_ssd(SSP_DIR if variant is None else SSP_DIR / "variants" / variant)
    assert ssp.instances(variant) == {name: Path(c.source).stem for name, c in system.components.items()}
    assert list(ssp.instances(variant)) == list(system.components)                   # Gauss-Seidel order
    assert sorted(ssp.connections(variant)) == sorted((*c.start, *c.end) for c in system.connections)


def test_the_units_of_a_systems_outputs_are_those_of_its_outputs_only():
    system = ssp.read_ssd(SSP_DIR)
    units = ssp.units_of(system)
    for c in system.connections:
        assert ".".join(c.start) in units and ".".join(c.end) not in units          # outputs, not inputs
    assert units["cable.fairlead_force_next.x"] == "N" and units["platform.roll"] == "rad"
    assert not any(k.startswith("platform.") and k.split(".", 1)[1] in system.components["platform"].parameters
                   for k in units)                                                    # nor parameters
