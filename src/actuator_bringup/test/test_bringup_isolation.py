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

"""Domain selection and reservation, namespaces, the cross-talk check (pure + one participant)."""

import random
import signal
import socket
import subprocess
import sys

import pytest

from actuator_bringup.isolation import (DomainReservation, IsolationError, bound_udp_ports,
                                        candidate_domains, check_domain_id, choose_domain,
                                        domain_of_port, domain_ports, domains_in_use,
                                        normalize_namespace, shm_port_numbers)
from actuator_bringup.runner_node import crosstalk


@pytest.mark.parametrize('domain, first', [(0, 7400), (1, 7650), (101, 32650), (215, 61150),
                                           (231, 65150)])
def test_domain_ports_follow_the_rtps_mapping(domain, first):
    ports = domain_ports(domain)
    assert ports[0] == first and len(ports) == 250
    # discovery unicast of participant 0 (+10) and user unicast of participant 119 (+249)
    assert {domain_of_port(first + 10), domain_of_port(first + 249)} == {domain}


def test_ports_outside_every_domain_map_to_none():
    assert domain_of_port(7399) is None and domain_of_port(22) is None
    assert domain_of_port(7400 + 250 * 233) is None


def test_bound_udp_ports_reads_the_kernel_tables(tmp_path):
    table = tmp_path / 'udp'
    table.write_text(
        '   sl  local_address rem_address   st tx_queue rx_queue\n'
        '  1: 00000000:75D0 00000000:0000 07 00000000:00000000\n'      # 0x75D0 = 30160
        '  2: 0100007F:1F90 00000000:0000 07 00000000:00000000\n')     # 8080
    assert bound_udp_ports((str(table), str(tmp_path / 'missing'))) == {30160, 8080}
    assert domains_in_use({30160, 8080}) == {91, 2}
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
        sock.bind(('127.0.0.1', 0))
        assert sock.getsockname()[1] in bound_udp_ports()


def test_shm_ports_are_read_from_their_file_names(tmp_path):
    for name in ('fastrtps_port30161', 'fastrtps_port30161_el', 'sem.fastrtps_port30161_mutex',
                 'fastrtps_0123456789abcdef', 'other'):
        (tmp_path / name).write_text('')
    assert shm_port_numbers(tmp_path) == {30161}
    assert shm_port_numbers(tmp_path / 'missing') == set()


@pytest.mark.process
def test_a_live_participant_marks_its_domain_in_use(ros_context):
    import os
    context, executor, _spin = ros_context
    import rclpy
    executor.add_node(rclpy.create_node('probe', context=context))
    domain = int(os.environ['ROS_DOMAIN_ID'])
    assert domain in domains_in_use(bound_udp_ports() | shm_port_numbers())


def test_candidates_avoid_the_ephemeral_range_and_domain_0():
    upper, lower = candidate_domains((32768, 60999))          # Linux's default
    assert upper == list(range(215, 232)) and lower == list(range(1, 101))
    upper, lower = candidate_domains((49152, 65535))          # RFC 6335's range
    assert upper == [] and lower == list(range(1, 167))
    assert 0 not in upper + lower


def test_choose_domain_skips_domains_in_use_and_reserved_ones():
    rng = random.Random(1)
    domain, first = choose_domain(in_use={201}, candidates=([201, 202], [200]), rng=rng)
    try:
        assert domain == 202
        # 202 is now reserved by this process: the next choice falls back to the other list
        other, second = choose_domain(in_use={201}, candidates=([201, 202], [200]), rng=rng)
        try:
            assert other == 200
            with pytest.raises(IsolationError, match='no free ROS domain'):
                choose_domain(in_use={201}, candidates=([201, 202], [200]), rng=rng)
        finally:
            second.release()
    finally:
        first.release()
    again = DomainReservation.acquire(202)
    assert again is not None
    again.release()


@pytest.mark.process
def test_a_reservation_dies_with_its_process():
    code = ('import sys, time\n'
            'from actuator_bringup.isolation import DomainReservation\n'
            'r = DomainReservation.acquire(199)\n'
            'print("held" if r else "busy", flush=True)\n'
            'time.sleep(60)\n')
    proc = subprocess.Popen([sys.executable, '-c', code], stdout=subprocess.PIPE, text=True)
    try:
        assert proc.stdout.readline().strip() == 'held'
        assert DomainReservation.acquire(199) is None
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=10)
        proc.stdout.close()
    mine = DomainReservation.acquire(199)
    assert mine is not None
    mine.release()


@pytest.mark.parametrize('value', [0, 17, 215, 232])
def test_valid_domain_ids(value):
    assert check_domain_id(value) == value


@pytest.mark.parametrize('value', [-1, 233, 300, True, 1.5])
def test_invalid_domain_ids_are_refused(value):
    with pytest.raises(IsolationError, match='--domain-id'):
        check_domain_id(value)


@pytest.mark.parametrize('given, expected', [('', ''), ('/', ''), ('arm1', '/arm1'),
                                             ('/arm1', '/arm1'), ('/lab/arm_2/', '/lab/arm_2')])
def test_namespaces_are_normalised(given, expected):
    assert normalize_namespace(given) == expected


@pytest.mark.parametrize('given', ['1arm', '/arm-1', 'a//b', '/a b', '~/x'])
def test_invalid_namespaces_are_refused(given):
    with pytest.raises(IsolationError, match='not a valid ROS namespace'):
        normalize_namespace(given)


def test_crosstalk_names_every_topic_with_a_second_publisher():
    assert crosstalk({'/actuator/angle': ['estimator'], '/plant/pressure': []}) == []
    lines = crosstalk({'/actuator/pressure_cmd': ['controller', 'controller'],
                       '/actuator/angle': ['estimator']})
    assert lines == ['/actuator/pressure_cmd: 2 publishers (controller, controller), '
                     'one expected']



def test_choose_domain_never_picks_the_domain_it_was_started_on(monkeypatch):
    # The session's own domain, even when nothing of it is up or its reservation is gone.
    # (The host's participants and reservations do not decide here: other runs on this host
    # may use 204. Nothing is seen in use, and every domain asked for is granted.)
    from actuator_bringup import isolation
    monkeypatch.setenv('ROS_DOMAIN_ID', '203')
    monkeypatch.setattr(isolation, 'bound_udp_ports', set)
    monkeypatch.setattr(isolation, 'shm_port_numbers', set)
    asked = []
    domain, _reservation = choose_domain(candidates=([203], [204]), rng=random.Random(1),
                                         reserve=lambda d: asked.append(d) or object())
    assert domain == 204 and asked == [204]
