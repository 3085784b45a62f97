"""XML namespaces of SSP 1.0."""
SSD = "http://ssp-standard.org/SSP1/SystemStructureDescription"
SSC = "http://ssp-standard.org/SSP1/SystemStructureCommon"
SSV = "http://ssp-standard.org/SSP1/SystemStructureParameterValues"
NS = {"ssd": SSD, "ssc": SSC, "ssv": SSV}
PHD = "urn:phd-cosim"
FMU_ANNOTATION = "io.github.phd-cosim.fmu"  # ssc:Annotation type holding the GUID of the FMU written with a component
