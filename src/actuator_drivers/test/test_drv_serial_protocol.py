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

"""The microcontroller line protocol (pure): requests, replies, errors."""

import pytest

from actuator_drivers import serial_protocol as proto


def test_requests_are_ascii_lines():
    assert proto.encode_hello() == b'HELLO\n'
    assert proto.encode_watchdog(500) == b'WDT 500\n'
    assert proto.encode_set(0) == b'SET 0\n'
    assert proto.encode_set(4095) == b'SET 4095\n'


@pytest.mark.parametrize('bad', [-1, 1.5, True, '12'])
def test_bad_counts_are_refused(bad):
    with pytest.raises(ValueError, match='counts'):
        proto.encode_set(bad)


def test_bad_watchdog_is_refused():
    with pytest.raises(ValueError, match='watchdog'):
        proto.encode_watchdog(-5)


@pytest.mark.parametrize('raw, reply', [
    (b'OK SET 2048\n', proto.Reply('SET', 2048)),
    (b'OK SET 2048 511\r\n', proto.Reply('SET', 2048, 511)),
    (b'OK WDT 500\n', proto.Reply('WDT', 500)),
    (b'OK HELLO itv-dac-1.0 12\n', proto.Reply('HELLO', firmware='itv-dac-1.0', dac_bits=12)),
])
def test_replies_parse(raw, reply):
    assert proto.parse_reply(raw) == reply


@pytest.mark.parametrize('raw, word', [
    (b'', 'timed out'), (b'OK SET 20', 'incomplete'), (b'ERR bad value\n', 'bad value'),
    (b'ERR\n', 'no reason'), (b'OK SET x\n', 'unexpected'), (b'\xff\xfe\n', 'ASCII'),
    (b'HELLO\n', 'unexpected'), (b'OK SET 1 2 3\n', 'unexpected')])
def test_malformed_replies_and_errors_raise(raw, word):
    with pytest.raises(proto.ProtocolError, match=word):
        proto.parse_reply(raw)


def test_expect_checks_kind_and_echo():
    reply = proto.Reply('SET', 7)
    assert proto.expect(reply, 'SET', 7) is reply
    with pytest.raises(proto.ProtocolError, match='acknowledged as SET 7'):
        proto.expect(reply, 'SET', 8)
    with pytest.raises(proto.ProtocolError, match='expected a reply to WDT'):
        proto.expect(reply, 'WDT')
