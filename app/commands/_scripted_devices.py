"""Scripted teaching devices for a browser page (an init script; tests and ``bench teach``).

The W3C gamepad specification has no WebDriver hook, so a page is given devices
that a script drives: ``navigator.getGamepads`` returns one standard-mapping pad
(``window.__pad``: ``connect()``, ``set({axes: {i: v}, buttons: {i: 0|1}})`` returns
the input's time, ``calls`` the ``vibrationActuator`` effects played, each
``{t, type, duration, weakMagnitude, strongMagnitude}``), and ``navigator.hid``
hands out one 3Dconnexion SpaceMouse (``window.__hid``: ``translate(x, y, z)`` in raw
counts emits input report 1, three int16 LE; ``buttons(mask)`` report 3).
"""

from __future__ import annotations

__all__ = ["SCRIPTED_DEVICES"]

SCRIPTED_DEVICES = r"""
(() => {
  const buttons = Array.from({ length: 17 }, () => ({ pressed: false, touched: false, value: 0 }));
  const calls = [];
  const pad = {
    id: "Scripted gamepad (STANDARD GAMEPAD)", index: 0, connected: true, mapping: "standard",
    axes: [0, 0, 0, 0], buttons, timestamp: performance.now(),
    vibrationActuator: {
      type: "dual-rumble", effects: ["dual-rumble"],
      playEffect(type, params) {
        calls.push({ t: performance.now(), type, ...params });
        return Promise.resolve("complete");
      },
      reset() {
        calls.push({ t: performance.now(), type: "reset" });
        return Promise.resolve("complete");
      },
    },
  };
  let plugged = false;
  navigator.getGamepads = () => [plugged ? pad : null, null, null, null];
  window.__pad = {
    pad, calls,
    connect() { plugged = true; },
    set({ axes = {}, buttons: b = {} } = {}) {
      for (const [i, v] of Object.entries(axes)) pad.axes[Number(i)] = v;
      for (const [i, v] of Object.entries(b)) {
        buttons[Number(i)] = { pressed: !!v, touched: !!v, value: v ? 1 : 0 };
      }
      pad.timestamp = performance.now();
      return pad.timestamp;
    },
  };
  const listeners = [];
  const device = {
    vendorId: 0x256f, productId: 0xc635, productName: "Scripted SpaceMouse",
    opened: false, collections: [],
    async open() { this.opened = true; },
    async close() { this.opened = false; },
    addEventListener(type, fn) { if (type === "inputreport") listeners.push(fn); },
    removeEventListener(type, fn) {
      const i = listeners.indexOf(fn);
      if (i >= 0) listeners.splice(i, 1);
    },
  };
  const hid = {
    async requestDevice() { return [device]; },
    async getDevices() { return device.opened ? [device] : []; },
    addEventListener() {}, removeEventListener() {},
  };
  Object.defineProperty(navigator, "hid", { value: hid, configurable: true });
  window.__hid = {
    device,
    emit(reportId, bytes) {
      const data = new DataView(new Uint8Array(bytes).buffer);
      const e = { reportId, data, device, timeStamp: performance.now() };
      for (const fn of [...listeners]) fn(e);
      return e.timeStamp;
    },
    translate(x, y, z) {
      const b = new DataView(new ArrayBuffer(12));
      b.setInt16(0, x, true); b.setInt16(2, y, true); b.setInt16(4, z, true);
      return this.emit(1, new Uint8Array(b.buffer));
    },
    buttons(mask) { return this.emit(3, [mask, 0]); },
  };
})();
"""
