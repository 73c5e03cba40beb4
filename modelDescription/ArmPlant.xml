<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription
  fmiVersion="2.0"
  modelName="ArmPlant"
  guid="{0b941c48-2d3f-5dbc-ec09-ada4e2ac152d}"
  description="Identified two-joint robot arm (paper eq. 23): 2x2 transfer-function model in the ccf16 realization, exact zero-order-hold integration for any step, input gains, exact input dead time, actuator saturation, frequency scaling of all poles and zeros, seeded measurement noise"
  version="0.1.0"
  generationTool="prc-fmu 0.1.0"
  variableNamingConvention="flat"
  numberOfEventIndicators="0">
  <CoSimulation
    modelIdentifier="ArmPlant"
    needsExecutionTool="false"
    canHandleVariableCommunicationStepSize="true"
    canInterpolateInputs="false"
    maxOutputDerivativeOrder="0"
    canRunAsynchronuously="false"
    canBeInstantiatedOnlyOncePerProcess="false"
    canNotUseMemoryManagementFunctions="true"
    canGetAndSetFMUstate="true"
    canSerializeFMUstate="true"
    providesDirectionalDerivative="false"/>
  <UnitDefinitions>
    <Unit name="deg">
      <BaseUnit rad="1" factor="0.017453292519943295"/>
    </Unit>
    <Unit name="s">
      <BaseUnit s="1"/>
    </Unit>
  </UnitDefinitions>
  <LogCategories>
    <Category name="logStatusWarning" description="Warnings (always reported with fmi2Warning)"/>
    <Category name="logStatusDiscard" description="Discarded steps (always reported with fmi2Discard)"/>
    <Category name="logStatusError" description="Errors (always reported with fmi2Error)"/>
    <Category name="logStatusFatal" description="Fatal errors (always reported with fmi2Fatal)"/>
    <Category name="logEvents" description="Mode changes, design summary at initialization, constraint activity"/>
    <Category name="logAll" description="Every FMI call with its arguments (verbose)"/>
  </LogCategories>
  <DefaultExperiment startTime="0.0" stopTime="60.0" stepSize="0.05"/>
  <ModelVariables>
    <!-- index 1 -->
    <ScalarVariable name="u1" valueReference="0" description="Drive command of joint 1 (dimensionless), held over each step" causality="input" variability="continuous">
      <Real start="0.0"/>
    </ScalarVariable>
    <!-- index 2 -->
    <ScalarVariable name="u2" valueReference="1" description="Drive command of joint 2 (dimensionless), held over each step" causality="input" variability="continuous">
      <Real start="0.0"/>
    </ScalarVariable>
    <!-- index 3 -->
    <ScalarVariable name="d1" valueReference="2" description="Input disturbance added at plant input 1 (not delayed)" causality="input" variability="continuous">
      <Real start="0.0"/>
    </ScalarVariable>
    <!-- index 4 -->
    <ScalarVariable name="d2" valueReference="3" description="Input disturbance added at plant input 2 (not delayed)" causality="input" variability="continuous">
      <Real start="0.0"/>
    </ScalarVariable>
    <!-- index 5 -->
    <ScalarVariable name="y1" valueReference="4" description="Measured angle of joint 1 (with noise if noise_std &gt; 0)" causality="output" variability="continuous" initial="calculated">
      <Real unit="deg"/>
    </ScalarVariable>
    <!-- index 6 -->
    <ScalarVariable name="y2" valueReference="5" description="Measured angle of joint 2 (with noise if noise_std &gt; 0)" causality="output" variability="continuous" initial="calculated">
      <Real unit="deg"/>
    </ScalarVariable>
    <!-- index 7 -->
    <ScalarVariable name="y1_start" valueReference="6" description="Joint 1 angle the plant starts at rest at (default: pick posture)" causality="parameter" variability="fixed" initial="exact">
      <Real start="-40.019487185716294" unit="deg"/>
    </ScalarVariable>
    <!-- index 8 -->
    <ScalarVariable name="y2_start" valueReference="7" description="Joint 2 angle the plant starts at rest at (default: pick posture)" causality="parameter" variability="fixed" initial="exact">
      <Real start="95.07413519068092" unit="deg"/>
    </ScalarVariable>
    <!-- index 9 -->
    <ScalarVariable name="gain1" valueReference="8" description="Input gain mismatch of joint 1: v1 = gain1*u1(t - dead_time) + d1" causality="parameter" variability="fixed" initial="exact">
      <Real start="1.0"/>
    </ScalarVariable>
    <!-- index 10 -->
    <ScalarVariable name="gain2" valueReference="9" description="Input gain mismatch of joint 2: v2 = gain2*u2(t - dead_time) + d2" causality="parameter" variability="fixed" initial="exact">
      <Real start="1.0"/>
    </ScalarVariable>
    <!-- index 11 -->
    <ScalarVariable name="dead_time" valueReference="10" description="Input dead time, exact for any value" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.0" min="0.0" unit="s"/>
    </ScalarVariable>
    <!-- index 12 -->
    <ScalarVariable name="noise_std" valueReference="11" description="Standard deviation of the Gaussian measurement noise on y1, y2" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.0" min="0.0" unit="deg"/>
    </ScalarVariable>
    <!-- index 13 -->
    <ScalarVariable name="noise_seed" valueReference="12" description="Seed of the noise generator (same seed and steps give the same noise)" causality="parameter" variability="fixed" initial="exact">
      <Integer start="1"/>
    </ScalarVariable>
    <!-- index 14 -->
    <ScalarVariable name="freq_scale" valueReference="13" description="Frequency scale alpha &gt; 0 of the model: every G_ij(s) -&gt; G_ij(s/alpha), all poles and zeros times alpha, DC gain kept" causality="parameter" variability="fixed" initial="exact">
      <Real start="1.0"/>
    </ScalarVariable>
    <!-- index 15 -->
    <ScalarVariable name="u1_sat" valueReference="14" description="Actuator saturation of u1 (&gt; 0): clipped to +-u1_sat before gain and dead time (&gt;= 1e300: none)" causality="parameter" variability="fixed" initial="exact">
      <Real start="1000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000.0"/>
    </ScalarVariable>
    <!-- index 16 -->
    <ScalarVariable name="u2_sat" valueReference="15" description="Actuator saturation of u2 (&gt; 0): clipped to +-u2_sat before gain and dead time (&gt;= 1e300: none)" causality="parameter" variability="fixed" initial="exact">
      <Real start="1000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000.0"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="5" dependencies=""/>
      <Unknown index="6" dependencies=""/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="5"/>
      <Unknown index="6"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
