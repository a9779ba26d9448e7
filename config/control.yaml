# Controller node (wbrd_control / wbrd_controller). Placeholder section written by the
# workspace issue; the control issue fills it.
wbrd_controller:
  ros__parameters:
    controller: hadrc            # hadrc | pd | pid
