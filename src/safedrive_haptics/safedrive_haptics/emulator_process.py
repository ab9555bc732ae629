# SPDX-License-Identifier: Apache-2.0
"""The emulator as a child process with its control channel (for tests and the benchmark)."""
import subprocess
import threading
import time

from safedrive_common.testing import ManagedProcess, python_module
from safedrive_haptics.sim import parse_sim_line


class EmulatorProcess(ManagedProcess):
    """safedrive-haptics-sim in its own process; stdin carries the misbehaviour commands."""

    def __init__(self, link=None, *extra_args, env=None):
        args = python_module('safedrive_haptics.sim', *extra_args)
        if link:
            args += ['--link', str(link)]
        super().__init__(args, env=env, name='haptics-sim')
        self.path = None

    def __enter__(self):
        self.process = subprocess.Popen(
            self.args, env=self.env, stdin=subprocess.PIPE, stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT, text=True, bufsize=1, start_new_session=True)
        threading.Thread(target=self._read, daemon=True).start()
        self.path = self.events('port', timeout=20.0)[0]['path']
        return self

    def send(self, command):
        self.process.stdin.write(command + '\n')
        self.process.stdin.flush()

    def mark(self):
        """Index of the next output line: pass it to events() to see only newer ones."""
        return len(self.lines)

    def events(self, kind, since=0, count=1, timeout=0.0, where=None):
        """The parsed `SIM <kind>` lines after line `since`, waiting up to `timeout` s
        for at least `count` of them that satisfy `where` (a predicate on the fields)."""
        deadline = time.monotonic() + timeout
        while True:
            found = []
            for line in self.lines[since:]:
                parsed = parse_sim_line(line)
                if parsed and parsed[0] == kind and (where is None or where(parsed[1])):
                    found.append(parsed[1])
            if len(found) >= count or time.monotonic() >= deadline:
                if timeout and len(found) < count:
                    raise TimeoutError(f'{count} SIM {kind} lines not seen in {timeout} s; '
                                       'output:\n' + '\n'.join(self.lines[-30:]))
                return found
            time.sleep(0.02)

    def current_pattern(self):
        levels = self.events('level')
        return levels[-1]['new'] if levels else '0'
