<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="EndFmu" guid="{7c2e9b14-5d3a-4f60-8e21-3b9a0c4d6f15}"
                     description="Crashes or hangs at the end of a run on purpose (tests)"
                     variableNamingConvention="flat" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="EndFmu" canHandleVariableCommunicationStepSize="true"/>
  <DefaultExperiment startTime="0" stopTime="1" stepSize="0.1"/>
  <ModelVariables>
    <ScalarVariable name="y" valueReference="0" causality="output" variability="continuous" initial="exact"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="fail_at" valueReference="1" causality="parameter" variability="fixed" initial="exact"><Real start="1e300"/></ScalarVariable>
    <ScalarVariable name="end_mode" valueReference="0" causality="parameter" variability="fixed" initial="exact"><Integer start="0"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="1" dependencies=""/>
    </Outputs>
  </ModelStructure>
</fmiModelDescription>
