# MCAP recorder (wbrd_bag / wbrd_recorder).
wbrd_recorder:
  ros__parameters:
    output_dir: bags/runs
