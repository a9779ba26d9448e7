# Camera node (wbrd_vision / wbrd_camera): marker-centroid joint angles (paper Algorithm 1
# done right). The pipeline (wbrd_vision.pipeline) and the tests read these values; the node
# declares them as ROS parameters. Marker layout and link lengths come from robot.yaml.
/**/wbrd_camera:
  ros__parameters:
    # ------------------------------------------------------------------ node
    source: topic                # topic (twin image, camera/image_raw) | v4l2 | video | folder | bag
    device: "/dev/video0"        # v4l2: device path or index ("0")
    path: ""                     # video: file; folder: directory of images (sorted by name); bag: bag folder
    bag_topic: /wbrd/camera/compressed  # bag: the image topic played at its own stamps (or /wbrd/camera/image_raw)
    fps: 20.0                    # v4l2/video/folder: frame rate asked / played at (paper: 0.05 s)
    loop: false                  # video/folder: start again at the end
    frame_width: 640             # v4l2: requested size
    frame_height: 480
    exposure: 100.0              # v4l2: fixed exposure (driver units; auto exposure off)
    white_balance: 4600.0        # v4l2: fixed white balance temperature (K; auto WB off)
    gain: -1.0                   # v4l2: fixed gain (driver units; < 0: left as the camera has it)
    # every control set is read back and the start-up log says what the camera accepted
    overlay: false               # publish camera/overlay (markers, chain, angles)
    method: hsv                  # marker pipeline: hsv (this package's) | literal (paper Algorithm 1 as printed)
    diagnostics_period: 1.0      # s
    # The controller's reference (topic reference: x* and its rate, stamped with the frame it
    # answered), extrapolated to each frame's stamp, is the prior of a joint rebuilt from a
    # hidden marker (chain.hint_sigma_deg): it keeps the joint's sign through the straight pose.
    reference_hint: true
    reference_max_age: 0.25      # s: an older reference (controller stopped, no gait) is ignored
    calibration_file: ""         # optional params file written by wbrd_calibrate (overrides calibration.*)
    # Frames in the bag (issue 24): every Nth measured frame as sensor_msgs/CompressedImage on
    # camera/compressed, the image the joints were measured on (PNG: lossless, so a re-vision
    # of the bag with the same parameters gives the same angles; needs every frame: 1).
    frames_every: 0              # 0 = none (the sim graph: its bag holds the twin's image_raw)
    hw_frames_every: 1           # what the hw and hil graphs pass as frames_every
    frames_format: png           # png | jpeg
    frames_jpeg_quality: 90
    # The rig's calibration (wbrd_calibrate's default --out, in config/): the hw graph passes it
    # as calibration_file when it exists; the node logs it and refuses one made for frames of
    # another size or another camera (calibration.image_size, calibration.camera_name).
    rig_calibration: vision_calibration.yaml

    # ------------------------------------------------------------------ colours
    # OpenCV HSV (H 0..179, S and V 0..255). One hue window per marker colour; pixels must
    # also pass s_min and v_min, which is what keeps dark clutter and black-level offsets
    # out (the paper's RGB rules accept any dark pixel as "green").
    # White balance first: calibration.white_balance (wbrd_calibrate white, from a frame of the
    # empty floor), then, if auto_white_balance, a grey-world gain per frame (the per-channel
    # median of a sparse pixel grid, i.e. the floor, scaled to grey; each gain clipped to
    # [1/wb_max_gain, wb_max_gain]; not applied while all are within
    # 1 +- wb_deadband). Without it a warm white balance on a warm-grey floor
    # makes the floor itself pass the orange test.
    hsv:
      s_min: 90
      v_min: 60
      auto_white_balance: true
      wb_deadband: 0.08          # automatic gains all within 1 +- this: not applied (marker edges move with the gains)
      wb_max_gain: 1.6
      orange: [3, 34]
      green: [38, 88]
      magenta: [135, 172]
      # blue from 92 (was 98): a flared blue under gain 1.6 washes towards cyan (hue 96-100
      # measured), green ends at 88: gain 1.6 + flare 120 went from 91 % to 99 % all-valid
      blue: [92, 130]

    # ------------------------------------------------------------------ blobs
    blobs:
      # Expected marker diameter as a fraction of the image width (twin 320x240: ~7-8 px;
      # the synthetic tests at 640 px: ~21 px). Only a prior: the areas seen in the frame
      # take over once markers are found. Area limits are factors of the expected disc area.
      expected_diameter_frac: 0.025
      area_min_factor: 0.15      # smaller: noise
      area_max_factor: 4.0       # larger: clutter
      merged_factor: 1.6         # area > merged_factor x the frame's marker area: two markers merged
      partial_factor: 0.85       # area < partial_factor x the frame's marker area: partly hidden, centroid biased
      fill_min: 0.45             # area / bounding-box area (a disc: 0.785)
      aspect_max: 2.0            # bounding-box aspect ratio
      ambiguous_frac: 0.25       # pixels of another marker colour beside the blob / its area: ambiguous colour
      morph_kernel: 3            # px at detection scale: opening then closing (0 = off)
      detect_min_diameter_px: 8.0  # detect on an image downscaled until markers are this big
      max_per_colour_extra: 1    # candidates kept per colour beyond the chain's count (best first)
      # Partly hidden markers: a blob below arc_max_area x the marker area gets its centre from
      # a circle of the marker's radius fitted to the visible rim (if at least arc_min_span_deg
      # of it is visible); where that fails, blobs below partial_factor are rejected.
      arc_max_area: 0.95
      arc_min_area: 0.3          # x the marker area: smaller remnants are rejected
      arc_min_span_deg: 150.0    # deg of visible rim needed
      arc_min_radius_px: 5.0     # smaller markers (twin at 320x240: ~4 px) are rejected instead

    # ------------------------------------------------------------------ chain
    chain:
      length_tol: 0.15           # |link length / (scale x L) - 1| above this: the pairing is wrong
      length_sigma: 0.03         # expected relative length noise (assignment cost)
      scale_prior_sigma: 0.35    # log-scale prior from marker size / previous frame
      missing_penalty: 30.0      # cost of leaving a chain position empty
      ambiguity_margin: 4.0      # another assignment within this cost of the best: ambiguous
                                 # (resolved by the last positions, else all NaN)
      rebuild: true              # rebuild a single hidden interior marker from its neighbours
      rebuild_max_err_deg: 4.0   # rebuilt joints whose predicted (3-sigma) error exceeds this are NaN
      rebuild_neighbour_area: 0.92  # both neighbours must show >= this x the marker area (not partly hidden)
      # The rebuild's prior: a constant-velocity filter of each joint angle over frames. It picks
      # the intersection's branch and carries the angle through the straight pose, where the
      # intersection alone is ill-posed. Acceleration: a gait joint swinging 40 deg with a 4 s
      # period at 20 fps changes its rate by <= 0.25 deg/frame per frame; 0.3 also covers the
      # tests' accelerating motions (2-4x that: with 0.15 the filter lagged them by 1-3 deg).
      rebuild_max_age: 10        # frames a joint's filter runs unmeasured before it is forgotten
      rebuild_accel_deg: 0.3     # white acceleration, deg/frame^2 (sigma)
      rebuild_rate_deg: 5.0      # sigma of a new joint's rate, deg/frame
      # Sign of a hidden joint near the straight pose: the chord cannot tell it there, and a
      # filter that carries it through zero unseen guesses under acceleration (the mirror
      # branch: up to 109 deg off on accelerating motions). Once the chord is in that zone the
      # joint is NaN until its marker shows again.
      rebuild_zero_sigma: 3.0    # straight zone: the chord within this many sigma of the straight pose's
      # Where the joints are expected (the camera node: the controller's last reference,
      # extrapolated with its rate to the frame's stamp) is a prior of a rebuilt joint that
      # does not lose its sign in the straight zone; its sigma is the controller's tracking
      # error per joint (twin: 0.35 deg RMS nominal, 0.6 deg on randomised plants) plus the
      # extrapolation's. Without a hint (no controller yet) the filter alone is the prior.
      hint_sigma_deg: 1.0
      centroid_sigma_px: 0.06    # floor of the centroid noise (px) used to predict a rebuilt joint's error
                                 # (the frame's own link-length residuals give the actual level)

    # ------------------------------------------------------------------ tracking
    tracking:
      enabled: true
      window_factor: 1.5         # ROI half-size = window_factor x marker diameter around the predicted position
      reacquire_every: 10        # while a marker is missing, search the full frame every N frames

    # ------------------------------------------------------------------ literal (paper Algorithm 1)
    literal:
      # RGB rules "P3<10 and P1>180" (P1=R, P2=G, P3=B; 0..255), all terms must hold.
      # orange and green are the paper's lines 3 and 8 as printed; the paper's robot had two
      # colours, so magenta and blue are added in the same style for our 7-marker layout.
      orange: "P3<10 and P1>180"
      green: "P3<60 and P1<128"
      magenta: "P2<60 and P1>128"
      blue: "P1<60 and P3>180"
      close_colours: [orange]    # imclose (line 13); the others get imopen (line 14)
      kernel: 3

    # ------------------------------------------------------------------ calibration
    # Zeros = not calibrated (then: no undistortion, image-plane angles, no offsets).
    # wbrd_calibrate writes these into config/vision_calibration.yaml (see calibration_file).
    calibration:
      camera_matrix: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]   # row-major 3x3
      dist_coeffs: [0.0, 0.0, 0.0, 0.0, 0.0]
      homography: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]      # undistorted px -> plane (x fwd, z up) m
      zero_offsets_deg: [0.0, 0.0, 0.0, 0.0, 0.0]                    # subtracted from the joints
      white_balance: [1.0, 1.0, 1.0]                                 # R, G, B gains (wbrd_calibrate white)
      image_size: [0, 0]                                             # w, h it was made from (0 = not recorded)
      camera_name: ""                                                # V4L2 card name ('' = not recorded)
