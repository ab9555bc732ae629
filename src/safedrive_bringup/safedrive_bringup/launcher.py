# SPDX-License-Identifier: Apache-2.0
"""safedrive-launch: start the graph's processes, prefix their logs, stop them together.

Each node runs as its own OS process (its own session and process group) with its
parameters file.

Stopping, and what the haptic device shows:
- Ctrl-C (SIGINT) or SIGTERM to the launcher is the user's clean stop of the whole
  system: every process gets SIGINT (then SIGTERM, then SIGKILL after grace periods),
  and the haptics node switches the device off.
- A process that exits by itself: with `respawn: true` (ROS launch's convention) it is
  started again after `respawn_delay` seconds, at most `respawn_max_retries` times
  (-1: no limit); meanwhile the haptics node, whose input is stale, keeps the device in
  the fault pattern F until the graph is whole again. Without respawn (or when retries
  run out) a required process's exit stops the rest with SIGTERM, never SIGINT, so the
  haptics node leaves the device in F; the launcher exits with that process's code.
- The children die with the launcher, even on SIGKILL: each is started with
  PR_SET_PDEATHSIG = SIGTERM (Linux), so they stop as after a crash (device in F). The
  kernel sends it when the thread that started the child ends: start and supervise from
  one long-lived thread (main() does all of it in the main thread).

Exit codes: a process killed by signal N is reported as "killed by signal N (SIGxxx)" and
counts as code 128 + N (the shell's convention); the launcher exits with the code of the
process whose exit stopped the graph, 0 after a clean stop, 1 if the graph did not start.
"""
import argparse
import ctypes
import os
import signal
import subprocess
import sys
import threading
import time

from safedrive_bringup.graph_config import GraphConfigError, load_graph
from safedrive_common.env import run_environment

PR_SET_PDEATHSIG = 1
try:
    _PRCTL = ctypes.CDLL(None, use_errno=True).prctl
except (OSError, AttributeError):        # not Linux: no parent-death signal
    _PRCTL = None


def _child_setup(parent_pid, nice=0):
    """preexec_fn: the child gets SIGTERM when the launcher dies (even by SIGKILL), and
    its CPU priority lowered by `nice`."""
    def setup():
        if nice:
            os.nice(nice)
        if _PRCTL is not None:
            _PRCTL(PR_SET_PDEATHSIG, int(signal.SIGTERM), 0, 0, 0)
        if os.getppid() != parent_pid:       # the launcher died before prctl took effect
            os.kill(os.getpid(), signal.SIGTERM)
    return setup


def exit_code(returncode):
    """Popen's returncode (-N when killed by signal N) as a shell-style exit code."""
    return 128 - returncode if returncode < 0 else returncode


def describe_exit(returncode):
    if returncode < 0:
        try:
            name = signal.Signals(-returncode).name
        except ValueError:
            name = 'unknown signal'
        return f'was killed by signal {-returncode} ({name})'
    return f'exited with code {returncode}'


class Launcher:
    """Supervises a list of ProcessSpecs.

    respawn=False ignores the specs' respawn: for measurements (demo, benchmark, tests),
    where a crash must be reported, not repaired behind the numbers' back.
    """

    def __init__(self, specs, env=None, output=None, log_dir=None, respawn=True):
        self.specs = list(specs)
        self.respawn = respawn
        self.env = run_environment(env)
        self.output = output or sys.stdout
        self.log_dir = log_dir
        self.children = {}            # name -> Popen (the current one after a respawn)
        self._ready = {}              # name -> Event set when ready_line was seen
        self._lock = threading.Lock()
        self.exit_codes = {}          # name -> shell-style code of its final exit
        self.respawns = {}            # name -> how many times it was started again
        self._respawn_at = {}         # name -> monotonic time of the pending respawn
        self._specs = {s.name: s for s in self.specs}

    def say(self, text):
        with self._lock:
            print(f'[launch] {text}', file=self.output, flush=True)

    def _pump(self, spec, process, ready):
        mode = 'a' if self.respawns.get(spec.name) else 'w'    # a respawn appends
        log = open(os.path.join(self.log_dir, f'{spec.name}.log'), mode) \
            if self.log_dir else None
        width = max(len(s.name) for s in self.specs)
        for line in process.stdout:
            line = line.rstrip('\n')
            if spec.ready_line and spec.ready_line in line:
                ready.set()
            with self._lock:
                print(f'[{spec.name:<{width}}] {line}', file=self.output, flush=True)
            if log:
                log.write(line + '\n')
                log.flush()
        if log:
            log.close()

    def _spawn(self, spec):
        env = dict(self.env, **spec.extra_env)
        process = subprocess.Popen(
            spec.argv, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
            stdin=subprocess.DEVNULL, text=True, bufsize=1, start_new_session=True,
            preexec_fn=_child_setup(os.getpid(), spec.nice))
        ready = threading.Event()
        self.children[spec.name] = process
        self._ready[spec.name] = ready
        threading.Thread(target=self._pump, args=(spec, process, ready),
                         daemon=True).start()
        return process, ready

    def start(self):
        """Start the processes in order; wait for each one's ready_line if it has one."""
        if self.log_dir:
            os.makedirs(self.log_dir, exist_ok=True)
        for spec in self.specs:
            process, ready = self._spawn(spec)
            self.say(f'started {spec.name} (pid {process.pid}): {" ".join(spec.argv)}')
            if spec.ready_line:
                deadline = time.monotonic() + spec.ready_timeout_s
                while not ready.wait(0.1):
                    if process.poll() is not None or time.monotonic() > deadline:
                        self.say(f'{spec.name} did not get ready '
                                 f'(no line with {spec.ready_line!r})')
                        return False
        return True

    def _respawn_due(self, now):
        for name, at in list(self._respawn_at.items()):
            if now >= at:
                del self._respawn_at[name]
                self.respawns[name] = self.respawns.get(name, 0) + 1
                process, _ = self._spawn(self._specs[name])
                self.say(f'respawned {name} (pid {process.pid}), '
                         f'respawn {self.respawns[name]}')

    def _on_exit(self, name, returncode, now):
        """A child ended by itself: schedule its respawn, or record its final exit.

        Returns True when the exit is final.
        """
        spec = self._specs[name]
        respawn = self.respawn and spec.respawn
        retries_left = (spec.respawn_max_retries < 0
                        or self.respawns.get(name, 0) < spec.respawn_max_retries)
        if respawn and retries_left:
            self._respawn_at[name] = now + spec.respawn_delay_s
            self.say(f'{name} {describe_exit(returncode)}: respawning in '
                     f'{spec.respawn_delay_s:g} s (the haptic device shows the fault '
                     'pattern until the graph is whole again)')
            return False
        self.exit_codes[name] = exit_code(returncode)
        if respawn:
            self.say(f'{name} {describe_exit(returncode)}; no respawn left '
                     f'({spec.respawn_max_retries} used)')
        return True

    def first_exit(self, timeout_s=None):
        """Supervise until a required process exits for good; (name, code) or None.

        Respawns whoever has `respawn` meanwhile. The code is shell-style (128 + N for a
        process killed by signal N).
        """
        deadline = None if timeout_s is None else time.monotonic() + timeout_s
        while True:   # looks at least once, also with timeout_s=0
            now = time.monotonic()
            self._respawn_due(now)
            for name, process in list(self.children.items()):
                if name in self.exit_codes or name in self._respawn_at:
                    continue
                returncode = process.poll()
                if returncode is None or not self._on_exit(name, returncode, now):
                    continue
                if self._specs[name].required:
                    return name, self.exit_codes[name]
                self.say(f'{name} {describe_exit(returncode)} (not required)')
            if deadline is not None and time.monotonic() >= deadline:
                return None
            time.sleep(0.1)

    def stop(self, grace_s=8.0, clean=True):
        """Stop everyone still running, in reverse start order.

        clean (the user's stop of the whole system): SIGINT, then SIGTERM, then SIGKILL.
        Not clean (a process died): SIGTERM, then SIGKILL; never SIGINT, which would tell
        the haptics node to switch the device off as if all were well.
        """
        self._respawn_at.clear()
        running = [(n, p) for n, p in reversed(list(self.children.items()))
                   if p.poll() is None]
        steps = ((signal.SIGINT, grace_s), (signal.SIGTERM, 3.0), (signal.SIGKILL, 2.0))
        for sig, wait_s in steps if clean else steps[1:]:
            if not running:
                break
            for _, process in running:
                try:
                    os.killpg(process.pid, sig)
                except ProcessLookupError:
                    pass
            deadline = time.monotonic() + wait_s
            while running and time.monotonic() < deadline:
                running = [(n, p) for n, p in running if p.poll() is None]
                time.sleep(0.05)
            if running and sig != signal.SIGKILL:
                self.say(f'still running after {signal.Signals(sig).name}: '
                         f'{", ".join(n for n, _ in running)}')
        for name, process in self.children.items():
            code = process.poll()
            self.exit_codes.setdefault(name, None if code is None else exit_code(code))


def parse_variables(pairs):
    variables = {}
    for pair in pairs or []:
        key, sep, value = pair.partition('=')
        if not sep:
            raise GraphConfigError(f'--var {pair!r}: expected NAME=VALUE')
        variables[key] = value
    return variables


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('graph', help='graph file (YAML), e.g. the bringup config/graph.yaml')
    parser.add_argument('--var', action='append', metavar='NAME=VALUE',
                        help='value for ${NAME} in the graph file (repeatable)')
    parser.add_argument('--only', help='comma-separated process names to start')
    parser.add_argument('--log-dir', help='also write each process log to DIR/<name>.log')
    args = parser.parse_args(argv)
    try:
        specs = load_graph(args.graph, parse_variables(args.var),
                           args.only.split(',') if args.only else None)
    except GraphConfigError as error:
        print(f'safedrive-launch: {error}', file=sys.stderr)
        return 2

    launcher = Launcher(specs, log_dir=args.log_dir)
    stop_requested = threading.Event()
    received = []

    def request_stop(signum, _frame):
        # Only note it: the handler may interrupt say() while it holds the output lock.
        received.append(signal.Signals(signum).name)
        stop_requested.set()

    signal.signal(signal.SIGINT, request_stop)
    signal.signal(signal.SIGTERM, request_stop)
    code = 0
    clean = True
    if not launcher.start():
        code, clean = 1, False
    else:
        launcher.say(f'all {len(specs)} processes started; Ctrl-C stops them')
        while not stop_requested.is_set():
            finished = launcher.first_exit(timeout_s=0.2)
            if finished:
                name, code = finished
                clean = False
                launcher.say(f'{name} {describe_exit(launcher.children[name].returncode)}: '
                             'stopping the others (SIGTERM: the haptic device stays in the '
                             'fault pattern)')
                break
    if received:
        launcher.say(f'{received[0]} received: stopping all processes (clean stop)')
    launcher.stop(clean=clean)
    launcher.say('stopped: ' + ', '.join(f'{n}={c}' for n, c in launcher.exit_codes.items()))
    return code


if __name__ == '__main__':
    sys.exit(main())
