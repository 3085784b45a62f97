<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="StatusFmu" guid="{6a4a5f0c-1f4e-4d6b-9a1e-status-fmu-test}"
    description="Test FMU: y = u, then fmi2Error or fmi2Fatal from step fail_at on" generationTool="phd-cosim tests"
    variableNamingConvention="flat">
  <CoSimulation modelIdentifier="StatusFmu" canGetAndSetFMUstate="false" canNotUseMemoryManagementFunctions="true"/>
  <LogCategories>
    <Category name="logStatusError"/>
  </LogCategories>
  <ModelVariables>
    <ScalarVariable name="u" valueReference="0" causality="input" variability="continuous" description="input">
      <Real start="0"/>
    </ScalarVariable>
    <ScalarVariable name="y" valueReference="1" causality="output" variability="continuous" description="y = u">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="fail_at" valueReference="2" causality="parameter" variability="fixed" description="first failing step">
      <Integer start="3"/>
    </ScalarVariable>
    <ScalarVariable name="status_at_fail" valueReference="3" causality="parameter" variability="fixed" description="3 Error, 4 Fatal">
      <Integer start="3"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="2" dependencies=""/>
    </Outputs>
  </ModelStructure>
</fmiModelDescription>
