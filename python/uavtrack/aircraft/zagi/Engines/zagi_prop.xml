<?xml version="1.0"?>
<!--
  zagi_prop: the propeller of uavtrack's Zagi flying wing (../zagi.xml), a two-blade 8-inch
  pusher. It is an ideal actuator disk, so that with the motor of zagi_motor.xml and the power
  law of zagi.xml's "Motor" channel it reproduces the thrust law of Beard & McLain (2012),
  eq. (4.18): T = 1/2 rho S_prop C_prop ((k_motor delta_t)^2 - V^2).

  Disk area S_prop = 0.0314 m^2 (Beard & McLain 2012, Appendix E, Zagi), so the diameter is
  D = 2 sqrt(S_prop/pi) = 0.19995 m = 7.872 in. Momentum theory for a disk whose far-wake speed
  is u = kappa n D (n in rev/s) in an axial inflow V = J n D gives
    T = 1/2 rho A (u^2 - V^2)           => C_T(J) = T/(rho n^2 D^4) = (pi/8)(kappa^2 - J^2)
    P = T (u + V)/2                     => C_P(J) = P/(rho n^3 D^5) = (pi/16)(kappa^2 - J^2)(kappa + J)
  with kappa = 0.6 (ours: a wake speed of 0.6 n D, so that the full-throttle wake speed of 30 m/s
  turns the propeller at 15,000 rpm, the speed of an 8x6 propeller on a 300-W motor). The
  disk has no profile losses, as the book's law has none. Tabulated every 0.02 in J
  (linear interpolation: C_T within 0.06 % of the formula at the trim's J = 0.45). Past J =
  kappa the disk windmills (C_T, C_P < 0).

  ixx: 4.0e-5 kg m^2 (ours: an 8x6 propeller of 11 g, (1/12) m D^2 = 3.7e-5, plus an outrunner's
  rotor, 25 g at 14 mm, 0.5e-5). It is light: from rest at full power JSBSim's propeller, which
  divides the power by max(omega, 1 rad/s), would spin up by some 3,000 rev/s in one 1/120-s
  step; uavtrack.sim.jsbsim therefore spins it up itself before it trims (docs/jsbsim.md).
-->
<propeller name="zagi_prop" version="1.1">
  <ixx unit="KG*M2"> 4.0e-5 </ixx>
  <diameter unit="M"> 0.19995 </diameter>
  <numblades> 2 </numblades>
  <constspeed> 0 </constspeed>
  <table name="C_THRUST" type="internal">
    <tableData>
         0.00   0.141372
         0.02   0.141215
         0.04   0.140743
         0.06   0.139958
         0.08   0.138858
         0.10   0.137445
         0.12   0.135717
         0.14   0.133675
         0.16   0.131319
         0.18   0.128648
         0.20   0.125664
         0.22   0.122365
         0.24   0.118752
         0.26   0.114825
         0.28   0.110584
         0.30   0.106029
         0.32   0.101159
         0.34   0.095976
         0.36   0.090478
         0.38   0.084666
         0.40   0.078540
         0.42   0.072100
         0.44   0.065345
         0.46   0.058277
         0.48   0.050894
         0.50   0.043197
         0.52   0.035186
         0.54   0.026861
         0.56   0.018221
         0.58   0.009268
         0.60   0.000000
         0.62  -0.009582
         0.64  -0.019478
         0.66  -0.029688
         0.68  -0.040212
         0.70  -0.051051
         0.72  -0.062204
         0.74  -0.073670
         0.76  -0.085451
         0.78  -0.097546
         0.80  -0.109956
         0.82  -0.122679
         0.84  -0.135717
         0.86  -0.149069
         0.88  -0.162734
         0.90  -0.176715
         0.92  -0.191009
         0.94  -0.205617
         0.96  -0.220540
         0.98  -0.235777
         1.00  -0.251327
         1.02  -0.267192
         1.04  -0.283372
         1.06  -0.299865
         1.08  -0.316673
         1.10  -0.333794
         1.12  -0.351230
         1.14  -0.368980
         1.16  -0.387044
         1.18  -0.405423
         1.20  -0.424115
    </tableData>
  </table>
  <table name="C_POWER" type="internal">
    <tableData>
         0.00   0.042412
         0.02   0.043777
         0.04   0.045038
         0.06   0.046186
         0.08   0.047212
         0.10   0.048106
         0.12   0.048858
         0.14   0.049460
         0.16   0.049901
         0.18   0.050173
         0.20   0.050265
         0.22   0.050170
         0.24   0.049876
         0.26   0.049375
         0.28   0.048657
         0.30   0.047713
         0.32   0.046533
         0.34   0.045109
         0.36   0.043429
         0.38   0.041486
         0.40   0.039270
         0.42   0.036771
         0.44   0.033979
         0.46   0.030887
         0.48   0.027483
         0.50   0.023758
         0.52   0.019704
         0.54   0.015311
         0.56   0.010568
         0.58   0.005468
         0.60   0.000000
         0.62  -0.005845
         0.64  -0.012076
         0.66  -0.018703
         0.68  -0.025736
         0.70  -0.033183
         0.72  -0.041054
         0.74  -0.049359
         0.76  -0.058107
         0.78  -0.067307
         0.80  -0.076969
         0.82  -0.087102
         0.84  -0.097716
         0.86  -0.108820
         0.88  -0.120424
         0.90  -0.132536
         0.92  -0.145167
         0.94  -0.158325
         0.96  -0.172021
         0.98  -0.186263
         1.00  -0.201062
         1.02  -0.216426
         1.04  -0.232365
         1.06  -0.248888
         1.08  -0.266005
         1.10  -0.283725
         1.12  -0.302058
         1.14  -0.321013
         1.16  -0.340599
         1.18  -0.360826
         1.20  -0.381704
    </tableData>
  </table>
</propeller>
