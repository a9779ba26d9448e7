# Bridge node (wbrd_bridge / wbrd_bridge): RS-232 link to the TI TIVA TM4C1294.
/**/wbrd_bridge:
  ros__parameters:
    port: /dev/ttyUSB0           # serial device (or a pyserial URL); the graph script's --port
    baud: 115200
    direction_flip: [false, false, false, false, false]  # per joint: motor wired reversed (wbrd_bringup writes it)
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
