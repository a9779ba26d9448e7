# Bridge node (wbrd_bridge / wbrd_bridge): RS-232 link to the TI TIVA TM4C1294.
/**/wbrd_bridge:
  ros__parameters:
    port: /dev/ttyUSB0           # serial device (or a pyserial URL); the graph script's --port
    baud: 115200
    direction_flip: [false, false, false, false, false]  # per joint: motor wired reversed (wbrd_bringup writes it)
    duty_cap: 255                # counts, largest |duty| forwarded (and the board's run-time cap); config/profiles/first_walk.yaml lowers it
    autostart: true              # configure + activate on start (no lifecycle CLI on pip installs)
    command_timeout: 0.2         # s without an actuation -> safe frame (PWM 0, pumps holding); below the board's 0.25 s watchdog
    keepalive_period: 0.1        # s; idle: the safe frame is repeated this often, so the board's watchdog trips only on a fault
    telemetry_timeout: 0.3       # s without board telemetry -> link fault (the board replies to every frame, 10 Hz otherwise)
    open_timeout: 2.0            # s at start trying to open the port; then exit 1 so the graph stops (hil: the twin's pty may come later)
    # Board-side evidence -> link fault (safe state, diagnostics ERROR), see link_health.py
    seq_stuck_frames: 5          # frames sent since the last one the board reports accepted
    frame_error_limit: 3         # corrupt frames counted by the board ...
    error_window: 1.0            # ... within this many s
    healthy_reports: 3           # after a fault: good reports in a row before actuations pass again
    reconnect_min: 0.25          # s, first delay before re-opening a failed port (doubles per try) ...
    reconnect_max: 2.0           # ... up to this
    # Actuation admission (admission.py): stamps against the bridge's ROS clock (hil: sim time)
    max_actuation_age: 0.2       # s: an older actuation is refused (the safe frame); = command_timeout
    future_tolerance: 0.1        # s: stamped further ahead is refused (two 20 Hz ticks: hil's /clock is per tick)
    stream_gap: 0.5              # s without an admitted actuation -> the stream restarts (never a backlog)
    refusal_run: 3               # refusals in a row -> the stream restarts
    # /diagnostics (bridge_status.py)
    report_window: 5.0           # s: refusals and malformed telemetry this recent are reported (WARN)
    malformed_error_rate: 1.0    # frames/s of malformed telemetry over report_window -> ERROR

# Bring-up of a new robot (wbrd_bringup; the procedure in wbrd_bridge/bringup.py): thresholds
# and step sizes. --jog-duty, --jog-frames, --ramp-step, --ramp-hold, --ramp-max, --move-deg,
# --timeout and --wait override the matching keys for one run.
/**/wbrd_bringup:
  ros__parameters:
    jog_duty: 40                 # counts, the polarity jog (and the most the return drive uses)
    jog_frames: 5                # frames of the jog (0.25 s at 20 Hz)
    move_deg: 2.0                # deg: a jog that moves the angle this much counts as motion
    settle_frames: 4             # frames at duty 0 after a pump change
    max_excursion_deg: 15.0      # deg: a joint moving farther from its start stops the jog
    return_tol_deg: 1.5          # deg: the return drive stops this close to the start angle
    return_frames: 60            # frames, longest return drive
    return_gain: 4.0             # counts per deg of the return drive
    ramp_step: 2                 # counts per level of the dead-zone staircase
    ramp_hold: 4                 # frames per level
    ramp_move_deg: 1.0           # deg: lift over one level that counts as motion
    ramp_max: 80                 # counts: no motion up to here is an error
    pump_off_frames: 10          # frames with the pump off (its sealed flag must drop)
    pump_on_frames: 20           # frames, longest wait for the seal with the pump on
    measurement_timeout: 3.0     # s without a new measurement: error
    first_timeout: 30.0          # s for the first measurement (DDS discovery, camera start)
    reply_timeout: 0.5           # s for the board's telemetry reply to a frame

# The board's own constants: the firmware build writes them into a header
# (firmware/tools/gen_config.py, run by firmware/Makefile) and the Python board core
# (wbrd_bridge.board.board_params: the emulator, the twin's board) reads them here. Change a
# value, rebuild and reflash the board.
/**/wbrd_board:
  ros__parameters:
    watchdog: 0.25               # s without an accepted frame -> every PWM 0, pumps holding
    hw_watchdog_stage: 0.1       # s, WDT0 time-out: a hung main loop -> outputs safe after one, chip reset after two
    estop_debounce: 0.005        # s the e-stop loop must read a new state (1 ms samples) before it counts
    duty_cap: 255                # counts: the board never drives |duty| above this (clips)
    seal_on_kpa: 40.0            # kPa below ambient: a cup counts as sealed at or above this ...
    seal_off_kpa: 25.0           # ... and unsealed at or below this (hysteresis)
    vacuum_full_scale_kpa: 100.0 # kPa: the vacuum sensor's 3.3 V (ADC 4095)
    vacuum_saturated_counts: 4090  # ADC counts: a reading at or above is "sensor saturated" (reported, not a fault)
    vacuum_model_kpa: 60.0       # boards without sensors (QEMU, the emulator): the cup model's level ...
    vacuum_model_tau: 0.1        # s ... and time constant

# The board check (wbrd_board_check --port PATH; the verdict in wbrd_bridge/board_check.py):
# the port alone, safe frames only (enable = 0: every PWM off). The cups' thresholds are the
# board's own (wbrd_board.seal_on_kpa / seal_off_kpa above).
/**/wbrd_board_check:
  ros__parameters:
    open_timeout: 3.0            # s trying to open the port (an emulator just started, a USB adapter plugged in)
    listen: 1.0                  # s of unsolicited telemetry (the PC silent) to measure its rate
    rate_min_hz: 7.0             # plausible telemetry rate: the firmware sends 10 Hz, +-30 % ...
    rate_max_hz: 13.0            # ... (QEMU on a loaded 2-core host measured 8.4 Hz: its clock lags)
    reply_timeout: 0.5           # s for the board's answer (info frame, boot frame)
    frame_period: 0.05           # s between the check's safe frames (the board's watchdog: 0.25 s)
    settle: 0.6                  # s with the pumps off (then on) before the cups are read (model tau 0.1 s)
