# SPDX-License-Identifier: Apache-2.0
"""The main() every safedrive node shares: environment, init, spin, shutdown on a signal.

A node that cannot start (bad parameters, missing model file, ...) raises
NodeConfigurationError (or ValueError/FileNotFoundError) in its constructor; main prints
one clear line and exits with code 2 instead of a traceback.

How a node stops, and whether that is a clean stop:
- SIGINT (Ctrl-C; the launcher's orderly shutdown of the whole graph) is the clean stop;
- SIGTERM and SIGHUP (the launcher stopping the graph because a node died, the launcher
  itself killed, a terminal closed) and an exception stop it too, but not cleanly; the
  exit code is then 128 + the signal number, as for a process the signal had killed, so
  a supervisor never mistakes it for an orderly end.
The signals only set a flag here (rclpy's own handlers are not installed, since they shut
the context down at once and the node could no longer publish); the executor spins in
short slices and stops within SPIN_SLICE_S. The node's close(clean=...) runs while its
context is still up, so it can still publish a last message (the haptics node withdraws
the brake request and leaves the fault pattern unless the stop was clean).

Parameters (safedrive_common.params): `--help` (or -h) before --ros-args prints the node's
parameters and exits 0 without rclpy.init (no DDS); at start, names given with -p or in a
params file that the node does not declare are warned about, and a set-parameters callback
rejects run-time changes the node does not apply (unless the node installed its own).
"""
import inspect
from pathlib import Path
import signal
import sys

from safedrive_common.env import configure_process_environment

SPIN_SLICE_S = 0.1
CLEAN_STOP_SIGNAL = signal.SIGINT
STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)


class NodeConfigurationError(Exception):
    """The node's parameters or files do not allow it to start."""


def _close(node, clean):
    close = getattr(node, 'close', None)
    if not callable(close):
        return
    if 'clean' in inspect.signature(close).parameters:
        close(clean=clean)
    else:
        close()


def _wants_help(argv):
    own = argv[1:argv.index('--ros-args')] if '--ros-args' in argv else argv[1:]
    return any(a in ('-h', '--help') for a in own)


def _check_parameters(node):
    from safedrive_common import params
    for name in params.unknown_overrides(node):
        node.get_logger().warning(
            f'unknown parameter {name!r}: not a parameter of this node, ignored '
            f'(--help lists them)')
    if not getattr(node, 'parameter_guard', None):
        node.parameter_guard = params.guard(node)


def _single_threaded_executor():
    """rclpy's EventsExecutor (C++): in the graph at 30 fps it cut the CPU per frame of
    ranging, tracker, danger, haptics and viz by a quarter to two thirds against the Python
    SingleThreadedExecutor (safedrive-bench, CPU per camera frame); SAFEDRIVE_EXECUTOR=single
    selects the Python one."""
    import os
    from rclpy.executors import SingleThreadedExecutor
    if os.environ.get('SAFEDRIVE_EXECUTOR', 'events') != 'single':
        try:
            from rclpy.experimental import EventsExecutor
            return EventsExecutor()
        except ImportError:
            pass
    return SingleThreadedExecutor()


def run_node(node_factory, args=None, executor_threads=1):
    argv = list(sys.argv if args is None else args)
    if _wants_help(argv):
        from safedrive_common.params import help_text
        print(help_text(Path(argv[0]).name if argv else 'node', node_factory), flush=True)
        return 0
    configure_process_environment()
    import rclpy
    from rclpy.executors import ExternalShutdownException, MultiThreadedExecutor
    from rclpy.signals import SignalHandlerOptions

    received = []
    for number in STOP_SIGNALS:
        signal.signal(number, lambda signum, _frame: received.append(signum))
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    node = None
    clean = False
    code = 0
    try:
        try:
            node = node_factory()
        except (NodeConfigurationError, ValueError, FileNotFoundError) as error:
            print(f'[{getattr(node_factory, "__name__", "node")}] cannot start: {error}',
                  file=sys.stderr, flush=True)
            return 2
        _check_parameters(node)
        executor = (MultiThreadedExecutor(num_threads=executor_threads)
                    if executor_threads > 1 else _single_threaded_executor())
        executor.add_node(node)
        while not received and rclpy.ok():
            executor.spin_once(timeout_sec=SPIN_SLICE_S)
        clean = received[:1] == [CLEAN_STOP_SIGNAL]
        code = 0 if clean or not received else 128 + received[0]
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None:
            _close(node, clean)
            node.destroy_node()
        if rclpy.ok():
            rclpy.try_shutdown()
    return code
