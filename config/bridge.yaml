# Bridge node (wbrd_bridge / wbrd_bridge): RS-232 link to the TI TIVA TM4C1294.
/**/wbrd_bridge:
  ros__parameters:
    port: /dev/ttyUSB0           # serial device (or a pyserial URL); the graph script's --port
    baud: 115200
    autostart: true              # configure + activate on start (no lifecycle CLI on pip installs)
    command_timeout: 0.25        # s without a command -> safe frame (PWM 0, pumps holding)
    telemetry_timeout: 1.0       # s without board telemetry -> error -> deactivate
