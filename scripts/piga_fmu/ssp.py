"""Build build/PIGA_on_BaseMotion.ssp: an SSP 1.0 system (the Modelica Association's System
Structure and Parameterization format) in which BaseMotion.fmu drives the nine base-motion
inputs of PIGA.fmu, with the base-motion profile in a parameter set (resources/*.ssv).

    piga-fmu ssp [--profile coning|tumble|sine|rate_table|constant] [--out PATH]
"""
import os
import sys
import zipfile

from .driver import INPUTS
from .paths import BUILD

SSP = os.path.join(BUILD, "PIGA_on_BaseMotion.ssp")
SYSTEM_OUTPUTS = ("alpha", "alpha_dot", "beta", "a_ind", "a_comp", "dV_ind")

# BaseMotion parameter values of each shipped profile (see fmu_src/basemotion/basemotion.h)
PROFILES = {
    "constant": {"profile": 0, "a_x": 9.81, "omega_y": 2.0},
    "rate_table": {"profile": 1, "rate": 2.0, "rate_accel": 4.0},
    "sine": {"profile": 2, "a_x": 9.81, "axis": 1, "amplitude": 2.0, "frequency": 1.5},
    "coning": {"profile": 3, "a_x": 9.81, "amplitude": 1.0, "frequency": 1.0},
    "tumble": {"profile": 4, "rate": 0.5},
}
INTEGER_PARAMETERS = {"profile", "axis"}

NS = ('xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon" '
      'xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription" '
      'xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues"')


def connector(name, kind):
    return f'<ssd:Connector name="{name}" kind="{kind}"><ssc:Real/></ssd:Connector>'


def system_description():
    piga = [connector(n, "input") for n in INPUTS] + [connector(n, "output")
                                                      for n in SYSTEM_OUTPUTS]
    base = [connector(n, "output") for n in INPUTS]
    links = [f'<ssd:Connection startElement="BaseMotion" startConnector="{n}" '
             f'endElement="PIGA" endConnector="{n}"/>' for n in INPUTS]
    links += [f'<ssd:Connection startElement="PIGA" startConnector="{n}" endConnector="{n}"/>'
              for n in SYSTEM_OUTPUTS]
    outputs = [connector(n, "output") for n in SYSTEM_OUTPUTS]
    nl = "\n          "
    return f'''<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription {NS} version="1.0" name="PIGA_on_BaseMotion">
  <ssd:System name="System">
    <ssd:Connectors>
      {(nl[:-4]).join(outputs)}
    </ssd:Connectors>
    <ssd:ParameterBindings>
      <ssd:ParameterBinding source="resources/base_motion.ssv"/>
    </ssd:ParameterBindings>
    <ssd:Elements>
      <ssd:Component name="BaseMotion" type="application/x-fmu-sharedlibrary"
                     source="resources/BaseMotion.fmu">
        <ssd:Connectors>
          {nl.join(base)}
        </ssd:Connectors>
      </ssd:Component>
      <ssd:Component name="PIGA" type="application/x-fmu-sharedlibrary"
                     source="resources/PIGA.fmu">
        <ssd:Connectors>
          {nl.join(piga)}
        </ssd:Connectors>
      </ssd:Component>
    </ssd:Elements>
    <ssd:Connections>
      {(nl[:-4]).join(links)}
    </ssd:Connections>
  </ssd:System>
</ssd:SystemStructureDescription>
'''


def parameter_values(profile):
    rows = []
    for name, value in PROFILES[profile].items():
        kind = "Integer" if name in INTEGER_PARAMETERS else "Real"
        rows.append(f'    <ssv:Parameter name="BaseMotion.{name}"><ssv:{kind} value="{value}"/>'
                    f'</ssv:Parameter>')
    body = "\n".join(rows)
    return f'''<?xml version="1.0" encoding="UTF-8"?>
<ssv:ParameterSet {NS} version="1.0" name="{profile}">
  <ssv:Parameters>
{body}
  </ssv:Parameters>
</ssv:ParameterSet>
'''


def build(profile="coning", path=SSP):
    """Write the .ssp (needs build/PIGA.fmu and build/BaseMotion.fmu: make fmu)."""
    for fmu in ("PIGA.fmu", "BaseMotion.fmu"):
        if not os.path.exists(os.path.join(BUILD, fmu)):
            sys.exit(f"build/{fmu} is missing: run `make fmu`")
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as z:
        z.writestr("SystemStructure.ssd", system_description())
        z.writestr("resources/base_motion.ssv", parameter_values(profile))
        for fmu in ("PIGA.fmu", "BaseMotion.fmu"):
            z.write(os.path.join(BUILD, fmu), f"resources/{fmu}")
    return path


def add_arguments(parser):
    parser.add_argument("--profile", default="coning", choices=sorted(PROFILES),
                        help="base-motion profile (default coning)")
    parser.add_argument("--out", default=SSP, help="the .ssp to write (default %(default)s)")


def run(args):
    print(f"written {build(args.profile, args.out)}")
