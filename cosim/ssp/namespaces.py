"""XML namespaces of SSP 1.0."""
SSD = "http://ssp-standard.org/SSP1/SystemStructureDescription"
SSC = "http://ssp-standard.org/SSP1/SystemStructureCommon"
SSV = "http://ssp-standard.org/SSP1/SystemStructureParameterValues"
NS = {"ssd": SSD, "ssc": SSC, "ssv": SSV}
