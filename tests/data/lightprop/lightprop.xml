<?xml version="1.0"?>
<!-- lightprop: a test aircraft of uavtrack's (tests/test_wing.py), a small conventional
     fixed-wing UAV of made-up but plausible figures (3 kg, 2.0-m span, an electric motor of
     150 W and a 10-inch propeller) whose propeller is deliberately light (Engines/lightprop_prop.xml),
     as the SITL models of autopilot projects have them: JSBSim's own trim fails on it, and
     uavtrack must fly it anyway. It is no aircraft anyone flies. -->
<fdm_config name="lightprop" version="2.0" release="ALPHA">
  <fileheader> <author>uavtrack tests</author> <description>test aircraft with a light propeller</description> </fileheader>
  <metrics>
    <wingarea unit="M2"> 0.5 </wingarea> <wingspan unit="M"> 2.0 </wingspan> <chord unit="M"> 0.26 </chord>
    <htailarea unit="M2"> 0.08 </htailarea> <htailarm unit="M"> 0.8 </htailarm>
    <vtailarea unit="M2"> 0.04 </vtailarea> <vtailarm unit="M"> 0.8 </vtailarm>
    <location name="AERORP" unit="M"> <x> 0.35 </x> <y> 0 </y> <z> 0 </z> </location>
    <location name="EYEPOINT" unit="M"> <x> 0.2 </x> <y> 0 </y> <z> 0 </z> </location>
    <location name="VRP" unit="M"> <x> 0 </x> <y> 0 </y> <z> 0 </z> </location>
  </metrics>
  <mass_balance negated_crossproduct_inertia="false">
    <ixx unit="KG*M2"> 0.30 </ixx> <iyy unit="KG*M2"> 0.35 </iyy> <izz unit="KG*M2"> 0.60 </izz>
    <ixy unit="KG*M2"> 0 </ixy> <ixz unit="KG*M2"> 0.01 </ixz> <iyz unit="KG*M2"> 0 </iyz>
    <emptywt unit="KG"> 3.0 </emptywt>
    <location name="CG" unit="M"> <x> 0.35 </x> <y> 0 </y> <z> 0 </z> </location>
  </mass_balance>
  <ground_reactions>
    <contact type="STRUCTURE" name="NOSE">
      <location unit="M"> <x> 0 </x> <y> 0 </y> <z> -0.1 </z> </location>
      <static_friction> 0.8 </static_friction> <dynamic_friction> 0.5 </dynamic_friction>
      <spring_coeff unit="N/M"> 1000 </spring_coeff> <damping_coeff unit="N/M/SEC"> 100 </damping_coeff>
    </contact>
    <contact type="STRUCTURE" name="LEFT_TIP">
      <location unit="M"> <x> 0.4 </x> <y> -1.0 </y> <z> 0 </z> </location>
      <static_friction> 0.8 </static_friction> <dynamic_friction> 0.5 </dynamic_friction>
      <spring_coeff unit="N/M"> 1000 </spring_coeff> <damping_coeff unit="N/M/SEC"> 100 </damping_coeff>
    </contact>
    <contact type="STRUCTURE" name="RIGHT_TIP">
      <location unit="M"> <x> 0.4 </x> <y> 1.0 </y> <z> 0 </z> </location>
      <static_friction> 0.8 </static_friction> <dynamic_friction> 0.5 </dynamic_friction>
      <spring_coeff unit="N/M"> 1000 </spring_coeff> <damping_coeff unit="N/M/SEC"> 100 </damping_coeff>
    </contact>
    <contact type="STRUCTURE" name="TAIL">
      <location unit="M"> <x> 1.2 </x> <y> 0 </y> <z> -0.05 </z> </location>
      <static_friction> 0.8 </static_friction> <dynamic_friction> 0.5 </dynamic_friction>
      <spring_coeff unit="N/M"> 1000 </spring_coeff> <damping_coeff unit="N/M/SEC"> 100 </damping_coeff>
    </contact>
  </ground_reactions>
  <propulsion>
    <engine file="lightprop_motor">
      <thruster file="lightprop_prop">
        <location unit="M"> <x> 0.0 </x> <y> 0 </y> <z> 0 </z> </location>
        <orient unit="DEG"> <pitch> 0 </pitch> <roll> 0 </roll> <yaw> 0 </yaw> </orient>
        <sense> 1 </sense>
      </thruster>
    </engine>
  </propulsion>
  <flight_control name="lightprop">
    <channel name="All">
      <summer name="Elevator sum"> <input>fcs/elevator-cmd-norm</input> <input>fcs/pitch-trim-cmd-norm</input>
        <clipto> <min>-1</min> <max>1</max> </clipto> </summer>
      <aerosurface_scale name="Elevator scale"> <input>fcs/elevator-sum</input>
        <range> <min>-0.35</min> <max>0.35</max> </range> <output>fcs/elevator-pos-rad</output> </aerosurface_scale>
      <summer name="Aileron sum"> <input>fcs/aileron-cmd-norm</input> <input>fcs/roll-trim-cmd-norm</input>
        <clipto> <min>-1</min> <max>1</max> </clipto> </summer>
      <aerosurface_scale name="Aileron scale"> <input>fcs/aileron-sum</input>
        <range> <min>-0.35</min> <max>0.35</max> </range> <output>fcs/left-aileron-pos-rad</output> </aerosurface_scale>
      <summer name="Rudder sum"> <input>fcs/rudder-cmd-norm</input> <input>fcs/yaw-trim-cmd-norm</input>
        <clipto> <min>-1</min> <max>1</max> </clipto> </summer>
      <aerosurface_scale name="Rudder scale"> <input>fcs/rudder-sum</input>
        <range> <min>-0.35</min> <max>0.35</max> </range> <output>fcs/rudder-pos-rad</output> </aerosurface_scale>
    </channel>
  </flight_control>
  <aerodynamics>
    <axis name="LIFT">
      <function name="aero/lp/CL-alpha"><product><property>aero/qbar-psf</property><property>metrics/Sw-sqft</property><table><independentVar>aero/alpha-rad</independentVar><tableData>
        -0.30 -1.25
        0.00  0.25
        0.22  1.35
        0.30  1.20
        0.60  0.80
      </tableData></table></product></function>
      <function name="aero/lp/CL-q"><product><property>aero/qbar-psf</property><property>metrics/Sw-sqft</property><property>aero/ci2vel</property><property>velocities/q-aero-rad_sec</property><value>7.0</value></product></function>
      <function name="aero/lp/CL-de"><product><property>aero/qbar-psf</property><property>metrics/Sw-sqft</property><property>fcs/elevator-pos-rad</property><value>0.4</value></product></function>
    </axis>
    <axis name="DRAG">
      <function name="aero/lp/CD0"><product><property>aero/qbar-psf</property><property>metrics/Sw-sqft</property><value>0.03</value></product></function>
      <function name="aero/lp/CD-induced"><product><property>aero/qbar-psf</property><property>metrics/Sw-sqft</property><property>aero/cl-squared</property><value>0.05</value></product></function>
      <function name="aero/lp/CD-beta"><product><property>aero/qbar-psf</property><property>metrics/Sw-sqft</property><property>aero/beta-rad</property><property>aero/beta-rad</property><value>0.3</value></product></function>
    </axis>
    <axis name="SIDE">
      <function name="aero/lp/CY-beta"><product><property>aero/qbar-psf</property><property>metrics/Sw-sqft</property><property>aero/beta-rad</property><value>-0.5</value></product></function>
      <function name="aero/lp/CY-dr"><product><property>aero/qbar-psf</property><property>metrics/Sw-sqft</property><property>fcs/rudder-pos-rad</property><value>0.15</value></product></function>
    </axis>
    <axis name="ROLL">
      <function name="aero/lp/Cl-beta"><product><property>aero/qbar-psf</property><property>metrics/Sw-sqft</property><property>metrics/bw-ft</property><property>aero/beta-rad</property><value>-0.08</value></product></function>
      <function name="aero/lp/Cl-p"><product><property>aero/qbar-psf</property><property>metrics/Sw-sqft</property><property>metrics/bw-ft</property><property>aero/bi2vel</property><property>velocities/p-aero-rad_sec</property><value>-0.45</value></product></function>
      <function name="aero/lp/Cl-r"><product><property>aero/qbar-psf</property><property>metrics/Sw-sqft</property><property>metrics/bw-ft</property><property>aero/bi2vel</property><property>velocities/r-aero-rad_sec</property><value>0.1</value></product></function>
      <function name="aero/lp/Cl-da"><product><property>aero/qbar-psf</property><property>metrics/Sw-sqft</property><property>metrics/bw-ft</property><property>fcs/left-aileron-pos-rad</property><value>0.15</value></product></function>
    </axis>
    <axis name="PITCH">
      <function name="aero/lp/Cm0"><product><property>aero/qbar-psf</property><property>metrics/Sw-sqft</property><property>metrics/cbarw-ft</property><value>0.02</value></product></function>
      <function name="aero/lp/Cm-alpha"><product><property>aero/qbar-psf</property><property>metrics/Sw-sqft</property><property>metrics/cbarw-ft</property><property>aero/alpha-rad</property><value>-0.8</value></product></function>
      <function name="aero/lp/Cm-q"><product><property>aero/qbar-psf</property><property>metrics/Sw-sqft</property><property>metrics/cbarw-ft</property><property>aero/ci2vel</property><property>velocities/q-aero-rad_sec</property><value>-12.0</value></product></function>
      <function name="aero/lp/Cm-de"><product><property>aero/qbar-psf</property><property>metrics/Sw-sqft</property><property>metrics/cbarw-ft</property><property>fcs/elevator-pos-rad</property><value>-1.0</value></product></function>
    </axis>
    <axis name="YAW">
      <function name="aero/lp/Cn-beta"><product><property>aero/qbar-psf</property><property>metrics/Sw-sqft</property><property>metrics/bw-ft</property><property>aero/beta-rad</property><value>0.08</value></product></function>
      <function name="aero/lp/Cn-r"><product><property>aero/qbar-psf</property><property>metrics/Sw-sqft</property><property>metrics/bw-ft</property><property>aero/bi2vel</property><property>velocities/r-aero-rad_sec</property><value>-0.12</value></product></function>
      <function name="aero/lp/Cn-da"><product><property>aero/qbar-psf</property><property>metrics/Sw-sqft</property><property>metrics/bw-ft</property><property>fcs/left-aileron-pos-rad</property><value>-0.01</value></product></function>
      <function name="aero/lp/Cn-dr"><product><property>aero/qbar-psf</property><property>metrics/Sw-sqft</property><property>metrics/bw-ft</property><property>fcs/rudder-pos-rad</property><value>-0.06</value></product></function>
    </axis>
  </aerodynamics>
</fdm_config>
