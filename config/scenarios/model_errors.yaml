# Twin scenario: the plant differs from the controller's nominal model (robot.yaml):
# heavier end links (cups + tubing), middle links 5 % heavier, lengths within +-2 %.
/**/wbrd_sim:
  ros__parameters:
    errors:
      mass_scale: [1.25, 1.05, 1.05, 1.05, 1.05, 1.25]
      length_scale: [1.02, 0.99, 1.01, 0.99, 1.01, 0.98]
