# Twin scenario: worn gearboxes and a driver dead band: 1.5 deg of backlash per joint,
# no output below 12 duty counts, 50 % more friction.
/**/wbrd_sim:
  ros__parameters:
    errors:
      backlash_deg: 1.5
      dead_zone: 12.0
      friction_scale: 1.5
