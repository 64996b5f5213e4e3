"""QoS profiles of the project, chosen in one place and passed to every node.

Images: sensor-data QoS (best effort, keep last 1 frame's worth of depth)
so a slow subscriber takes the newest frame instead of falling behind.
Angles, pressures, references: reliable, depth 10, so no command is lost.
"""

from rclpy.qos import (HistoryPolicy, QoSProfile, ReliabilityPolicy, DurabilityPolicy,
                       qos_profile_sensor_data)

#: camera/image_raw (best effort, volatile, keep last 5).
SENSOR_DATA_QOS = qos_profile_sensor_data

#: actuator/* and plant/* Float64 topics.
COMMAND_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                         reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.VOLATILE)
