<?xml version="1.0"?>
<!-- The propeller of the test aircraft lightprop (uavtrack's tests): a 10-inch two-blade fixed
     pitch propeller with made-up but plausible coefficients (C_T = 0.10 - 0.12 J,
     C_P = 0.045 - 0.02 J - 0.03 J^2: an efficiency of 0.7 at J = 0.5 to 0.7) and a deliberately
     light inertia, 2e-6 slug ft^2 (a real one is ten times that): JSBSim's own trim, which
     spins propellers up in 0.5-s steps, cannot trim it (uavtrack.sim.jsbsim flies it anyway,
     tests/test_wing.py). -->
<propeller name="lightprop_prop" version="1.1">
  <ixx unit="SLUG*FT2"> 2.0e-6 </ixx>
  <diameter unit="IN"> 10.0 </diameter>
  <numblades> 2 </numblades>
  <table name="C_THRUST" type="internal">
    <tableData>
       0.0   0.1000
       0.1   0.0880
       0.2   0.0760
       0.3   0.0640
       0.4   0.0520
       0.5   0.0400
       0.6   0.0280
       0.7   0.0160
       0.8   0.0040
       0.9  -0.0080
       1.0  -0.0200
       1.1  -0.0320
       1.2  -0.0440
    </tableData>
  </table>
  <table name="C_POWER" type="internal">
    <tableData>
       0.0   0.0450
       0.1   0.0427
       0.2   0.0398
       0.3   0.0363
       0.4   0.0322
       0.5   0.0275
       0.6   0.0222
       0.7   0.0163
       0.8   0.0098
       0.9   0.0027
       1.0  -0.0050
       1.1  -0.0133
       1.2  -0.0222
    </tableData>
  </table>
</propeller>
