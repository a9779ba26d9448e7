# Camera node (wbrd_vision / wbrd_camera). Placeholder written by the workspace issue.
wbrd_camera:
  ros__parameters:
    source: topic                # topic (twin image) | v4l2 | video | folder
