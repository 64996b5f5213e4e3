"""`ros2 run`-style executable lookup; lives in actuator_ros_utils (no cycles)."""

from actuator_ros_utils.executables import (ExecutableNotFoundError, list_executables,
                                            resolve_executable)

__all__ = ['ExecutableNotFoundError', 'list_executables', 'resolve_executable']
