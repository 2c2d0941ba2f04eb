"""Teleoperation devices behind one interface.

A :class:`Device` is polled once per 20 Hz control step and returns a :class:`Command`: a 7-D delta
action in [-1, 1] -- (dx, dy, dz, drx, dry, drz, gripper), TCP deltas in the world frame as the
environment expects, gripper > 0 closes -- plus an optional control *event*:

* ``"accept"``  -- save the current attempt as a demo (labelled by the task's success predicate) and
  start a new scene;
* ``"discard"`` -- throw the attempt away and start a new scene;
* ``"reset"``   -- restart the attempt from the same initial scene (the recorded steps are dropped);
* ``"quit"``    -- stop the session (the demos saved so far are kept).

Devices:

* :class:`KeyboardDevice` -- keys of MuJoCo's interactive viewer (``mujoco.viewer.launch_passive``
  with ``key_callback``), robosuite's key layout. See :data:`KEYMAP_HELP` / docs/teleoperation.md.
* :class:`SpaceMouseDevice` -- a 3Dconnexion SpaceMouse read through ``hidapi`` (optional dependency).
* :class:`ScriptDevice` -- a programmatic sequence of commands, so the whole recording path runs
  headless in tests.

The viewer's key callback reaches every device through :meth:`Device.on_key`, so accept / discard /
reset keys also work while a SpaceMouse drives the arm.
"""
from __future__ import annotations

import threading
import time
from collections import deque
from dataclasses import dataclass, field
from typing import Callable, Iterable

import numpy as np

from prism.errors import ConfigError, DeviceError

EVENTS = ("accept", "discard", "reset", "quit")

# GLFW key codes as delivered by mujoco.viewer's key_callback (letters are upper-case ASCII)
KEY_SPACE, KEY_ENTER, KEY_KP_ENTER, KEY_BACKSPACE, KEY_DELETE = 32, 257, 335, 259, 261

# (axis, sign) in the world frame; axis 0-2 translation, 3-5 rotation
TRANSLATION_KEYS = {"W": (1, +1), "S": (1, -1), "A": (0, -1), "D": (0, +1), "R": (2, +1), "F": (2, -1)}
ROTATION_KEYS = {"Z": (3, +1), "X": (3, -1), "T": (4, +1), "G": (4, -1), "C": (5, +1), "V": (5, -1)}
EVENT_KEYS = {KEY_ENTER: "accept", KEY_KP_ENTER: "accept", KEY_BACKSPACE: "discard", KEY_DELETE: "discard",
              ord("Q"): "reset"}

KEYMAP_HELP = """\
  w / s      move the gripper away from / towards the front camera (world +y / -y)
  a / d      move left / right in the front camera's view (world -x / +x)
  r / f      move up / down (world +z / -z)
  z / x      rotate about world x (+ / -)
  t / g      rotate about world y (+ / -)
  c / v      rotate about world z (+ / -)
  space      toggle the gripper (open <-> closed)
  Enter      accept: save the attempt (labelled by the success predicate), next scene
  Backspace  discard the attempt, next scene            (Delete works too)
  q          reset: restart the attempt from the same scene
  close the viewer window to stop; demos saved so far are kept"""


@dataclass
class Command:
    action: np.ndarray = field(default_factory=lambda: np.zeros(7))
    event: str | None = None

    def __post_init__(self):
        self.action = np.clip(np.asarray(self.action, dtype=np.float64).reshape(7), -1.0, 1.0)
        if self.event is not None and self.event not in EVENTS:
            raise ValueError(f"unknown event {self.event!r}; expected one of {EVENTS}")


class Device:
    """Base class: event queue, gripper toggle state, key routing. Subclasses implement ``_motion``."""

    name = "device"

    def __init__(self):
        self._events: deque[str] = deque()
        self._lock = threading.Lock()
        self.gripper_closed = False

    # lifecycle
    def start(self) -> None:
        """Acquire the hardware (no-op for keyboard/script)."""

    def close(self) -> None:
        """Release the hardware."""

    def reset(self) -> None:
        """A new attempt begins: open the gripper, clear pending motion."""
        self.gripper_closed = False

    def __enter__(self):
        self.start()
        return self

    def __exit__(self, *exc):
        self.close()
        return False

    # events
    def push_event(self, event: str) -> None:
        if event not in EVENTS:
            raise ValueError(f"unknown event {event!r}; expected one of {EVENTS}")
        with self._lock:
            self._events.append(event)

    def on_key(self, keycode: int) -> bool:
        """MuJoCo viewer key callback; handles the event keys. Returns True when the key was used."""
        ev = EVENT_KEYS.get(int(keycode))
        if ev is not None:
            self.push_event(ev)
            return True
        return False

    def _pop_event(self) -> str | None:
        with self._lock:
            return self._events.popleft() if self._events else None

    def _motion(self, state) -> np.ndarray:
        return np.zeros(6)

    def poll(self, state: dict | None = None) -> Command:
        """The command for this control step (``state``: the env's state dict for this env, optional)."""
        ev = self._pop_event()
        if ev is not None:
            return Command(np.r_[np.zeros(6), 1.0 if self.gripper_closed else -1.0], ev)
        return Command(np.r_[self._motion(state), 1.0 if self.gripper_closed else -1.0])


class KeyboardDevice(Device):
    """Keys of MuJoCo's viewer (press-and-hold via key auto-repeat; see :data:`KEYMAP_HELP`).

    MuJoCo reports key presses (and auto-repeats), not releases: each press keeps its axis moving for
    ``hold_s`` seconds, and the auto-repeat of a held key keeps extending it. ``pos_speed`` and
    ``rot_speed`` are the action magnitudes of a held key (1.0 = 5 cm or 0.5 rad per step).
    """

    name = "keyboard"

    def __init__(self, pos_speed: float = 0.3, rot_speed: float = 0.25, hold_s: float = 0.25,
                 toggle_debounce_s: float = 0.3, clock: Callable[[], float] = time.monotonic):
        super().__init__()
        self.pos_speed, self.rot_speed = float(pos_speed), float(rot_speed)
        self.hold_s, self.toggle_debounce_s = float(hold_s), float(toggle_debounce_s)
        self.clock = clock
        self._until = np.full(6, -np.inf)
        self._sign = np.zeros(6)
        self._last_toggle = -np.inf

    def reset(self) -> None:
        super().reset()
        self._until[:] = -np.inf
        self._sign[:] = 0.0

    def on_key(self, keycode: int) -> bool:
        if super().on_key(keycode):
            return True
        now = self.clock()
        if keycode == KEY_SPACE:
            if now - self._last_toggle >= self.toggle_debounce_s:   # auto-repeat must not flip it back
                self.gripper_closed = not self.gripper_closed
                self._last_toggle = now
            return True
        ch = chr(keycode).upper() if 0 < keycode < 0x110000 else ""
        hit = TRANSLATION_KEYS.get(ch) or ROTATION_KEYS.get(ch)
        if hit is None:
            return False
        axis, sign = hit
        with self._lock:
            self._until[axis] = now + self.hold_s
            self._sign[axis] = sign
        return True

    def _motion(self, state) -> np.ndarray:
        now = self.clock()
        with self._lock:
            active = self._until > now
            m = np.where(active, self._sign, 0.0)
        return m * np.r_[np.full(3, self.pos_speed), np.full(3, self.rot_speed)]


# ------------------------------------------------------------------------------------------ SpaceMouse
# (vendor id, product id) of 3Dconnexion devices (old Logitech-era ids and current ones)
SPACEMOUSE_IDS = (
    (0x046D, 0xC626), (0x046D, 0xC627), (0x046D, 0xC628), (0x046D, 0xC629), (0x046D, 0xC62B),
    (0x256F, 0xC62E), (0x256F, 0xC62F), (0x256F, 0xC631), (0x256F, 0xC632), (0x256F, 0xC635),
    (0x256F, 0xC652),
)


def _int16(lo: int, hi: int) -> int:
    v = lo | (hi << 8)
    return v - 65536 if v >= 32768 else v


def parse_spacemouse_report(data, state: dict) -> dict:
    """Update ``state`` ({"trans": (3,), "rot": (3,), "buttons": int}) from one HID report.

    Report 1 carries translation (x, y, z as little-endian int16; 13-byte reports of newer devices
    also carry rotation), report 2 rotation, report 3 the button bitmask (bit 0 left, bit 1 right).
    Raw device axes: x right, y towards the user, z down; values about +-350 at full deflection.
    """
    data = list(data or [])
    if not data:
        return state
    rid = data[0]
    if rid == 1 and len(data) >= 7:
        state["trans"] = np.array([_int16(data[1], data[2]), _int16(data[3], data[4]), _int16(data[5], data[6])], float)
        if len(data) >= 13:
            state["rot"] = np.array([_int16(data[7], data[8]), _int16(data[9], data[10]),
                                     _int16(data[11], data[12])], float)
    elif rid == 2 and len(data) >= 7:
        state["rot"] = np.array([_int16(data[1], data[2]), _int16(data[3], data[4]), _int16(data[5], data[6])], float)
    elif rid == 3 and len(data) >= 2:
        state["buttons"] = int(data[1])
    return state


def _import_hid():
    try:
        import hid  # hidapi (pip install hidapi)
    except ImportError as e:
        raise DeviceError(
            "SpaceMouse support needs the optional 'hidapi' package: pip install hidapi "
            "(or pip install 'prism-robot[spacemouse]'); on Linux also give your user read access to "
            "/dev/hidraw* (see docs/teleoperation.md)") from e
    return hid


class SpaceMouseDevice(Device):
    """A 3Dconnexion SpaceMouse through ``hidapi``: 6-DoF motion; left button toggles the gripper,
    right button resets the attempt. Accept / discard come from the viewer's keys (Enter / Backspace).

    ``axis_map``: for each PRISM world axis (x, y, z, rx, ry, rz), (raw index 0-5, sign) into the
    device's (x, y, z, rx, ry, rz); the default assumes you sit facing the scene as the front camera
    does (push away = world +y, push right = world +x, lift = world +z).
    """

    name = "spacemouse"
    DEFAULT_AXIS_MAP = ((0, +1), (1, -1), (2, -1), (4, -1), (3, -1), (5, -1))

    def __init__(self, vendor_id: int | None = None, product_id: int | None = None, pos_speed: float = 1.0,
                 rot_speed: float = 1.0, deadzone: float = 0.08, full_scale: float = 350.0,
                 axis_map=DEFAULT_AXIS_MAP):
        super().__init__()
        self.vendor_id, self.product_id = vendor_id, product_id
        self.pos_speed, self.rot_speed = float(pos_speed), float(rot_speed)
        self.deadzone, self.full_scale = float(deadzone), float(full_scale)
        self.axis_map = tuple(axis_map)
        self._raw = {"trans": np.zeros(3), "rot": np.zeros(3), "buttons": 0}
        self._dev = None
        self._thread = None
        self._stop = threading.Event()
        self._prev_buttons = 0

    def start(self) -> None:
        hid = _import_hid()
        ids = [(self.vendor_id, self.product_id)] if self.vendor_id else list(SPACEMOUSE_IDS)
        present = {(d["vendor_id"], d["product_id"]) for d in hid.enumerate()}
        found = [i for i in ids if i in present]
        if not found:
            raise DeviceError("no 3Dconnexion SpaceMouse found (hid.enumerate() lists none of the known "
                              "vendor/product ids); is it plugged in and readable (/dev/hidraw* permissions)?")
        vid, pid = found[0]
        try:
            if hasattr(hid, "device"):
                dev = hid.device()
                dev.open(vid, pid)
                dev.set_nonblocking(False)
            else:  # the 'hid' ctypes package
                dev = hid.Device(vid, pid)
        except (OSError, IOError) as e:
            raise DeviceError(f"cannot open SpaceMouse {vid:04x}:{pid:04x}: {e} (check /dev/hidraw* permissions)") from e
        self._dev = dev
        self._stop.clear()
        self._thread = threading.Thread(target=self._reader, daemon=True, name="spacemouse")
        self._thread.start()

    def _reader(self) -> None:
        while not self._stop.is_set():
            try:
                data = self._dev.read(13, 50)      # both hidapi and 'hid' take (size, timeout_ms)
            except TypeError:
                data = self._dev.read(13)
            except (OSError, IOError, ValueError):
                break
            if data:
                with self._lock:
                    parse_spacemouse_report(data, self._raw)
                    self._handle_buttons()

    def _handle_buttons(self) -> None:
        b, prev = self._raw["buttons"], self._prev_buttons
        pressed = b & ~prev
        if pressed & 1:
            self.gripper_closed = not self.gripper_closed
        if pressed & 2:
            self._events.append("reset")
        self._prev_buttons = b

    def feed(self, report) -> None:
        """Inject one raw HID report (what the reader thread does; used by tests)."""
        with self._lock:
            parse_spacemouse_report(report, self._raw)
            self._handle_buttons()

    def _motion(self, state) -> np.ndarray:
        with self._lock:
            raw = np.r_[self._raw["trans"], self._raw["rot"]] / self.full_scale
        raw = np.clip(raw, -1.0, 1.0)
        raw = np.where(np.abs(raw) < self.deadzone, 0.0, (np.abs(raw) - self.deadzone) / (1 - self.deadzone) * np.sign(raw))
        out = np.array([s * raw[i] for i, s in self.axis_map])
        return out * np.r_[np.full(3, self.pos_speed), np.full(3, self.rot_speed)]

    def reset(self) -> None:
        super().reset()

    def close(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=1.0)
        if self._dev is not None:
            try:
                self._dev.close()
            except Exception:
                pass
            self._dev = None


# ------------------------------------------------------------------------------------------ scripted
class ScriptDevice(Device):
    """A programmatic operator: a sequence of commands, one consumed per poll.

    Items: a :class:`Command`; an array-like of 7 numbers (an action); an event name ("accept",
    "discard", "reset", "quit"); or a callable ``f(state) -> item`` (state: the env's state for this
    env). When the sequence is exhausted the device returns "quit".
    """

    name = "script"

    def __init__(self, commands: Iterable):
        super().__init__()
        self._items = iter(commands)
        self.num_polled = 0

    @classmethod
    def from_actions(cls, actions, then: str | None = "accept") -> "ScriptDevice":
        items = [np.asarray(a, float) for a in np.asarray(actions)]
        return cls(items + ([then] if then else []))

    def poll(self, state: dict | None = None) -> Command:
        ev = self._pop_event()
        if ev is not None:
            return Command(np.zeros(7), ev)
        self.num_polled += 1
        try:
            item = next(self._items)
        except StopIteration:
            return Command(np.zeros(7), "quit")
        if callable(item):
            item = item(state)
        if isinstance(item, Command):
            return item
        if isinstance(item, str):
            return Command(np.zeros(7), item)
        return Command(np.asarray(item, float))


def make_device(name: str, **kwargs) -> Device:
    """``"keyboard"`` | ``"spacemouse"`` -> a device (not started)."""
    if name == "keyboard":
        return KeyboardDevice(**kwargs)
    if name == "spacemouse":
        return SpaceMouseDevice(**kwargs)
    raise ConfigError(f"unknown teleoperation device {name!r}; expected 'keyboard' or 'spacemouse'")


__all__ = ["Command", "Device", "DeviceError", "KeyboardDevice", "SpaceMouseDevice", "ScriptDevice", "EVENTS",
           "KEYMAP_HELP", "make_device", "parse_spacemouse_report"]
