# SPDX-License-Identifier: Apache-2.0
"""Other work on the machine, on purpose: processes that keep a share of every CPU busy.

A benchmark on a quiet machine says little about a vehicle PC that runs other software,
or about a slower CPU: with `share` = 0.5 the graph is left about half of each core, as on
a CPU of half the speed (the project's figures come from 2-core VMs whose detector times
differ by 2x). Each process spins for share x PERIOD_S, then sleeps the rest.
"""
import multiprocessing
import time

PERIOD_S = 0.01


def _spin(share, stop):
    busy_s = share * PERIOD_S
    while not stop.is_set():
        start = time.perf_counter()
        while time.perf_counter() - start < busy_s:
            pass
        time.sleep(max(PERIOD_S - busy_s, 0.0))


class BackgroundLoad:
    """with BackgroundLoad(0.5, processes=2): ...  (share 0: nothing is started)."""

    def __init__(self, share, processes=None):
        if not 0.0 <= share < 1.0:
            raise ValueError(f'background load share {share}: expected 0 <= share < 1')
        self.share = share
        self.processes = processes or multiprocessing.cpu_count()
        self._context = multiprocessing.get_context('spawn')
        self._stop = self._context.Event()
        self._workers = []

    def __enter__(self):
        if self.share > 0.0:
            self._workers = [self._context.Process(target=_spin, args=(self.share, self._stop),
                                                   daemon=True)
                             for _ in range(self.processes)]
            for worker in self._workers:
                worker.start()
        return self

    def __exit__(self, *exc):
        self._stop.set()
        for worker in self._workers:
            worker.join(timeout=2.0)
            if worker.is_alive():
                worker.kill()
        self._workers = []

    @property
    def pids(self):
        return [w.pid for w in self._workers]

    def describe(self):
        if self.share <= 0.0:
            return 'no background load'
        return (f'background load: {self.processes} processes, each busy {self.share:.0%} of '
                f'every {PERIOD_S * 1e3:.0f} ms')
