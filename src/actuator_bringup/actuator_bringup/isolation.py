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

"""Where an experiment runs: its ROS domain and namespace (no rclpy).

A free domain is found from what the host shows, without joining DDS:

- RTPS (DDS-RTPS 2.2 §9.6.1.1, Fast DDS's PortParameters) maps domain d to
  the UDP ports PB + DG d + offset, PB = 7400, DG = 250: discovery multicast
  +0, user multicast +1, participant i's discovery unicast +10 + 2i and user
  unicast +11 + 2i. Every participant of domain d on this host therefore
  holds a UDP socket in [7400 + 250 d, 7650 + 250 d): `/proc/net/udp` and
  `/proc/net/udp6` list every bound socket of this network namespace, of any
  DDS vendor, in about a millisecond.
- Fast DDS names its shared-memory ports after the same numbers
  (/dev/shm/fastrtps_port<N>), so a participant that talks over shared
  memory only shows up there (stale ports of dead processes are removed by
  `cleanup.clean_shm` before the scan).
- Two runners that scan at the same moment must not both take the same
  domain: each holds a reservation (an abstract UNIX socket named after the
  domain, which the kernel releases when the process dies, even by SIGKILL)
  for as long as it runs, and skips domains reserved by another.

The candidates are the domains whose whole port block lies outside the
kernel's ephemeral range (/proc/sys/net/ipv4/ip_local_port_range; Linux's
default 32768-60999 gives 1-100 and 215-231; the ROS 2 docs, "The
ROS_DOMAIN_ID", give 0-101 and 215-232 counting fewer participants) and
below port 65535, preferring the upper block that hardly anyone sets by hand;
0, where every ROS process without ROS_DOMAIN_ID lives, is never chosen.
"""

from __future__ import annotations

import os
import random
import re
import socket
import sys
import time
from pathlib import Path

from actuator_bringup.scenario import config_dir

PORT_BASE = 7400
DOMAIN_GAIN = 250
MAX_DOMAIN_ID = 232          # the highest domain whose ports fit in 16 bits (ROS 2 docs)
MAX_PORT = 65535
EPHEMERAL_DEFAULT = (32768, 60999)   # Linux's default ip_local_port_range
_SHM_PORT = re.compile(r'^fastrtps_port(\d+)$')
_TOKEN = re.compile(r'^[A-Za-z_][A-Za-z0-9_]*$')
_LOCK_PREFIX = 'actuator_bringup/experiment/domain/'


class IsolationError(ValueError):
    """A domain id or namespace is invalid, or no free domain is left."""


def check_domain_id(domain_id: int) -> int:
    if isinstance(domain_id, bool) or not isinstance(domain_id, int) \
            or not 0 <= domain_id <= MAX_DOMAIN_ID:
        raise IsolationError(f'--domain-id must be an integer in 0..{MAX_DOMAIN_ID}, '
                             f'got {domain_id!r}')
    return domain_id


def domain_ports(domain_id: int) -> range:
    """Return the UDP ports RTPS reserves for one domain: [7400 + 250 d, 7650 + 250 d)."""
    start = PORT_BASE + DOMAIN_GAIN * domain_id
    return range(start, start + DOMAIN_GAIN)


def domain_of_port(port: int) -> int | None:
    d = (port - PORT_BASE) // DOMAIN_GAIN
    return d if port >= PORT_BASE and 0 <= d <= MAX_DOMAIN_ID else None


def bound_udp_ports(tables=('/proc/net/udp', '/proc/net/udp6')) -> set:
    """Local ports of every bound UDP socket in this network namespace."""
    ports = set()
    for table in tables:
        try:
            lines = Path(table).read_text().splitlines()[1:]
        except OSError:
            continue
        for line in lines:
            fields = line.split()
            if len(fields) > 1 and ':' in fields[1]:
                ports.add(int(fields[1].rsplit(':', 1)[1], 16))
    return ports


def shm_port_numbers(shm_dir: Path = Path('/dev/shm')) -> set:
    """Port numbers of Fast DDS shared-memory ports present in shm_dir."""
    try:
        names = [p.name for p in Path(shm_dir).iterdir()]
    except OSError:
        return set()
    return {int(m.group(1)) for m in map(_SHM_PORT.match, names) if m}


def domains_in_use(ports) -> set:
    """Domains that have at least one of the given ports in their RTPS block."""
    return {d for d in map(domain_of_port, ports) if d is not None}


def ephemeral_range(path: str = '/proc/sys/net/ipv4/ip_local_port_range') -> tuple:
    try:
        low, high = map(int, Path(path).read_text().split())
        return low, high
    except (OSError, ValueError):
        return EPHEMERAL_DEFAULT


def candidate_domains(ephemeral=None) -> tuple:
    """(preferred, fallback) domains whose ports all lie outside the ephemeral range."""
    low, high = ephemeral or ephemeral_range()
    safe = [d for d in range(1, MAX_DOMAIN_ID + 1) if domain_ports(d)[-1] <= MAX_PORT
            and (domain_ports(d)[-1] < low or domain_ports(d)[0] > high)]
    upper = [d for d in safe if domain_ports(d)[0] > high]
    return upper, [d for d in safe if d not in upper]


class DomainReservation:
    """Holds one domain for this process (an abstract UNIX socket; Linux).

    The kernel frees the name when the process exits, however it exits, so a
    killed runner never blocks a domain. `acquire` returns None if another
    process holds it.
    """

    def __init__(self, domain_id: int, sock):
        self.domain_id = domain_id
        self._sock = sock

    @classmethod
    def acquire(cls, domain_id: int):
        if not sys.platform.startswith('linux'):      # no abstract sockets: no reservation
            return cls(domain_id, None)
        sock = socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM)
        try:
            sock.bind('\0' + _LOCK_PREFIX + str(domain_id))
        except OSError:
            sock.close()
            return None
        return cls(domain_id, sock)

    def release(self) -> None:
        if self._sock is not None:
            self._sock.close()
            self._sock = None


def _inherited_domain() -> set:
    """{ROS_DOMAIN_ID of this process's environment} (empty if unset or not a number).

    The graph that started this process lives there (a user's shell, a test session),
    so a domain "of its own" is never that one, even while none of its participants is
    up and its reservation, if any, cannot be seen.
    """
    try:
        return {int(os.environ['ROS_DOMAIN_ID'])}
    except (KeyError, ValueError):
        return set()


def choose_domain(in_use=None, candidates=None, rng=None, reserve=DomainReservation.acquire):
    """Find a free domain and reserve it: return (domain_id, DomainReservation).

    in_use: domains seen in use (default: scanned from /proc/net/udp* and
    /dev/shm now); candidates: (preferred, fallback) lists. Within each list
    the order is random, so that concurrent runners rarely contend.
    """
    if in_use is None:
        in_use = domains_in_use(bound_udp_ports() | shm_port_numbers()) | _inherited_domain()
    preferred, fallback = candidates or candidate_domains()
    rng = rng or random.Random()
    for group in (preferred, fallback):
        free = [d for d in group if d not in in_use]
        rng.shuffle(free)
        for domain_id in free:
            reservation = reserve(domain_id)
            if reservation is not None:
                return domain_id, reservation
    raise IsolationError('no free ROS domain on this host (every safe domain has '
                         'participants or is reserved by another experiment); '
                         'pass --domain-id N to join one')


def normalize_namespace(namespace: str) -> str:
    """'' for the root namespace, else '/a/b' (leading '/', no trailing '/').

    ROS 2 name rules (REP 144 / rcl's validate_namespace): tokens of letters,
    digits and '_' that do not start with a digit.
    """
    text = (namespace or '').strip()
    if text in ('', '/'):
        return ''
    tokens = text.strip('/').split('/')
    bad = [t for t in tokens if not _TOKEN.match(t)]
    if bad or text.endswith('//') or '//' in text:
        raise IsolationError(f'--namespace {namespace!r} is not a valid ROS namespace '
                             '(tokens of letters, digits and _, not starting with a digit, '
                             "separated by '/')")
    return '/' + '/'.join(tokens)


def experiment_environment(domain_id: int) -> dict:
    """Return the environment of every process: its domain, localhost discovery, the profile."""
    env = dict(os.environ)
    if 'ROS_AUTOMATIC_DISCOVERY_RANGE' not in env and 'ROS_LOCALHOST_ONLY' not in env:
        env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    env['ROS_DOMAIN_ID'] = str(check_domain_id(domain_id))
    profile = config_dir() / 'fastdds_shm.xml'
    if 'FASTRTPS_DEFAULT_PROFILES_FILE' not in env and profile.is_file():
        env['FASTRTPS_DEFAULT_PROFILES_FILE'] = str(profile)
    env['PYTHONUNBUFFERED'] = '1'
    return env


def select_domain(domain_id):
    """Return (domain id, reservation or None, how it was chosen) for --domain-id or a free one."""
    if domain_id is not None:
        return check_domain_id(domain_id), None, 'joined with --domain-id'
    start = time.perf_counter()
    chosen, reservation = choose_domain()
    took_ms = (time.perf_counter() - start) * 1e3
    return chosen, reservation, (f'free on this host, found in {took_ms:.1f} ms; '
                                 '--domain-id N joins another')
