<?xml version="1.0"?>
<!--
  zagi: a Zagi-class flying wing for JSBSim, the airframe class of Quintero & Hespanha's flight
  tests (a Unicorn/Zagi wing, Section 4.1), written for uavtrack (issue 23). It is the default
  aircraft of the JSBSim truth model (uavtrack.sim.jsbsim).

  SOURCE of every figure not marked "ours": R. W. Beard and T. W. McLain, Small Unmanned
  Aircraft: Theory and Practice, Princeton University Press, 2012, Appendix E, the parameter
  tables of the "Zagi flying wing" (physical parameters and aerodynamic coefficients; we cite
  the appendix, not a table number, as we have not checked the numbering against a printed
  copy). The same figures appear in independent implementations of the book's simulator. Of
  them, C_n_beta is the least certain: most copies give -0.00040, one translation +0.00040;
  -0.00040 is used here (either way the wing is nearly neutral in yaw).
  The model is the book's: forces and moments of eqs (4.18)-(4.20) with the lift of eq. (4.9)
  (linear, blended into a flat plate's past alpha0 by the sigma of eq. 4.10) and the drag polar
  of eq. (4.11), C_D(alpha) = C_D_p + (C_L_0 + C_L_alpha alpha)^2/(pi e AR), taken in body axes
  (X forward, Y right, Z down; moments about the CG, where the aerodynamic reference point is).
  Units of the coefficients: per rad; the rate terms use the non-dimensional rates
  p b/(2V), q c/(2V), r b/(2V).

  Where we depart from the book (each checked against tests/wing6dof.py, which departs the same
  way):
  1. Elevon drag: the book's term C_D_delta_e delta_e, with delta_e < 0 (trailing edge up) at
     every trim of this wing (C_m_0 < 0), lowers the drag, to C_D = -0.03 at 18 m/s (a negative
     drag). We take C_D_delta_e |delta_e|: a deflected surface adds drag either way.
  2. Propulsion: the book's thrust law, T = 1/2 rho S_prop C_prop ((k_motor delta_t)^2 - V^2)
     (eq. 4.18), with k_motor = 30 m/s (ours; the book's Zagi has k_motor = 20: its wake is then
     barely faster than the paper's 18 m/s, and with the drag of (1) the wing cannot hold 18 m/s
     at full throttle; with 30 it trims at 18 m/s at delta_t = 0.80 and climbs at 7 m/s at full
     throttle). It is made by a JSBSim electric motor (Engines/zagi_motor.xml) and an
     actuator-disk propeller of area S_prop (Engines/zagi_prop.xml): the "Motor" channel below
     sets the motor's power to what the disk needs for the book's thrust at the commanded
     delta_t, so that in steady state the thrust is the book's law exactly, on the inflow along
     the propeller's axis (velocities/u-aero-fps, within 0.6 % of V_a^2 in this envelope).
     What the book's law does not have and this propeller has: a spin-up lag (its inertia,
     0.2 s), its torque reaction (P/Omega, 0.06 N m at the 18-m/s trim: the book's Zagi has
     k_T_p = 0) and its gyroscopic moment. Below k_motor delta_t < V the book's law gives a
     drag (1/2 rho S_prop (V^2 - (k_motor delta_t)^2)); the motor here delivers no negative power, so the
     propeller windmills at zero thrust instead.
  3. Elevons and servos (ours: the book's model takes delta_e, delta_a directly): the pitch and
     roll commands, normalized, map to delta_e = 0.4 rad x pitch and delta_a = 0.4 rad x roll;
     the left and right elevons are delta_e + delta_a and delta_e - delta_a (trailing edge down
     positive), each limited to +-0.5 rad (29 deg), and follow their commands through a servo:
     a first-order lag of 0.05 s and a rate limit of 5 rad/s. The aerodynamics sees
     delta_e = (left + right)/2, delta_a = (left - right)/2. Positive delta_a rolls right (the
     left elevon down), positive delta_e pitches down.
  4. Geometry the book does not give (ours): the CG 0.25 m behind the nose on the centerline,
     the pusher propeller 0.35 m behind it on the thrust line through the CG (the book's thrust
     acts along body x through the CG); contact points at the nose and the wing tips. No rudder.

  Mass and inertia (Appendix E): m = 1.56 kg, Jx = 0.1147, Jy = 0.0576, Jz = 0.1712,
  Jxz = 0.0015 kg m^2 (Jxz = the integral of x z dm, entered with
  negated_crossproduct_inertia="false" so that JSBSim's inertia matrix is [[Jx, 0, -Jxz], ...],
  the book's). Geometry: S = 0.2589 m^2, b = 1.4224 m, c = 0.3302 m.
-->
<fdm_config name="zagi" version="2.0" release="ALPHA">

  <fileheader>
    <author>uavtrack</author>
    <filecreationdate>2025-12-21</filecreationdate>
    <version>1</version>
    <description>Zagi-class flying wing (Beard and McLain 2012, Appendix E), elevons, electric pusher</description>
    <reference refID="BM2012" author="R. W. Beard, T. W. McLain"
               title="Small Unmanned Aircraft: Theory and Practice" date="2012"/>
  </fileheader>

  <metrics>
    <wingarea unit="M2"> 0.2589 </wingarea>  <!-- S, Appendix E -->
    <wingspan unit="M"> 1.4224 </wingspan>   <!-- b, Appendix E -->
    <chord unit="M"> 0.3302 </chord>         <!-- c, Appendix E -->
    <htailarea unit="M2"> 0 </htailarea>
    <htailarm unit="M"> 0 </htailarm>
    <vtailarea unit="M2"> 0 </vtailarea>
    <vtailarm unit="M"> 0 </vtailarm>
    <location name="AERORP" unit="M"> <x> 0.25 </x> <y> 0 </y> <z> 0 </z> </location>
    <location name="EYEPOINT" unit="M"> <x> 0.15 </x> <y> 0 </y> <z> 0 </z> </location>
    <location name="VRP" unit="M"> <x> 0.25 </x> <y> 0 </y> <z> 0 </z> </location>
  </metrics>

  <mass_balance negated_crossproduct_inertia="false">
    <ixx unit="KG*M2"> 0.1147 </ixx>         <!-- Jx, Appendix E -->
    <iyy unit="KG*M2"> 0.0576 </iyy>         <!-- Jy -->
    <izz unit="KG*M2"> 0.1712 </izz>         <!-- Jz -->
    <ixy unit="KG*M2"> 0 </ixy>
    <ixz unit="KG*M2"> 0.0015 </ixz>         <!-- Jxz -->
    <iyz unit="KG*M2"> 0 </iyz>
    <emptywt unit="KG"> 1.56 </emptywt>      <!-- m -->
    <location name="CG" unit="M"> <x> 0.25 </x> <y> 0 </y> <z> 0 </z> </location>
  </mass_balance>

  <ground_reactions>
    <contact type="STRUCTURE" name="NOSE">
      <location unit="M"> <x> 0 </x> <y> 0 </y> <z> -0.03 </z> </location>
      <static_friction> 0.8 </static_friction>
      <dynamic_friction> 0.5 </dynamic_friction>
      <spring_coeff unit="N/M"> 500 </spring_coeff>
      <damping_coeff unit="N/M/SEC"> 50 </damping_coeff>
    </contact>
    <contact type="STRUCTURE" name="LEFT_TIP">
      <location unit="M"> <x> 0.5 </x> <y> -0.7112 </y> <z> 0 </z> </location>
      <static_friction> 0.8 </static_friction>
      <dynamic_friction> 0.5 </dynamic_friction>
      <spring_coeff unit="N/M"> 500 </spring_coeff>
      <damping_coeff unit="N/M/SEC"> 50 </damping_coeff>
    </contact>
    <contact type="STRUCTURE" name="RIGHT_TIP">
      <location unit="M"> <x> 0.5 </x> <y> 0.7112 </y> <z> 0 </z> </location>
      <static_friction> 0.8 </static_friction>
      <dynamic_friction> 0.5 </dynamic_friction>
      <spring_coeff unit="N/M"> 500 </spring_coeff>
      <damping_coeff unit="N/M/SEC"> 50 </damping_coeff>
    </contact>
  </ground_reactions>

  <propulsion>
    <engine file="zagi_motor">
      <thruster file="zagi_prop">
        <location unit="M"> <x> 0.60 </x> <y> 0 </y> <z> 0 </z> </location>
        <orient unit="DEG"> <pitch> 0 </pitch> <roll> 0 </roll> <yaw> 0 </yaw> </orient>
        <sense> 1 </sense>
      </thruster>
    </engine>
  </propulsion>

  <flight_control name="zagi">

    <!-- The book's thrust law, eq. (4.18), and the disk's power for it (design note 2). -->
    <property value="30.0"> zagi/k-motor-mps </property>   <!-- ours (the book: 20) -->
    <property value="0.0314"> zagi/S-prop-m2 </property>   <!-- S_prop, Appendix E -->
    <property value="1.0"> zagi/C-prop </property>         <!-- C_prop, Appendix E -->
    <property value="320.0"> zagi/motor-power-W </property> <!-- Engines/zagi_motor.xml -->

    <channel name="Elevons">
      <summer name="fcs/zagi/pitch-sum">
        <input> fcs/elevator-cmd-norm </input>
        <input> fcs/pitch-trim-cmd-norm </input>
        <clipto> <min> -1 </min> <max> 1 </max> </clipto>
      </summer>
      <summer name="fcs/zagi/roll-sum">
        <input> fcs/aileron-cmd-norm </input>
        <input> fcs/roll-trim-cmd-norm </input>
        <clipto> <min> -1 </min> <max> 1 </max> </clipto>
      </summer>
      <fcs_function name="fcs/zagi/left-elevon-cmd-rad">
        <function>
          <product>
            <value> 0.4 </value>
            <sum> <property> fcs/zagi/pitch-sum </property> <property> fcs/zagi/roll-sum </property> </sum>
          </product>
        </function>
        <clipto> <min> -0.5 </min> <max> 0.5 </max> </clipto>
      </fcs_function>
      <fcs_function name="fcs/zagi/right-elevon-cmd-rad">
        <function>
          <product>
            <value> 0.4 </value>
            <difference> <property> fcs/zagi/pitch-sum </property> <property> fcs/zagi/roll-sum </property> </difference>
          </product>
        </function>
        <clipto> <min> -0.5 </min> <max> 0.5 </max> </clipto>
      </fcs_function>
      <actuator name="fcs/zagi/left-elevon-pos-rad">
        <input> fcs/zagi/left-elevon-cmd-rad </input>
        <lag> 20 </lag>
        <rate_limit> 5 </rate_limit>
        <clipto> <min> -0.5 </min> <max> 0.5 </max> </clipto>
      </actuator>
      <actuator name="fcs/zagi/right-elevon-pos-rad">
        <input> fcs/zagi/right-elevon-cmd-rad </input>
        <lag> 20 </lag>
        <rate_limit> 5 </rate_limit>
        <clipto> <min> -0.5 </min> <max> 0.5 </max> </clipto>
      </actuator>
      <fcs_function name="fcs/zagi/elevator-rad">
        <function>
          <product>
            <value> 0.5 </value>
            <sum> <property> fcs/zagi/left-elevon-pos-rad </property> <property> fcs/zagi/right-elevon-pos-rad </property> </sum>
          </product>
        </function>
        <output> fcs/elevator-pos-rad </output>
      </fcs_function>
      <fcs_function name="fcs/zagi/aileron-rad">
        <function>
          <product>
            <value> 0.5 </value>
            <difference> <property> fcs/zagi/left-elevon-pos-rad </property> <property> fcs/zagi/right-elevon-pos-rad </property> </difference>
          </product>
        </function>
        <output> fcs/left-aileron-pos-rad </output>
      </fcs_function>
    </channel>

    <channel name="Motor">
      <!-- u_c = k_motor delta_t (ft/s), delta_t = fcs/throttle-cmd-norm in [0, 1]. -->
      <fcs_function name="fcs/zagi/wake-speed-cmd-fps">
        <function>
          <product>
            <property> zagi/k-motor-mps </property>
            <value> 3.280839895 </value>
            <max> <value> 0 </value> <min> <value> 1 </value> <property> fcs/throttle-cmd-norm </property> </min> </max>
          </product>
        </function>
      </fcs_function>
      <!-- The disk's power for the book's thrust at u_c on the axial inflow V = u-aero:
           P = 1/2 rho A (u_c^2 - V^2) (u_c + V)/2 (ft lbf/s), as a fraction of the motor's
           power (320 W = 236.02 ft lbf/s), no less than 0 (the motor does not brake). -->
      <fcs_function name="fcs/zagi/motor-power-fraction">
        <function>
          <max>
            <value> 0 </value>
            <quotient>
              <product>
                <value> 0.25 </value>
                <property> atmosphere/rho-slugs_ft3 </property>
                <property> zagi/S-prop-m2 </property>
                <value> 10.7639104 </value>
                <property> zagi/C-prop </property>
                <difference>
                  <pow> <property> fcs/zagi/wake-speed-cmd-fps </property> <value> 2 </value> </pow>
                  <pow> <property> velocities/u-aero-fps </property> <value> 2 </value> </pow>
                </difference>
                <sum> <property> fcs/zagi/wake-speed-cmd-fps </property> <property> velocities/u-aero-fps </property> </sum>
              </product>
              <product> <property> zagi/motor-power-W </property> <value> 0.737562149 </value> </product>
            </quotient>
          </max>
        </function>
        <clipto> <min> 0 </min> <max> 1 </max> </clipto>
        <output> fcs/throttle-pos-norm </output>
      </fcs_function>
    </channel>

  </flight_control>

  <aerodynamics>

    <!-- Appendix E, the Zagi's aerodynamic coefficients (per rad). -->
    <property value="0.09167"> zagi/C-L-0 </property>
    <property value="3.5016"> zagi/C-L-alpha </property>
    <property value="2.8932"> zagi/C-L-q </property>
    <property value="0.2724"> zagi/C-L-delta-e </property>
    <property value="0.0254"> zagi/C-D-p </property>
    <property value="0.0"> zagi/C-D-q </property>
    <property value="0.3045"> zagi/C-D-delta-e </property>  <!-- on |delta_e|: design note 1 -->
    <property value="0.9"> zagi/e </property>
    <property value="-0.02338"> zagi/C-m-0 </property>
    <property value="-0.5675"> zagi/C-m-alpha </property>
    <property value="-1.3990"> zagi/C-m-q </property>
    <property value="-0.3254"> zagi/C-m-delta-e </property>
    <property value="50.0"> zagi/M </property>
    <property value="0.4712"> zagi/alpha0-rad </property>
    <property value="-0.07359"> zagi/C-Y-beta </property>
    <property value="0.0"> zagi/C-Y-p </property>
    <property value="0.0"> zagi/C-Y-r </property>
    <property value="0.0"> zagi/C-Y-delta-a </property>
    <property value="-0.02854"> zagi/C-ell-beta </property>
    <property value="-0.3209"> zagi/C-ell-p </property>
    <property value="0.03066"> zagi/C-ell-r </property>
    <property value="0.1682"> zagi/C-ell-delta-a </property>
    <property value="-0.00040"> zagi/C-n-beta </property>  <!-- sign: see the header -->
    <property value="-0.01297"> zagi/C-n-p </property>
    <property value="-0.00434"> zagi/C-n-r </property>
    <property value="-0.00328"> zagi/C-n-delta-a </property>
    <!-- The winglets (ours, design note 5): two fins of 0.01 m^2, lift slope a_v = 1.5/rad,
         0.25 m behind the CG: C_Y_beta,w = -a_v S_v/S, C_n_beta,w = a_v S_v l_v/(S b),
         C_Y_r,w = 2 a_v S_v l_v/(S b), C_n_r,w = -2 a_v S_v l_v^2/(S b^2). -->
    <property value="-0.11587"> zagi/C-Y-beta-winglets </property>
    <property value="0.020366"> zagi/C-n-beta-winglets </property>
    <property value="0.040732"> zagi/C-Y-r-winglets </property>
    <property value="-0.007159"> zagi/C-n-r-winglets </property>
    <!-- AR = b^2/S = 1.4224^2/0.2589 = 7.814684 -->
    <property value="7.814684"> zagi/AR </property>
    <!-- The book's Zagi has no epsilon term in the model used here; it lists epsilon =
         0.1592, unused by eqs (4.9)-(4.11) and not used here. -->

    <!-- Eq. (4.10): sigma(alpha) = (1 + e^(-M(a - a0)) + e^(M(a + a0))) /
         ((1 + e^(-M(a - a0))) (1 + e^(M(a + a0)))) -->
    <function name="aero/zagi/sigma">
      <quotient>
        <sum>
          <value> 1 </value>
          <exp> <product> <value> -1 </value> <property> zagi/M </property>
            <difference> <property> aero/alpha-rad </property> <property> zagi/alpha0-rad </property> </difference> </product> </exp>
          <exp> <product> <property> zagi/M </property>
            <sum> <property> aero/alpha-rad </property> <property> zagi/alpha0-rad </property> </sum> </product> </exp>
        </sum>
        <product>
          <sum> <value> 1 </value> <exp> <product> <value> -1 </value> <property> zagi/M </property>
            <difference> <property> aero/alpha-rad </property> <property> zagi/alpha0-rad </property> </difference> </product> </exp> </sum>
          <sum> <value> 1 </value> <exp> <product> <property> zagi/M </property>
            <sum> <property> aero/alpha-rad </property> <property> zagi/alpha0-rad </property> </sum> </product> </exp> </sum>
        </product>
      </quotient>
    </function>

    <!-- C_L_0 + C_L_alpha alpha, the linear lift of eqs (4.9) and (4.11). -->
    <function name="aero/zagi/CL-linear">
      <sum>
        <property> zagi/C-L-0 </property>
        <product> <property> zagi/C-L-alpha </property> <property> aero/alpha-rad </property> </product>
      </sum>
    </function>

    <!-- Eq. (4.9) plus the rate and elevator terms of eq. (4.18):
         C_L = (1 - sigma)(C_L_0 + C_L_alpha a) + sigma 2 sign(a) sin^2(a) cos(a)
               + C_L_q c q/(2V) + C_L_delta_e delta_e -->
    <function name="aero/zagi/CL">
      <sum>
        <product>
          <difference> <value> 1 </value> <property> aero/zagi/sigma </property> </difference>
          <property> aero/zagi/CL-linear </property>
        </product>
        <product>
          <property> aero/zagi/sigma </property>
          <value> 2 </value>
          <sign> <property> aero/alpha-rad </property> </sign>
          <pow> <sin> <property> aero/alpha-rad </property> </sin> <value> 2 </value> </pow>
          <cos> <property> aero/alpha-rad </property> </cos>
        </product>
        <product> <property> zagi/C-L-q </property> <property> aero/ci2vel </property> <property> velocities/q-aero-rad_sec </property> </product>
        <product> <property> zagi/C-L-delta-e </property> <property> fcs/zagi/elevator-rad </property> </product>
      </sum>
    </function>

    <!-- Eq. (4.11) plus the rate and elevator terms of eq. (4.18) (|delta_e|: design note 1):
         C_D = C_D_p + (C_L_0 + C_L_alpha a)^2/(pi e AR) + C_D_q c q/(2V) + C_D_delta_e |delta_e| -->
    <function name="aero/zagi/CD">
      <sum>
        <property> zagi/C-D-p </property>
        <quotient>
          <pow> <property> aero/zagi/CL-linear </property> <value> 2 </value> </pow>
          <product> <value> 3.14159265358979 </value> <property> zagi/e </property> <property> zagi/AR </property> </product>
        </quotient>
        <product> <property> zagi/C-D-q </property> <property> aero/ci2vel </property> <property> velocities/q-aero-rad_sec </property> </product>
        <product> <property> zagi/C-D-delta-e </property> <abs> <property> fcs/zagi/elevator-rad </property> </abs> </product>
      </sum>
    </function>

    <!-- Eq. (4.18): f_x = qbar S (-C_D cos a + C_L sin a), f_z = qbar S (-C_D sin a - C_L cos a) -->
    <axis name="X">
      <function name="aero/force/X">
        <description>Body-x force: -D cos(alpha) + L sin(alpha)</description>
        <product>
          <property> aero/qbar-psf </property>
          <property> metrics/Sw-sqft </property>
          <sum>
            <product> <value> -1 </value> <property> aero/zagi/CD </property> <cos> <property> aero/alpha-rad </property> </cos> </product>
            <product> <property> aero/zagi/CL </property> <sin> <property> aero/alpha-rad </property> </sin> </product>
          </sum>
        </product>
      </function>
    </axis>

    <!-- Eq. (4.18): f_y = qbar S (C_Y_beta beta + C_Y_p b p/(2V) + C_Y_r b r/(2V) + C_Y_delta_a delta_a) -->
    <axis name="Y">
      <function name="aero/force/Y">
        <description>Side force</description>
        <product>
          <property> aero/qbar-psf </property>
          <property> metrics/Sw-sqft </property>
          <sum>
            <product> <property> zagi/C-Y-beta </property> <property> aero/beta-rad </property> </product>
            <product> <property> zagi/C-Y-p </property> <property> aero/bi2vel </property> <property> velocities/p-aero-rad_sec </property> </product>
            <product> <property> zagi/C-Y-r </property> <property> aero/bi2vel </property> <property> velocities/r-aero-rad_sec </property> </product>
            <product> <property> zagi/C-Y-delta-a </property> <property> fcs/zagi/aileron-rad </property> </product>
            <product> <property> zagi/C-Y-beta-winglets </property> <property> aero/beta-rad </property> </product>
            <product> <property> zagi/C-Y-r-winglets </property> <property> aero/bi2vel </property> <property> velocities/r-aero-rad_sec </property> </product>
          </sum>
        </product>
      </function>
    </axis>

    <axis name="Z">
      <function name="aero/force/Z">
        <description>Body-z force: -D sin(alpha) - L cos(alpha)</description>
        <product>
          <property> aero/qbar-psf </property>
          <property> metrics/Sw-sqft </property>
          <sum>
            <product> <value> -1 </value> <property> aero/zagi/CD </property> <sin> <property> aero/alpha-rad </property> </sin> </product>
            <product> <value> -1 </value> <property> aero/zagi/CL </property> <cos> <property> aero/alpha-rad </property> </cos> </product>
          </sum>
        </product>
      </function>
    </axis>

    <!-- Eq. (4.20): l = qbar S b (C_ell_beta beta + C_ell_p b p/(2V) + C_ell_r b r/(2V) + C_ell_delta_a delta_a) -->
    <axis name="ROLL">
      <function name="aero/moment/roll">
        <description>Rolling moment</description>
        <product>
          <property> aero/qbar-psf </property>
          <property> metrics/Sw-sqft </property>
          <property> metrics/bw-ft </property>
          <sum>
            <product> <property> zagi/C-ell-beta </property> <property> aero/beta-rad </property> </product>
            <product> <property> zagi/C-ell-p </property> <property> aero/bi2vel </property> <property> velocities/p-aero-rad_sec </property> </product>
            <product> <property> zagi/C-ell-r </property> <property> aero/bi2vel </property> <property> velocities/r-aero-rad_sec </property> </product>
            <product> <property> zagi/C-ell-delta-a </property> <property> fcs/zagi/aileron-rad </property> </product>
          </sum>
        </product>
      </function>
    </axis>

    <!-- Eq. (4.20): m = qbar S c (C_m_0 + C_m_alpha alpha + C_m_q c q/(2V) + C_m_delta_e delta_e) -->
    <axis name="PITCH">
      <function name="aero/moment/pitch">
        <description>Pitching moment</description>
        <product>
          <property> aero/qbar-psf </property>
          <property> metrics/Sw-sqft </property>
          <property> metrics/cbarw-ft </property>
          <sum>
            <property> zagi/C-m-0 </property>
            <product> <property> zagi/C-m-alpha </property> <property> aero/alpha-rad </property> </product>
            <product> <property> zagi/C-m-q </property> <property> aero/ci2vel </property> <property> velocities/q-aero-rad_sec </property> </product>
            <product> <property> zagi/C-m-delta-e </property> <property> fcs/zagi/elevator-rad </property> </product>
          </sum>
        </product>
      </function>
    </axis>

    <!-- Eq. (4.20): n = qbar S b (C_n_beta beta + C_n_p b p/(2V) + C_n_r b r/(2V) + C_n_delta_a delta_a) -->
    <axis name="YAW">
      <function name="aero/moment/yaw">
        <description>Yawing moment</description>
        <product>
          <property> aero/qbar-psf </property>
          <property> metrics/Sw-sqft </property>
          <property> metrics/bw-ft </property>
          <sum>
            <product> <property> zagi/C-n-beta </property> <property> aero/beta-rad </property> </product>
            <product> <property> zagi/C-n-p </property> <property> aero/bi2vel </property> <property> velocities/p-aero-rad_sec </property> </product>
            <product> <property> zagi/C-n-r </property> <property> aero/bi2vel </property> <property> velocities/r-aero-rad_sec </property> </product>
            <product> <property> zagi/C-n-delta-a </property> <property> fcs/zagi/aileron-rad </property> </product>
            <product> <property> zagi/C-n-beta-winglets </property> <property> aero/beta-rad </property> </product>
            <product> <property> zagi/C-n-r-winglets </property> <property> aero/bi2vel </property> <property> velocities/r-aero-rad_sec </property> </product>
          </sum>
        </product>
      </function>
    </axis>

  </aerodynamics>

</fdm_config>
