# Twin scenario: weak suction cups. A held cup loses its seal when pulled up by more than
# 3 N or pitched by more than 0.8 N m (a full cantilever from one cup needs ~2 N m),
# i.e. a gait that lifts the whole chain off one cup fails: tests the safe stop.
/**/wbrd_sim:
  ros__parameters:
    plant:
      pump:
        pull_off_limit: 3.0
        peel_moment_limit: 0.8
