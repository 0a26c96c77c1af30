"""Spin of the population view: the browser-side rotation, linked to a frame slider.

Spinning runs on the browser's animation clock (the action's ``timeScale``): no message
passes per frame. Stepping a slider from a timer instead sent each step to the kernel
three times (timer, slider, action), and on software WebGL every kernel message costs the
page a composite for the kernel's busy/idle status: 16 figures spun at 7.7 frames/s that
way and at 17 on the clock alone.
"""

from __future__ import annotations

import time

import numpy as np
import pythreejs as p3
from ipywidgets import jslink

from ._coalesce import _running_loop
from ._layout import FRAMES, IDLE_S, RETIRE_S, SPIN_FPS, spin_quaternions


class _SpinMixin:
    """The rotation half of :class:`~humevo.widgets._three.PopulationView`: one
    ``AnimationAction`` turns every cell, its time ``jslink``-ed to frame sliders; the
    kernel starts the browser's render loop when the spin moves and pauses it when still.
    It uses the view's cells and root group, which ``PopulationView.__init__`` makes."""

    def link_frame(self, source) -> None:
        """``jslink`` an integer widget (frame 1..FRAMES) to the spin of every figure."""
        self._time_sources.append(source)
        if self.action is not None:
            self._time_links.append(jslink((source, "value"), (self.action, "time")))
        source.observe(self._on_frame_change, names=["value"])

    def spin(self, on: bool = True) -> None:
        """Turn every figure continuously (``on``) or stop where the browser has them.

        The browser's animation clock advances the rotation; the kernel only starts and
        stops it. Moving a frame slider afterwards turns the figures to its frame again.
        """
        self._spin_on = bool(on)
        if self.action is None:
            return
        self.action.timeScale = SPIN_FPS if self._spin_on else 0.0
        if self._spin_on:
            if not self._playing:
                self.start_animation()
        else:  # still: the render loop pauses once idle
            self._frame_changed_at = time.monotonic()
            self._schedule_idle_check(IDLE_S)

    @property
    def spinning_on_clock(self) -> bool:
        """The figures turn on the browser's clock (:meth:`spin`)."""
        return self._spin_on

    def _on_frame_change(self, change) -> None:
        # The browser applies frames itself; the kernel only starts its render loop when
        # the rotation starts moving and pauses it once the rotation has been still for
        # IDLE_S (the loop redraws every frame, a whole CPU core on software WebGL).
        self._frame_changed_at = time.monotonic()
        if not self._playing and self.action is not None:
            self.start_animation()
        self._schedule_idle_check(IDLE_S)

    def _schedule_idle_check(self, delay: float) -> None:
        loop = _running_loop()
        if loop is None:  # no event loop (plain Python, tests): the loop keeps running
            return
        if self._idle_handle is not None:
            self._idle_handle.cancel()
        self._idle_handle = loop.call_later(delay, self._pause_when_idle)

    def _pause_when_idle(self) -> None:
        self._idle_handle = None
        still = time.monotonic() - self._frame_changed_at
        if still < IDLE_S:
            self._schedule_idle_check(IDLE_S - still)
        elif self._playing and self.action is not None and not self.spinning_on_clock:
            self.action.pause()
            self._playing = False
            self.set_spinning(False)

    def start_animation(self) -> None:
        """Start the browser-side loop that applies the animation time to the figures."""
        if self.action is not None:
            self.set_spinning(True)
            self.action.play()
            self._playing = True

    def set_spinning(self, spinning: bool) -> None:
        """Draw the spin's lighter figures (``True``) or the full ones (see ``_cell``)."""
        spinning = bool(spinning)
        if spinning == self._spinning:
            return
        self._spinning = spinning
        new, old = ((self._spin_materials, self._materials) if spinning
                    else (self._materials, self._spin_materials))
        with self.batch():  # one frame: the new set shown, the old one hidden
            # the spin meshes hold their geometry only while spinning (see _cell)
            for cell in self._cells[: self._count]:
                cell.show_spin(spinning)
            for material in dict.fromkeys(new.values()):
                material.visible = True
            for material in dict.fromkeys(old.values()):
                material.visible = False

    @property
    def spinning(self) -> bool:
        """The spin's lighter figures are drawn."""
        return self._spinning

    def _retire(self, widgets) -> None:
        """Close ``widgets`` after :data:`RETIRE_S` (at once without an event loop)."""
        loop = _running_loop()
        if loop is None:
            for widget in widgets:
                widget.close()
            return
        loop.call_later(RETIRE_S, lambda: [widget.close() for widget in widgets])

    def _rebuild_animation(self) -> None:
        for link in self._time_links:
            link.unlink()
        self._time_links = []
        if self.action is not None:
            # Close the old animation: left open, its models keep listening to the
            # population in the browser and relay every change of every figure. Not at
            # once: the browser may still be making those models (a view that grows
            # twice in a row), and a model closed under a model being made is "widget
            # model not found" in the page's console.
            self.action.stop()
            clip = self.action.clip
            self._retire((self.action, self._mixer, *clip.tracks, clip))
        times = np.arange(1, FRAMES + 2, dtype=np.float32)
        values = spin_quaternions(times)
        tracks = [
            p3.QuaternionKeyframeTrack(name=f"cell{i}.quaternion", times=times, values=values)
            for i in range(len(self._cells))
        ]
        clip = p3.AnimationClip(tracks=tracks, duration=float(FRAMES + 1))
        # The action binds its tracks under its local root (the population); the mixer's
        # own root is a quiet object outside the scene, so that the mixer does not relay
        # the population's changes in the browser a second time.
        if getattr(self, "_mixer_root", None) is None:
            self._mixer_root = p3.Object3D(name="spin-mixer-root")
        self._mixer = p3.AnimationMixer(self._mixer_root)
        start = float(self._time_sources[0].value) if self._time_sources else 1.0
        self.action = p3.AnimationAction(
            self._mixer, clip, self.root, timeScale=SPIN_FPS if self.spinning_on_clock else 0.0,
            time=start, clampWhenFinished=True
        )
        for source in self._time_sources:
            self._time_links.append(jslink((source, "value"), (self.action, "time")))
        if self._playing:
            self.start_animation()
