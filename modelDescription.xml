<?xml version="1.0" encoding="UTF-8"?>
<!-- The FMU's interface and the single source of truth for its variables:
     scripts/piga_fmu/build_tools/gen_variables.py turns this file into the C variable table
     at build time. -->
<fmiModelDescription
  fmiVersion="2.0"
  modelName="PIGA"
  guid="{9b117dfc-aebc-443b-91f7-95d099e223b6}"
  description="Pendulous integrating gyro accelerometer: nonlinear two-gimbal + rotor dynamics on a moving base, with its servo loop"
  author="piga-fmu"
  copyright="Copyright (c) 2026, the piga-fmu developers"
  license="BSD-3-Clause (documentation/licenses/piga-fmu-LICENSE.txt); SUNDIALS inside: BSD-3-Clause (documentation/licenses/SUNDIALS-LICENSE.txt)"
  version="0.1.0"
  generationTool="piga-fmu (hand-written C)"
  variableNamingConvention="flat"
  numberOfEventIndicators="0">

  <CoSimulation
    modelIdentifier="PIGA"
    needsExecutionTool="false"
    canHandleVariableCommunicationStepSize="true"
    canInterpolateInputs="true"
    maxOutputDerivativeOrder="1"
    canRunAsynchronuously="false"
    canBeInstantiatedOnlyOncePerProcess="false"
    canNotUseMemoryManagementFunctions="false"
    canGetAndSetFMUstate="true"
    canSerializeFMUstate="true"
    providesDirectionalDerivative="false"/>

  <UnitDefinitions>
    <Unit name="m/s2"><BaseUnit m="1" s="-2"/><DisplayUnit name="g" factor="0.10197162129779283"/></Unit>
    <Unit name="m/s"><BaseUnit m="1" s="-1"/></Unit>
    <Unit name="rad"><BaseUnit rad="1"/><DisplayUnit name="deg" factor="57.29577951308232"/></Unit>
    <Unit name="rad/s"><BaseUnit rad="1" s="-1"/><DisplayUnit name="deg/s" factor="57.29577951308232"/></Unit>
    <Unit name="rad/s2"><BaseUnit rad="1" s="-2"/><DisplayUnit name="deg/s2" factor="57.29577951308232"/></Unit>
    <Unit name="kg"><BaseUnit kg="1"/></Unit>
    <Unit name="m"><BaseUnit m="1"/></Unit>
    <Unit name="s"><BaseUnit s="1"/></Unit>
    <Unit name="kg.m2"><BaseUnit kg="1" m="2"/></Unit>
    <Unit name="kg.m2/s"><BaseUnit kg="1" m="2" s="-1"/></Unit>
    <Unit name="N.m"><BaseUnit kg="1" m="2" s="-2"/></Unit>
    <Unit name="N.m/rad"><BaseUnit kg="1" m="2" s="-2" rad="-1"/></Unit>
    <Unit name="N.m/(rad.s)"><BaseUnit kg="1" m="2" s="-3" rad="-1"/></Unit>
    <Unit name="N.m.s/rad"><BaseUnit kg="1" m="2" s="-1" rad="-1"/></Unit>
    <Unit name="count"><BaseUnit/></Unit>
    <Unit name="m/N"><BaseUnit kg="-1" s="2"/></Unit>
    <Unit name="Hz"><BaseUnit s="-1"/></Unit>
    <Unit name="1"><BaseUnit/></Unit>
  </UnitDefinitions>

  <TypeDefinitions>
    <SimpleType name="Acceleration"><Real quantity="Acceleration" unit="m/s2" displayUnit="g"/></SimpleType>
    <SimpleType name="Velocity"><Real quantity="Velocity" unit="m/s"/></SimpleType>
    <SimpleType name="Angle"><Real quantity="Angle" unit="rad" displayUnit="deg"/></SimpleType>
    <SimpleType name="AngularVelocity"><Real quantity="AngularVelocity" unit="rad/s" displayUnit="deg/s"/></SimpleType>
    <SimpleType name="AngularAcceleration"><Real quantity="AngularAcceleration" unit="rad/s2" displayUnit="deg/s2"/></SimpleType>
    <SimpleType name="Mass"><Real quantity="Mass" unit="kg" min="0"/></SimpleType>
    <SimpleType name="Length"><Real quantity="Length" unit="m"/></SimpleType>
    <SimpleType name="Time"><Real quantity="Time" unit="s"/></SimpleType>
    <SimpleType name="Inertia"><Real quantity="MomentOfInertia" unit="kg.m2"/></SimpleType>
    <SimpleType name="AngularMomentum"><Real quantity="AngularMomentum" unit="kg.m2/s"/></SimpleType>
    <SimpleType name="Torque"><Real quantity="Torque" unit="N.m"/></SimpleType>
    <SimpleType name="TorquePerAngle"><Real unit="N.m/rad"/></SimpleType>
    <SimpleType name="TorquePerAngleTime"><Real unit="N.m/(rad.s)"/></SimpleType>
    <SimpleType name="TorquePerAngularVelocity"><Real unit="N.m.s/rad"/></SimpleType>
    <SimpleType name="Counts"><Real quantity="Counts" unit="count"/></SimpleType>
    <SimpleType name="Compliance"><Real unit="m/N"/></SimpleType>
    <SimpleType name="Frequency"><Real quantity="Frequency" unit="Hz"/></SimpleType>
    <SimpleType name="Ratio"><Real unit="1"/></SimpleType>
    <SimpleType name="SolverMethod">
      <Enumeration>
        <Item name="auto" value="0" description="CVODE BDF with the servo on (stiff) while the inputs are smooth, the exponential integrator exprb43 while they jump at every step, ARKODE ERK with the servo off"/>
        <Item name="cvode_bdf" value="1" description="CVODE, variable-order BDF with a dense Newton solver"/>
        <Item name="arkode_erk" value="2" description="ARKODE ERKStep, explicit Runge-Kutta Fehlberg 13-7-8"/>
      </Enumeration>
    </SimpleType>
  </TypeDefinitions>

  <LogCategories>
    <Category name="logStatusError" description="errors: bad calls, bad values, solver failures"/>
    <Category name="logStatusWarning" description="warnings: questionable but accepted values"/>
    <Category name="logStatusDiscard" description="refused values and failed steps (fmi2Discard)"/>
    <Category name="logParameterNotes" description="remarks on accepted parameter values (e.g. the paper's outer-gimbal products of inertia), logged with status OK"/>
    <Category name="logEvents" description="solver re-initialisations and set FMU states"/>
    <Category name="logAll" description="every FMI call"/>
  </LogCategories>

  <DefaultExperiment startTime="0" stopTime="10" tolerance="1e-08" stepSize="0.001"/>

  <ModelVariables>
    <ScalarVariable name="a_x0" valueReference="1" causality="input" variability="continuous" description="specific force of the case along its x axis (the reference of the input axis: x0 without misalignment)">
      <Real declaredType="Acceleration" min="-1000" max="1000" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="a_y0" valueReference="2" causality="input" variability="continuous" description="specific force of the case along its y axis">
      <Real declaredType="Acceleration" min="-1000" max="1000" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="a_z0" valueReference="3" causality="input" variability="continuous" description="specific force of the case along its z axis">
      <Real declaredType="Acceleration" min="-1000" max="1000" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="omega_x0" valueReference="4" causality="input" variability="continuous" description="angular rate of the case about its x axis (value at the communication point)">
      <Real declaredType="AngularVelocity" min="-20" max="20" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="omega_y0" valueReference="5" causality="input" variability="continuous" description="angular rate of the case about its y axis (value at the communication point)">
      <Real declaredType="AngularVelocity" min="-20" max="20" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="omega_z0" valueReference="6" causality="input" variability="continuous" description="angular rate of the case about its z axis (value at the communication point)">
      <Real declaredType="AngularVelocity" min="-20" max="20" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="domega_x0" valueReference="7" causality="input" variability="continuous" description="angular acceleration of the case about its x axis: once set (connected), the slope of the rate over each step, ahead of an input derivative of omega_x0 (docs/dynamics.md, Inputs)">
      <Real declaredType="AngularAcceleration" min="-1e5" max="1e5" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="domega_y0" valueReference="8" causality="input" variability="continuous" description="angular acceleration of the case about its y axis: once set (connected), the slope of the rate over each step, ahead of an input derivative of omega_y0 (docs/dynamics.md, Inputs)">
      <Real declaredType="AngularAcceleration" min="-1e5" max="1e5" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="domega_z0" valueReference="9" causality="input" variability="continuous" description="angular acceleration of the case about its z axis: once set (connected), the slope of the rate over each step, ahead of an input derivative of omega_z0 (docs/dynamics.md, Inputs)">
      <Real declaredType="AngularAcceleration" min="-1e5" max="1e5" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="m" valueReference="10" causality="parameter" variability="fixed" initial="exact" description="pendulous mass on the rotor axis">
      <Real declaredType="Mass" start="0.02"/>
    </ScalarVariable>
    <ScalarVariable name="l" valueReference="11" causality="parameter" variability="fixed" initial="exact" description="distance of the pendulous mass from the inner-gimbal axis, along +Z2">
      <Real declaredType="Length" start="0.01"/>
    </ScalarVariable>
    <ScalarVariable name="H" valueReference="12" causality="parameter" variability="fixed" initial="exact" description="rotor angular momentum along +Z2">
      <Real declaredType="AngularMomentum" start="0.0006"/>
    </ScalarVariable>
    <ScalarVariable name="J_X1" valueReference="13" causality="parameter" variability="fixed" initial="exact" description="outer gimbal moment of inertia about X1">
      <Real declaredType="Inertia" start="1e-08"/>
    </ScalarVariable>
    <ScalarVariable name="J_Y1" valueReference="14" causality="parameter" variability="fixed" initial="exact" description="outer gimbal moment of inertia about Y1">
      <Real declaredType="Inertia" start="1e-08"/>
    </ScalarVariable>
    <ScalarVariable name="J_Z1" valueReference="15" causality="parameter" variability="fixed" initial="exact" description="outer gimbal moment of inertia about Z1">
      <Real declaredType="Inertia" start="1e-08"/>
    </ScalarVariable>
    <ScalarVariable name="J_X1Y1" valueReference="16" causality="parameter" variability="fixed" initial="exact" description="outer gimbal product of inertia X1Y1 (+integral x y dm)">
      <Real declaredType="Inertia" start="1e-08"/>
    </ScalarVariable>
    <ScalarVariable name="J_X1Z1" valueReference="17" causality="parameter" variability="fixed" initial="exact" description="outer gimbal product of inertia X1Z1">
      <Real declaredType="Inertia" start="1e-08"/>
    </ScalarVariable>
    <ScalarVariable name="J_Y1Z1" valueReference="18" causality="parameter" variability="fixed" initial="exact" description="outer gimbal product of inertia Y1Z1">
      <Real declaredType="Inertia" start="1e-08"/>
    </ScalarVariable>
    <ScalarVariable name="I_X2" valueReference="19" causality="parameter" variability="fixed" initial="exact" description="inner gimbal + rotor equatorial moment of inertia about X2">
      <Real declaredType="Inertia" start="9.8e-05"/>
    </ScalarVariable>
    <ScalarVariable name="I_Y2" valueReference="20" causality="parameter" variability="fixed" initial="exact" description="inner gimbal + rotor equatorial moment of inertia about Y2 (output axis)">
      <Real declaredType="Inertia" start="5.7e-05"/>
    </ScalarVariable>
    <ScalarVariable name="I_Z2" valueReference="21" causality="parameter" variability="fixed" initial="exact" description="inner gimbal moment of inertia about Z2 (rotor axis, spin excluded)">
      <Real declaredType="Inertia" start="0.000101"/>
    </ScalarVariable>
    <ScalarVariable name="J_X2Y2" valueReference="22" causality="parameter" variability="fixed" initial="exact" description="inner gimbal product of inertia X2Y2">
      <Real declaredType="Inertia" start="-1.5e-07"/>
    </ScalarVariable>
    <ScalarVariable name="J_X2Z2" valueReference="23" causality="parameter" variability="fixed" initial="exact" description="inner gimbal product of inertia X2Z2">
      <Real declaredType="Inertia" start="2e-09"/>
    </ScalarVariable>
    <ScalarVariable name="J_Y2Z2" valueReference="24" causality="parameter" variability="fixed" initial="exact" description="inner gimbal product of inertia Y2Z2">
      <Real declaredType="Inertia" start="8e-08"/>
    </ScalarVariable>
    <ScalarVariable name="M_X1R" valueReference="25" causality="parameter" variability="fixed" initial="exact" description="constant disturbance torque about the outer axis X1">
      <Real declaredType="Torque" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="M_Y2R" valueReference="26" causality="parameter" variability="fixed" initial="exact" description="constant disturbance torque about the inner axis Y2">
      <Real declaredType="Torque" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="servo_kp" valueReference="27" causality="parameter" variability="fixed" initial="exact" description="servo proportional gain: M_D per rad of beta">
      <Real declaredType="TorquePerAngle" start="300"/>
    </ScalarVariable>
    <ScalarVariable name="servo_ki" valueReference="28" causality="parameter" variability="fixed" initial="exact" description="servo integral gain">
      <Real declaredType="TorquePerAngleTime" start="7500"/>
    </ScalarVariable>
    <ScalarVariable name="servo_kd" valueReference="29" causality="parameter" variability="fixed" initial="exact" description="servo derivative gain">
      <Real declaredType="TorquePerAngularVelocity" start="3.3"/>
    </ScalarVariable>
    <ScalarVariable name="servo_tau" valueReference="30" causality="parameter" variability="fixed" initial="exact" description="time constant of the servo derivative filter">
      <Real declaredType="Time" start="0.00015"/>
    </ScalarVariable>
    <ScalarVariable name="c_Y2" valueReference="31" causality="parameter" variability="fixed" initial="exact" description="viscous damping of the output axis (float), applied only with servo_on">
      <Real declaredType="TorquePerAngularVelocity" start="0.06"/>
    </ScalarVariable>
    <ScalarVariable name="alpha_start" valueReference="32" causality="parameter" variability="fixed" initial="exact" description="initial outer-gimbal angle">
      <Real declaredType="Angle" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="beta_start" valueReference="33" causality="parameter" variability="fixed" initial="exact" description="initial inner-gimbal angle">
      <Real declaredType="Angle" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="alpha_dot_start" valueReference="34" causality="parameter" variability="fixed" initial="exact" description="initial outer-gimbal rate">
      <Real declaredType="AngularVelocity" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="beta_dot_start" valueReference="35" causality="parameter" variability="fixed" initial="exact" description="initial inner-gimbal rate">
      <Real declaredType="AngularVelocity" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="counts_per_rev" valueReference="45" causality="parameter" variability="fixed" initial="exact" description="outer-gimbal encoder counts per revolution (pulses)">
      <Integer min="1" start="65536"/>
    </ScalarVariable>
    <ScalarVariable name="pickoff_noise" valueReference="48" causality="parameter" variability="fixed" initial="exact" description="standard deviation of the beta pickoff's white noise, one sample held per communication step, seen by the servo (0: off)">
      <Real declaredType="Angle" min="0" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="encoder_noise" valueReference="49" causality="parameter" variability="fixed" initial="exact" description="standard deviation, in counts, of the encoder's reading noise, one sample per communication point (0: off)">
      <Real declaredType="Counts" min="0" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="noise_seed" valueReference="50" causality="parameter" variability="fixed" initial="exact" description="seed of the pickoff and encoder noise">
      <Integer start="1"/>
    </ScalarVariable>
    <ScalarVariable name="servo_on" valueReference="36" causality="parameter" variability="fixed" initial="exact" description="servo loop closed (false: free gimbals, M_D = 0, no output-axis damping)">
      <Boolean start="true"/>
    </ScalarVariable>
    <ScalarVariable name="alpha" valueReference="37" causality="output" variability="continuous" initial="calculated" description="outer-gimbal angle relative to the base (precession angle)">
      <Real declaredType="Angle"/>
    </ScalarVariable>
    <ScalarVariable name="alpha_dot" valueReference="38" causality="output" variability="continuous" initial="calculated" description="outer-gimbal rate relative to the base">
      <Real declaredType="AngularVelocity"/>
    </ScalarVariable>
    <ScalarVariable name="beta" valueReference="39" causality="output" variability="continuous" initial="calculated" description="inner-gimbal angle relative to the outer gimbal (pickoff angle)">
      <Real declaredType="Angle"/>
    </ScalarVariable>
    <ScalarVariable name="beta_dot" valueReference="40" causality="output" variability="continuous" initial="calculated" description="inner-gimbal rate relative to the outer gimbal">
      <Real declaredType="AngularVelocity"/>
    </ScalarVariable>
    <ScalarVariable name="M_D" valueReference="41" causality="output" variability="continuous" initial="calculated" description="servo motor torque on the outer axis">
      <Real declaredType="Torque"/>
    </ScalarVariable>
    <ScalarVariable name="V_ind" valueReference="42" causality="output" variability="continuous" initial="calculated" description="indicated velocity (H/(m l)) alpha">
      <Real declaredType="Velocity"/>
    </ScalarVariable>
    <ScalarVariable name="a_ind" valueReference="43" causality="output" variability="continuous" initial="calculated" description="indicated acceleration (H/(m l)) alpha_dot">
      <Real declaredType="Acceleration"/>
    </ScalarVariable>
    <ScalarVariable name="a_comp" valueReference="44" causality="output" variability="continuous" initial="calculated" description="specific force along x0 recovered from alpha_dot by the quasi-static error model, compensating the base angular motion (servo on; docs/error-model.md)">
      <Real declaredType="Acceleration"/>
    </ScalarVariable>
    <ScalarVariable name="pulses" valueReference="46" causality="output" variability="discrete" initial="calculated" description="outer-gimbal encoder count floor(alpha counts_per_rev / 2 pi), wrapping modulo 2^32 like a hardware counter">
      <Integer/>
    </ScalarVariable>
    <ScalarVariable name="dV_ind" valueReference="47" causality="output" variability="discrete" initial="calculated" description="indicated velocity increment over the last communication step, from the encoder counts: (counts) 2 pi/counts_per_rev H/(m l)">
      <Real declaredType="Velocity"/>
    </ScalarVariable>
    <ScalarVariable name="beta_pickoff" valueReference="51" causality="output" variability="continuous" initial="calculated" description="the pickoff's reading of beta: beta plus its noise, the servo's input">
      <Real declaredType="Angle"/>
    </ScalarVariable>
    <ScalarVariable name="estimate_domega" valueReference="52" causality="parameter" variability="fixed" initial="exact" description="for masters that give the base rate without its derivative: ignore domega_* and take it from the last three omega_* samples (smooth base motion only: a rate step then overshoots)">
      <Boolean start="false"/>
    </ScalarVariable>
    <ScalarVariable name="solver" valueReference="53" causality="parameter" variability="fixed" initial="exact" description="integrator: auto (by regime: BDF with the servo on, explicit Runge-Kutta off), cvode_bdf, arkode_erk (docs/performance.md)">
      <Enumeration declaredType="SolverMethod" min="0" max="2" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="misalignment_o" valueReference="54" causality="parameter" variability="fixed" initial="exact" description="input-axis misalignment of the gimbals in the case about the case's y axis: the input axis x0 leans towards +z_c by this angle (the inputs are in the case frame; docs/dynamics.md, Error sources)">
      <Real declaredType="Angle" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="misalignment_p" valueReference="55" causality="parameter" variability="fixed" initial="exact" description="input-axis misalignment of the gimbals in the case about the case's z axis: the input axis x0 leans towards -y_c by this angle">
      <Real declaredType="Angle" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="compliance_ii" valueReference="56" causality="parameter" variability="fixed" initial="exact" description="compliance of the pendulous mass's suspension along X2 (input axis at beta = 0): displacement per unit force (docs/dynamics.md, Error sources)">
      <Real declaredType="Compliance" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="compliance_oo" valueReference="57" causality="parameter" variability="fixed" initial="exact" description="compliance of the pendulous mass's suspension along Y2 (output axis)">
      <Real declaredType="Compliance" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="compliance_ss" valueReference="58" causality="parameter" variability="fixed" initial="exact" description="compliance of the pendulous mass's suspension along Z2 (spin = pendulous axis)">
      <Real declaredType="Compliance" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="compliance_is" valueReference="59" causality="parameter" variability="fixed" initial="exact" description="input-spin coupling compliance (the X2-Z2 off-diagonal entry of the compliance tensor); gives the g-squared term K2">
      <Real declaredType="Compliance" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="H_hunting" valueReference="60" causality="parameter" variability="fixed" initial="exact" description="relative amplitude eps of the spin-motor speed variation, H(t) = H (1 + eps sin(2 pi f_h t + phi_h)), |eps| &lt; 1">
      <Real declaredType="Ratio" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="H_hunting_frequency" valueReference="61" causality="parameter" variability="fixed" initial="exact" description="frequency f_h of the spin-motor speed variation (t the FMU's absolute simulation time)">
      <Real declaredType="Frequency" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="H_hunting_phase" valueReference="62" causality="parameter" variability="fixed" initial="exact" description="phase phi_h of the spin-motor speed variation at t = 0">
      <Real declaredType="Angle" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="friction_coulomb" valueReference="63" causality="parameter" variability="fixed" initial="exact" description="Coulomb friction torque T_c of the outer-gimbal (X1) bearing, smoothed as T_c tanh(alpha_dot/friction_slip_rate) (docs/dynamics.md, Error sources)">
      <Real declaredType="Torque" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="friction_viscous" valueReference="64" causality="parameter" variability="fixed" initial="exact" description="viscous friction coefficient of the outer-gimbal (X1) bearing: torque -friction_viscous alpha_dot">
      <Real declaredType="TorquePerAngularVelocity" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="friction_slip_rate" valueReference="65" causality="parameter" variability="fixed" initial="exact" description="rate alpha_dot over which the Coulomb friction torque rises from 0 to 76 % of friction_coulomb (tanh regularisation); must be positive where friction_coulomb is">
      <Real declaredType="AngularVelocity" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="torque_motor_scale_error" valueReference="66" causality="parameter" variability="fixed" initial="exact" description="relative scale-factor error of the outer-axis torque motor: M_D = (1 + torque_motor_scale_error) times the compensator's command">
      <Real declaredType="Ratio" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="pickoff_bias" valueReference="67" causality="parameter" variability="fixed" initial="exact" description="null offset of the inner-gimbal angle pickoff and its electronics: the servo's input is beta + pickoff_bias (+ noise), so the servo holds beta at -pickoff_bias">
      <Real declaredType="Angle" start="0"/>
    </ScalarVariable>
  </ModelVariables>

  <ModelStructure>
    <Outputs>
      <Unknown index="41" dependencies=""/>
      <Unknown index="42" dependencies=""/>
      <Unknown index="43" dependencies=""/>
      <Unknown index="44" dependencies=""/>
      <Unknown index="45" dependencies=""/>
      <Unknown index="46" dependencies=""/>
      <Unknown index="47" dependencies=""/>
      <!-- a_comp: before the first communication step it is computed from the inputs set
           so far; after that from the base motion of the step just taken (no feedthrough) -->
      <Unknown index="48" dependencies="2 3 4 5 6 7 8 9" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="49" dependencies=""/>
      <Unknown index="50" dependencies=""/>
      <Unknown index="51" dependencies=""/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="41"/>
      <Unknown index="42"/>
      <Unknown index="43"/>
      <Unknown index="44"/>
      <Unknown index="45"/>
      <Unknown index="46"/>
      <Unknown index="47"/>
      <Unknown index="48"/>
      <Unknown index="49"/>
      <Unknown index="50"/>
      <Unknown index="51"/>
    </InitialUnknowns>
  </ModelStructure>

</fmiModelDescription>
