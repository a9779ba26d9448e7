"""WBRD recording: MCAP recorder (rosbag2 layout), player, reports."""
