rosbag2_bagfile_information:
  compression_format: ''
  compression_mode: ''
  custom_data: null
  duration:
    nanoseconds: 17555442159
  files:
  - duration:
      nanoseconds: 17555442159
    message_count: 1036
    path: bag.mcap
    starting_time:
      nanoseconds_since_epoch: 1798079600289976467
  message_count: 1036
  relative_file_paths:
  - bag.mcap
  ros_distro: rosbags
  starting_time:
    nanoseconds_since_epoch: 1798079600289976467
  storage_identifier: mcap
  topics_with_message_count:
  - message_count: 87
    topic_metadata:
      name: /clock
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 854775807
          sec: 9223372036
        depth: 0
        durability: volatile
        history: unknown
        lifespan:
          nsec: 854775807
          sec: 9223372036
        liveliness: automatic
        liveliness_lease_duration:
          nsec: 854775807
          sec: 9223372036
        reliability: reliable
      serialization_format: cdr
      type: rosgraph_msgs/msg/Clock
      type_description_hash: 
        RIHS01_692f7a66e93a3c83e71765d033b60349ba68023a8c689a79e48078bcb5c58564
  - message_count: 86
    topic_metadata:
      name: /sim/truth
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 854775807
          sec: 9223372036
        depth: 0
        durability: volatile
        history: unknown
        lifespan:
          nsec: 854775807
          sec: 9223372036
        liveliness: automatic
        liveliness_lease_duration:
          nsec: 854775807
          sec: 9223372036
        reliability: reliable
      serialization_format: cdr
      type: ptz_interfaces/msg/SimTruth
      type_description_hash: 
        RIHS01_50a943d4632f60f08d4c719a81f9de3cf7c8f7b2ac107ca4129b13e9ffaeeadf
  - message_count: 86
    topic_metadata:
      name: /cam0/ptz/state
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 854775807
          sec: 9223372036
        depth: 0
        durability: volatile
        history: unknown
        lifespan:
          nsec: 854775807
          sec: 9223372036
        liveliness: automatic
        liveliness_lease_duration:
          nsec: 854775807
          sec: 9223372036
        reliability: reliable
      serialization_format: cdr
      type: ptz_interfaces/msg/PtzState
      type_description_hash: 
        RIHS01_63a79db74f555c31271fae73c32cf02fbbcf2928ac9ccacc7fd1540e8169df0c
  - message_count: 86
    topic_metadata:
      name: /cam0/sim/detections
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 854775807
          sec: 9223372036
        depth: 0
        durability: volatile
        history: unknown
        lifespan:
          nsec: 854775807
          sec: 9223372036
        liveliness: automatic
        liveliness_lease_duration:
          nsec: 854775807
          sec: 9223372036
        reliability: reliable
      serialization_format: cdr
      type: ptz_interfaces/msg/DetectionArray
      type_description_hash: 
        RIHS01_ee0ef842c26d3ecc757fcda38a4cd7f518c22f13a53c5972fd9467013fff51ca
  - message_count: 86
    topic_metadata:
      name: /cam1/ptz/state
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 854775807
          sec: 9223372036
        depth: 0
        durability: volatile
        history: unknown
        lifespan:
          nsec: 854775807
          sec: 9223372036
        liveliness: automatic
        liveliness_lease_duration:
          nsec: 854775807
          sec: 9223372036
        reliability: reliable
      serialization_format: cdr
      type: ptz_interfaces/msg/PtzState
      type_description_hash: 
        RIHS01_63a79db74f555c31271fae73c32cf02fbbcf2928ac9ccacc7fd1540e8169df0c
  - message_count: 86
    topic_metadata:
      name: /cam1/sim/detections
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 854775807
          sec: 9223372036
        depth: 0
        durability: volatile
        history: unknown
        lifespan:
          nsec: 854775807
          sec: 9223372036
        liveliness: automatic
        liveliness_lease_duration:
          nsec: 854775807
          sec: 9223372036
        reliability: reliable
      serialization_format: cdr
      type: ptz_interfaces/msg/DetectionArray
      type_description_hash: 
        RIHS01_ee0ef842c26d3ecc757fcda38a4cd7f518c22f13a53c5972fd9467013fff51ca
  - message_count: 86
    topic_metadata:
      name: /cam2/ptz/state
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 854775807
          sec: 9223372036
        depth: 0
        durability: volatile
        history: unknown
        lifespan:
          nsec: 854775807
          sec: 9223372036
        liveliness: automatic
        liveliness_lease_duration:
          nsec: 854775807
          sec: 9223372036
        reliability: reliable
      serialization_format: cdr
      type: ptz_interfaces/msg/PtzState
      type_description_hash: 
        RIHS01_63a79db74f555c31271fae73c32cf02fbbcf2928ac9ccacc7fd1540e8169df0c
  - message_count: 86
    topic_metadata:
      name: /cam2/sim/detections
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 854775807
          sec: 9223372036
        depth: 0
        durability: volatile
        history: unknown
        lifespan:
          nsec: 854775807
          sec: 9223372036
        liveliness: automatic
        liveliness_lease_duration:
          nsec: 854775807
          sec: 9223372036
        reliability: reliable
      serialization_format: cdr
      type: ptz_interfaces/msg/DetectionArray
      type_description_hash: 
        RIHS01_ee0ef842c26d3ecc757fcda38a4cd7f518c22f13a53c5972fd9467013fff51ca
  - message_count: 86
    topic_metadata:
      name: /cam1/detections
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 854775807
          sec: 9223372036
        depth: 0
        durability: volatile
        history: unknown
        lifespan:
          nsec: 854775807
          sec: 9223372036
        liveliness: automatic
        liveliness_lease_duration:
          nsec: 854775807
          sec: 9223372036
        reliability: reliable
      serialization_format: cdr
      type: ptz_interfaces/msg/DetectionArray
      type_description_hash: 
        RIHS01_ee0ef842c26d3ecc757fcda38a4cd7f518c22f13a53c5972fd9467013fff51ca
  - message_count: 7
    topic_metadata:
      name: /cam1/lea/status
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 854775807
          sec: 9223372036
        depth: 0
        durability: volatile
        history: unknown
        lifespan:
          nsec: 854775807
          sec: 9223372036
        liveliness: automatic
        liveliness_lease_duration:
          nsec: 854775807
          sec: 9223372036
        reliability: reliable
      serialization_format: cdr
      type: ptz_interfaces/msg/LeaStatus
      type_description_hash: 
        RIHS01_60d97af9f44be2629e0b6444919c7d453a5af31dd6378f7c281ad93da60f6310
  - message_count: 86
    topic_metadata:
      name: /cam0/detections
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 854775807
          sec: 9223372036
        depth: 0
        durability: volatile
        history: unknown
        lifespan:
          nsec: 854775807
          sec: 9223372036
        liveliness: automatic
        liveliness_lease_duration:
          nsec: 854775807
          sec: 9223372036
        reliability: reliable
      serialization_format: cdr
      type: ptz_interfaces/msg/DetectionArray
      type_description_hash: 
        RIHS01_ee0ef842c26d3ecc757fcda38a4cd7f518c22f13a53c5972fd9467013fff51ca
  - message_count: 50
    topic_metadata:
      name: /cam0/lea/status
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 854775807
          sec: 9223372036
        depth: 0
        durability: volatile
        history: unknown
        lifespan:
          nsec: 854775807
          sec: 9223372036
        liveliness: automatic
        liveliness_lease_duration:
          nsec: 854775807
          sec: 9223372036
        reliability: reliable
      serialization_format: cdr
      type: ptz_interfaces/msg/LeaStatus
      type_description_hash: 
        RIHS01_60d97af9f44be2629e0b6444919c7d453a5af31dd6378f7c281ad93da60f6310
  - message_count: 86
    topic_metadata:
      name: /cam2/detections
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 854775807
          sec: 9223372036
        depth: 0
        durability: volatile
        history: unknown
        lifespan:
          nsec: 854775807
          sec: 9223372036
        liveliness: automatic
        liveliness_lease_duration:
          nsec: 854775807
          sec: 9223372036
        reliability: reliable
      serialization_format: cdr
      type: ptz_interfaces/msg/DetectionArray
      type_description_hash: 
        RIHS01_ee0ef842c26d3ecc757fcda38a4cd7f518c22f13a53c5972fd9467013fff51ca
  - message_count: 16
    topic_metadata:
      name: /cam2/lea/status
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 854775807
          sec: 9223372036
        depth: 0
        durability: volatile
        history: unknown
        lifespan:
          nsec: 854775807
          sec: 9223372036
        liveliness: automatic
        liveliness_lease_duration:
          nsec: 854775807
          sec: 9223372036
        reliability: reliable
      serialization_format: cdr
      type: ptz_interfaces/msg/LeaStatus
      type_description_hash: 
        RIHS01_60d97af9f44be2629e0b6444919c7d453a5af31dd6378f7c281ad93da60f6310
  - message_count: 16
    topic_metadata:
      name: /gpa/assignments
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 854775807
          sec: 9223372036
        depth: 0
        durability: transient_local
        history: unknown
        lifespan:
          nsec: 854775807
          sec: 9223372036
        liveliness: automatic
        liveliness_lease_duration:
          nsec: 854775807
          sec: 9223372036
        reliability: reliable
      serialization_format: cdr
      type: ptz_interfaces/msg/AssignmentArray
      type_description_hash: 
        RIHS01_ecbcf75689c25114087d12617c4126cae9e936ce334481fc14c31204f71a4325
  version: 9
