"""The ROS 2 message definitions coopik's MCAP logs use, as data.

MCAP's ``ros2msg`` schema encoding carries each type's ``.msg`` text followed by every type it
depends on (`schema_text`), so that a reader (Foxglove, PlotJuggler, rosbag2, the ``mcap``
Python reader) decodes the messages without a ROS installation. The texts are the field and
constant lines of the ``.msg`` files of ROS 2 Humble and Jazzy (``common_interfaces``,
``rcl_interfaces``, ``geometry2``), comments left out; both distributions define these types
alike.
"""

from __future__ import annotations

import re

DEFINITIONS: dict[str, str] = {
    "builtin_interfaces/Time": "int32 sec\nuint32 nanosec\n",
    "builtin_interfaces/Duration": "int32 sec\nuint32 nanosec\n",
    "std_msgs/Header": "builtin_interfaces/Time stamp\nstring frame_id\n",
    "std_msgs/ColorRGBA": "float32 r\nfloat32 g\nfloat32 b\nfloat32 a\n",
    "geometry_msgs/Point": "float64 x\nfloat64 y\nfloat64 z\n",
    "geometry_msgs/Vector3": "float64 x\nfloat64 y\nfloat64 z\n",
    "geometry_msgs/Quaternion": "float64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1\n",
    "geometry_msgs/Pose": "Point position\nQuaternion orientation\n",
    "geometry_msgs/Transform": "Vector3 translation\nQuaternion rotation\n",
    "geometry_msgs/TransformStamped": (
        "std_msgs/Header header\nstring child_frame_id\nTransform transform\n"
    ),
    "tf2_msgs/TFMessage": "geometry_msgs/TransformStamped[] transforms\n",
    "sensor_msgs/JointState": (
        "std_msgs/Header header\n"
        "string[] name\n"
        "float64[] position\n"
        "float64[] velocity\n"
        "float64[] effort\n"
    ),
    "sensor_msgs/CompressedImage": "std_msgs/Header header\nstring format\nuint8[] data\n",
    "visualization_msgs/UVCoordinate": "float32 u\nfloat32 v\n",
    "visualization_msgs/MeshFile": "string filename\nuint8[] data\n",
    "visualization_msgs/Marker": (
        "int32 ARROW=0\n"
        "int32 CUBE=1\n"
        "int32 SPHERE=2\n"
        "int32 CYLINDER=3\n"
        "int32 LINE_STRIP=4\n"
        "int32 LINE_LIST=5\n"
        "int32 CUBE_LIST=6\n"
        "int32 SPHERE_LIST=7\n"
        "int32 POINTS=8\n"
        "int32 TEXT_VIEW_FACING=9\n"
        "int32 MESH_RESOURCE=10\n"
        "int32 TRIANGLE_LIST=11\n"
        "int32 ADD=0\n"
        "int32 MODIFY=0\n"
        "int32 DELETE=2\n"
        "int32 DELETEALL=3\n"
        "std_msgs/Header header\n"
        "string ns\n"
        "int32 id\n"
        "int32 type\n"
        "int32 action\n"
        "geometry_msgs/Pose pose\n"
        "geometry_msgs/Vector3 scale\n"
        "std_msgs/ColorRGBA color\n"
        "builtin_interfaces/Duration lifetime\n"
        "bool frame_locked\n"
        "geometry_msgs/Point[] points\n"
        "std_msgs/ColorRGBA[] colors\n"
        "string texture_resource\n"
        "sensor_msgs/CompressedImage texture\n"
        "UVCoordinate[] uv_coordinates\n"
        "string text\n"
        "string mesh_resource\n"
        "MeshFile mesh_file\n"
        "bool mesh_use_embedded_materials\n"
    ),
    "visualization_msgs/MarkerArray": "Marker[] markers\n",
}
"""Per type (``package/Type``), the field and constant lines of its ``.msg`` file."""

PRIMITIVES = frozenset(
    [
        "bool",
        "byte",
        "char",
        "float32",
        "float64",
        "int8",
        "uint8",
        "int16",
        "uint16",
        "int32",
        "uint32",
        "int64",
        "uint64",
        "string",
        "wstring",
    ]
)
_SEPARATOR = "=" * 80


def dependencies(name: str) -> list[str]:
    """The message types `name`'s fields use, directly or not, each once, depth first."""
    out: list[str] = []

    def visit(current: str) -> None:
        package = current.split("/")[0]
        for line in DEFINITIONS[current].splitlines():
            kind = re.sub(r"\[.*\]$", "", line.split()[0])
            if kind in PRIMITIVES or "=" in line.split()[1]:
                continue
            full = kind if "/" in kind else f"{package}/{kind}"
            if full not in out:
                out.append(full)
                visit(full)

    visit(name)
    return out


def schema_text(name: str) -> str:
    """The ``ros2msg`` schema of `name` (``package/Type``): its definition, then each
    dependency's after a line of 80 ``=`` and ``MSG: package/Type``, as rosbag2 writes it."""
    parts = [DEFINITIONS[name]]
    parts += [f"{_SEPARATOR}\nMSG: {dep}\n{DEFINITIONS[dep]}" for dep in dependencies(name)]
    return "".join(parts)


def datatype(name: str) -> str:
    """The schema name of `name` in a ROS 2 MCAP file: ``package/msg/Type``."""
    package, kind = name.split("/")
    return f"{package}/msg/{kind}"
