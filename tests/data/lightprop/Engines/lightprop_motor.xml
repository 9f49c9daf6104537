<?xml version="1.0"?>
<!-- The motor of the test aircraft lightprop: a plain JSBSim electric engine whose power is the
     throttle times 150 W, as an autopilot project's SITL models have them. -->
<electric_engine name="lightprop_motor">
  <power unit="WATTS"> 150.0 </power>
</electric_engine>
