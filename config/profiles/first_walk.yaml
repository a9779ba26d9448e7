# Profile: the first walk of a new robot (ros2_ws/wbrd_graph.sh hw --profile first_walk, or
# scripts/walk_twin.sh hil --profile first_walk to rehearse it). A params file like any other
# (--params), for the nodes it names; later --params files and options still win.
# - a duty cap of 100 counts (39 % of the 255 full scale), enforced three times: the controller
#   saturates its law there, the bridge clips every frame to it, and the bridge sends it to the
#   board as its run-time cap (the board clips what it drives);
# - a 1.5x slower gait (phase_duration 4 -> 6 s): on the twin its peak |duty| is between 60 and
#   80 counts (wbrd_inprocess --params-file: a cap of 60 raises the RMS error 0.0139 -> 0.0328
#   rad, 80 and above leave it at 0.0139), so 100 leaves margin for a heavier robot;
# - a shorter settling allowance: Ts = 8 s, i.e. 2 s after the reference ends (the default's is
#   9 - 4 = 5 s); the twin settles 0.6 s after it;
# - one cycle (two phases).
/**/wbrd_controller:
  ros__parameters:
    duty_cap: 100
    cycles: 1
    gait:
      phase_duration: 6.0
    supervisor:
      ts: 8.0
/**/wbrd_bridge:
  ros__parameters:
    duty_cap: 100
