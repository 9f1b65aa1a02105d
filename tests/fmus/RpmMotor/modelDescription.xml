<?xml version="1.0" encoding="UTF-8"?>
<!-- A motor as another tool would export it: its own names, speed in rpm, torque in N.mm. Written for the
     tests in the manner of the Modelica Association's Reference-FMUs (one C file, FMI 2.0 co-simulation). -->
<fmiModelDescription fmiVersion="2.0" modelName="RpmMotor" guid="{3f1c9a62-0b7e-4d8a-9e35-6c2d4b1a7f08}"
  description="Linear torque-speed characteristic with a first-order torque lag (small-slip induction motor)"
  generationTool="hand-written (CEMG tests)" variableNamingConvention="flat" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="RpmMotor" canHandleVariableCommunicationStepSize="true">
    <SourceFiles><File name="model.c"/></SourceFiles>
  </CoSimulation>
  <UnitDefinitions>
    <Unit name="rpm"><BaseUnit rad="1" s="-1" factor="0.10471975511965977"/></Unit>
    <Unit name="N.mm"><BaseUnit kg="1" m="2" s="-2" factor="0.001"/></Unit>
    <Unit name="N.mm/rpm"><BaseUnit kg="1" m="2" s="-1" rad="-1" factor="0.009549296585513721"/></Unit>
    <Unit name="s"><BaseUnit s="1"/></Unit>
  </UnitDefinitions>
  <DefaultExperiment startTime="0" stopTime="1" stepSize="1e-5"/>
  <ModelVariables>
    <!-- 1 --><ScalarVariable name="speed" valueReference="0" causality="input" variability="continuous" description="Shaft speed"><Real unit="rpm" start="0"/></ScalarVariable>
    <!-- 2 --><ScalarVariable name="torque" valueReference="1" causality="output" variability="continuous" initial="approx" description="Shaft torque (first-order lag state; start value settable before initialization)"><Real unit="N.mm" start="0"/></ScalarVariable>
    <!-- 3 --><ScalarVariable name="n_sync" valueReference="2" causality="parameter" variability="fixed" description="Synchronous speed"><Real unit="rpm" start="1500" min="0"/></ScalarVariable>
    <!-- 4 --><ScalarVariable name="slope" valueReference="3" causality="parameter" variability="fixed" description="Torque per rpm of slip"><Real unit="N.mm/rpm" start="500" min="0"/></ScalarVariable>
    <!-- 5 --><ScalarVariable name="T_lag" valueReference="4" causality="parameter" variability="fixed" description="Torque time constant"><Real unit="s" start="0.002" min="1e-9"/></ScalarVariable>
    <!-- 6 --><ScalarVariable name="torque_ss" valueReference="5" causality="calculatedParameter" variability="fixed" initial="calculated" description="Torque at standstill, slope n_sync"><Real unit="N.mm"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs><Unknown index="2"/></Outputs>
    <InitialUnknowns><Unknown index="2"/><Unknown index="6"/></InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
