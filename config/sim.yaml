# Twin node (wbrd_sim / wbrd_sim). Placeholder written by the workspace issue.
wbrd_sim:
  ros__parameters:
    measurement: image           # image | joint_states (bypass vision)
