# Copyright 2026 mvbayes_ros maintainers
# SPDX-License-Identifier: MIT
"""A node's synchroniser poll: fast only while messages wait, slow otherwise.

The tracker node polls its stamp synchroniser so that partial frames become due without a
message arriving (sync_max_delay). Polling every 25 ms all the time kept an idle tracker node
at 4.6% of a core (0.8-0.9% without it; 5 cameras, loaded 2-core machine), which, at the 1 Hz a
loaded machine reaches, is 40 ms of CPU per frame that tracks nothing. With nothing queued no
frame can become due; only the time-driven events (a camera silent for sync_camera_timeout, a
quarantine announced) still need a clock, and the slow timer (10 Hz: idle 1.2-1.3%) gives them
one. It must tick well within the synchroniser's max_service_gap, or its idle gaps would be
taken for a busy node and slow the listening clock down.
"""


class AdaptivePoll:
    """Two timers on `node` calling `callback`: the fast one armed by `update(True)`."""

    def __init__(self, node, callback, fast_period: float, idle_period: float):
        """Create both timers; the fast one starts disarmed (nothing waits yet)."""
        self.fast = node.create_timer(fast_period, callback)
        self.fast.cancel()
        self.idle = node.create_timer(max(fast_period, idle_period), callback)

    def update(self, waiting: bool):
        """Arm the fast timer while messages wait for their frame, disarm it otherwise."""
        if waiting and self.fast.is_canceled():
            self.fast.reset()
        elif not waiting and not self.fast.is_canceled():
            self.fast.cancel()

    @property
    def fast_armed(self) -> bool:
        """Whether the fast timer runs."""
        return not self.fast.is_canceled()
