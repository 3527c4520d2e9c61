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

"""Stop signals as a request to finish cleanly (both runtimes; no rclpy here)."""

import signal
from typing import Any, Optional

# Signals that end a run or a node cleanly: Ctrl-C, a supervisor's SIGTERM, a closed terminal.
STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)


class StopRequest:
    """
    Records the first stop signal received while installed (a context manager).

    A second Ctrl-C while stopping does not cut the stop short: the bag is still finished.
    """

    def __init__(self) -> None:
        """Record nothing yet."""
        self.signal: Optional[int] = None
        self._previous: dict = {}

    def _on_signal(self, signum: int, _frame: Any) -> None:
        if self.signal is None:
            self.signal = signum

    @property
    def exit_code(self) -> int:
        """Return the shell's code for death by the signal: 128 + its number (130 for SIGINT)."""
        return 128 + int(self.signal or 0)

    @property
    def name(self) -> str:
        """Return the name of the signal received ('SIGINT'), or '' if none arrived."""
        return signal.Signals(self.signal).name if self.signal else ''

    def __enter__(self) -> 'StopRequest':
        """Catch STOP_SIGNALS until exit."""
        for sig in STOP_SIGNALS:
            self._previous[sig] = signal.signal(sig, self._on_signal)
        return self

    def __exit__(self, *exc: Any) -> None:
        """Restore the previous handlers."""
        for sig, handler in self._previous.items():
            signal.signal(sig, handler)
