"""A URDF file read as XML before pinocchio parses it.

pinocchio's parser (urdfdom) prints its own lines to the process's stderr on a file
that is not XML, before raising; reading the file with Python's XML parser first
refuses it in one line that names the file, the line and the column.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

from zmpwalk.exceptions import RobotDescriptionError


def check_urdf_file(path: Path) -> None:
    """Raise :class:`RobotDescriptionError` unless ``path`` is an XML file whose root is
    a ``<robot>`` element."""
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as err:
        line, column = err.position
        raise RobotDescriptionError(
            f"urdf: {path} is not valid XML (line {line}, column {column + 1})"
        ) from None
    except (OSError, UnicodeDecodeError) as err:
        raise RobotDescriptionError(f"urdf: {path} cannot be read ({err})") from None
    tag = root.tag.rsplit("}", 1)[-1]  # '{namespace}robot' is a robot too
    if tag != "robot":
        raise RobotDescriptionError(
            f"urdf: {path} is XML but not a URDF: its root element is <{tag}>, not <robot>"
        )
