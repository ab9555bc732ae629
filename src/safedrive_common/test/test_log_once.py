# SPDX-License-Identifier: Apache-2.0
"""LogOnce: one line per kind of problem, at the level asked for."""
from safedrive_common.log_once import LogOnce


class Recorder:
    def __init__(self):
        self.lines = []

    def warning(self, text):
        self.lines.append(('warning', text))

    def error(self, text):
        self.lines.append(('error', text))


def test_each_kind_is_logged_once_at_its_level():
    logger = Recorder()
    log_once = LogOnce(logger)
    assert log_once('a', 'first a')
    assert not log_once('a', 'second a', level='error')
    assert log_once(('b', 1), 'first b', level='error')
    assert logger.lines == [('warning', 'first a'), ('error', 'first b')]


def test_default_level_and_suffix():
    logger = Recorder()
    LogOnce(logger, level='error', suffix=' (once)')('k', 'text')
    assert logger.lines == [('error', 'text (once)')]
