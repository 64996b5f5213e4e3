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

"""Simulated hosts for cross-host tests: Linux network namespaces on a private bridge.

    with SimulatedHosts(['plant', 'control', 'recorder']) as hosts:
        argv = hosts.command('plant', [executable, '--ros-args', ...])

Each simulated host is a network namespace with loopback and one interface
`eth0` (10.23.0.N/24, MTU 1500 as on a lab Ethernet). The other end of each
veth pair is a port of the bridge `br0` in one more namespace, the switch.
Nothing is created in the caller's namespace, so every packet between the
hosts stays inside the namespaces, and deleting the namespaces removes every
veth and the bridge with them. `hosts.command(host, argv)` runs argv on a host
(`ip netns exec`, which execs argv: signals sent to the process reach it).

What is and is not simulated: the hosts share the machine's clock (so
latencies between them are exact), its CPUs and its /dev/shm. Fast DDS still
talks UDP between them: its shared-memory locators carry a host id hashed from
the MAC addresses a process sees, and each namespace sees a different eth0.
Kernel-wide limits (net.core.rmem_max, wmem_max) are the machine's; they
cannot be set from inside a namespace.

Names are `acthost-<pid>-<start ticks>-<n>-<host>`, where pid and start ticks
identify the process that made them (pid alone can be reused). Each start
first removes the namespaces of owners that no longer run (a crashed earlier
run), never those of a live owner, so parallel runs cannot collide.
No rclpy, no pytest: the benchmarks use it too.
"""

from __future__ import annotations

import itertools
import os
import re
import shutil
import signal
import subprocess
import sys
import time

PREFIX = 'acthost'
SWITCH = 'switch'
SUBNET = '10.23.0.{}/24'
_NAME = re.compile(rf'^{PREFIX}-(\d+)-(\d+)-(\d+)-([a-z0-9_]+)$')
_COUNTER = itertools.count()


class HostsUnavailable(RuntimeError):
    """Network namespaces cannot be made here (the message says why, in one line)."""


class HostsError(RuntimeError):
    """Setting up or removing the simulated hosts failed."""


def unavailable_reason() -> str | None:
    """Why network namespaces cannot be used here, or None if they may be tried."""
    if not sys.platform.startswith('linux'):
        return f'network namespaces need Linux (this is {sys.platform})'
    if shutil.which('ip') is None:
        return 'no `ip` command (iproute2) on PATH'
    if os.geteuid() != 0:
        return 'network namespaces need root (CAP_SYS_ADMIN, CAP_NET_ADMIN)'
    return None


def process_start_ticks(pid: int) -> int | None:
    """Start time of process pid in clock ticks since boot (None if it does not run)."""
    try:
        with open(f'/proc/{pid}/stat', encoding='ascii', errors='replace') as stream:
            stat = stream.read()
    except OSError:
        return None
    # comm (field 2) may hold spaces and parentheses: split after its closing one
    return int(stat.rsplit(')', 1)[1].split()[19])


def owner_alive(pid: int, ticks: int) -> bool:
    return process_start_ticks(pid) == ticks


def parse_name(name: str):
    """(pid, ticks, run number, host) of one of our namespace names, or None."""
    match = _NAME.match(name)
    if not match:
        return None
    return int(match[1]), int(match[2]), int(match[3]), match[4]


def list_namespaces() -> list:
    """Names of every named network namespace (`ip netns list`)."""
    out = subprocess.run(['ip', 'netns', 'list'], capture_output=True, text=True,
                         check=False).stdout
    return [line.split()[0] for line in out.splitlines() if line.strip()]


def our_namespaces() -> list:
    return [name for name in list_namespaces() if parse_name(name)]


def _netns_inode(name: str) -> int | None:
    try:
        return os.stat(f'/run/netns/{name}').st_ino
    except OSError:
        return None


def pids_in_namespace(name: str) -> list:
    out = subprocess.run(['ip', 'netns', 'pids', name], capture_output=True, text=True,
                         check=False).stdout
    return [int(p) for p in out.split() if p.isdigit()]


def processes_in_netns_inodes(inodes) -> list:
    """Pids of every process whose network namespace is one of these inodes."""
    inodes = set(inodes)
    found = []
    for entry in os.listdir('/proc'):
        if not entry.isdigit():
            continue
        try:
            if os.stat(f'/proc/{entry}/ns/net').st_ino in inodes:
                found.append(int(entry))
        except OSError:
            continue
    return found


def delete_namespaces(names, timeout_s: float = 5.0) -> list:
    """Kill what still runs in these namespaces, delete them; returns the names left."""
    names = list(names)
    for sig in (signal.SIGTERM, signal.SIGKILL):
        pids = [pid for name in names for pid in pids_in_namespace(name)]
        for pid in pids:
            try:
                os.kill(pid, sig)
            except ProcessLookupError:
                pass
        if not pids or _all_gone(pids, timeout_s):
            break
    for name in names:
        subprocess.run(['ip', 'netns', 'delete', name], capture_output=True, check=False)
    present = set(list_namespaces())
    return [name for name in names if name in present]


def _all_gone(pids, timeout_s: float) -> bool:
    """Poll until every pid has exited or timeout_s passes; True if they all have."""
    deadline = time.monotonic() + timeout_s
    while [p for p in pids if not _gone(p)]:
        if time.monotonic() >= deadline:
            return False
        time.sleep(0.01)
    return True


def _gone(pid: int) -> bool:
    """Tell whether pid has exited (a zombie waiting for its parent counts as gone)."""
    try:
        with open(f'/proc/{pid}/stat', encoding='ascii', errors='replace') as stream:
            return stream.read().rsplit(')', 1)[1].split()[0] == 'Z'
    except OSError:
        return True


def remove_leftovers() -> list:
    """Delete the namespaces of owners that no longer run; returns what was removed."""
    stale = [name for name in our_namespaces()
             if not owner_alive(*parse_name(name)[:2])]
    if stale:
        delete_namespaces(stale)
    return stale


class SimulatedHosts:
    """Hosts as network namespaces on one bridge; a context manager that always cleans up.

    hosts: host names ([a-z0-9_]+). qdisc: None, or the `tc qdisc add dev eth0
    root` arguments for the egress of every host's link, so each packet between
    two hosts passes one such queue: ['netem', 'delay', '2ms', 'loss', '1%'],
    or ['tbf', 'rate', '1gbit', ...] for a link of that bandwidth.
    """

    def __init__(self, hosts, qdisc=None, mtu: int = 1500):
        hosts = list(hosts)
        if not hosts or len(set(hosts)) != len(hosts) or SWITCH in hosts:
            raise ValueError(f'host names must be distinct and not {SWITCH!r}: {hosts}')
        for host in hosts:
            if not re.fullmatch(r'[a-z0-9_]+', host):
                raise ValueError(f'host name {host!r}: use [a-z0-9_]+')
        self.hosts = hosts
        self.qdisc = [str(word) for word in qdisc] if qdisc else None
        self.mtu = mtu
        pid = os.getpid()
        self.run_id = f'{PREFIX}-{pid}-{process_start_ticks(pid)}-{next(_COUNTER)}'
        self.addresses = {host: SUBNET.format(i + 1).split('/')[0]
                          for i, host in enumerate(hosts)}
        self.made = []          # namespaces made so far, in order
        self.inodes = []        # their namespace inodes (to prove they are gone)
        self.removed_leftovers = []

    def namespace(self, host: str) -> str:
        if host != SWITCH and host not in self.hosts:
            raise KeyError(f'no simulated host {host!r} (hosts: {self.hosts})')
        return f'{self.run_id}-{host}'

    def command(self, host: str, argv) -> list:
        """Return the argv run on `host` (in its network namespace)."""
        return ['ip', 'netns', 'exec', self.namespace(host), *map(str, argv)]

    # -- set-up and tear-down ---------------------------------------------------------
    def _ip(self, *args) -> None:
        result = subprocess.run(['ip', *args], capture_output=True, text=True, check=False)
        if result.returncode != 0:
            raise HostsError(f'`ip {" ".join(args)}` failed: {result.stderr.strip()}')

    def _add_namespace(self, host: str) -> str:
        name = self.namespace(host)
        result = subprocess.run(['ip', 'netns', 'add', name], capture_output=True, text=True,
                                check=False)
        if result.returncode != 0:
            message = result.stderr.strip().splitlines()[-1:] or ['no message']
            if not self.made:   # the very first one: namespaces are not possible here
                raise HostsUnavailable(f'`ip netns add` failed: {message[0]}')
            raise HostsError(f'`ip netns add {name}` failed: {message[0]}')
        self.made.append(name)
        self.inodes.append(_netns_inode(name))
        self._ip('-n', name, 'link', 'set', 'lo', 'up')
        return name

    def start(self) -> 'SimulatedHosts':
        reason = unavailable_reason()
        if reason:
            raise HostsUnavailable(reason)
        self.removed_leftovers = remove_leftovers()
        try:
            switch = self._add_namespace(SWITCH)
            # No IGMP snooping: the bridge floods multicast (DDS discovery) to every
            # port, as an unmanaged switch does.
            self._ip('-n', switch, 'link', 'add', 'br0', 'type', 'bridge',
                     'mcast_snooping', '0')
            self._ip('-n', switch, 'link', 'set', 'br0', 'up')
            for i, host in enumerate(self.hosts):
                name = self._add_namespace(host)
                port = f'port{i}'
                self._ip('-n', switch, 'link', 'add', port, 'mtu', str(self.mtu), 'type',
                         'veth', 'peer', 'name', 'eth0', 'mtu', str(self.mtu), 'netns', name)
                self._ip('-n', switch, 'link', 'set', port, 'master', 'br0', 'up')
                self._ip('-n', name, 'addr', 'add', SUBNET.format(i + 1), 'dev', 'eth0')
                self._ip('-n', name, 'link', 'set', 'eth0', 'up')
                if self.qdisc:
                    self._add_qdisc(name)
        except BaseException:
            self.stop()
            raise
        return self

    def _add_qdisc(self, name: str) -> None:
        words = ' '.join(self.qdisc)
        if shutil.which('tc') is None:
            raise HostsUnavailable(f'no `tc` command (iproute2) for link shaping ({words})')
        result = subprocess.run(['ip', 'netns', 'exec', name, 'tc', 'qdisc', 'add', 'dev',
                                 'eth0', 'root', *self.qdisc],
                                capture_output=True, text=True, check=False)
        if result.returncode != 0:
            message = result.stderr.strip().splitlines()[:1] or ['no message']
            raise HostsUnavailable(f'link shaping `tc qdisc add ... root {words}` failed: '
                                   f'{message[0]} (kernel without sch_{self.qdisc[0]}?)')

    def stop(self) -> None:
        """Kill every process left on the hosts and delete every namespace made."""
        left = delete_namespaces(reversed(self.made))
        if left:
            raise HostsError(f'could not delete namespaces {left}')
        self.made = []

    def leftovers(self) -> dict:
        """List what of this run still exists: namespace names, and processes in its namespaces."""
        names = [name for name in list_namespaces() if name.startswith(self.run_id + '-')]
        inodes = [inode for inode in self.inodes if inode is not None]
        return {'namespaces': names, 'processes': processes_in_netns_inodes(inodes)}

    def __enter__(self) -> 'SimulatedHosts':
        return self.start()

    def __exit__(self, *exc) -> None:
        self.stop()

    # -- counters ---------------------------------------------------------------------
    def snmp(self, host: str) -> dict:
        """Read the host's /proc/net/snmp counters, e.g. 'Udp:RcvbufErrors' (dropped datagrams)."""
        out = subprocess.run(self.command(host, ['cat', '/proc/net/snmp']),
                             capture_output=True, text=True, check=True).stdout
        lines = out.splitlines()
        counters = {}
        for head, values in zip(lines[::2], lines[1::2]):
            keys, numbers = head.split(), values.split()
            for key, number in zip(keys[1:], numbers[1:]):
                counters[keys[0] + key] = int(number)
        return counters
