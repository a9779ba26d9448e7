# Twin scenario: the gearboxes have twice the nominal Coulomb and viscous friction
# (wear, cold grease). The controller's duty mapping still assumes the nominal motor.
/**/wbrd_sim:
  ros__parameters:
    errors:
      friction_scale: 2.0
