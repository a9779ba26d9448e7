# Twin node (wbrd_sim / wbrd_sim). The sim issue fills the plant sections; the camera
# section is shared with the vision tests (the twin's camera is the vision node's input).
/**/wbrd_sim:
  ros__parameters:
    measurement: image           # image | joint_states (bypass vision: noisy ground truth)
    camera:
      # Side view from the robot's right (-y), optical axis perpendicular to the robot's
      # plane, so image angles equal joint angles (square pixels). Image x = world +x.
      width: 320
      height: 240
      fov_deg: 45.0              # vertical field of view (pybullet convention)
      eye: [0.45, -1.3, 0.15]    # m, world
      target: [0.45, 0.0, 0.15]  # m, world
      near: 0.05
      far: 5.0
      light_direction: [0.3, -1.0, 0.6]  # towards the light, world (from the camera side)
      noise_std: 0.0             # image noise, intensity counts (0..255), Gaussian, seeded
      # fixed: eye/target as above. dolly: eye and target move along world x with the middle of
      # the chain (midway between the end markers), keeping the first frame's framing, so a
      # long walk stays in view (a camera on a rail beside the track; distance and scale unchanged).
      follow: dolly
      # Render only the robot: its links' bounds (+ roi_margin: the marker discs overhang the
      # collision boxes) projected to a pixel box, rendered with the matching off-axis frustum
      # (same intrinsics, same pixels as a full render) and pasted on a background of the
      # static scene (floor, sky) rendered once; ~7x faster at 320x240. The background is
      # re-used while the dolly moves (a uniform floor longer than the view looks the same);
      # a static scene that does not allow that falls back to full renders.
      roi: true
      roi_margin: 0.02           # m (the discs' 0.015 m radius + 5 mm)
      # Anti-aliasing: render at S x the width and height and average each S x S block, as a
      # real camera integrates the light over each pixel. TinyRenderer samples one point per
      # pixel, so at 1 a marker's centroid is off by ~0.1 px (std) and up to 0.3 px, which at
      # 320x240 (22-29 px per link) is 0.4-0.6 deg of angle error (std) on the nominal twin;
      # 2 cuts it to ~0.2 deg. The render costs about S^2 as much. 1 = off (the default: the
      # tuned gains and the benchmark figures in the README were measured at 1).
      supersample: 1
    # ---------------------------------------------------------------- lock-step node
    seed: 0                      # seeds noise and random torque pulses (same seed = same run)
    scenario: ""                 # scenario file (path or name in config/scenarios/) loaded at start / by ~/load_scenario
    real_time_factor: 0.0        # 0 = lock-step as fast as possible, 1 = paced to the wall clock
    command_timeout: 1.0         # s wall clock to wait for the command stamped t_k (then: missed tick, duty 0)
    start_timeout: 30.0          # s wall clock to wait for the first tick's command (wait_for_controller: DDS may still be matching the controller to the bridge/twin)
    resend_after: 0.25           # s wall clock without the actuation: send the same measurement again (a sample lost while DDS matches)
    latency: 0.0                 # s sim time between a command's arrival and its application (modelled)
    wait_for_controller: true    # do not start ticking until a `command` publisher is matched
    diagnostics_every: 20        # ticks between /diagnostics messages (and on every missed tick)
    max_ticks: 0                 # > 0: exit after this many ticks (benchmarks, tests); 0 = run until stopped
    noise_std_deg: 0.0           # measurement: joint_states -> Gaussian noise on the published angles
    # ---------------------------------------------------------------- plant (pybullet DIRECT)
    plant:
      gravity: 9.81              # m/s^2
      solver_iterations: 50
      floor_friction: 0.8        # lateral friction floor/cups (and links)
      settle_steps: 200          # physics steps with locked joints at reset before t = 0
      coulomb_model: smooth      # smooth: F_c tanh(w/w_s), default motors at force 0 | constraint: zero-velocity motor limited to F_c (stiction)
      pump:
        contact_threshold: 0.05  # N, floor normal force (touch, paper 6.1) before a commanded pump seals; also the on_floor flag
        max_force: 500.0         # N, strength of the fixed constraint
        pull_off_limit: 0.0      # N, seal lost when the cup is pulled up harder (0 = never)
        peel_moment_limit: 0.0   # N m, seal lost when the pitch moment at the cup exceeds it (0 = never)
        # Vacuum per cup (what the board senses): pump on + cup resting flat on the floor ->
        # rises to the level with vacuum_tau; open cup leaks, pump off vents, same constant.
        # Seals at seal_on_kpa: 0.1 ln(60 / 20) = 0.110 s after touch-down. Same thresholds
        # as the board core (wbrd_bridge.board) so twin and board report alike.
        vacuum_level_kpa: 60.0   # kPa below ambient
        vacuum_tau: 0.1          # s
        seal_on_kpa: 40.0        # kPa: seals (pump constraint created, sensor: sealed)
        seal_off_kpa: 25.0       # kPa: sensor reports unsealed at or below (hysteresis)
        seal_tilt_deg: 5.0       # deg: a cup tilted more (peeled) cannot build vacuum
    # ---------------------------------------------------------------- hardware-in-the-loop
    hil:
      link: ""                   # "" = sim mode (actuation topic); a path = HIL: serve the board protocol on a pty linked there
      watchdog: 0.25             # s, the twin's board watchdog (the TIVA firmware's)
      telemetry_rate: 10.0       # Hz, the twin's board: unsolicited telemetry
      board: ""                  # "" = the twin's board (Python core); qemu | tm4c-emu | /dev/ttyACM0: the firmware board behind a tap
      firmware: ""               # board qemu / tm4c-emu: the ELF (empty: firmware/build/lm3s6965|tm4c1294/wbrd_fw.elf)
    # ---------------------------------------------------------------- unmodelled dynamics
    errors:
      mass_scale: [1.0, 1.0, 1.0, 1.0, 1.0, 1.0]     # plant link masses = robot.link_masses * this
      length_scale: [1.0, 1.0, 1.0, 1.0, 1.0, 1.0]   # plant link lengths = robot.link_lengths * this
      friction_scale: 1.0        # multiplies motor Coulomb and viscous friction
      backlash_deg: 0.0          # total lost motion per gearbox, deg at the output
      dead_zone: 0.0             # duty counts below which the motor gets no voltage
      pulse_rate: 0.0            # random external torque pulses per second (Poisson, seeded)
      pulse_torque: 0.5          # N m, magnitude of a pulse (random sign and joint)
      pulse_duration: 0.1        # s
      pulse_time: -1.0           # s, one scheduled pulse (< 0 = none) ...
      pulse_joint: 3             # ... on this body joint (1..5) ...
      pulse_value: 0.5           # ... with this signed torque, N m, for pulse_duration
      # Scheduled pulses, "; "-separated entries "JOINT TORQUE START DURATION CLOCK": body joint
      # 1..5, signed N m, s, s; CLOCK absolute = START is sim time, phase = START is measured
      # from the start of EVERY phase (the tick a cup is released). Example:
      # "3 0.6 2.0 0.1 absolute; 2 -0.4 1.5 0.1 phase". Empty = none.
      pulses: ""
      coulomb_scale: 1.0         # Coulomb friction only (times friction_scale)
      viscous_scale: 1.0         # viscous friction only (times friction_scale)
      joint_backlash_deg: [0.0, 0.0, 0.0, 0.0, 0.0]   # per joint, added to backlash_deg
      joint_dead_zone: [0.0, 0.0, 0.0, 0.0, 0.0]      # per joint, counts, added to dead_zone
      # A jammed gearbox (config/scenarios/jammed_joint.yaml): body joint jam_joint (1..5; 0 =
      # none) is held where it is from sim time jam_time on, whatever its motor does.
      jam_joint: 0
      jam_time: 0.0              # s
      # Camera noise in degrees-equivalent (measurement: image): each frame draws the chain at
      # q + N(0, this) per joint (the markers jitter as if every angle were off by that), from
      # the measurement stream; the plant's state is put back exactly after the render.
      camera_noise_deg: 0.0
    # ---------------------------------------------------------------- randomised plants (Monte Carlo)
    # enabled: at construction the twin draws its plant from these uniform [lo, hi] ranges with
    # `seed`, replacing errors.mass_scale (per link), coulomb_scale, viscous_scale,
    # joint_backlash_deg and joint_dead_zone (per joint), camera_noise_deg, and adding
    # pulses_per_phase phase-relative pulses (random joint, sign, torque, start, duration) to
    # errors.pulses. The scalar errors (friction_scale, backlash_deg, dead_zone) still apply.
    random:
      enabled: false
      seed: 0
      mass_scale: [0.7, 1.3]
      coulomb_scale: [0.5, 2.5]
      viscous_scale: [0.5, 2.5]
      backlash_deg: [0.0, 1.5]
      dead_zone: [0.0, 15.0]
      camera_noise_deg: [0.3, 0.8]
      pulses_per_phase: [0, 2]
      pulse_torque: [0.2, 0.6]     # N m
      pulse_start: [0.5, 3.5]      # s after the phase's start
      pulse_duration: [0.05, 0.2]  # s
