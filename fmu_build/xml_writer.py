"""Write modelDescription.xml (FMI 2.0 and 3.0) and sources/buildDescription.xml for a model."""
from __future__ import annotations

from xml.sax.saxutils import quoteattr

from cosim.engine.variables import UNITS, Model, Variable

GENERATION_TOOL = "ism-dubins-fmi build_fmu.py"

#: the fmiModelDescription attributes that let an FMU be handed on (FMI 2.0 and 3.0 both define
#: them); the licence text travels in the FMU as documentation/licenses/LICENSE.txt (package.stage)
COPYRIGHT = "Copyright (c) 2026, the ism-dubins-fmi authors"
LICENSE = "BSD-2-Clause"

LOG_CATEGORIES = (
    ("logStatusError", "Errors: rejected values, wrong call order, inadmissible parameters"),
    ("logAll", "Diagnostic messages (with debug logging on)"),
)

_FMI3_TYPES = {"Real": "Float64", "Integer": "Int32", "Boolean": "Boolean", "String": "String"}


def _num(value) -> str:
    return repr(float(value)) if isinstance(value, float) else str(value)


def _units(model: Model) -> list[str]:
    used = sorted({v.unit for v in model.all_variables if v.unit} | {"s"})  # s: the time variable
    lines = ["  <UnitDefinitions>"]
    for unit in used:
        exps = UNITS[unit]
        if exps:
            attrs = " ".join(f'{k}="{e}"' for k, e in exps.items())
            lines.append(f'    <Unit name={quoteattr(unit)}><BaseUnit {attrs}/></Unit>')
        else:
            lines.append(f'    <Unit name={quoteattr(unit)}/>')
    lines.append("  </UnitDefinitions>")
    return lines


#: Every interface of every FMU gets, sets and serialises its state (fmu_core.c).
_FMI2_STATE = 'canGetAndSetFMUstate="true" canSerializeFMUstate="true"'
_FMI3_STATE = 'canGetAndSetFMUState="true" canSerializeFMUState="true"'


def _log_categories() -> list[str]:
    return (["  <LogCategories>"]
            + [f"    <Category name={quoteattr(n)} description={quoteattr(d)}/>" for n, d in LOG_CATEGORIES]
            + ["  </LogCategories>"])


def _header(model: Model, version: str, id_attr: str) -> list[str]:
    return [
        '<?xml version="1.0" encoding="UTF-8"?>',
        f'<fmiModelDescription fmiVersion="{version}" modelName={quoteattr(model.name)} '
        f'{id_attr}={quoteattr(model.instantiation_token)} description={quoteattr(model.description)} '
        f'generationTool={quoteattr(GENERATION_TOOL)} copyright={quoteattr(COPYRIGHT)} '
        f'license={quoteattr(LICENSE)} variableNamingConvention="flat"'
        + (' numberOfEventIndicators="0">' if version == "2.0" else ">"),
    ]


def _type_attrs(v: Variable, with_start: bool) -> str:
    attrs = []
    if with_start and v.start is not None and v.type != "String":
        start = ("true" if v.start else "false") if v.type == "Boolean" else _num(v.start)
        attrs.append(f'start="{start}"')
    if v.unit and v.type == "Real":
        attrs.append(f"unit={quoteattr(v.unit)}")
    if v.min is not None:
        attrs.append(f'min="{_num(v.min)}"')
    if v.max is not None:
        attrs.append(f'max="{_num(v.max)}"')
    return " ".join(attrs)


def _dependencies(model: Model, v: Variable) -> str:
    """Output dependency attributes; FMI 2 indices equal value references here (see below)."""
    deps = " ".join(str(model.by_name(d).value_reference) for d in v.depends)
    kinds = " ".join("dependent" for _ in v.depends)
    return f'dependencies="{deps}" dependenciesKind="{kinds}"'


def _model_exchange_fmi2(model: Model, source_files: list[str]) -> list[str]:
    """The Model Exchange interface of a model with continuous states: the same binary (model
    identifier) as its co-simulation interface."""
    if not model.states:
        return []
    return ([f'  <ModelExchange modelIdentifier={quoteattr(model.name)} '
             'completedIntegratorStepNotNeeded="true" canNotUseMemoryManagementFunctions="true" '
             f'{_FMI2_STATE}>',
             "    <SourceFiles>"]
            + [f"      <File name={quoteattr(f)}/>" for f in source_files]
            + ["    </SourceFiles>", "  </ModelExchange>"])


def model_description_fmi2(model: Model, source_files: list[str]) -> str:
    lines = _header(model, "2.0", "guid")
    lines += _model_exchange_fmi2(model, source_files)
    lines += [f'  <CoSimulation modelIdentifier={quoteattr(model.name)} '
              'canHandleVariableCommunicationStepSize="true" canNotUseMemoryManagementFunctions="true" '
              f'{_FMI2_STATE}>',
              "    <SourceFiles>"]
    lines += [f"      <File name={quoteattr(f)}/>" for f in source_files]
    lines += ["    </SourceFiles>", "  </CoSimulation>"]
    lines += _units(model) + _log_categories()
    lines.append(f'  <DefaultExperiment startTime="0" stepSize="{_num(model.step_size)}"/>')
    lines.append("  <ModelVariables>")
    # FMI 2 makes the independent variable optional, and FMI Library (libcosim's importer)
    # rejects a declared one without a start value, so time (value reference 0) is left out.
    for v in model.all_variables:
        lines.append(f'    <ScalarVariable name={quoteattr(v.name)} valueReference="{v.value_reference}" '
                     f'causality="{v.causality}" variability="{v.variability}" '
                     f'description={quoteattr(v.description)}>')
        if v.type == "String":
            lines.append(f"      <String start={quoteattr(v.start)}/>")
        else:
            attrs = _type_attrs(v, with_start=True)
            if v.derivative_of:
                attrs += f' derivative="{model.by_name(v.derivative_of).value_reference}"'
            lines.append(f"      <{v.type}{' ' + attrs.strip() if attrs.strip() else ''}/>")
        lines.append("    </ScalarVariable>")
    lines.append("  </ModelVariables>")
    # FMI 2 refers to variables by 1-based position, which equals the value reference here.
    outputs = [v for v in model.variables if v.causality == "output"]
    lines.append("  <ModelStructure>")
    lines.append("    <Outputs>")
    for v in outputs:
        lines.append(f'      <Unknown index="{v.value_reference}" {_dependencies(model, v)}/>')
    lines.append("    </Outputs>")
    if model.derivatives:
        lines.append("    <Derivatives>")
        for v in model.derivatives:
            lines.append(f'      <Unknown index="{v.value_reference}" {_dependencies(model, v)}/>')
        lines.append("    </Derivatives>")
    lines.append("    <InitialUnknowns>")
    lines += [f'      <Unknown index="{v.value_reference}"/>' for v in outputs + list(model.derivatives)]
    lines.append("    </InitialUnknowns>")
    lines.append("  </ModelStructure>")
    lines.append("</fmiModelDescription>")
    return "\n".join(lines) + "\n"


def model_description_fmi3(model: Model) -> str:
    lines = _header(model, "3.0", "instantiationToken")
    if model.states:  # the same binary serves Model Exchange and co-simulation
        lines.append(f'  <ModelExchange modelIdentifier={quoteattr(model.name)} '
                     f'needsCompletedIntegratorStep="false" {_FMI3_STATE}/>')
    lines.append(f'  <CoSimulation modelIdentifier={quoteattr(model.name)} '
                 f'canHandleVariableCommunicationStepSize="true" {_FMI3_STATE}/>')
    lines += _units(model) + _log_categories()
    lines.append(f'  <DefaultExperiment startTime="0" stepSize="{_num(model.step_size)}"/>')
    lines.append("  <ModelVariables>")
    lines.append('    <Float64 name="time" valueReference="0" causality="independent" '
                 'variability="continuous" unit="s" description="simulation time"/>')
    for v in model.all_variables:
        tag = _FMI3_TYPES[v.type]
        head = (f'    <{tag} name={quoteattr(v.name)} valueReference="{v.value_reference}" '
                f'causality="{v.causality}" variability="{v.variability}" '
                f'description={quoteattr(v.description)}')
        attrs = _type_attrs(v, with_start=True)
        if v.derivative_of:
            attrs += f' derivative="{model.by_name(v.derivative_of).value_reference}"'
        attrs = attrs.strip()
        if v.type == "String":
            lines.append(f"{head}><Start value={quoteattr(v.start)}/></{tag}>")
        else:
            lines.append(f"{head}{' ' + attrs if attrs else ''}/>")
    lines.append("  </ModelVariables>")
    outputs = [v for v in model.variables if v.causality == "output"]
    lines.append("  <ModelStructure>")
    for v in outputs:
        lines.append(f'    <Output valueReference="{v.value_reference}" {_dependencies(model, v)}/>')
    for v in model.derivatives:
        lines.append(f'    <ContinuousStateDerivative valueReference="{v.value_reference}" '
                     f'{_dependencies(model, v)}/>')
    lines += [f'    <InitialUnknown valueReference="{v.value_reference}"/>'
              for v in outputs + list(model.derivatives)]
    lines.append("  </ModelStructure>")
    lines.append("</fmiModelDescription>")
    return "\n".join(lines) + "\n"


def build_description(model: Model, source_files: list[str]) -> str:
    """``sources/buildDescription.xml`` (FMI 3.0 format; fmpy also reads it for FMI 2.0)."""
    lines = ['<?xml version="1.0" encoding="UTF-8"?>',
             '<fmiBuildDescription fmiVersion="3.0">',
             f"  <BuildConfiguration modelIdentifier={quoteattr(model.name)}>",
             '    <SourceFileSet language="C99">']
    lines += [f"      <SourceFile name={quoteattr(f)}/>" for f in source_files]
    lines += ["    </SourceFileSet>",
              '    <Library name="m" external="true" description="the C math library (libm); '
              'link it on POSIX platforms"/>',
              "  </BuildConfiguration>", "</fmiBuildDescription>"]
    return "\n".join(lines) + "\n"
