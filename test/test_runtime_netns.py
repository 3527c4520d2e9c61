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

"""runtime.netns on real namespaces: hosts made and removed, links cut, counters, stale runs."""

import os
import subprocess
import time

from hilbert_coverage_ros.runtime import netns
import pytest

pytestmark = pytest.mark.skipif(os.geteuid() != 0, reason='network namespaces need root')


def namespaces() -> set:
    return set(netns.NETNS_DIR.iterdir()) if netns.NETNS_DIR.is_dir() else set()


def in_host(host: netns.Host, *argv: str) -> subprocess.CompletedProcess:
    return subprocess.run(['ip', 'netns', 'exec', host.netns, *argv], capture_output=True,
                          text=True, timeout=30)


def test_every_host_is_made_and_removed_with_nothing_left():
    before = namespaces()
    with netns.Network(3, pid=os.getpid()) as network:
        assert {h.netns for h in network.hosts} == set(netns.run_namespaces(os.getpid()))
        assert [h.address for h in network.hosts] == [
            '10.213.0.1', '10.213.0.11', '10.213.0.12', '10.213.0.13']
        assert network.peers(network.robots[1]) == '10.213.0.1;10.213.0.11;10.213.0.13'
        shown = in_host(network.robots[0], 'ip', '-o', '-4', 'addr', 'show', 'wlan0').stdout
        assert '10.213.0.11/24' in shown
        # No link outside the namespaces: this host's interfaces are as they were.
        assert 'wlan0' not in netns.ip('-o', 'link', 'show')
    assert namespaces() == before


def test_the_namespaces_go_even_when_the_block_raises():
    before = namespaces()
    with pytest.raises(RuntimeError), netns.Network(1):
        raise RuntimeError('a failed run')
    assert namespaces() == before


def test_a_cut_link_carries_nothing_until_it_is_restored():
    with netns.Network(2) as network:
        robot = network.robots[0]

        def reach(address: str, wait_s: float = 5.0) -> bool:  # a datagram, robot 0 to base
            code = ('import socket; s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM); '
                    f's.sendto(b"x" * 1000, ("{address}", 9))')
            before = network.link_bytes()[robot.name][0]
            in_host(robot, 'python3', '-c', code)
            deadline = time.monotonic() + wait_s  # the first one waits for ARP
            while time.monotonic() < deadline:
                if network.link_bytes()[robot.name][0] - before >= 1000:
                    return True
                time.sleep(0.05)
            return False

        assert reach(netns.BASE_ADDRESS)
        network.set_link(0, up=False)
        assert not reach(netns.BASE_ADDRESS, wait_s=1.0)
        network.set_link(0, up=True)
        assert reach(netns.BASE_ADDRESS)


def test_the_namespaces_of_a_run_killed_outright_go_with_the_next_run():
    dead = subprocess.Popen(['true'])
    dead.wait()
    netns.ip('netns', 'add', f'{netns.PREFIX}-{dead.pid}-base')
    assert netns.remove_stale() == [f'{netns.PREFIX}-{dead.pid}-base']
    assert netns.run_namespaces(dead.pid) == []


def test_the_calling_thread_enters_a_host_and_comes_back():
    own = os.readlink('/proc/thread-self/ns/net')
    with netns.Network(1) as network:
        with netns.inside(network.base.netns):
            assert os.readlink('/proc/thread-self/ns/net') != own
            assert 'br0' in open('/proc/thread-self/net/dev', encoding='utf-8').read()
        assert os.readlink('/proc/thread-self/ns/net') == own


def test_without_root_it_is_one_clear_refusal(monkeypatch):
    monkeypatch.setattr(os, 'geteuid', lambda: 1000)
    with pytest.raises(OSError, match='--hosts needs root'):
        netns.check_can_create()
    with pytest.raises(ValueError, match=r'--robots must lie in \[1, 32\]'):
        netns.Network(33)
