# Twin scenario: external torque pulses (a hand pushing a link, a cable snagging) at random
# (Poisson, 0.5 per s, 0.4 N m for 0.1 s, seeded), one scheduled pulse on joint 3 at t = 2 s,
# measurement noise on the bypass joint_states and on the camera image, 10 ms command latency.
/**/wbrd_sim:
  ros__parameters:
    seed: 7
    latency: 0.01
    noise_std_deg: 0.3
    camera:
      noise_std: 3.0
    errors:
      pulse_rate: 0.5
      pulse_torque: 0.4
      pulse_duration: 0.1
      pulse_time: 2.0
      pulse_joint: 3
      pulse_value: 0.6
