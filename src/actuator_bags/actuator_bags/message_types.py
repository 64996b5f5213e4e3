# Copyright 2026 The actuator project authors
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.

"""Message types named by a bag: Python classes and definitions (no rclpy).

A bag names its types as strings (`pkg/msg/Name`). A class is looked up only
among the interface packages the ament index lists (resource type
`rosidl_interfaces`, whose entry of each package lists its interface files):
the type's package must be registered there and list the interface, and only
then is `pkg.msg` imported. Nothing else a bag names is ever imported.

Search path: the prefixes of AMENT_PREFIX_PATH (what `source setup.bash`
sets up, e.g. /opt/ros/jazzy) and, where ROS comes as pip wheels, the Python
environment's own prefix (`sys.prefix`): the wheels register their packages
in `<sys.prefix>/share/ament_index`, which colcon's setup scripts do not put
on AMENT_PREFIX_PATH.

Definitions (for writing a type into a bag, and decoding with rosbags) come
from rosbags' Jazzy type store, then from the definitions a bag stores, then
from the `.msg` files the interface packages install.
"""

from __future__ import annotations

import importlib
import re
import sys
from functools import lru_cache
from pathlib import Path

from actuator_bags.bag_format import BagError, full_type_name

_RESOURCE = Path('share') / 'ament_index' / 'resource_index' / 'rosidl_interfaces'
_NAME = re.compile(r'^[A-Za-z][A-Za-z0-9_]*$')
_KINDS = ('msg', 'srv', 'action')


class UnknownType(BagError):
    """A type string names no interface installed in the ament index."""


def index_prefixes() -> list:
    """Install prefixes searched for interface packages (see the module doc)."""
    from ament_index_python import get_search_paths
    prefixes = [Path(p) for p in get_search_paths()]
    if (Path(sys.prefix) / _RESOURCE).is_dir() and Path(sys.prefix) not in prefixes:
        prefixes.append(Path(sys.prefix))
    return prefixes


@lru_cache(maxsize=None)
def _interfaces(package: str) -> tuple:
    """(prefix, interface files of `package`) from the first prefix that registers it."""
    for prefix in index_prefixes():
        entry = prefix / _RESOURCE / package
        if entry.is_file():
            return prefix, frozenset(line.strip() for line in
                                     entry.read_text('utf8').splitlines() if line.strip())
    return None, frozenset()


def split_type(msgtype: str) -> tuple:
    """Split 'pkg/msg/Name' into ('pkg', 'msg', 'Name'); 'pkg/Name' too.

    'pkg/Name' is read as rosbag2's typesupport lookup reads a type without its middle
    part: a message. UnknownType otherwise.
    """
    parts = str(msgtype).split('/')
    if len(parts) == 2:
        parts.insert(1, 'msg')
    if len(parts) != 3 or parts[1] not in _KINDS or not all(_NAME.match(p) for p in parts):
        raise UnknownType(f"'{msgtype}' is not a ROS 2 type name (package/msg/Name)")
    return tuple(parts)


def _listed(files: frozenset, kind: str, name: str) -> bool:
    """Tell whether `kind/name` is an interface of these files (or a part of one).

    Parts: a service's `Name_Event`, `Name_Request`; an action's `Name_Goal`,
    `Name_FeedbackMessage`, ...
    """
    for entry in files:
        folder, _, filename = entry.partition('/')
        base = filename.rsplit('.', 1)[0]
        if folder == kind and (name == base or name.startswith(base + '_')):
            return True
    return False


def is_installed(msgtype: str) -> bool:
    try:
        package, kind, name = split_type(msgtype)
    except UnknownType:
        return False
    return _listed(_interfaces(package)[1], kind, name)


def message_class(msgtype: str):
    """Return the Python class of an installed type; UnknownType (why) if it is not installed."""
    package, kind, name = split_type(msgtype)
    prefix, files = _interfaces(package)
    if prefix is None:
        raise UnknownType(f"'{msgtype}' is not installed: the ament index lists no interface "
                          f"package '{package}'")
    if not _listed(files, kind, name):
        raise UnknownType(f"'{msgtype}' is not installed: package '{package}' has no "
                          f"interface {kind}/{name}")
    try:
        return getattr(importlib.import_module(f'{package}.{kind}'), name)
    except (ImportError, AttributeError) as exc:
        raise UnknownType(f"'{msgtype}' is listed in the ament index but its Python module "
                          f'does not load ({exc})') from exc


# -- definitions -----------------------------------------------------------------------------
_STORE = None


def _jazzy_store():
    from rosbags.typesys import Stores, get_typestore
    return get_typestore(Stores.ROS2_JAZZY)


def _register_installed(store, msgtype: str) -> None:
    """Register an installed type from its .msg file, then each type it needs that is missing.

    rosbags names the first missing one in its error.
    """
    from rosbags.typesys import TypesysError
    from rosbags.typesys.msg import get_types_from_msg
    package, kind, name = split_type(msgtype)
    prefix, _files = _interfaces(package)
    path = None if prefix is None else prefix / 'share' / package / kind / f'{name}.msg'
    if kind != 'msg' or path is None or not path.is_file():
        raise UnknownType(f"no definition of '{msgtype}': not in rosbags' Jazzy types, "
                          'not stored in the bag and no installed .msg file')
    store.register(get_types_from_msg(path.read_text('utf8'), msgtype))
    for _ in range(64):
        try:
            store.generate_msgdef(msgtype, ros_version=2)
            return
        except TypesysError as exc:
            missing = re.findall(r"'([^']+/[^']+)'", str(exc))
            if not missing or missing[0] in store.fielddefs:
                raise UnknownType(f"cannot register '{msgtype}': {exc}") from exc
            _register_installed(store, missing[0])
    raise UnknownType(f"cannot register '{msgtype}': too many nested types")


def describe_type(msgtype: str) -> tuple:
    """(message definition text, RIHS01 hash) of a ROS 2 type, e.g. 'std_msgs/msg/Float64'."""
    global _STORE  # one parsed Jazzy store per process (about 0.2 s to parse)
    from rosbags.typesys import TypesysError
    if _STORE is None:
        _STORE = _jazzy_store()
    if msgtype not in _STORE.fielddefs:
        _register_installed(_STORE, msgtype)
    try:
        msgdef, _ = _STORE.generate_msgdef(msgtype, ros_version=2)
        return msgdef, _STORE.hash_rihs01(msgtype)
    except TypesysError as exc:
        raise UnknownType(f"cannot describe '{msgtype}': {exc}") from exc


def typestore_for(topics):
    """Return a rosbags type store that can decode these TopicInfo's types.

    Its types: Jazzy's, the definitions the bag stores, then installed .msg files.
    """
    from rosbags.typesys import get_types_from_idl, get_types_from_msg
    store = _jazzy_store()
    for topic in topics:
        msgtype = full_type_name(topic.msgtype)
        if msgtype in store.fielddefs:
            continue
        if topic.msgdef:
            try:
                parse = get_types_from_idl if topic.msgdef_encoding == 'ros2idl' \
                    else get_types_from_msg
                store.register(parse(topic.msgdef, msgtype))
                continue
            except Exception:  # noqa: BLE001 - a bad stored definition: try the installed one
                pass
        _register_installed(store, msgtype)
    return store
