<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription
  fmiVersion="2.0"
  modelName="PredictiveRepetitiveController"
  guid="{05672ab6-ba20-433e-4e90-b17e44d20a47}"
  description="Observer-based predictive repetitive controller: a disturbance observer with an internal model of the periodic reference, an MPC on the plant model, u = u~ - mu^, optional input/rate/output constraints solved as a QP"
  version="0.1.0"
  generationTool="prc-fmu 0.1.0"
  variableNamingConvention="flat"
  numberOfEventIndicators="0">
  <CoSimulation
    modelIdentifier="PrcController"
    needsExecutionTool="false"
    canHandleVariableCommunicationStepSize="false"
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
    <ScalarVariable name="y1" valueReference="0" description="Measured joint angle 1, sampled at every controller sample" causality="input" variability="continuous">
      <Real start="0.0" unit="deg"/>
    </ScalarVariable>
    <!-- index 2 -->
    <ScalarVariable name="y2" valueReference="1" description="Measured joint angle 2, sampled at every controller sample" causality="input" variability="continuous">
      <Real start="0.0" unit="deg"/>
    </ScalarVariable>
    <!-- index 3 -->
    <ScalarVariable name="r1_ext" valueReference="2" description="External reference 1 (used when reference_source = 1)" causality="input" variability="continuous">
      <Real start="0.0" unit="deg"/>
    </ScalarVariable>
    <!-- index 4 -->
    <ScalarVariable name="r2_ext" valueReference="3" description="External reference 2 (used when reference_source = 1)" causality="input" variability="continuous">
      <Real start="0.0" unit="deg"/>
    </ScalarVariable>
    <!-- index 5 -->
    <ScalarVariable name="u1" valueReference="4" description="Control input 1, u = u~ - mu^ (held until the next sample)" causality="output" variability="discrete" initial="calculated">
      <Real/>
    </ScalarVariable>
    <!-- index 6 -->
    <ScalarVariable name="u2" valueReference="5" description="Control input 2, u = u~ - mu^ (held until the next sample)" causality="output" variability="discrete" initial="calculated">
      <Real/>
    </ScalarVariable>
    <!-- index 7 -->
    <ScalarVariable name="r1" valueReference="6" description="Reference 1 in use at this communication point" causality="output" variability="discrete" initial="calculated">
      <Real unit="deg"/>
    </ScalarVariable>
    <!-- index 8 -->
    <ScalarVariable name="r2" valueReference="7" description="Reference 2 in use at this communication point" causality="output" variability="discrete" initial="calculated">
      <Real unit="deg"/>
    </ScalarVariable>
    <!-- index 9 -->
    <ScalarVariable name="mu1" valueReference="8" description="Estimated periodic input disturbance 1, mu^ = Cd xi^" causality="output" variability="discrete" initial="calculated">
      <Real/>
    </ScalarVariable>
    <!-- index 10 -->
    <ScalarVariable name="mu2" valueReference="9" description="Estimated periodic input disturbance 2, mu^ = Cd xi^" causality="output" variability="discrete" initial="calculated">
      <Real/>
    </ScalarVariable>
    <!-- index 11 -->
    <ScalarVariable name="qp_status" valueReference="10" description="0 unconstrained optimum, 1 QP solved, 2 fallback after QP failure, 3 QP solved with an output limit relaxed" causality="output" variability="discrete" initial="calculated">
      <Integer/>
    </ScalarVariable>
    <!-- index 12 -->
    <ScalarVariable name="Ts" valueReference="11" description="Sampling interval (&gt; 0)" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.05" unit="s"/>
    </ScalarVariable>
    <!-- index 13 -->
    <ScalarVariable name="Np" valueReference="12" description="Prediction horizon (&gt;= Nc)" causality="parameter" variability="fixed" initial="exact">
      <Integer start="20" min="1" max="2000"/>
    </ScalarVariable>
    <!-- index 14 -->
    <ScalarVariable name="Nc" valueReference="13" description="Control horizon (number of future moves, 1..Np)" causality="parameter" variability="fixed" initial="exact">
      <Integer start="6" min="1" max="100"/>
    </ScalarVariable>
    <!-- index 15 -->
    <ScalarVariable name="rc" valueReference="14" description="MPC input weight, R = rc*I (&gt; 0)" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.1"/>
    </ScalarVariable>
    <!-- index 16 -->
    <ScalarVariable name="rob" valueReference="15" description="Observer measurement weight, Rob = rob*I (&gt; 0)" causality="parameter" variability="fixed" initial="exact">
      <Real start="10000.0"/>
    </ScalarVariable>
    <!-- index 17 -->
    <ScalarVariable name="period" valueReference="16" description="Period of the reference/disturbance; period/Ts must be a whole number" causality="parameter" variability="fixed" initial="exact">
      <Real start="20.0" unit="s"/>
    </ScalarVariable>
    <!-- index 18 -->
    <ScalarVariable name="harmonics" valueReference="17" description="Number K of harmonics in the internal model D (2*K+1 &lt; period/Ts)" causality="parameter" variability="fixed" initial="exact">
      <Integer start="2" min="1" max="100"/>
    </ScalarVariable>
    <!-- index 19 -->
    <ScalarVariable name="internal_model" valueReference="18" description="Internal-model realization: 0 companion (paper eq. 5), 1 modal" causality="parameter" variability="fixed" initial="exact">
      <Integer start="0" min="0" max="1"/>
    </ScalarVariable>
    <!-- index 20 -->
    <ScalarVariable name="reference_source" valueReference="19" description="0 built-in pick-and-place trajectory, 1 external inputs r1_ext, r2_ext" causality="parameter" variability="fixed" initial="exact">
      <Integer start="0" min="0" max="1"/>
    </ScalarVariable>
    <!-- index 21 -->
    <ScalarVariable name="start_at_rest" valueReference="20" description="Start the observer at rest at the reference (z^(0) = [0; xi*], u(-1) = u*)" causality="parameter" variability="fixed" initial="exact">
      <Boolean start="true"/>
    </ScalarVariable>
    <!-- index 22 -->
    <ScalarVariable name="u1_min" valueReference="21" description="Lower limit of u1 (&lt;= -1e300: none)" causality="parameter" variability="fixed" initial="exact">
      <Real start="-1000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000.0"/>
    </ScalarVariable>
    <!-- index 23 -->
    <ScalarVariable name="u1_max" valueReference="22" description="Upper limit of u1 (&gt;= 1e300: none)" causality="parameter" variability="fixed" initial="exact">
      <Real start="1000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000.0"/>
    </ScalarVariable>
    <!-- index 24 -->
    <ScalarVariable name="u2_min" valueReference="23" description="Lower limit of u2 (&lt;= -1e300: none)" causality="parameter" variability="fixed" initial="exact">
      <Real start="-1000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000.0"/>
    </ScalarVariable>
    <!-- index 25 -->
    <ScalarVariable name="u2_max" valueReference="24" description="Upper limit of u2 (&gt;= 1e300: none)" causality="parameter" variability="fixed" initial="exact">
      <Real start="1000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000.0"/>
    </ScalarVariable>
    <!-- index 26 -->
    <ScalarVariable name="du1_max" valueReference="25" description="Rate limit |u1(k) - u1(k-1)| (&gt;= 1e300: none)" causality="parameter" variability="fixed" initial="exact">
      <Real start="1000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000.0"/>
    </ScalarVariable>
    <!-- index 27 -->
    <ScalarVariable name="du2_max" valueReference="26" description="Rate limit |u2(k) - u2(k-1)| (&gt;= 1e300: none)" causality="parameter" variability="fixed" initial="exact">
      <Real start="1000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000.0"/>
    </ScalarVariable>
    <!-- index 28 -->
    <ScalarVariable name="y1_min" valueReference="27" description="Soft lower limit of predicted y1, samples d+1..d+Nc ahead (&lt;= -1e300: none)" causality="parameter" variability="fixed" initial="exact">
      <Real start="-1000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000.0" unit="deg"/>
    </ScalarVariable>
    <!-- index 29 -->
    <ScalarVariable name="y1_max" valueReference="28" description="Soft upper limit of predicted y1, samples d+1..d+Nc ahead (&gt;= 1e300: none)" causality="parameter" variability="fixed" initial="exact">
      <Real start="1000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000.0" unit="deg"/>
    </ScalarVariable>
    <!-- index 30 -->
    <ScalarVariable name="y2_min" valueReference="29" description="Soft lower limit of predicted y2, samples d+1..d+Nc ahead (&lt;= -1e300: none)" causality="parameter" variability="fixed" initial="exact">
      <Real start="-1000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000.0" unit="deg"/>
    </ScalarVariable>
    <!-- index 31 -->
    <ScalarVariable name="y2_max" valueReference="30" description="Soft upper limit of predicted y2, samples d+1..d+Nc ahead (&gt;= 1e300: none)" causality="parameter" variability="fixed" initial="exact">
      <Real start="1000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000.0" unit="deg"/>
    </ScalarVariable>
    <!-- index 32 -->
    <ScalarVariable name="constrain_all_moves" valueReference="31" description="Apply the amplitude limits to all Nc moves (with the predicted disturbance)" causality="parameter" variability="fixed" initial="exact">
      <Boolean start="false"/>
    </ScalarVariable>
    <!-- index 33 -->
    <ScalarVariable name="observer_weighting" valueReference="32" description="0 Qob = I (paper), 1 harmonic weighting (robust mode, needs internal_model = 1)" causality="parameter" variability="fixed" initial="exact">
      <Integer start="0" min="0" max="1"/>
    </ScalarVariable>
    <!-- index 34 -->
    <ScalarVariable name="weight_exponent" valueReference="33" description="Exponent p of the harmonic weighting w_k = 1/k^p" causality="parameter" variability="fixed" initial="exact">
      <Real start="1.0"/>
    </ScalarVariable>
    <!-- index 35 -->
    <ScalarVariable name="model_file" valueReference="34" description="Design model: a 2x2 transfer-function TOML file in the FMU&apos;s resources/" causality="parameter" variability="fixed" initial="exact">
      <String start="arm.toml"/>
    </ScalarVariable>
    <!-- index 36 -->
    <ScalarVariable name="n_states" valueReference="35" description="Dimension of the augmented observer state z = [xm; xi]" causality="calculatedParameter" variability="fixed" initial="calculated">
      <Integer/>
    </ScalarVariable>
    <!-- index 37 -->
    <ScalarVariable name="dare_iterations" valueReference="36" description="Iterations of the doubling Riccati solver for Kob" causality="calculatedParameter" variability="fixed" initial="calculated">
      <Integer/>
    </ScalarVariable>
    <!-- index 38 -->
    <ScalarVariable name="dare_residual" valueReference="37" description="Relative residual of the observer Riccati solution" causality="calculatedParameter" variability="fixed" initial="calculated">
      <Real/>
    </ScalarVariable>
    <!-- index 39 -->
    <ScalarVariable name="laguerre_a" valueReference="38" description="Pole a in [0, 1) of the Laguerre functions of the future moves (with laguerre_n &gt; 0)" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.0"/>
    </ScalarVariable>
    <!-- index 40 -->
    <ScalarVariable name="laguerre_n" valueReference="39" description="Laguerre functions per input (Wang 2009); 0 = the paper&apos;s pulse basis with Nc moves" causality="parameter" variability="fixed" initial="exact">
      <Integer start="0" min="0" max="10000"/>
    </ScalarVariable>
    <!-- index 41 -->
    <ScalarVariable name="start_periodic" valueReference="40" description="Start the observer and u(-1) on the periodic steady state of the design model&apos;s loop for the built-in reference (needs reference_source = 0, start_at_rest = true)" causality="parameter" variability="fixed" initial="exact">
      <Boolean start="false"/>
    </ScalarVariable>
    <!-- index 42 -->
    <ScalarVariable name="design_delay" valueReference="41" description="Samples d of input delay in the design model (0..100): design for a plant dead time of d*Ts" causality="parameter" variability="fixed" initial="exact">
      <Integer start="0" min="0" max="100"/>
    </ScalarVariable>
    <!-- index 43 -->
    <ScalarVariable name="observer" valueReference="42" description="0 full-order predictor observer (eq. 19), 1 reduced-order disturbance observer (eqs. 9-13 on the steady-state map Cm*Pi; plant transient from the model, needs a stable model)" causality="parameter" variability="fixed" initial="exact">
      <Integer start="0" min="0" max="1"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="5" dependencies=""/>
      <Unknown index="6" dependencies=""/>
      <Unknown index="7" dependencies=""/>
      <Unknown index="8" dependencies=""/>
      <Unknown index="9" dependencies=""/>
      <Unknown index="10" dependencies=""/>
      <Unknown index="11" dependencies=""/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="5"/>
      <Unknown index="6"/>
      <Unknown index="7"/>
      <Unknown index="8"/>
      <Unknown index="9"/>
      <Unknown index="10"/>
      <Unknown index="11"/>
      <Unknown index="36"/>
      <Unknown index="37"/>
      <Unknown index="38"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
