<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="StairFmu" guid="{5a1f0c7e-3b2d-4e8f-9a61-1d2c3b4a5e6f}"
                     description="Counts steps, asks to terminate at stop_time, discards long steps (tests)"
                     variableNamingConvention="flat" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="StairFmu" canHandleVariableCommunicationStepSize="true"
                canGetAndSetFMUstate="true"/>
  <DefaultExperiment startTime="0" stopTime="10" stepSize="0.2"/>
  <ModelVariables>
    <ScalarVariable name="u" valueReference="0" causality="input" variability="continuous"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="y" valueReference="1" causality="output" variability="continuous" initial="calculated"><Real/></ScalarVariable>
    <ScalarVariable name="stop_time" valueReference="2" causality="parameter" variability="fixed" initial="exact"><Real start="1e300"/></ScalarVariable>
    <ScalarVariable name="max_step" valueReference="3" causality="parameter" variability="fixed" initial="exact"><Real start="1e300"/></ScalarVariable>
    <ScalarVariable name="no_set_prior" valueReference="4" causality="output" variability="discrete" initial="exact"><Real start="-1"/></ScalarVariable>
    <ScalarVariable name="counter" valueReference="0" causality="output" variability="discrete" initial="exact"><Integer start="0"/></ScalarVariable>
    <ScalarVariable name="discard_from" valueReference="1" causality="parameter" variability="fixed" initial="exact"><Integer start="1000000000"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="2" dependencies=""/>
      <Unknown index="5" dependencies=""/>
      <Unknown index="6" dependencies=""/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="2" dependencies="1"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
