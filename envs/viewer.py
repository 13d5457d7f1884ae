"""Driving ``mujoco.viewer.launch_passive`` safely from a script.

Two rules, both learnt the hard way (issue 19):

* Calls that wait for the viewer's render thread (``set_texts``, ``set_figures``,
  ``set_images``, ``sync``, ``update_*``) must not run under ``viewer.lock()``: the render
  thread needs that lock to take what they hand over, so holding it deadlocks. Only changes to
  the model and data belong under the lock.
* When a viewer is closed its render thread still tears the window down; opening another viewer
  or letting the interpreter exit before it has finished can crash GLFW (a segfault at exit).
  :func:`passive_viewer` waits for it.
"""

from __future__ import annotations

import threading
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any

import mujoco


class NoDisplayError(RuntimeError):
    """The viewer cannot open a window on this machine."""


CLOSE_TIMEOUT_S = 5.0
"""Longest wait for a closed viewer's render thread, s."""


@contextmanager
def passive_viewer(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    key_callback: Callable[[int], None] | None = None,
    show_ui: bool = True,
) -> Iterator[Any]:
    """``mujoco.viewer.launch_passive`` as a context manager that, on exit, closes the window
    and waits (at most ``CLOSE_TIMEOUT_S``) for its render thread to finish.

    Raises:
        NoDisplayError: when the viewer cannot open a window.
    """
    import mujoco.viewer

    before = set(threading.enumerate())
    try:
        viewer = mujoco.viewer.launch_passive(
            model, data, key_callback=key_callback, show_left_ui=show_ui, show_right_ui=show_ui
        )
    except Exception as exc:  # the viewer raises plain RuntimeErrors from GLFW
        raise NoDisplayError(f"the MuJoCo viewer could not open a window: {exc}") from exc
    try:
        yield viewer
    finally:
        viewer.close()
        for thread in set(threading.enumerate()) - before:
            thread.join(timeout=CLOSE_TIMEOUT_S)
