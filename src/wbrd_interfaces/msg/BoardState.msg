# What the board (the TIVA, its emulator, or the twin standing in for it) applied and senses.
#
# header.stamp: when this report was received (bridge) or produced (twin), ROS time.
std_msgs/Header header

# Stamp of the Actuation whose frame the board applied last (zero if none yet).
builtin_interfaces/Time applied_stamp

# Sequence number of the last command frame the board applied.
uint8 last_seq

# Signed PWM duty the board is driving, body numbering (0 while disabled, watchdog or e-stop).
int16[5] duty

# Pump outputs: true = pump on.
bool rear_pump
bool front_pump

# Vacuum per cup, kPa below ambient; NaN where the board has no sensor.
float32 rear_vacuum_kpa
float32 front_vacuum_kpa

# Vacuum above the board's seal threshold (with hysteresis): the cup holds.
bool rear_sealed
bool front_sealed

# The largest |duty| the board drives now (counts): its run-time cap, which the bridge sets
# from its duty_cap (config/profiles/first_walk.yaml: 100); 255 = full scale.
uint8 duty_cap

# A vacuum sensor reads at its rail (reported, not a fault: wiring, divider, a sensor gone).
bool vacuum_saturated

# Why the board last reset (its boot frame: bit 0 power-on, 1 external pin, 2 brown-out,
# 3 watchdog, 4 software, 5 fault, 6 other, 7 unknown; 0 = no boot frame seen yet).
uint8 reset_cause

# Board-side safety state.
bool watchdog        # no valid command in time: PWM off, pumps holding
bool estop           # e-stop latched
bool fault           # any other board fault

# Counters since the board started (they wrap).
uint32 frame_errors     # corrupt frames (CRC, framing)
uint32 rejected_frames  # valid frames refused (reserved bits, sequence, stale)
