# Twin scenario: an anti-aliased camera. TinyRenderer samples one point per pixel, so at
# 320x240 a marker's centroid is off by ~0.1 px (std, up to 0.3 px) and a joint angle by
# 0.4-0.6 deg (std) on the nominal twin; a real camera integrates the light over each pixel.
# camera.supersample 2 renders 2x the width and height and averages each 2x2 block: the
# angle error falls to ~0.2 deg and the nominal 3-cycle walk's RMS error to about half.
# The render costs ~4x (the in-process walk ~1.7x the wall time).
/**/wbrd_sim:
  ros__parameters:
    camera:
      supersample: 2
