<?xml version="1.0"?>
<!--
  zagi_motor: the electric motor of uavtrack's Zagi flying wing (../zagi.xml). JSBSim's electric
  engine delivers the shaft power PowerWatts x fcs/throttle-pos-norm; zagi.xml's "Motor" channel
  sets that fraction to the power the propeller disk (zagi_prop.xml) absorbs when it makes the
  thrust of Beard & McLain (2012), eq. (4.18), for the commanded throttle: the speed controller
  of the book's model. 320 W covers the most that law asks for, 303 W (at full throttle,
  k_motor = 30 m/s, an inflow of 10 m/s), the class of motor a 1.4-m foam wing carries.
-->
<electric_engine name="zagi_motor">
  <power unit="WATTS"> 320.0 </power>
</electric_engine>
