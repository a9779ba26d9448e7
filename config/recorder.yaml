# MCAP recorder (wbrd_bag / wbrd_recorder).
/**/wbrd_recorder:
  ros__parameters:
    output_dir: bags/runs
    flush_period: 1.0            # s; a killed recorder loses at most this much
    discovery_period: 1.0        # s; topics outside the contract are picked up this often
