"""Three helmet push-buttons through gpiozero: debounced presses and long presses as records.

gpiozero runs its callbacks in its own threads (the pin factory's event thread); each edge is
handed to the asyncio loop with ``loop.call_soon_threadsafe`` and everything after that runs on
the loop. Debouncing is done here, in software, identically for every pin factory (MockPin
ignores gpiozero's ``bounce_time`` and lgpio's debounce has other semantics): after each edge
the button must stay at one level for ``bounce_s`` before the change counts. A settled press
starts the hold timer; a release before ``hold_s`` emits ``"press"``, staying down ``hold_s``
emits ``"hold"`` at once and the release after it emits nothing, so a long press is never also
a short one. What a hold *does* is the Selector's business (docs/devices.md lists the defaults).

Wiring: each button between its GPIO (BCM numbering) and GND, internal pull-up on.
"""

from __future__ import annotations

import asyncio
import contextlib
import logging
import os
import time
import warnings
from collections.abc import AsyncIterator, Mapping
from dataclasses import dataclass
from typing import Any

from uwbnav.drivers.base import Clock, RecordSource
from uwbnav.errors import ConfigError, DeviceError, DeviceNotFound
from uwbnav.records import BUTTONS, ButtonEvent

log = logging.getLogger(__name__)

DEFAULT_PINS: Mapping[str, int | str] = {"select": 17, "start": 27, "cancel": 22}
#: events waiting for a consumer; a user cannot press faster than a few a second, so 64 means
#: the consumer is stuck, and the oldest presses are the ones to forget
QUEUE_LEN = 64


@dataclass
class _ButtonState:
    level: bool = False  # last raw level reported (True = pressed)
    pressed: bool = False  # debounced state
    held: bool = False
    settle: asyncio.TimerHandle | None = None
    hold: asyncio.TimerHandle | None = None


class GpioButtonPanel(RecordSource):
    """Async source of :class:`~uwbnav.records.ButtonEvent` from gpiozero buttons.

    :param pins: button name (``select``/``start``/``cancel``) -> GPIO (17, ``"GPIO17"``, ``"BOARD11"``).
    :param bounce_s: how long a level must hold before it counts (contact bounce is < 10-20 ms).
    :param hold_s: how long a press lasts before it is a long press.
    :param pin_factory: a gpiozero pin factory (``MockFactory()`` in tests); ``None`` = gpiozero's
        default (``GPIOZERO_PIN_FACTORY``, lgpio on a Pi).
    """

    backend = "gpio"

    def __init__(
        self,
        pins: Mapping[str, int | str] = DEFAULT_PINS,
        *,
        bounce_s: float = 0.05,
        hold_s: float = 1.5,
        pin_factory: Any = None,
        clock: Clock = time.monotonic,
    ) -> None:
        super().__init__(clock=clock)
        unknown = sorted(set(pins) - set(BUTTONS))
        if unknown:
            raise ConfigError(f"[buttons] unknown button(s) {unknown}; known: {', '.join(BUTTONS)}")
        if not pins:
            raise ConfigError("[buttons] pins is empty")
        seen: dict[str, str] = {}
        for name, pin in pins.items():
            key = str(pin).upper().removeprefix("GPIO").removeprefix("BCM")
            if key in seen:
                raise ConfigError(f"[buttons] {name} and {seen[key]} are both on pin {pin}")
            seen[key] = name
        if not 0.0 <= bounce_s <= 0.5:
            raise ConfigError(f"[buttons] bounce_s must be within 0..0.5 s, got {bounce_s!r}")
        if hold_s <= bounce_s + 0.1:
            raise ConfigError(f"[buttons] hold_s ({hold_s!r}) must exceed bounce_s by more than 0.1 s")
        self.pins = dict(pins)
        self.bounce_s = bounce_s
        self.hold_s = hold_s
        self.pin_factory = pin_factory
        self._devices: dict[str, Any] = {}
        self._state: dict[str, _ButtonState] = {name: _ButtonState() for name in self.pins}
        self._loop: asyncio.AbstractEventLoop | None = None
        self._queue: asyncio.Queue[ButtonEvent | None] | None = None
        self._closed = False

    # -- gpiozero side (any thread) ---------------------------------------------------------------
    def _from_thread(self, name: str, level: bool) -> None:
        loop = self._loop
        if loop is None:
            return
        # RuntimeError: the loop is closing; a press during shutdown is nobody's business
        with contextlib.suppress(RuntimeError):
            loop.call_soon_threadsafe(self._edge, name, level)

    def _open(self) -> None:
        try:
            from gpiozero import Button  # hardware library: imported only when the panel is opened
            from gpiozero.exc import (
                BadPinFactory,
                GPIOPinInUse,
                GPIOZeroError,
                PinFactoryFallback,
                PinInvalidPin,
            )
        except ImportError as exc:
            raise DeviceNotFound(f"gpiozero is not installed: {exc}") from exc
        fix = (
            "on a Pi install python3-lgpio and set GPIOZERO_PIN_FACTORY=lgpio and LG_WD to a writable "
            "directory; on a PC use the sim buttons backend"
        )
        # gpiozero reports each pin library it skips as a warning on stderr; collect them so the
        # reasons go into our message or the log instead (a silent fallback is docs/devices.md)
        with warnings.catch_warnings(record=True) as skipped:
            warnings.simplefilter("always", PinFactoryFallback)
            try:
                for name, pin in self.pins.items():
                    btn = Button(pin, pull_up=True, bounce_time=None, pin_factory=self.pin_factory)
                    btn.when_pressed = lambda n=name: self._from_thread(n, True)
                    btn.when_released = lambda n=name: self._from_thread(n, False)
                    self._devices[name] = btn
            except BadPinFactory as exc:
                self._release()
                why = "; ".join(str(w.message) for w in skipped) or str(exc)
                raise DeviceNotFound(f"no GPIO pin factory works here ({why}); {fix}") from exc
            except ImportError as exc:
                # GPIOZERO_PIN_FACTORY names a library that is not installed (it raises, no fallback)
                self._release()
                chosen = os.environ.get("GPIOZERO_PIN_FACTORY", "the default")
                raise DeviceNotFound(f"GPIO pin factory {chosen!r} cannot be loaded ({exc}); {fix}") from exc
            except GPIOPinInUse as exc:
                self._release()
                raise DeviceError(f"[buttons] {name} pin {pin} is already in use: {exc}") from exc
            except (PinInvalidPin, ValueError) as exc:
                self._release()
                raise ConfigError(f"[buttons] {name} pin {pin!r} is not a usable GPIO: {exc}") from exc
            except GPIOZeroError as exc:
                self._release()
                raise DeviceError(f"[buttons] cannot open {name} on pin {pin}: {exc}") from exc
            except Exception as exc:
                # pin libraries raise their own types (lgpio.error when it cannot create its FIFO)
                self._release()
                raise DeviceError(
                    f"[buttons] cannot open {name} on pin {pin}: {type(exc).__name__}: {exc}; {fix}"
                ) from exc
        for w in skipped:
            log.warning("buttons: gpiozero %s", w.message)

    def _release(self) -> None:
        for btn in self._devices.values():
            with contextlib.suppress(Exception):
                btn.close()
        self._devices.clear()

    # -- loop side ------------------------------------------------------------------------------
    def _edge(self, name: str, level: bool) -> None:
        st = self._state[name]
        st.level = level
        if st.settle is not None:
            st.settle.cancel()
            st.settle = None
        self.health.count("edges")
        if self.bounce_s == 0:
            self._settle(name)
        else:
            assert self._loop is not None
            st.settle = self._loop.call_later(self.bounce_s, self._settle, name)

    def _settle(self, name: str) -> None:
        st = self._state[name]
        st.settle = None
        if st.level == st.pressed:
            self.health.count("bounces")
            return
        st.pressed = st.level
        if st.pressed:
            st.held = False
            assert self._loop is not None
            st.hold = self._loop.call_later(max(0.0, self.hold_s - self.bounce_s), self._hold, name)
            return
        if st.hold is not None:
            st.hold.cancel()
            st.hold = None
        if not st.held:
            self._emit(name, "press")

    def _hold(self, name: str) -> None:
        st = self._state[name]
        st.hold = None
        if st.pressed and not st.held:
            st.held = True
            self._emit(name, "hold")

    def _emit(self, name: str, action: str) -> None:
        q = self._queue
        if q is None or self._closed:
            return
        if q.full():
            with contextlib.suppress(asyncio.QueueEmpty):
                q.get_nowait()
            self.health.count("dropped")
        q.put_nowait(ButtonEvent(t=self.clock(), button=name, action=action))
        self.health.count(action)

    async def records(self) -> AsyncIterator[ButtonEvent]:
        if self._closed:
            return
        self._loop = asyncio.get_running_loop()
        self._queue = asyncio.Queue(maxsize=QUEUE_LEN + 1)
        self._open()
        self.health.state = "ok"
        self.health.detail = ", ".join(
            f"{n}=GPIO{p}" if isinstance(p, int) else f"{n}={p}" for n, p in self.pins.items()
        )
        try:
            while True:
                ev = await self._queue.get()
                if ev is None:
                    return
                yield ev
        finally:
            self._shutdown()

    def _shutdown(self) -> None:
        for st in self._state.values():
            for handle in (st.settle, st.hold):
                if handle is not None:
                    handle.cancel()
            st.settle = st.hold = None
        self._release()

    async def close(self) -> None:
        """Release the pins (so another process or test can use them); ends the iterator."""
        self._closed = True
        if self._queue is not None:
            if self._queue.full():
                self._queue.get_nowait()
            self._queue.put_nowait(None)
        self._shutdown()
        await super().close()
