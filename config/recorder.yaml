# MCAP recorder, player and live Foxglove bridge (wbrd_bag: wbrd_recorder, wbrd_player, wbrd_foxglove).
/**/wbrd_recorder:
  ros__parameters:
    output_dir: bags/runs
    bag_name: ""                 # empty: wbrd_<date>_<time>_d<ROS_DOMAIN_ID>
    flush_period: 0.5            # s; chunk + metadata.yaml written out: a killed recorder loses at most this
    discovery_period: 1.0        # s; topics outside the contract are picked up this often
    compression: zstd            # zstd | lz4 | none (per MCAP chunk)
    max_bag_duration: 0.0        # s; split into <name>_<i>.mcap files (0 = one file)
    max_bag_size_mb: 0.0         # MB; split by size (0 = never)
    topics: ""                   # regex on topic names to record; empty = all
    exclude: ""                  # regex on topic names not to record, e.g. "camera/" for small fixtures
    on_failure: stop             # stop | continue: does a disk-full/permission error stop the walk?
    parameters_of: "wbrd_controller,wbrd_sim,wbrd_bridge"   # nodes whose parameters go into the bag (those up)
/**/wbrd_player:
  ros__parameters:
    bag: ""                      # bag folder to play (the graph script's --bag)
    rate: 1.0                    # playback speed factor
    loop: false
    start_offset: 0.0            # s after the first message
    duration: 0.0                # s to play; 0 = to the end
    topics: ""                   # regex on topic names; empty = all
    exclude: ""                  # regex on topic names not to play
    remap: ""                    # FROM:=TO,... (absolute names)
    start_paused: false
    clock: false                 # publish /clock from the bag's time
    clock_frequency: 100.0       # Hz, /clock between messages with clock
    qos_overrides: ""            # YAML file; empty = QoS as recorded
    wait_for: ""                 # e.g. "node:wbrd_recorder=all,topic:joint_states=1"; empty = start at once
    wait_timeout: 30.0           # s; then exit 4 naming what is missing
/**/wbrd_foxglove:
  ros__parameters:
    host: 127.0.0.1              # localhost only
    port: 8765                   # ws://127.0.0.1:8765 in Foxglove ("Open connection" > Foxglove WebSocket)
    topics: ""                   # regex on topic names to serve; empty = all
    discovery_period: 1.0        # s
    call_timeout: 1.0            # s per ROS call of an operator service (/wbrd/operator/estop, ...)
    param_timeout: 0.5           # s per node's parameter services (Foxglove getParameters)
