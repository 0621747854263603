"""Write the closed loop as an SSP 1.0 archive (``ClosedLoop.ssp``) and validate it.

Layout of the archive::

    SystemStructure.ssd                       the system: components, connectors, connections
    resources/IsmController.fmu, resources/DubinsPlant.fmu
    resources/parameters/<set>/<Component>.ssv  one parameter set per named scenario

The parameter sets are bound per component (``ssd:ParameterBinding`` on each component,
the default set first), because that is where libcosim and ecos read them; libcosim applies
the first binding of every component when no set is named.  The communication step is given
twice, in the two annotations the fixed-step importers read: libcosim's
``osp:FixedStepAlgorithm baseStepSize`` under ``ssd:DefaultExperiment``, and
``osp:StepSizeHint`` on each component (read by libcosim and ecos).  Both importers match
elements by their literal ``ssd:``/``ssc:``/``ssv:``/``osp:`` prefixes (no namespace
processing), so the documents use exactly those prefixes.

Validation uses the SSP 1.0 schema that fmpy ships (``fmpy/ssp/schema``) through lxml, the
same check ``fmpy.ssp.ssd.read_ssd`` makes.
"""
from __future__ import annotations

import io
import zipfile
from pathlib import Path

from lxml import etree

from ...engine.variables import UNITS

from .system import ClosedLoopSystem, Component, ParameterSet

__all__ = ["NS", "SSD_NAME", "ssd_document", "ssv_document", "write_ssp", "validate_ssp",
           "SspValidationError", "parameter_set_path"]

NS = {
    "ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
    "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
    "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
    "osp": "http://opensimulationplatform.com/SSP/OSPAnnotations",
}
SSD_NAME = "SystemStructure.ssd"
OSP_ANNOTATION = "com.opensimulationplatform"
SYSTEM_NAME = "ClosedLoop"

# A fixed timestamp for every archive member: the same inputs give the same archive bytes.
_ZIP_DATE = (2020, 1, 1, 0, 0, 0)

_SSC_TYPE = {"Real": "Real", "Integer": "Integer", "Boolean": "Boolean", "String": "String"}
_KIND = {"input": "input", "output": "output", "parameter": "parameter"}


class SspValidationError(ValueError):
    """A document of the archive does not validate against the SSP 1.0 schema."""


def _q(prefix: str, tag: str) -> str:
    return f"{{{NS[prefix]}}}{tag}"


def _num(x: float) -> str:
    return repr(float(x))  # shortest string that reads back to the same double


def _value_text(var_type: str, value) -> str:
    if var_type == "Real":
        return _num(value)
    if var_type == "Integer":
        return str(int(value))
    if var_type == "Boolean":
        return "true" if value else "false"
    return str(value)


def resource_path(component: Component) -> str:
    return f"resources/{component.fmu.name}"


def parameter_set_path(set_name: str, component_name: str) -> str:
    return f"resources/parameters/{set_name}/{component_name}.ssv"


def _units_used(system: ClosedLoopSystem) -> list[str]:
    return sorted({v.unit for c in system.components for v in c.connectors if v.unit})


def _units(parent, prefix: str, names: list[str]) -> None:
    units = etree.SubElement(parent, _q(prefix, "Units"))
    for name in names:
        unit = etree.SubElement(units, _q("ssc", "Unit"), name=name)
        etree.SubElement(unit, _q("ssc", "BaseUnit"),
                         {k: str(e) for k, e in sorted(UNITS[name].items())})


def _osp_annotations(parent, child_tag: str, **attrs) -> None:
    annotations = etree.SubElement(parent, _q("ssd", "Annotations"))
    annotation = etree.SubElement(annotations, _q("ssc", "Annotation"), type=OSP_ANNOTATION)
    if child_tag == "FixedStepAlgorithm":
        algorithm = etree.SubElement(annotation, _q("osp", "Algorithm"))
        etree.SubElement(algorithm, _q("osp", child_tag), attrs)
    else:
        etree.SubElement(annotation, _q("osp", child_tag), attrs)


def ssd_document(system: ClosedLoopSystem) -> bytes:
    """``SystemStructure.ssd`` of the closed loop."""
    root = etree.Element(_q("ssd", "SystemStructureDescription"), nsmap=NS, version="1.0",
                         name=SYSTEM_NAME, generationTool="ism-cosim export (ism-dubins-fmi)")
    sys_el = etree.SubElement(root, _q("ssd", "System"), name=SYSTEM_NAME,
                              description="iSM path-tracking controller and uncertain Dubins "
                                          "plant (the paper's closed loop)")
    elements = etree.SubElement(sys_el, _q("ssd", "Elements"))
    for comp in system.components:
        el = etree.SubElement(elements, _q("ssd", "Component"), name=comp.name,
                              type="application/x-fmu-sharedlibrary", source=resource_path(comp),
                              implementation="CoSimulation")
        connectors = etree.SubElement(el, _q("ssd", "Connectors"))
        for v in comp.connectors:
            c = etree.SubElement(connectors, _q("ssd", "Connector"), name=v.name,
                                 kind=_KIND[v.causality])
            if v.description:
                c.set("description", v.description)
            t = etree.SubElement(c, _q("ssc", _SSC_TYPE[v.type]))
            if v.unit:
                t.set("unit", v.unit)
        bindings = etree.SubElement(el, _q("ssd", "ParameterBindings"))
        for ps in system.parameter_sets:
            etree.SubElement(bindings, _q("ssd", "ParameterBinding"),
                             type="application/x-ssp-parameter-set",
                             source=parameter_set_path(ps.name, comp.name))
        _osp_annotations(el, "StepSizeHint", value=_num(system.h))
    connections = etree.SubElement(sys_el, _q("ssd", "Connections"))
    for c in system.connections:
        etree.SubElement(connections, _q("ssd", "Connection"), startElement=c.start_element,
                         startConnector=c.start_connector, endElement=c.end_element,
                         endConnector=c.end_connector)
    units = _units_used(system)
    if units:
        _units(root, "ssd", units)
    experiment = etree.SubElement(root, _q("ssd", "DefaultExperiment"), startTime="0.0",
                                  stopTime=_num(system.t_end))
    _osp_annotations(experiment, "FixedStepAlgorithm", baseStepSize=_num(system.h))
    return etree.tostring(root, xml_declaration=True, encoding="UTF-8", pretty_print=True)


def ssv_document(parameter_set: ParameterSet, component: Component) -> bytes:
    """The values of ``parameter_set`` for ``component`` as an ``ssv:ParameterSet``."""
    root = etree.Element(_q("ssv", "ParameterSet"), nsmap={k: NS[k] for k in ("ssv", "ssc")},
                         version="1.0", name=parameter_set.name,
                         description=parameter_set.description)
    params = etree.SubElement(root, _q("ssv", "Parameters"))
    units = set()
    for name, value in parameter_set.values[component.name].items():
        var = component.variable(name)
        p = etree.SubElement(params, _q("ssv", "Parameter"), name=name)
        t = etree.SubElement(p, _q("ssv", var.type), value=_value_text(var.type, value))
        if var.type == "Real" and var.unit:
            t.set("unit", var.unit)
            units.add(var.unit)
    if units:
        _units(root, "ssv", sorted(units))
    return etree.tostring(root, xml_declaration=True, encoding="UTF-8", pretty_print=True)


def _schema(name: str) -> etree.XMLSchema:
    import fmpy

    return etree.XMLSchema(file=str(Path(fmpy.__file__).parent / "ssp" / "schema" / name))


def _validate(document: bytes, schema_name: str, what: str) -> None:
    schema = _schema(schema_name)
    tree = etree.parse(io.BytesIO(document))
    if not schema.validate(tree):
        errors = "\n".join(f"  line {e.line}: {e.message}" for e in schema.error_log)
        raise SspValidationError(f"{what} is not valid SSP 1.0 ({schema_name}):\n{errors}")


def validate_ssp(path: str | Path) -> list[str]:
    """Validate every ``.ssd`` and ``.ssv`` document of the archive against the SSP 1.0 schema
    (raises :class:`SspValidationError`); returns the names of the validated documents."""
    checked = []
    with zipfile.ZipFile(path) as zf:
        names = zf.namelist()
        if SSD_NAME not in names:
            raise SspValidationError(f"{path} has no {SSD_NAME} at its root")
        for name in names:
            if name.endswith(".ssd"):
                _validate(zf.read(name), "SystemStructureDescription.xsd", f"{path}:{name}")
            elif name.endswith(".ssv"):
                _validate(zf.read(name), "SystemStructureParameterValues.xsd", f"{path}:{name}")
            else:
                continue
            checked.append(name)
    return checked


def _write_member(zf: zipfile.ZipFile, name: str, data: bytes) -> None:
    info = zipfile.ZipInfo(name, date_time=_ZIP_DATE)
    info.compress_type = zipfile.ZIP_DEFLATED
    info.external_attr = 0o644 << 16
    zf.writestr(info, data)


def write_ssp(system: ClosedLoopSystem, path: str | Path) -> Path:
    """Write ``path`` (``ClosedLoop.ssp``), validated before it replaces an older file."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    try:
        with zipfile.ZipFile(tmp, "w") as zf:
            _write_member(zf, SSD_NAME, ssd_document(system))
            for comp in system.components:
                _write_member(zf, resource_path(comp), comp.fmu.read_bytes())
            for ps in system.parameter_sets:
                for comp in system.components:
                    _write_member(zf, parameter_set_path(ps.name, comp.name),
                                  ssv_document(ps, comp))
        validate_ssp(tmp)
        tmp.replace(path)
    finally:
        tmp.unlink(missing_ok=True)
    return path
