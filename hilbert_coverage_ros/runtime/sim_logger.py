# Copyright 2026 The hilbert_coverage_ros Authors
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

"""The embedded runtime's rclpy-style logger: every line recorded with its simulated time."""

import logging
from typing import Any, NamedTuple, Optional, TYPE_CHECKING

if TYPE_CHECKING:
    from hilbert_coverage_ros.runtime.sim_executor import SimExecutor

_PY_LEVELS = {'DEBUG': logging.DEBUG, 'INFO': logging.INFO, 'WARN': logging.WARNING,
              'ERROR': logging.ERROR, 'FATAL': logging.CRITICAL}


class LogRecord(NamedTuple):
    """One log line: simulated time, level, logger name and message."""

    time_ns: int
    level: str
    logger: str
    message: str


class SimLogger:
    """rclpy-style logger that records every line (for tests) and echoes to Python logging."""

    def __init__(self, name: str, executor: 'SimExecutor') -> None:
        """Log as `name` (ROS style: 'robot_0.planner') with the executor's time."""
        self.name = name
        self._executor = executor
        self._py = logging.getLogger(f'hilbert_coverage_ros.sim.{name}')
        self.records: list[LogRecord] = []
        self._once: set = set()
        self._last_ns: dict[tuple[str, str], int] = {}
        self._seen: set = set()

    def _log(self, level: str, message: Any, once: bool = False,
             throttle_duration_sec: Optional[float] = None, skip_first: bool = False) -> bool:
        text = str(message)
        key = (level, text)
        if once:
            if key in self._once:
                return False
            self._once.add(key)
        if skip_first and key not in self._seen:
            self._seen.add(key)
            return False
        now = self._executor.now_ns
        if throttle_duration_sec is not None:
            last = self._last_ns.get(key)
            if last is not None and now - last < throttle_duration_sec * 1e9:
                return False
            self._last_ns[key] = now
        record = LogRecord(now, level, self.name, text)
        self.records.append(record)
        self._executor.log_records.append(record)
        self._py.log(_PY_LEVELS[level], '[%.3f] [%s] %s', now * 1e-9, self.name, text)
        return True

    def debug(self, message: Any, **kwargs: Any) -> bool:
        """Log at DEBUG."""
        return self._log('DEBUG', message, **kwargs)

    def info(self, message: Any, **kwargs: Any) -> bool:
        """Log at INFO."""
        return self._log('INFO', message, **kwargs)

    def warning(self, message: Any, **kwargs: Any) -> bool:
        """Log at WARN."""
        return self._log('WARN', message, **kwargs)

    def warn(self, message: Any, **kwargs: Any) -> bool:
        """Log at WARN (rclpy's older spelling)."""
        return self._log('WARN', message, **kwargs)

    def error(self, message: Any, **kwargs: Any) -> bool:
        """Log at ERROR."""
        return self._log('ERROR', message, **kwargs)

    def fatal(self, message: Any, **kwargs: Any) -> bool:
        """Log at FATAL."""
        return self._log('FATAL', message, **kwargs)

    def lines(self, level: Optional[str] = None) -> list[str]:
        """Return the recorded messages, optionally of one level ('WARN', 'ERROR', ...)."""
        return [r.message for r in self.records if level is None or r.level == level]
