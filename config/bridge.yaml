# Bridge node (wbrd_bridge / wbrd_bridge): RS-232 link to the TI TIVA TM4C1294.
wbrd_bridge:
  ros__parameters:
    port: /dev/ttyUSB0
    baud: 115200
    autostart: true              # configure + activate on start (no lifecycle CLI on pip installs)
