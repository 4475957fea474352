/*
 * pidob explorer: when a simulated run has diverged, with the rule of pidob_design.sim.divergence
 * (non-finite state, state limit, gimbal lock, attitude envelope, torque limit, exponential
 * growth of the late error over consecutive windows), one run at a time, for explorer_sim.js.
 */
(function (root) {
  "use strict";

  const GIMBAL_STOP = (89.5 * Math.PI) / 180;
  const CAUSES = [
    "non-finite state",
    "state limit",
    "gimbal lock",
    "attitude envelope",
    "torque limit",
    "exponential growth",
  ];

  function createMonitor(spec, columnAxes) {
    const rule = spec.divergence;
    const late = spec.duration - spec.transient;
    return {
      rule: rule,
      columnAxes: columnAxes,
      diverged: false,
      time: NaN,
      cause: null,
      axis: -1,
      column: -1,
      value: NaN,
      window: Number.isFinite(late) && late > 0 ? late / rule.growth_windows : 0,
      windowIndex: -1,
      peak: [0, 0, 0],
      history: [],
      closed: 0,
    };
  }

  function record(monitor, t, cause, axis, value, column) {
    monitor.diverged = true;
    monitor.time = t;
    monitor.cause = CAUSES[cause];
    monitor.axis = axis;
    monitor.value = value;
    monitor.column = column;
  }

  function checkState(monitor, spec, t, x) {
    if (monitor.diverged) {
      return false;
    }
    const limit = monitor.rule.state_limit;
    for (let i = 0; i < x.length; i++) {
      if (!Number.isFinite(x[i])) {
        record(monitor, t, 0, monitor.columnAxes[i], x[i], i);
        return true;
      }
    }
    for (let i = 0; i < x.length; i++) {
      if (Math.abs(x[i]) > limit) {
        record(monitor, t, 1, monitor.columnAxes[i], x[i], i);
        return true;
      }
    }
    if (spec.kinematics === "full" && Math.abs(x[1]) >= GIMBAL_STOP) {
      record(monitor, t, 2, 1, x[1], 1);
      return true;
    }
    for (let i = 0; i < 2; i++) {
      if (Math.abs(x[i]) > monitor.rule.attitude_limit) {
        record(monitor, t, 3, i, x[i], i);
        return true;
      }
    }
    return false;
  }

  function closeWindow(monitor, spec, t) {
    const rule = monitor.rule;
    monitor.history.push(monitor.peak.slice());
    if (monitor.history.length > rule.growth_run + 1) {
      monitor.history.shift();
    }
    monitor.closed += 1;
    if (monitor.closed <= rule.growth_run || monitor.diverged) {
      return false;
    }
    const peaks = monitor.history;
    for (let axis = 0; axis < 3; axis++) {
      let growing = peaks[0][axis] > 0;
      for (let step = 1; step <= rule.growth_run; step++) {
        growing = growing && peaks[step][axis] >= rule.growth_factor * peaks[step - 1][axis];
      }
      growing = growing && peaks[peaks.length - 1][axis] > spec.band;
      if (growing) {
        record(monitor, t, 5, axis, peaks[peaks.length - 1][axis], -1);
        return true;
      }
    }
    return false;
  }

  function observe(monitor, spec, t, x, torque) {
    let found = false;
    const limit = monitor.rule.torque_limit;
    if (limit && !monitor.diverged) {
      for (let i = 0; i < 3; i++) {
        if (Math.abs(torque[i]) > limit[i] * (1 + monitor.rule.torque_tolerance)) {
          record(monitor, t, 4, i, torque[i], -1);
          found = true;
          break;
        }
      }
    }
    if (monitor.window > 0 && t >= spec.transient) {
      const index = Math.min(Math.floor((t - spec.transient) / monitor.window), monitor.rule.growth_windows - 1);
      if (index !== monitor.windowIndex) {
        if (monitor.windowIndex >= 0) {
          found = closeWindow(monitor, spec, t) || found;
        }
        monitor.windowIndex = index;
        monitor.peak = [0, 0, 0];
      }
      for (let i = 0; i < 3; i++) {
        const error = Math.abs(spec.target[i] - x[i]);
        if (!Number.isNaN(error)) {
          monitor.peak[i] = Number.isNaN(monitor.peak[i]) ? error : Math.max(monitor.peak[i], error);
        }
      }
    }
    return found;
  }

  function finishMonitor(monitor, spec, t) {
    if (monitor.windowIndex < 0) {
      return false;
    }
    monitor.windowIndex = -1;
    return closeWindow(monitor, spec, t);
  }

  const AXIS_NAMES = ["roll", "pitch", "yaw"];
  const SYMBOLS = ["φ", "θ", "ψ"];

  function describe(monitor) {
    const axis = monitor.axis >= 0 && monitor.axis < 3 ? AXIS_NAMES[monitor.axis] : "rotor";
    const value = Math.abs(monitor.value);
    switch (monitor.cause) {
      case "attitude envelope":
        return `|${SYMBOLS[monitor.axis]}| = ${value.toPrecision(3)} rad left the attitude envelope ` +
          `|φ|, |θ| ≤ ${monitor.rule.attitude_limit.toPrecision(4)} rad`;
      case "torque limit":
        return `|τ ${axis}| = ${value.toPrecision(3)} N·m exceeded the deliverable ` +
          `${monitor.rule.torque_limit[monitor.axis].toPrecision(3)} N·m (${monitor.rule.torque_limit_source})`;
      case "exponential growth":
        return `the late attitude error of ${axis} grew by ≥ ${monitor.rule.growth_factor}× over ` +
          `${monitor.rule.growth_run} consecutive ${monitor.window.toPrecision(3)} s windows`;
      case "gimbal lock":
        return "gimbal lock: |θ| reached 89.5°";
      case "state limit":
        return `a state of ${axis} exceeded ${monitor.rule.state_limit}`;
      default:
        return `a state of ${axis} became non-finite`;
    }
  }

  root.PidobDivergence = Object.freeze({
    createMonitor: createMonitor,
    checkState: checkState,
    observe: observe,
    finishMonitor: finishMonitor,
    describe: describe,
  });
})(typeof window !== "undefined" ? window : globalThis);
