# Controller node (wbrd_control / wbrd_controller): H-ADRC (paper eq. 17-23, 29-30, 48),
# PD/PID baselines, gait reference (eq. 18), hybrid pump supervisor (sections 3-4),
# certified gains (Remark 4, Theorem 1). Arrays are per joint in BODY numbering
# (joint_1 rear .. joint_5 front); the controller converts to the anchored numbering
# of each mode internally. Units: rad/s for bandwidths, s for times, deg where named _deg.
/**/wbrd_controller:
  ros__parameters:
    controller: hadrc            # hadrc | pd | pid
    adaptive: true               # eq. 48 adaptive K_a (bounded, with leakage)
    disturbance_estimate: true   # false = ablation: rhohat_0 not used by the law
    barrier: true                # BLF term (eq. 29-30 spirit) in the law
    auto_start: false            # start the gait on the first valid measurement
    exit_when_done: false        # exit 0 after `cycles`, exit 3 after a safe stop
    cycles: 3                    # gait cycles per start_gait (1 cycle = contraction + extension)
    duty_cap: 255                # counts: the largest |duty| commanded (the law saturates here); config/profiles/first_walk.yaml lowers it
    require_arm: false           # true: start_gait refused until ~/arm passes its preconditions (the hw and hil graphs set it)
    stale_limit: 0.5             # s on the steady clock without a valid measurement -> safe stop
    max_invalid_frames: 5        # consecutive NaN measurements tolerated (observer predicts)
    watchdog_period: 0.05        # s, steady-clock timer that checks for stale measurements
    executor: events             # events (rclpy's EventsExecutor: measurement -> board 1 ms faster) | single
    nominal_mass_scale: 1.0      # nominal model masses = robot.link_masses * this
    nominal_gravity: true        # the nominal drift includes gravity G(x_a) (wbrd_control.nominal, numpy)
    emf_compensation: estimate   # omega in the duty map: estimate (xhat_b) | reference (x_b*) | none; H-ADRC refuses the last two where B T > lambda_min(D) (here 3.5x: the sampled loop oscillates)
    sampled_emf_model: true      # g^-1 = D_T, the inertia seen over one held period (see controller.py)
    disturbance_on_switch: reset # reset | map: rho (and the PID integral) at the reset map
    gait:
      # Poses in body numbering, deg. Contract sign: positive = next link pitches down,
      # so joint_1 = -40 raises link 2 (the arch rises from the rear end).
      arch_deg: [-40.0, 0.0, 80.0, 0.0, -40.0]
      flat_deg: [0.0, 0.0, 0.0, 0.0, 0.0]
      # Lift of the free end, deg, applied as a C2 bump on the two joints next to it
      # (the end link stays parallel to the floor and rises; zero at both ends of a phase).
      lift_deg: 12.0
      phase_duration: 4.0        # s, reference from start pose to target pose
      target_a: flat             # rear pump holds: the chain extends, the front end moves +x
      target_b: arch             # front pump holds: the chain contracts, the rear end moves +x
      start_phase: auto          # auto | a | b (auto: the phase whose target is farther)
      # Touch-down search (gait.py): reference final and tracked but the free end not on the
      # floor (camera bias) -> lower it (end link level) at this rate, at most this far.
      touchdown_rate_deg: 4.0    # deg/s on the two joints next to the free end
      touchdown_max_deg: 10.0    # deg
    supervisor:
      sw_star: 0.05              # rad, guard ||Delta|| <= SW* (checked once the reference is final)
      ts: 9.0                    # s, a phase must reach its guard within Ts (time-out -> safe stop)
      overlap: 0.5               # s both pumps hold (controller holds the final pose) before release
      barrier_stop_deg: 2.0      # safe stop when a measured angle is this close to a Table 1 limit
      contact_required: true     # when `contact` reports the free end, it must be on the floor
    arming:                      # ~/arm's preconditions (wbrd_control/arming.py); e-stop released and both cups sealed always
      joint_margin_deg: 5.0      # deg: every measured angle this far inside its Table 1 limit
      max_measurement_age: 0.25  # s since the last valid measurement (5 periods at 20 Hz)
      max_board_state_age: 0.5   # s since the last board/state report (the board replies to every frame)
    stall:                       # wbrd_control/stall.py: a joint at the cap that does not move -> safe stop naming it
      enabled: true
      duty_fraction: 0.9         # |duty| >= 0.9 x duty_cap counts as pushing at the cap ...
      time: 1.0                  # s, for this long ...
      min_motion_deg: 1.0        # deg, ... moving less than this
    hadrc:
      p: 0                       # disturbance chain order (0 = classic 3-state ESO: chosen, see README "Control quality")
      gain_design: bandwidth     # bandwidth | riccati
      # wc, wo, adapt_gamma, adapt_min_scale, barrier_gain: the best of 80 wbrd_tune trials
      # (objective mean RMS + 0.1 x energy / 1e6 over the nominal twin + random twins
      # 2000-2003, through the camera; the Monte-Carlo twins 1000.. are held out), the same
      # tool, budget and set as PD's and PID's gains below
      wc: [9.488, 9.488, 9.488, 9.488, 9.488]        # controller bandwidth, rad/s (K_a = wc^2, K_b = 2 wc)
      wo: [17.334, 17.334, 17.334, 17.334, 17.334]   # observer bandwidth, rad/s (all poles at -wo, ZOH)
      # riccati design weights (gain_design: riccati), scaled coordinates
      q_ctrl: [1.0, 1.0]         # LQR state weights [Delta_a, Delta_b] (time scaled by wc)
      r_ctrl: 1.0
      q_obs: 1.0e-3              # Kalman process weight on the top of the chain (time-scaled, per sample)
      r_obs: 1.0e-6              # measurement noise variance, rad^2
      # Delta_a of the law's K_a term: measurement (x_a - x*, paper eq. 23) | estimate (our
      # extension: xhat_a - x*, the observer's position; camera noise reaches the law filtered)
      error_source: estimate     # 20 random twins: median RMS 0.0239 -> 0.0215 rad with wo 15 (control_montecarlo.py)
      scalar_gain: false         # true: g = 1/b0 (scalar inertia) instead of D^-1(x_a)
      b0_inertia: 0.08           # kg m^2, scalar nominal inertia for scalar_gain
      barrier_gain: 0.965        # dimensionless: BLF term = -gain K_a z r^2/(1 - r^2), r = z/k (law.py)
      barrier_horizon: 0.1       # s, predicted position x + xhat_b * horizon enters the BLF
      # eq. 48 adaptation of K_a (per joint, law.AdaptiveGains):
      #   dk/dt = gamma Delta^2 / (V+ - |Delta|^2) - sigma (k - k_min), k in [min, max] x K_a0
      adapt_gamma: 165.69
      adapt_sigma: 0.5
      adapt_min_scale: 0.6445
      adapt_max_scale: 2.0
      v_plus: 0.5                # rad^2, V+ of the BLF (eq. 20)
      # Our extension (not in the paper): inverse of a PWM dead zone, applied duty =
      # duty + dead_zone_comp * tanh(duty / dead_zone_width); the observer is fed the torque of
      # the uncompensated duty (what the motor gives when its dead zone equals the compensation).
      dead_zone_comp: 3.0        # counts, 0 = off; with error_source estimate: 0 / 2 / 3 / 5 compared on 20 random twins (dead zones 0..15): 3 as good as 2 in RMS and energy, 5 costs energy
      dead_zone_width: 2.0       # counts
    baseline:
      # Paper section 8 gains, read as duty counts per deg, per deg/s and per deg*s.
      kp: [23.0, 45.0, 50.0, 45.0, 23.0]
      kd: [2.41, 3.51, 4.0, 3.51, 2.41]
      ki: [0.5, 0.9, 1.2, 0.75, 0.3]
      # Scales of the paper's gains: best of a sweep on the twin through the camera pipeline
      # (ros2_ws/wbrd_graph.sh sim --controller pd|pid --cycles 1, lowest RMS that completes:
      # kp x {0.25, 0.5, 0.75}, kd x {0.02, 0.1}, ki x {3, 8}). The paper's gains as printed
      # (scale 1) saturate and oscillate on this twin at 20 Hz. The planar benchmark
      # (benchmarks/control_compare.py) sweeps its own scales.
      # PD and PID: the best of 80 wbrd_tune trials each, with H-ADRC's tool, budget,
      # objective and tuning set (see hadrc above); every study's best beat the earlier
      # defaults on that set (objective H-ADRC 0.0231 -> 0.0219, PD 0.0480 -> 0.0474,
      # PID 0.0446 -> 0.0428).
      pd_kp_scale: 0.5978
      pd_kd_scale: 0.001932
      pid_kp_scale: 0.4315
      pid_kd_scale: 0.007234
      pid_ki_scale: 13.66
      integral_limit: 120.0      # duty counts, anti-windup clamp of the integral term
    certificate:
      lambda1: 0.05              # Young-inequality weights of eq. 26-27 (scaled coordinates)
      lambda2: 0.05
      lambda3: 0.01
      q_r: 0.1
      q_l: 0.1
      epsilon: 0.5
      period_min: 0.03           # s, the discrete checks run over [period_min, period_max]
      period_max: 0.07
