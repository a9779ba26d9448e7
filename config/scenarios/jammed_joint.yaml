# Twin scenario: a seized gearbox: the middle joint (joint_3) jams 2 s into the walk and stays
# where it is whatever its motor does; the controller's stall guard must stop the walk naming it.
/**/wbrd_sim:
  ros__parameters:
    errors:
      jam_joint: 3
      jam_time: 2.0
