# SPDX-License-Identifier: Apache-2.0
"""The SDH frames: encoding, checksums, every way a line can be wrong, line splitting."""
import pytest

from safedrive_haptics import protocol
from safedrive_haptics.device import HapticDevice


def test_command_frame_layout_and_checksum():
    frame = protocol.encode_command(42, '2', 500)
    assert frame.startswith(b'$SDH,1,42,2,500*') and frame.endswith(b'\r\n')
    body = b'SDH,1,42,2,500'
    expected = 0
    for byte in body:
        expected ^= byte
    assert frame == b'$' + body + f'*{expected:02X}\r\n'.encode()


@pytest.mark.parametrize('frame, parsed', [
    (protocol.encode_command(7, 'F', 300), protocol.Command(7, 'F', 300)),
    (protocol.encode_command(65536 + 3, '0', 1), protocol.Command(3, '0', 1)),
    (protocol.encode_ack(65535), protocol.Ack(65535)),
    (protocol.encode_error(9, protocol.ERR_ACTUATOR), protocol.DeviceError(9, 6)),
    (protocol.encode_error(None, protocol.ERR_CHECKSUM), protocol.DeviceError(None, 1)),
])
def test_round_trip(frame, parsed):
    assert protocol.parse_line(frame) == parsed
    assert protocol.parse_line(frame.rstrip(b'\r\n')) == parsed


def _with_checksum(body):
    return f'${body}*{protocol.checksum(body):02X}\r\n'.encode()


@pytest.mark.parametrize('line, code', [
    (b'$SDA,1,12*00\r\n', protocol.ERR_CHECKSUM),
    (b'$SDA,1,12\r\n', protocol.ERR_SYNTAX),                  # no checksum at all
    (protocol.encode_ack(12).replace(b'*', b'*z'), protocol.ERR_CHECKSUM),
    (protocol.encode_ack(12).lower(), protocol.ERR_CHECKSUM),
    (_with_checksum('SDA,2,12'), protocol.ERR_VERSION),
    (_with_checksum('SDH,1,1,7,500'), protocol.ERR_PATTERN),
    (_with_checksum('SDH,1,1,2,0'), protocol.ERR_HOLD),
    (_with_checksum('SDH,1,1,2,60001'), protocol.ERR_HOLD),
    (_with_checksum('SDH,1,x,2,500'), protocol.ERR_SYNTAX),
    (_with_checksum('SDA,1,65536'), protocol.ERR_SYNTAX),
    (_with_checksum('SDA,1,1,1'), protocol.ERR_SYNTAX),      # wrong field count
    (_with_checksum('GPGGA,1,2'), protocol.ERR_SYNTAX),      # someone else's sentence
    (b'\x00\xff\xfe noise\r\n', protocol.ERR_SYNTAX),
    (b'$' + b'A' * 100 + b'\r\n', protocol.ERR_SYNTAX),
    (b'', protocol.ERR_SYNTAX),
])
def test_bad_lines_are_rejected_with_a_code(line, code):
    with pytest.raises(protocol.ProtocolError) as error:
        protocol.parse_line(line)
    assert error.value.code == code


def test_encode_refuses_unknown_pattern():
    with pytest.raises(ValueError):
        protocol.encode_command(1, '4', 500)


def test_splitter_reassembles_partial_lines():
    splitter = protocol.LineSplitter()
    ack = protocol.encode_ack(5)
    assert splitter.feed(ack[:4]) == []
    assert splitter.feed(ack[4:] + ack[:3]) == [ack]
    assert splitter.feed(ack[3:]) == [ack]


def test_splitter_drops_endless_garbage_but_keeps_a_frame_start():
    splitter = protocol.LineSplitter()
    ack = protocol.encode_ack(8)
    assert splitter.feed(b'#' * 200) == []
    assert splitter.overflows == 1
    assert splitter.feed(b'#' * 50 + ack[:5]) == []
    # A short run of junk stays glued to the frame; parse_line then rejects the line.
    assert splitter.feed(ack[5:]) == [b'#' * 50 + ack]
    splitter.clear()
    assert splitter.feed(b'x' * 90 + ack[:6]) == []          # overflow keeps '$SDA,1'
    assert splitter.feed(ack[6:]) == [ack]


def test_device_acks_sets_pattern_and_falls_to_fault_when_hold_runs_out():
    device = HapticDevice()
    reply, change = device.on_line(protocol.encode_command(3, '2', 500), now=10.0)
    assert reply == protocol.encode_ack(3)
    assert (change.old, change.new, change.seq) == ('0', '2', 3)
    assert device.on_line(protocol.encode_command(4, '2', 500), now=10.1)[1] is None
    assert device.tick(10.59) is None
    change = device.tick(10.6)
    # A silent host is a broken warning system: F, never a quiet 0.
    assert (change.new, change.reason) == ('F', 'hold expired')
    assert device.tick(100.0) is None and device.pattern == 'F'


def test_only_the_orderly_stop_switches_the_device_off_for_good():
    device = HapticDevice()
    device.on_line(protocol.encode_command(1, '3', 500), now=0.0)
    reply, change = device.on_line(protocol.encode_command(2, '0', 0), now=0.1)
    assert reply == protocol.encode_ack(2) and (change.new, change.reason) == ('0', 'stop')
    assert device.tick(1000.0) is None and device.pattern == '0'
    with pytest.raises(ValueError):
        protocol.encode_command(3, 'F', 0)
    reply, _ = device.on_line(_with_checksum('SDH,1,3,2,0'), now=0.2)
    assert protocol.parse_line(reply) == protocol.DeviceError(3, protocol.ERR_HOLD)


def test_a_device_that_never_hears_a_host_shows_the_fault_pattern():
    device = HapticDevice(now=5.0)
    assert device.pattern == '0' and device.tick(5.0 + 2.9) is None
    change = device.tick(5.0 + 3.0)
    assert (change.old, change.new, change.reason) == ('0', 'F', 'no host since power-on')
    device.reset()                               # power cycle; the first tick arms the wait
    assert device.tick(50.0) is None and device.tick(52.9) is None
    assert device.tick(53.0).new == 'F'


def test_device_answers_garbage_with_error_and_keeps_pattern():
    device = HapticDevice()
    device.on_line(protocol.encode_command(1, '3', 500), now=0.0)
    reply, change = device.on_line(b'$SDH,1,2,0,500*00\r\n', now=0.1)
    assert protocol.parse_line(reply) == protocol.DeviceError(None, protocol.ERR_CHECKSUM)
    assert change is None and device.pattern == '3'
    reply, _ = device.on_line(_with_checksum('SDH,1,2,9,500'), now=0.1)
    assert protocol.parse_line(reply) == protocol.DeviceError(2, protocol.ERR_PATTERN)
