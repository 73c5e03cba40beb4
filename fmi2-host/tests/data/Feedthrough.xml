<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription
  xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
  fmiVersion="2.0"
  modelName="Feedthrough"
  description="A model to test different variable types, causalities, and variabilities"
  author="Reference FMUs authors"
  version="0.0.30"
  copyright="Copyright (c) 2024"
  license="BSD-2-Clause"
  guid="{37B954F1-CC86-4D8F-B97F-C7C36F6670D2}"
  generationTool="Reference FMUs (development build)"
  generationDateAndTime="2024-01-01T00:00:00Z"
  variableNamingConvention="structured"
  numberOfEventIndicators="0">
  <ModelExchange modelIdentifier="Feedthrough" canGetAndSetFMUstate="true" canSerializeFMUstate="true">
    <SourceFiles>
      <File name="all.c"/>
    </SourceFiles>
  </ModelExchange>
  <CoSimulation
    modelIdentifier="Feedthrough"
    canHandleVariableCommunicationStepSize="true"
    canGetAndSetFMUstate="1"
    canSerializeFMUstate="true"
    maxOutputDerivativeOrder="0">
    <SourceFiles>
      <File name="all.c"/>
      <File name="model.c"/>
    </SourceFiles>
  </CoSimulation>
  <TypeDefinitions>
    <SimpleType name="Option" description="An enumeration">
      <Enumeration>
        <Item name="Option 1" value="1" description="First option"/>
        <Item name="Option 2" value="2" description="Second option"/>
      </Enumeration>
    </SimpleType>
  </TypeDefinitions>
  <LogCategories>
    <Category name="logEvents" description="Log events"/>
    <Category name="logStatusError" description="Log error messages"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="2"/>
  <VendorAnnotations>
    <Tool name="someTool"><anything goes="here"><deeper/></anything></Tool>
  </VendorAnnotations>
  <ModelVariables>
    <!-- 1 -->
    <ScalarVariable name="time" valueReference="0" causality="independent" variability="continuous" description="Simulation time">
      <Real/>
    </ScalarVariable>
    <!-- 2 -->
    <ScalarVariable name="Float64_fixed_parameter" valueReference="5" causality="parameter" variability="fixed">
      <Real start="0"/>
    </ScalarVariable>
    <!-- 3 -->
    <ScalarVariable name="Float64_tunable_parameter" valueReference="6" causality="parameter" variability="tunable">
      <Real start="0"/>
    </ScalarVariable>
    <!-- 4 -->
    <ScalarVariable name="Float64_continuous_input" valueReference="7" causality="input" canHandleMultipleSetPerTimeInstant="false">
      <Real start="0"/>
      <Annotations><Tool name="x"/></Annotations>
    </ScalarVariable>
    <!-- 5 -->
    <ScalarVariable name="Float64_continuous_output" valueReference="8" causality="output" initial="calculated">
      <Real/>
    </ScalarVariable>
    <!-- 6 -->
    <ScalarVariable name="Float64_discrete_input" valueReference="9" causality="input" variability="discrete">
      <Real start="0"/>
    </ScalarVariable>
    <!-- 7 -->
    <ScalarVariable name="Float64_discrete_output" valueReference="10" causality="output" variability="discrete" initial="calculated">
      <Real/>
    </ScalarVariable>
    <!-- 8 -->
    <ScalarVariable name="Int32_input" valueReference="19" causality="input" variability="discrete">
      <Integer start="0"/>
    </ScalarVariable>
    <!-- 9 -->
    <ScalarVariable name="Int32_output" valueReference="20" causality="output" variability="discrete" initial="calculated">
      <Integer/>
    </ScalarVariable>
    <!-- 10 -->
    <ScalarVariable name="Boolean_input" valueReference="27" causality="input" variability="discrete">
      <Boolean start="false"/>
    </ScalarVariable>
    <!-- 11 -->
    <ScalarVariable name="Boolean_output" valueReference="28" causality="output" variability="discrete" initial="calculated">
      <Boolean/>
    </ScalarVariable>
    <!-- 12 -->
    <ScalarVariable name="String_parameter" valueReference="29" causality="parameter" variability="fixed">
      <String start="Set me!"/>
    </ScalarVariable>
    <!-- 13 -->
    <ScalarVariable name="Enumeration_input" valueReference="33" causality="input" variability="discrete">
      <Enumeration declaredType="Option" start="1"/>
    </ScalarVariable>
    <!-- 14 -->
    <ScalarVariable name="Enumeration_output" valueReference="34" causality="output" variability="discrete" initial="calculated">
      <Enumeration declaredType="Option"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="5" dependencies="4" dependenciesKind="dependent"/>
      <Unknown index="7" dependencies="6"/>
      <Unknown index="9" dependencies="8"/>
      <Unknown index="11" dependencies="10"/>
      <Unknown index="14" dependencies="13"/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="5" dependencies="4"/>
      <Unknown index="7" dependencies="6"/>
      <Unknown index="9" dependencies="8"/>
      <Unknown index="11" dependencies="10"/>
      <Unknown index="14" dependencies="13"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
