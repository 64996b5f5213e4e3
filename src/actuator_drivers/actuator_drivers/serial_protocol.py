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

r"""The line protocol between the regulator driver and a microcontroller with a DAC (pure).

ASCII, one request per line, one reply per request, lines end in '\n' (a
'\r' before it is ignored), numbers are decimal integers, 115200 baud 8N1
by default. The PC always speaks first; docs/bench.md is the reference for
firmware writers.

    PC -> microcontroller        microcontroller -> PC
    HELLO                        OK HELLO <firmware-name> <dac-bits>
    WDT <ms>                     OK WDT <ms>
    SET <counts>                 OK SET <counts> [<adc-counts>]
    (anything else, or a bad     ERR <reason text>
     value)

- SET writes <counts> (0 .. 2**dac_bits - 1) to the DAC at once and echoes
  the value it applied; the optional <adc-counts> is the regulator's monitor
  output (measured pressure) read just after.
- WDT arms the firmware's own watchdog: when no SET arrives for <ms>
  milliseconds, the firmware writes 0 counts itself (0 disarms it). The
  driver re-sends its setpoint faster than that, so the watchdog only
  fires when the PC, the driver or the cable is gone.
- On power-up and on reset the firmware writes 0 counts.
"""

import re
from typing import NamedTuple, Optional

ENCODING = 'ascii'
MAX_LINE_BYTES = 128
_INT = r'-?\d+'


class ProtocolError(RuntimeError):
    """A reply that is not what the protocol allows, or an ERR from the firmware."""


class Reply(NamedTuple):
    """A parsed reply: kind ('HELLO', 'WDT', 'SET') and its fields."""

    kind: str
    value: Optional[int] = None
    adc_counts: Optional[int] = None
    firmware: str = ''
    dac_bits: Optional[int] = None


def _line(text: str) -> bytes:
    return (text + '\n').encode(ENCODING)


def encode_hello() -> bytes:
    return _line('HELLO')


def encode_watchdog(timeout_ms: int) -> bytes:
    if not isinstance(timeout_ms, int) or timeout_ms < 0:
        raise ValueError(f'watchdog timeout must be an integer >= 0 ms, got {timeout_ms!r}')
    return _line(f'WDT {timeout_ms}')


def encode_set(counts: int) -> bytes:
    if not isinstance(counts, int) or isinstance(counts, bool) or counts < 0:
        raise ValueError(f'DAC counts must be an integer >= 0, got {counts!r}')
    return _line(f'SET {counts}')


def parse_reply(raw: bytes) -> Reply:
    """Reply of one line (with or without its line end); ProtocolError if malformed or ERR."""
    if not raw:
        raise ProtocolError('no reply (timed out)')
    if not raw.endswith(b'\n'):
        raise ProtocolError(f'incomplete reply {raw[:MAX_LINE_BYTES]!r} (timed out mid-line)')
    try:
        text = raw.decode(ENCODING).rstrip('\r\n')
    except UnicodeDecodeError:
        raise ProtocolError(f'reply is not ASCII: {raw[:MAX_LINE_BYTES]!r}') from None
    if text.startswith('ERR'):
        raise ProtocolError(f'firmware error: {text[3:].strip() or "(no reason given)"}')
    match = re.fullmatch(rf'OK SET ({_INT})(?: ({_INT}))?', text)
    if match:
        adc = match.group(2)
        return Reply('SET', int(match.group(1)), None if adc is None else int(adc))
    match = re.fullmatch(rf'OK WDT ({_INT})', text)
    if match:
        return Reply('WDT', int(match.group(1)))
    match = re.fullmatch(r'OK HELLO (\S+) (\d+)', text)
    if match:
        return Reply('HELLO', firmware=match.group(1), dac_bits=int(match.group(2)))
    raise ProtocolError(f'unexpected reply {text!r}')


def expect(reply: Reply, kind: str, value: Optional[int] = None) -> Reply:
    """`reply` if it answers a `kind` request (echoing `value`); ProtocolError otherwise."""
    if reply.kind != kind:
        raise ProtocolError(f'expected a reply to {kind}, got one to {reply.kind}')
    if value is not None and reply.value != value:
        raise ProtocolError(f'{kind} {value} was acknowledged as {kind} {reply.value}')
    return reply
