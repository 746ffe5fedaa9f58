<?xml version="1.0" encoding="UTF-8" ?>
<!-- A 1 kg weight in the hand, for shoulder_pin's segmented arm: written by
     shoulder_pin.io.example_carry.write_example_carry (synthetic example). -->
<OpenSimDocument Version="40000">
  <ExternalLoads name="example_hand_load">
    <objects>
      <ExternalForce name="weight_1kg">
        <applied_to_body>hand</applied_to_body>
        <force_expressed_in_body>ground</force_expressed_in_body>
        <point_expressed_in_body>hand</point_expressed_in_body>
        <force_identifier>hand_force_v</force_identifier>
        <point_identifier>hand_force_p</point_identifier>
        <torque_identifier>hand_torque_</torque_identifier>
        <data_source_name>Unassigned</data_source_name>
      </ExternalForce>
    </objects>
    <groups />
    <datafile>example_hand_load.mot</datafile>
  </ExternalLoads>
</OpenSimDocument>
