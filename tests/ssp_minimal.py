"""Write a minimal SSP 1.0 archive (components, connections, Real parameter values as SSV) for the test hosts."""
from __future__ import annotations

import zipfile
from pathlib import Path
from xml.sax.saxutils import quoteattr

SSD_NS = ('xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon" '
          'xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription"')
SSV_NS = ('xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon" '
          'xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues"')


def write_ssp(path: Path, components: dict, connections: list, parameters: dict) -> Path:
    """components: name -> (fmu_path, {connector: 'input'|'output'}); connections: (src, out, dst, in);
    parameters: component -> {name: float}. Returns path."""
    with zipfile.ZipFile(path, "w") as ssp:
        elements = []
        for name, (fmu, connectors) in components.items():
            ssp.write(fmu, f"resources/{name}.fmu")
            rows = "".join(f'<ssd:Connector name={quoteattr(c)} kind="{kind}"><ssc:Real/></ssd:Connector>'
                           for c, kind in connectors.items())
            binding = ""
            if parameters.get(name):
                values = "".join(f'<ssv:Parameter name={quoteattr(p)}><ssv:Real value="{v!r}"/></ssv:Parameter>'
                                 for p, v in parameters[name].items())
                ssp.writestr(f"ssv/{name}.ssv", f'<?xml version="1.0" encoding="UTF-8"?><ssv:ParameterSet {SSV_NS} '
                             f'version="1.0" name="{name}"><ssv:Parameters>{values}</ssv:Parameters></ssv:ParameterSet>')
                binding = (f'<ssd:ParameterBindings><ssd:ParameterBinding source="ssv/{name}.ssv"/>'
                           f'</ssd:ParameterBindings>')
            elements.append(f'<ssd:Component name={quoteattr(name)} source="resources/{name}.fmu">'
                            f'<ssd:Connectors>{rows}</ssd:Connectors>{binding}</ssd:Component>')
        links = "".join(f'<ssd:Connection startElement="{a}" startConnector="{b}" endElement="{c}" endConnector="{d}"/>'
                        for a, b, c, d in connections)
        ssp.writestr("SystemStructure.ssd", f'<?xml version="1.0" encoding="UTF-8"?><ssd:SystemStructureDescription '
                     f'{SSD_NS} name="test" version="1.0"><ssd:System name="test"><ssd:Elements>{"".join(elements)}'
                     f'</ssd:Elements><ssd:Connections>{links}</ssd:Connections></ssd:System>'
                     f'</ssd:SystemStructureDescription>')
    return path
