rosbag2_bagfile_information:
  version: 9
  storage_identifier: mcap
  duration:
    nanoseconds: 1523990235
  starting_time:
    nanoseconds_since_epoch: 1797063391184378043
  message_count: 2087
  topics_with_message_count:
  - topic_metadata:
      name: /wbrd/camera/image_raw
      type: sensor_msgs/msg/Image
      serialization_format: cdr
      offered_qos_profiles: "- history: keep_last\n  depth: 2\n  reliability: reliable\n\
        \  durability: volatile\n  deadline: &id001\n    sec: 9223372036\n    nsec:\
        \ 854775807\n  lifespan: *id001\n  liveliness: automatic\n  liveliness_lease_duration:\
        \ *id001\n  avoid_ros_namespace_conventions: false\n"
      type_description_hash: RIHS01_d31d41a9a4c4bc8eae9be757b0beed306564f7526c88ea6a4588fb9582527d47
    message_count: 0
  - topic_metadata:
      name: /wbrd/joint_states
      type: sensor_msgs/msg/JointState
      serialization_format: cdr
      offered_qos_profiles: "- history: keep_last\n  depth: 10\n  reliability: reliable\n\
        \  durability: volatile\n  deadline: &id001\n    sec: 9223372036\n    nsec:\
        \ 854775807\n  lifespan: *id001\n  liveliness: automatic\n  liveliness_lease_duration:\
        \ *id001\n  avoid_ros_namespace_conventions: false\n"
      type_description_hash: RIHS01_a13ee3a330e346c9d87b5aa18d24e11690752bd33a0350f11c5882bc9179260e
    message_count: 229
  - topic_metadata:
      name: /wbrd/command
      type: sensor_msgs/msg/JointState
      serialization_format: cdr
      offered_qos_profiles: "- history: keep_last\n  depth: 10\n  reliability: reliable\n\
        \  durability: volatile\n  deadline: &id001\n    sec: 9223372036\n    nsec:\
        \ 854775807\n  lifespan: *id001\n  liveliness: automatic\n  liveliness_lease_duration:\
        \ *id001\n  avoid_ros_namespace_conventions: false\n"
      type_description_hash: RIHS01_a13ee3a330e346c9d87b5aa18d24e11690752bd33a0350f11c5882bc9179260e
    message_count: 228
  - topic_metadata:
      name: /wbrd/pumps
      type: std_msgs/msg/UInt8MultiArray
      serialization_format: cdr
      offered_qos_profiles: "- history: keep_last\n  depth: 10\n  reliability: reliable\n\
        \  durability: volatile\n  deadline: &id001\n    sec: 9223372036\n    nsec:\
        \ 854775807\n  lifespan: *id001\n  liveliness: automatic\n  liveliness_lease_duration:\
        \ *id001\n  avoid_ros_namespace_conventions: false\n"
      type_description_hash: RIHS01_5687e861b8d307a5e48b7515467ae7a5fc2daf805bd0ce6d8e9e604bade9f385
    message_count: 229
  - topic_metadata:
      name: /wbrd/mode
      type: std_msgs/msg/String
      serialization_format: cdr
      offered_qos_profiles: "- history: keep_last\n  depth: 1\n  reliability: reliable\n\
        \  durability: transient_local\n  deadline: &id001\n    sec: 9223372036\n\
        \    nsec: 854775807\n  lifespan: *id001\n  liveliness: automatic\n  liveliness_lease_duration:\
        \ *id001\n  avoid_ros_namespace_conventions: false\n"
      type_description_hash: RIHS01_df668c740482bbd48fb39d76a70dfd4bd59db1288021743503259e948f6b1a18
    message_count: 6
  - topic_metadata:
      name: /wbrd/reference
      type: sensor_msgs/msg/JointState
      serialization_format: cdr
      offered_qos_profiles: "- history: keep_last\n  depth: 10\n  reliability: reliable\n\
        \  durability: volatile\n  deadline: &id001\n    sec: 9223372036\n    nsec:\
        \ 854775807\n  lifespan: *id001\n  liveliness: automatic\n  liveliness_lease_duration:\
        \ *id001\n  avoid_ros_namespace_conventions: false\n"
      type_description_hash: RIHS01_a13ee3a330e346c9d87b5aa18d24e11690752bd33a0350f11c5882bc9179260e
    message_count: 228
  - topic_metadata:
      name: /wbrd/estimate
      type: sensor_msgs/msg/JointState
      serialization_format: cdr
      offered_qos_profiles: "- history: keep_last\n  depth: 10\n  reliability: reliable\n\
        \  durability: volatile\n  deadline: &id001\n    sec: 9223372036\n    nsec:\
        \ 854775807\n  lifespan: *id001\n  liveliness: automatic\n  liveliness_lease_duration:\
        \ *id001\n  avoid_ros_namespace_conventions: false\n"
      type_description_hash: RIHS01_a13ee3a330e346c9d87b5aa18d24e11690752bd33a0350f11c5882bc9179260e
    message_count: 228
  - topic_metadata:
      name: /wbrd/contact
      type: std_msgs/msg/Float64MultiArray
      serialization_format: cdr
      offered_qos_profiles: "- history: keep_last\n  depth: 10\n  reliability: reliable\n\
        \  durability: volatile\n  deadline: &id001\n    sec: 9223372036\n    nsec:\
        \ 854775807\n  lifespan: *id001\n  liveliness: automatic\n  liveliness_lease_duration:\
        \ *id001\n  avoid_ros_namespace_conventions: false\n"
      type_description_hash: RIHS01_1025ddc6b9552d191f89ef1a8d2f60f3d373e28b283d8891ddcc974e8c55397f
    message_count: 229
  - topic_metadata:
      name: /wbrd/sim/joint_states
      type: sensor_msgs/msg/JointState
      serialization_format: cdr
      offered_qos_profiles: "- history: keep_last\n  depth: 10\n  reliability: reliable\n\
        \  durability: volatile\n  deadline: &id001\n    sec: 9223372036\n    nsec:\
        \ 854775807\n  lifespan: *id001\n  liveliness: automatic\n  liveliness_lease_duration:\
        \ *id001\n  avoid_ros_namespace_conventions: false\n"
      type_description_hash: RIHS01_a13ee3a330e346c9d87b5aa18d24e11690752bd33a0350f11c5882bc9179260e
    message_count: 229
  - topic_metadata:
      name: /wbrd/sim/advance
      type: std_msgs/msg/Float64
      serialization_format: cdr
      offered_qos_profiles: "- history: keep_last\n  depth: 10\n  reliability: reliable\n\
        \  durability: volatile\n  deadline: &id001\n    sec: 9223372036\n    nsec:\
        \ 854775807\n  lifespan: *id001\n  liveliness: automatic\n  liveliness_lease_duration:\
        \ *id001\n  avoid_ros_namespace_conventions: false\n"
      type_description_hash: RIHS01_705ba9c3d1a09df43737eb67095534de36fd426c0587779bda2bc51fe790182a
    message_count: 229
  - topic_metadata:
      name: /wbrd/camera/overlay
      type: sensor_msgs/msg/Image
      serialization_format: cdr
      offered_qos_profiles: "- history: keep_last\n  depth: 2\n  reliability: reliable\n\
        \  durability: volatile\n  deadline: &id001\n    sec: 9223372036\n    nsec:\
        \ 854775807\n  lifespan: *id001\n  liveliness: automatic\n  liveliness_lease_duration:\
        \ *id001\n  avoid_ros_namespace_conventions: false\n"
      type_description_hash: RIHS01_d31d41a9a4c4bc8eae9be757b0beed306564f7526c88ea6a4588fb9582527d47
    message_count: 0
  - topic_metadata:
      name: /diagnostics
      type: diagnostic_msgs/msg/DiagnosticArray
      serialization_format: cdr
      offered_qos_profiles: "- history: keep_last\n  depth: 10\n  reliability: reliable\n\
        \  durability: volatile\n  deadline: &id001\n    sec: 9223372036\n    nsec:\
        \ 854775807\n  lifespan: *id001\n  liveliness: automatic\n  liveliness_lease_duration:\
        \ *id001\n  avoid_ros_namespace_conventions: false\n"
      type_description_hash: RIHS01_5a8a36efb05fb25070fa0fb3810290c0e6cd4862b54a8fb975a1ee8dc55a333e
    message_count: 23
  - topic_metadata:
      name: /clock
      type: rosgraph_msgs/msg/Clock
      serialization_format: cdr
      offered_qos_profiles: "- history: keep_last\n  depth: 1\n  reliability: reliable\n\
        \  durability: volatile\n  deadline: &id001\n    sec: 9223372036\n    nsec:\
        \ 854775807\n  lifespan: *id001\n  liveliness: automatic\n  liveliness_lease_duration:\
        \ *id001\n  avoid_ros_namespace_conventions: false\n"
      type_description_hash: RIHS01_692f7a66e93a3c83e71765d033b60349ba68023a8c689a79e48078bcb5c58564
    message_count: 229
  compression_format: ''
  compression_mode: ''
  relative_file_paths:
  - wbrd_20261212_081630_d55_0.mcap
  files:
  - path: wbrd_20261212_081630_d55_0.mcap
    starting_time:
      nanoseconds_since_epoch: 1797063391184378043
    duration:
      nanoseconds: 1523990235
    message_count: 2087
  custom_data: {}
  ros_distro: jazzy
