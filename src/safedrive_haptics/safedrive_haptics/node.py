# SPDX-License-Identifier: Apache-2.0
"""safedrive-haptics: danger -> haptic actuator on a serial port, brake request, diagnostics.

Thin ROS layer: the decisions are in controller.py, the serial I/O in link.py (its own
thread, so a slow or vanished port never blocks this executor). Every time here is on
the steady clock: with use_sim_time and a stopped /clock the watchdog still fires.

Exit: close(clean=True) only for SIGINT (a user's clean stop of the whole system, see
safedrive_common.node_main): the device is switched off. Any other exit (SIGTERM from a
launcher whose sibling crashed, an exception) leaves the fault pattern F, and the device
keeps it. Both withdraw the brake request first.
"""
import time

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.clock import Clock, ClockType
from rclpy.duration import Duration
from rclpy.node import Node
from safedrive_common.node_main import NodeConfigurationError, run_node
from safedrive_common.params import declare
from safedrive_common.qos import DANGER_QOS, eba_request_qos
from safedrive_haptics.controller import DangerFrame, HapticController
from safedrive_haptics.link import SerialHapticLink, STANDARD_BAUDS
from safedrive_msgs.msg import Danger, EbaRequest

TICK_PERIOD_S = 0.02     # how often the watchdog ages the data and refreshes the link
EBA_DEADLINE_PERIODS = 3  # offered deadline of eba/request, in republish periods
WITHDRAW_ACK_TIMEOUT_S = 0.5    # on exit, wait this long for subscribers to get the withdrawal


def _require(ok, name, value, expected):
    if not ok:
        raise NodeConfigurationError(f'parameter {name}={value!r}: expected {expected}')


class HapticsNode(Node):
    def __init__(self):
        super().__init__('haptics')
        p = {
            'port': declare(self, 'port', '/dev/ttyACM0',
                            'Serial device of the actuator; may be the emulator --link path. '
                            'The node keeps retrying while it does not exist.'),
            'baud': declare(self, 'baud', 115200, f'Baud rate, one of {STANDARD_BAUDS}'),
            'heartbeat_hz': declare(self, 'heartbeat_hz', 10.0,
                                    'Rate at which the current pattern is resent [Hz]'),
            'hold_ms': declare(self, 'hold_ms', 500,
                               'How long the device keeps a pattern without a newer frame '
                               '[ms]; must exceed the heartbeat period'),
            'watchdog_timeout_s': declare(self, 'watchdog_timeout_s', 0.3,
                                          'danger older than this (node clock, from its '
                                          'arrival) -> fault pattern [s]'),
            'min_on_time_s': declare(self, 'min_on_time_s', [0.5, 0.5, 0.5],
                                     'Minimum on-time of levels 1, 2, 3 before a lower level '
                                     'may follow [s]'),
            'ack_timeout_s': declare(self, 'ack_timeout_s', 0.2,
                                     'A frame not acked within this counts as missed [s]'),
            'reconnect_max_s': declare(self, 'reconnect_max_s', 2.0,
                                       'Longest wait between two tries to open the port [s]'),
            'diagnostics_period_s': declare(self, 'diagnostics_period_s', 1.0,
                                            'Period of the /diagnostics status [s]'),
            'eba_rate_hz': declare(self, 'eba_rate_hz', 10.0,
                                   'Rate at which the brake request state is republished '
                                   f'[Hz]; the offered deadline is {EBA_DEADLINE_PERIODS} '
                                   'periods'),
        }
        self._check(p)
        self.port = p['port']
        self.controller = HapticController(p['watchdog_timeout_s'], list(p['min_on_time_s']),
                                           self._now())
        self.link = SerialHapticLink(
            p['port'], p['baud'], p['heartbeat_hz'], p['hold_ms'], p['ack_timeout_s'],
            backoff_max_s=p['reconnect_max_s'], log=self._log_from_link)
        self.eba_deadline_s = EBA_DEADLINE_PERIODS / p['eba_rate_hz']
        self.eba_publisher = self.create_publisher(EbaRequest, 'eba/request',
                                                   eba_request_qos(self.eba_deadline_s))
        self.eba_state = EbaRequest(active=False)      # latched; republished by a timer
        self.eba_publisher.publish(self.eba_state)
        self.diagnostics_publisher = self.create_publisher(DiagnosticArray, '/diagnostics', 10)
        self.create_subscription(Danger, 'danger', self._on_danger, DANGER_QOS)
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(TICK_PERIOD_S, self._tick, clock=steady)
        self.create_timer(1.0 / p['eba_rate_hz'], self._republish_eba, clock=steady)
        self.create_timer(p['diagnostics_period_s'], self._publish_diagnostics, clock=steady)
        self._noted = set()
        self._closed = False
        self.link.start()
        self.get_logger().info(
            f'driving {self.port} at {p["baud"]} baud, heartbeat {p["heartbeat_hz"]} Hz, '
            f'watchdog {p["watchdog_timeout_s"]} s (steady clock); fault pattern until the '
            f'first valid danger frame')

    @staticmethod
    def _check(p):
        _require(isinstance(p['port'], str) and p['port'], 'port', p['port'], 'a device path')
        _require(p['baud'] in STANDARD_BAUDS, 'baud', p['baud'], f'one of {STANDARD_BAUDS}')
        _require(0 < p['heartbeat_hz'] <= 100, 'heartbeat_hz', p['heartbeat_hz'],
                 'a rate in (0, 100] Hz')
        _require(1000.0 / p['heartbeat_hz'] < p['hold_ms'] <= 60000, 'hold_ms', p['hold_ms'],
                 f'more than the heartbeat period ({1000.0 / p["heartbeat_hz"]:.0f} ms) '
                 'and at most 60000')
        _require(p['watchdog_timeout_s'] > 0, 'watchdog_timeout_s', p['watchdog_timeout_s'],
                 'a time > 0 s')
        times = list(p['min_on_time_s'])
        _require(len(times) == 3 and all(t >= 0 for t in times), 'min_on_time_s', times,
                 '3 non-negative times (levels 1, 2, 3)')
        for name in ('ack_timeout_s', 'reconnect_max_s', 'diagnostics_period_s'):
            _require(p[name] > 0, name, p[name], 'a time > 0 s')
        _require(0 < p['eba_rate_hz'] <= 100, 'eba_rate_hz', p['eba_rate_hz'],
                 'a rate in (0, 100] Hz')

    @staticmethod
    def _now():
        # Steady, not the node's clock: a sim clock that stops must not stop the watchdog.
        return time.monotonic()

    def _on_danger(self, msg):
        try:
            frame = DangerFrame(valid=bool(msg.valid), max_danger=float(msg.max_danger),
                                track_id=int(msg.max_danger_track_id),
                                haptic_level=int(msg.haptic_level),
                                invalid_reason=msg.invalid_reason, header=msg.header)
            decision = self.controller.on_danger(frame, self._now())
        except (TypeError, ValueError) as error:
            self._note_once(f'unusable danger message ({type(error).__name__}: {error})')
            return
        self._apply(decision)

    def _tick(self):
        self._apply(self.controller.tick(self._now()))

    def _apply(self, decision):
        self.link.command(decision.pattern)      # also refreshes the link's stall guard
        if decision.fault_started:
            self.get_logger().warn(f'watchdog: {decision.fault_started}; '
                                   'sending the fault pattern')
        if decision.fault_cleared:
            self.get_logger().info('watchdog: good danger data again; fault cleared')
        for note in decision.notes:
            self._note_once(note)
        if decision.eba is not None:
            request = EbaRequest(active=decision.eba.active, track_id=decision.eba.track_id,
                                 danger=decision.eba.danger)
            if decision.eba.header is not None:
                request.header = decision.eba.header
            self._set_eba(request, 'track {request.track_id}, D={request.danger:.2f}')

    def _set_eba(self, request, why):
        self.eba_state = request
        self.eba_publisher.publish(request)
        self.get_logger().warn(f'EBA request {"ON" if request.active else "withdrawn"}: '
                               + why.format(request=request))

    def _republish_eba(self):
        self.eba_publisher.publish(self.eba_state)

    def _note_once(self, text):
        if text not in self._noted:
            self._noted.add(text)
            self.get_logger().warn(text)

    def _log_from_link(self, level, text):
        # One call site per severity: rclpy refuses a severity change at the same line.
        if level == 'info':
            self.get_logger().info(text)
        elif level == 'error':
            self.get_logger().error(text)
        else:
            self.get_logger().warn(text)

    def _publish_diagnostics(self):
        stats = self.link.stats()
        fault = self.controller.fault
        status = DiagnosticStatus(name='safedrive_haptics: actuator', hardware_id=self.port)
        if not stats['connected']:
            status.level = DiagnosticStatus.ERROR
            status.message = f'port not open ({stats["last_error"]})'
        elif stats['actuator_fault']:
            status.level = DiagnosticStatus.ERROR
            status.message = 'the device reports an actuator fault: it cannot vibrate'
        elif fault is not None:
            status.level = DiagnosticStatus.WARN
            status.message = f'fault pattern: {fault[1]}'
        elif stats['last_ack_age_s'] > 1.0:
            status.level = DiagnosticStatus.WARN
            status.message = 'device not acknowledging'
        else:
            status.level = DiagnosticStatus.OK
            status.message = f'pattern {stats["sent_pattern"]}'
        values = {
            'connected': stats['connected'],
            'pattern': self.controller.pattern,
            'sent_pattern': stats['sent_pattern'],
            'watchdog': 'ok' if fault is None else fault[0],
            'eba_active': self.controller.eba is not None,
            'last_rtt_ms': f'{stats["last_rtt_ms"]:.2f}',
        }
        for key, value in sorted(stats.items()):
            if key not in values and key != 'last_rtt_ms':
                values[key] = value
        status.values = [KeyValue(key=key, value=str(value)) for key, value in values.items()]
        array = DiagnosticArray(status=[status])
        array.header.stamp = self.get_clock().now().to_msg()
        self.diagnostics_publisher.publish(array)

    def close(self, clean=False):
        """Withdraw the brake request, then leave the device off (clean) or in F."""
        if self._closed:
            return
        self._closed = True
        last = self.controller.last_frame
        withdrawal = EbaRequest(active=False, track_id=self.eba_state.track_id,
                                danger=self.eba_state.danger)
        if last is not None and last.header is not None:
            withdrawal.header = last.header
        if self.eba_state.active:
            self._set_eba(withdrawal, 'the node stops')
        else:
            self.eba_publisher.publish(withdrawal)
        self.eba_publisher.wait_for_all_acked(
            Duration(nanoseconds=int(WITHDRAW_ACK_TIMEOUT_S * 1e9)))
        self.link.stop(clean=clean)
        if clean:
            self.get_logger().info('clean stop: the device is switched off')
        else:
            self.get_logger().warn('stopping, not a clean stop of the system: the device is '
                                   'left in the fault pattern')


def main(args=None):
    return run_node(HapticsNode, args=args)
