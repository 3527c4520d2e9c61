# Copyright 2026 The hilbert_coverage_ros Authors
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

"""
Hosts on one machine: a network namespace per robot and one for the base station, by `ip`.

Each robot's namespace has one interface (`wlan0`, the Wi-Fi stand-in), a veth whose other end
sits in the base station's namespace on a bridge (the access point), so robot-to-robot traffic
crosses both robots' links as it would in infrastructure mode. Nothing is created outside the
namespaces: removing them removes every link. Needs root.
"""

import atexit
from collections.abc import Iterator
import contextlib
import ctypes
from dataclasses import dataclass
import json
import os
from pathlib import Path
import shutil
import signal
import subprocess

NETNS_DIR = Path('/run/netns')  # where `ip netns add` mounts a named namespace
PREFIX = 'hcr'  # every namespace of a run is named hcr-<orchestrator pid>-<host>
# A private /24 that exists only inside these namespaces (each run has its own bridge).
SUBNET = '10.213.0'
BASE_ADDRESS = f'{SUBNET}.1'
FIRST_ROBOT_HOST = 11  # robot i is SUBNET.(11 + i)
MAX_ROBOTS = 32  # every host lists every other as a static peer: keep the mesh small
ROBOT_INTERFACE = 'wlan0'
BRIDGE = 'br0'
CLONE_NEWNET = 0x40000000
BASE = 'base'


@dataclass(frozen=True)
class Host:
    """One host: its name ('base', 'robot_0'), namespace, address and base-side link."""

    name: str
    netns: str
    address: str
    link: str = ''  # the base station's end of this robot's link ('' for the base)


def check_can_create() -> None:
    """Raise OSError unless this process can make namespaces (root and iproute2's `ip`)."""
    if os.geteuid() != 0:
        raise OSError('--hosts needs root: network namespaces are created with `ip netns`')
    if shutil.which('ip') is None:
        raise OSError('--hosts needs iproute2 (`ip`) on PATH')


def ip(*args: str) -> str:
    """Run `ip args`; return its stdout; OSError with its message if it fails."""
    done = subprocess.run(['ip', *args], capture_output=True, text=True, check=False)
    if done.returncode != 0:
        raise OSError(f"ip {' '.join(args)}: {done.stderr.strip() or done.returncode}")
    return done.stdout


def run_namespaces(pid: int) -> list:
    """Return the names of the namespaces that run `pid` made and that still exist."""
    head = f'{PREFIX}-{pid}-'
    return sorted(p.name for p in NETNS_DIR.glob(head + '*')) if NETNS_DIR.is_dir() else []


def remove_namespace(name: str) -> None:
    """Kill the processes left in a namespace and delete it (no error if it is gone)."""
    if not (NETNS_DIR / name).exists():
        return
    with contextlib.suppress(OSError):
        for pid in ip('netns', 'pids', name).split():
            with contextlib.suppress(ProcessLookupError):
                os.kill(int(pid), signal.SIGKILL)
    ip('netns', 'delete', name)


def remove_stale() -> list:
    """Delete the namespaces of runs whose orchestrator is gone (SIGKILL); return their names."""
    stale = []
    for path in NETNS_DIR.glob(f'{PREFIX}-*-*') if NETNS_DIR.is_dir() else []:
        pid = path.name.split('-')[1]
        if pid.isdigit() and not Path(f'/proc/{pid}').exists():
            remove_namespace(path.name)
            stale.append(path.name)
    return stale


def _setns(fd: int) -> None:
    libc = ctypes.CDLL(None, use_errno=True)
    if libc.setns(fd, CLONE_NEWNET) != 0:
        errno = ctypes.get_errno()
        raise OSError(errno, f'setns: {os.strerror(errno)}')


@contextlib.contextmanager
def inside(netns: str) -> Iterator[None]:
    """
    Move the calling thread into a named namespace until the block ends.

    Sockets opened meanwhile stay in it, and so do threads started meanwhile (a DDS
    participant's): enter before rclpy starts, leave after it stopped.
    """
    home = os.open('/proc/thread-self/ns/net', os.O_RDONLY)
    try:
        target = os.open(NETNS_DIR / netns, os.O_RDONLY)
        try:
            _setns(target)
        finally:
            os.close(target)
        try:
            yield
        finally:
            _setns(home)
    finally:
        os.close(home)


class Network:
    """
    The base station and the robots' hosts, made on enter and removed on exit (a context).

    Removed on every way out of the block, and at exit of the process if the block never
    ended (atexit); a run killed with SIGKILL leaves its namespaces to the next run's
    remove_stale().
    """

    def __init__(self, robots: int, pid: int = 0) -> None:
        """Plan the hosts of `robots` robots; nothing is created yet."""
        if not 1 <= robots <= MAX_ROBOTS:
            raise ValueError(f'--hosts: --robots must lie in [1, {MAX_ROBOTS}], got {robots}')
        run = f'{PREFIX}-{pid or os.getpid()}'
        self.base = Host(BASE, f'{run}-{BASE}', BASE_ADDRESS)
        self.robots = [Host(f'robot_{i}', f'{run}-robot_{i}', f'{SUBNET}.{FIRST_ROBOT_HOST + i}',
                            f'r{i}') for i in range(robots)]

    @property
    def hosts(self) -> list:
        """Return every host, the base station first."""
        return [self.base] + self.robots

    def __enter__(self) -> 'Network':
        """Create the namespaces, the bridge and every robot's link (all up)."""
        check_can_create()
        remove_stale()
        atexit.register(self.remove)
        try:
            self.create()
        except BaseException:
            self.remove()
            raise
        return self

    def __exit__(self, *exc: object) -> None:
        """Remove every namespace of the run."""
        self.remove()

    def create(self) -> None:
        """Make the namespaces and links (see the module docstring)."""
        base = self.base.netns
        for host in self.hosts:
            ip('netns', 'add', host.netns)
            ip('-n', host.netns, 'link', 'set', 'lo', 'up')
            # IPv4 only: no IPv6 neighbour discovery in the link counters.
            ip('netns', 'exec', host.netns, 'sysctl', '-q', '-w',
               'net.ipv6.conf.all.disable_ipv6=1', 'net.ipv6.conf.default.disable_ipv6=1')
        ip('-n', base, 'link', 'add', BRIDGE, 'type', 'bridge')
        ip('-n', base, 'addr', 'add', f'{BASE_ADDRESS}/24', 'dev', BRIDGE)
        ip('-n', base, 'link', 'set', BRIDGE, 'up')
        for host in self.robots:
            ip('link', 'add', ROBOT_INTERFACE, 'netns', host.netns, 'type', 'veth', 'peer',
               'name', host.link, 'netns', base)
            ip('-n', base, 'link', 'set', host.link, 'master', BRIDGE)
            ip('-n', host.netns, 'addr', 'add', f'{host.address}/24', 'dev', ROBOT_INTERFACE)
            ip('-n', host.netns, 'link', 'set', ROBOT_INTERFACE, 'up')
            ip('-n', base, 'link', 'set', host.link, 'up')

    def remove(self) -> None:
        """Delete every namespace of the run (their links go with them); safe to repeat."""
        atexit.unregister(self.remove)
        errors = []
        for host in reversed(self.hosts):
            try:
                remove_namespace(host.netns)
            except OSError as exc:
                errors.append(str(exc))
        if errors:
            raise OSError('; '.join(errors))

    def peers(self, host: Host) -> str:
        """Return ROS_STATIC_PEERS for a host: every other host's address."""
        return ';'.join(h.address for h in self.hosts if h != host)

    def set_link(self, robot: int, up: bool) -> None:
        """Bring robot `robot`'s link up or down (down: neither end carries anything)."""
        ip('-n', self.base.netns, 'link', 'set', self.robots[robot].link,
           'up' if up else 'down')

    def link_bytes(self) -> dict:
        """Return {robot name: (bytes robot -> base, bytes base -> robot)} from the veths."""
        links = json.loads(ip('-j', '-s', '-n', self.base.netns, 'link', 'show'))
        by_link = {entry['ifname']: entry['stats64'] for entry in links}
        return {host.name: (int(by_link[host.link]['rx']['bytes']),
                            int(by_link[host.link]['tx']['bytes'])) for host in self.robots}
