# SPDX-License-Identifier: Apache-2.0
"""Helpers for tests that start real processes on real DDS (loopback only)."""
import os
import queue
import signal
import subprocess
import sys
import threading
import time

from safedrive_common.env import run_environment


class ManagedProcess:
    """A child process whose output lines are collected in the background.

    Use as a context manager: on exit the process gets SIGINT, then SIGKILL if needed.
    """

    def __init__(self, args, env=None, name=None):
        self.args = [str(a) for a in args]
        self.name = name or os.path.basename(self.args[0])
        self.env = run_environment(env)
        self.lines = []
        self._queue = queue.Queue()
        self.process = None

    def __enter__(self):
        self.process = subprocess.Popen(
            self.args, env=self.env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
            text=True, bufsize=1, start_new_session=True)
        threading.Thread(target=self._read, daemon=True).start()
        return self

    def __exit__(self, *exc):
        self.stop()

    def _read(self):
        for line in self.process.stdout:
            self.lines.append(line.rstrip('\n'))
            self._queue.put(line)

    def wait_for_line(self, text, timeout=20.0):
        """Block until an output line contains `text`; return it or raise TimeoutError."""
        deadline = time.monotonic() + timeout
        for line in list(self.lines):
            if text in line:
                return line
        while time.monotonic() < deadline:
            try:
                line = self._queue.get(timeout=0.1)
            except queue.Empty:
                if self.process.poll() is not None and self._queue.empty():
                    break
                continue
            if text in line:
                return line
        raise TimeoutError(f'{self.name}: no line with {text!r} within {timeout} s; '
                           f'output:\n' + '\n'.join(self.lines[-40:]))

    def output(self):
        return '\n'.join(self.lines)

    def stop(self, timeout=10.0):
        if self.process is None or self.process.poll() is not None:
            return None if self.process is None else self.process.returncode
        os.killpg(self.process.pid, signal.SIGINT)
        try:
            return self.process.wait(timeout)
        except subprocess.TimeoutExpired:
            os.killpg(self.process.pid, signal.SIGKILL)
            return self.process.wait(5)


def publish_until(publisher, msg, process, line, timeout=60.0):
    """Publish msg every 0.2 s until `process` prints `line` (discovery takes a moment)."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        publisher.publish(msg)
        try:
            return process.wait_for_line(line, timeout=0.2)
        except TimeoutError:
            continue
    raise TimeoutError(f'no {line!r}:\n{process.output()}')


def python_module(module, *args):
    """argv that runs `python -m module args` in this test's interpreter."""
    return [sys.executable, '-m', module, *args]


def venv_script(name):
    """Path of a console script installed next to this interpreter."""
    return os.path.join(os.path.dirname(sys.executable), name)


def message_class(type_name):
    """'pkg/msg/Name' -> the rclpy message class."""
    import importlib
    package, _, name = type_name.split('/')
    return getattr(importlib.import_module(f'{package}.msg'), name)


def filled_message(cls, seed=1):
    """A message of `cls` with every field set to a deterministic non-default value.

    Sequences get two elements, so nested types are exercised too. The same (cls, seed)
    always gives an equal message: a sender and a receiver can each build it.
    """
    from rosidl_parser import definition as idl

    counter = [seed]

    def next_number():
        counter[0] += 1
        return counter[0]

    def value_for(slot_type):
        if isinstance(slot_type, idl.BasicType):
            kind = slot_type.typename
            if kind == 'boolean':
                return next_number() % 2 == 0
            if kind in ('float', 'double'):
                return next_number() + 0.25
            if kind in ('octet', 'uint8', 'char'):
                return next_number() % 256 if kind != 'octet' else bytes([next_number() % 256])
            if kind.startswith('int'):
                return -next_number()
            return next_number()
        if isinstance(slot_type, (idl.UnboundedString, idl.BoundedString)):
            return f'text{next_number()}'
        if isinstance(slot_type, idl.NamespacedType):
            nested = message_class('/'.join([*slot_type.namespaces, slot_type.name]))
            return fill(nested())
        if isinstance(slot_type, idl.Array):
            return [value_for(slot_type.value_type) for _ in range(slot_type.size)]
        if isinstance(slot_type, (idl.UnboundedSequence, idl.BoundedSequence)):
            return [value_for(slot_type.value_type) for _ in range(2)]
        raise TypeError(f'no filler for {slot_type!r}')

    def fill(msg):
        for field, slot_type in zip(msg.get_fields_and_field_types(), msg.SLOT_TYPES):
            setattr(msg, field, value_for(slot_type))
        return msg

    return fill(cls())


def seeded_pixels(index, width=1242, height=375):
    """Frame `index` of a reproducible random rgb8 stream (sender and receiver agree)."""
    import numpy as np
    return np.random.default_rng(index).integers(0, 256, (height, width, 3), dtype=np.uint8)


class RosPeer:
    """The test side of a node test: its own rclpy context, a node, an executor thread.

    Subclasses (or callers) add publishers and subscriptions to `self.node`; `wait_until`
    polls a condition while the executor delivers messages in the background.
    """

    def __init__(self, name, timeout_s=30.0):
        import rclpy
        from rclpy.executors import SingleThreadedExecutor

        self.timeout_s = timeout_s
        self.context = rclpy.Context()
        rclpy.init(context=self.context)
        self.node = rclpy.create_node(name, context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self._thread = threading.Thread(target=self.executor.spin, daemon=True)
        self._thread.start()

    def wait_until(self, condition, what, timeout_s=None):
        """Poll `condition()` until true; TimeoutError naming `what` otherwise."""
        deadline = time.monotonic() + (self.timeout_s if timeout_s is None else timeout_s)
        while time.monotonic() < deadline:
            result = condition()
            if result:
                return result
            time.sleep(0.05)
        raise TimeoutError(f'{self.node.get_name()}: timed out waiting for {what}')

    def wait_connected(self, publishers=(), topics_with_publishers=()):
        """Until each publisher has a subscriber and each topic a publisher."""
        self.wait_until(
            lambda: all(p.get_subscription_count() for p in publishers) and all(
                self.node.count_publishers(t) for t in topics_with_publishers),
            'the node under test to connect')

    def close(self):
        import rclpy

        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.shutdown(context=self.context)


def process_sockets(pid):
    """The internet sockets process `pid` holds: [(protocol, local (ip, port), remote)].

    /proc/<pid>/net/* lists every socket of the process's network namespace; the socket
    inodes in /proc/<pid>/fd say which of them belong to this process.
    """
    import socket

    inodes = set()
    for fd in os.listdir(f'/proc/{pid}/fd'):
        try:
            target = os.readlink(f'/proc/{pid}/fd/{fd}')
        except OSError:
            continue            # closed meanwhile
        if target.startswith('socket:['):
            inodes.add(target[len('socket:['):-1])

    def address(text, family):
        ip, port = text.split(':')
        raw = bytes.fromhex(ip)
        # The kernel prints each 32-bit word in host (little-endian) order.
        raw = b''.join(raw[i:i + 4][::-1] for i in range(0, len(raw), 4))
        return socket.inet_ntop(family, raw), int(port, 16)

    found = []
    for protocol in ('udp', 'tcp', 'udp6', 'tcp6', 'raw', 'raw6'):
        family = socket.AF_INET6 if protocol.endswith('6') else socket.AF_INET
        try:
            with open(f'/proc/{pid}/net/{protocol}') as table:
                rows = table.read().splitlines()[1:]
        except OSError:
            continue
        for row in rows:
            fields = row.split()
            if fields[9] in inodes:
                found.append((protocol, address(fields[1], family), address(fields[2], family)))
    return found


def prepare_test_session():
    """What every test process needs (loopback-only DDS, a domain of its own): the set-up
    of the repository's conftest.py and of each package's, so `colcon test` runs alone."""
    from safedrive_common.env import configure_process_environment, pick_domain_id
    configure_process_environment()
    os.environ.setdefault('ROS_DOMAIN_ID', str(pick_domain_id()))


def kitti_dir():
    """Body of the `kitti_dir` fixture: the KITTI folder (safedrive_common.paths.kitti_root);
    a test that needs real KITTI data fails loudly when it is missing."""
    import pytest
    from safedrive_common.paths import kitti_root
    try:
        return kitti_root()
    except FileNotFoundError as error:
        pytest.fail(str(error))
