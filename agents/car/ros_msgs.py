"""ROS 1 message classes, imported lazily: ``AckermannDriveStamped`` built at run time.

Debian ships no ``ackermann_msgs`` package, so the class is generated with
``genpy.dynamic`` from the upstream .msg text vendored in ``msg/`` (BSD, see
``msg/LICENSE.ackermann_msgs``). Its md5 equals the real one, so it interoperates with the
MuSHR's ``ackermann_cmd_mux`` and VESC nodes built from the upstream package.
"""

from __future__ import annotations

import functools
import importlib.util
from importlib import resources
from typing import Any

#: md5 sums of the message types the adapter publishes (``ecosystem_interfaces.md`` 2.2).
ACKERMANN_STAMPED_MD5 = "1fd5d7f58889cefd44d29f6653240d0c"
ACKERMANN_DRIVE_MD5 = "3512e91b48d69674a0e86fadf1ea8231"
POSE_STAMPED_MD5 = "d3812c3cbc69362b77dc0b19b345f8f5"


class RosUnavailableError(ImportError):
    """rospy or genpy cannot be imported (install Debian's ROS packages: docs/hardware.md)."""


def ros_available() -> bool:
    """Whether rospy, genpy and geometry_msgs can be imported (without importing them)."""
    return all(importlib.util.find_spec(m) is not None
               for m in ("rospy", "genpy", "geometry_msgs", "std_msgs"))


def require_ros() -> None:
    """Raise :class:`RosUnavailableError` naming the fix unless ROS 1 Python is importable."""
    if not ros_available():
        raise RosUnavailableError(
            "ROS 1 Python packages are missing: as root run .ci/install_ros.sh "
            "<venv>/bin/python (apt-get install python3-rospy python3-rosmaster "
            "python3-genpy python3-geometry-msgs, then a .pth into the venv); "
            "see docs/hardware.md")


def _msg_text(name: str) -> str:
    return resources.files("agents.car").joinpath(f"msg/{name}.msg").read_text("utf-8")


@functools.cache
def ackermann_classes() -> tuple[Any, Any]:
    """``(AckermannDriveStamped, AckermannDrive)`` generated with ``genpy.dynamic``.

    Raises:
        RosUnavailableError: genpy or std_msgs is missing.
        RuntimeError: The generated md5 differs from the upstream one.
    """
    require_ros()
    import genpy.dynamic
    from std_msgs.msg import Header

    sep = "=" * 80
    full_text = (f"{_msg_text('AckermannDriveStamped')}\n{sep}\nMSG: std_msgs/Header\n"
                 f"{Header._full_text}\n{sep}\nMSG: ackermann_msgs/AckermannDrive\n"
                 f"{_msg_text('AckermannDrive')}")
    classes = genpy.dynamic.generate_dynamic("ackermann_msgs/AckermannDriveStamped", full_text)
    stamped = classes["ackermann_msgs/AckermannDriveStamped"]
    drive = classes["ackermann_msgs/AckermannDrive"]
    for cls, md5 in ((stamped, ACKERMANN_STAMPED_MD5), (drive, ACKERMANN_DRIVE_MD5)):
        if cls._md5sum != md5:
            raise RuntimeError(f"generated {cls._type} md5 {cls._md5sum} != upstream {md5}")
    return stamped, drive


def pose_stamped_class() -> Any:
    """``geometry_msgs/PoseStamped`` (Debian's generated module)."""
    require_ros()
    from geometry_msgs.msg import PoseStamped

    return PoseStamped
