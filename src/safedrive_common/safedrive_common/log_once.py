# SPDX-License-Identifier: Apache-2.0
"""Log each kind of problem once per node: a bad input stream must not flood the log."""


class LogOnce:
    """`log_once(kind, text, level=None)`: logs `text` the first time `kind` is seen, at
    `level` ('warning' or 'error'; default the one given here), `suffix` appended."""

    def __init__(self, logger, level='warning', suffix=''):
        self._logger = logger
        self._level = level
        self._suffix = suffix
        self._seen = set()

    def __call__(self, kind, text, level=None):
        if kind in self._seen:
            return False
        self._seen.add(kind)
        text += self._suffix
        level = level or self._level
        # One call site per severity: rclpy refuses a severity change at the same line.
        if level == 'error':
            self._logger.error(text)
        else:
            self._logger.warning(text)
        return True
