/*
 * pidob explorer: the closed-loop cockpit. As the gains move it simulates the design's runs
 * (PidobSim: the nominal run, and the run with the observer's inertia error eps when eps is not
 * zero, as the report does), analyses each axis's linearised loop (PidobLoop), fills the loop
 * readouts, judges the simulation and loop requirements, and draws the time responses and the
 * closed-loop poles (PidobCockpitCharts). Work is deferred to a timer so that a slider drag
 * stays responsive; ``body[data-cockpit]`` counts the finished updates.
 */
(function () {
  "use strict";

  const M = window.PidobMath;
  const SIM = window.PidobSim;
  const LOOP = window.PidobLoop;

  let data = null;
  let cockpit = null;
  let state = null;
  let timer = 0;
  let finished = 0;
  const latest = { key: null, runs: null, loops: null, gains: null };
  const cache = new Map();

  const $ = (selector) => document.querySelector(selector);

  function gainsOf(current) {
    const k1 = [];
    const k2 = [];
    for (let axis = 0; axis < 3; axis++) {
      const [a, b] = M.scaledGains(current.law, current.rho, current.k1Base[axis], current.k2Base[axis]);
      k1.push(a);
      k2.push(b);
    }
    return { k1: k1, k2: k2 };
  }

  function loopParameters(axis, k1, k2) {
    const loop = cockpit.loop;
    return {
      inertia: loop.inertia[axis],
      alphaOdd: loop.alpha_odd[axis],
      alphaEven: loop.alpha_even[axis],
      k1: k1,
      k2: k2,
      epsilon: 0,
      motorTimeConstant: loop.motor_time_constant,
      samplePeriod: loop.sample_period,
      gyroStd: loop.gyro_std,
      noiseStep: loop.noise_step,
    };
  }

  function memo(key, compute) {
    if (!cache.has(key)) {
      if (cache.size > 64) {
        cache.delete(cache.keys().next().value);
      }
      cache.set(key, compute());
    }
    return cache.get(key);
  }

  /** Loop analysis of each axis (axes with the same parameters are analysed once). */
  function analyseLoops(gains) {
    return [0, 1, 2].map((axis) => {
      const p = loopParameters(axis, gains.k1[axis], gains.k2[axis]);
      const key = "loop|" + JSON.stringify(p);
      if (cockpit.loop.linearisable === false) {
        return { stable: null, reason: "the sign switching law has no linearisation at z2 = 0", poles: [] };
      }
      return memo(key, () => LOOP.analyseLoop(p));
    });
  }

  function validGains(gains) {
    return gains.k1.every((v) => Number.isFinite(v)) && gains.k2.every((v) => Number.isFinite(v));
  }

  /** The runs of a gain set: nominal, and with the observer inertia error eps when it is set. */
  function simulateRuns(gains, epsilon) {
    const spec = cockpit.simulation;
    if (!validGains(gains)) {
      return null;
    }
    const run = (eps) =>
      memo(`sim|${gains.k1}|${gains.k2}|${eps}`, () =>
        SIM.simulate(spec, { k1: gains.k1, k2: gains.k2, epsilon: eps, points: 1200 }),
      );
    const runs = { nominal: run([0, 0, 0]) };
    if (epsilon.some((value) => value !== 0)) {
      runs.mismatch = run(epsilon.slice());
    }
    return runs;
  }

  function schedule(current) {
    state = current;
    if (timer) {
      return;
    }
    timer = window.setTimeout(() => {
      timer = 0;
      compute();
    }, 15);
  }

  function compute() {
    const gains = gainsOf(state);
    latest.gains = gains;
    latest.runs = simulateRuns(gains, state.epsilon);
    latest.loops = analyseLoops(gains);
    latest.key = JSON.stringify([gains, state.epsilon]);
    if (window.PidobCandidates) {
      window.PidobCandidates.refresh((candidate) => ({
        runs: simulateRuns(candidate, state.epsilon),
        loops: analyseLoops(candidate),
      }));
    }
    render();
    if (window.PidobExplorer) {
      window.PidobExplorer.renderRequirements();
    }
    if (window.PidobCockpitCharts) {
      window.PidobCockpitCharts.update(state, latest, cockpit);
    }
    finished += 1;
    document.body.dataset.cockpit = String(finished);
  }

  // ------------------------------------------------------------ requirement values
  function gainMarginFactor(gm) {
    return gm > 0 ? Math.max(gm, 1 / gm) : NaN;
  }

  const LOOP_VALUES = {
    phase_margin: (loop) => loop.phase_margin,
    gain_margin: (loop) => gainMarginFactor(loop.gain_margin),
    delay_margin: (loop) => loop.delay_margin,
    sensitivity_peak: (loop) => loop.sensitivity_peak,
    epsilon_stable: (loop) => loop.epsilon_stable,
  };

  /** The toolbox's rule for one value (M.judge), with measured intervals that must cover. */
  function judgeValue(value, requirement) {
    if (requirement.direction === "interval" && Array.isArray(value)) {
      if (value.some((item) => Number.isNaN(item))) {
        return "not evaluated";
      }
      return value[0] <= requirement.limit[0] && requirement.limit[1] <= value[1] ? "pass" : "fail";
    }
    return M.judge(value, requirement.limit, requirement.direction);
  }

  /** Verdict cell of a simulation or loop requirement on one axis; null for other bases. */
  function requirementCell(requirement, axis) {
    if (requirement.basis !== "simulation" && requirement.basis !== "loop") {
      return null;
    }
    if (!latest.key || latest.key !== JSON.stringify([gainsOf(state), state.epsilon])) {
      return { outcome: "not evaluated", value: null, text: "…", title: "computing" };
    }
    if (requirement.basis === "loop") {
      const loop = latest.loops[axis];
      if (!loop.stable) {
        const why = loop.stable === null ? loop.reason : `the loop is unstable: ${loop.reason}`;
        return { outcome: "not evaluated", value: null, text: "unstable", title: `not evaluated: ${why}` };
      }
      const value = LOOP_VALUES[requirement.metric](loop);
      const outcome = judgeValue(value, requirement);
      return { outcome: outcome, value: value, text: formatValue(value), title: `${requirement.label} ${requirement.limit_text}` };
    }
    if (!latest.runs) {
      return { outcome: "not evaluated", value: null, text: "—", title: "not evaluated: no finite gains" };
    }
    const outcomes = [];
    let worst = null;
    const missing = [];
    for (const [label, run] of Object.entries(latest.runs)) {
      const value = run.metrics[requirement.metric][axis];
      const outcome = M.judge(value, requirement.limit, requirement.direction);
      outcomes.push(outcome);
      if (outcome === "not evaluated") {
        missing.push(run.diverged ? `${label} run diverged (${run.divergence.reason})` : `${label}: no finite value`);
      } else if (worst === null || (requirement.direction === "min" ? value < worst : value > worst)) {
        worst = value;
      }
    }
    let outcome = "pass";
    if (outcomes.includes("fail")) {
      outcome = "fail";
    } else if (outcomes.includes("not evaluated")) {
      outcome = "not evaluated";
    }
    const runs = Object.keys(latest.runs).join(" and ");
    const title =
      outcome === "not evaluated"
        ? `not evaluated: ${missing.join("; ")}`
        : `${requirement.label} ${requirement.limit_text}, worst of the ${runs} runs`;
    return {
      outcome: outcome,
      value: outcome === "not evaluated" ? null : worst,
      text: outcome === "not evaluated" ? (missing.some((m) => m.includes("diverged")) ? "diverged" : "—") : formatValue(worst),
      title: title,
    };
  }

  // ------------------------------------------------------------ readouts
  function formatValue(value) {
    const format = window.PidobExplorer ? window.PidobExplorer.formatNumber : (v) => String(v);
    if (Array.isArray(value)) {
      const end = (v) => (v === Infinity ? "∞" : v === -Infinity ? "−∞" : format(v));
      return `(${end(value[0])}, ${end(value[1])})`;
    }
    if (value === Infinity) {
      return "∞";
    }
    return format(value);
  }

  function plain(value) {
    if (Array.isArray(value)) {
      return value.map(plain);
    }
    return value === null || value === undefined || !Number.isFinite(value) ? (value === Infinity ? "inf" : null) : value;
  }

  function setCell(quantity, axis, value, text, title) {
    const cell = $(`td[data-quantity="${quantity}"][data-axis="${data.axes[axis]}"]`);
    if (!cell) {
      return;
    }
    cell.dataset.value = JSON.stringify(plain(value));
    cell.textContent = text === undefined ? formatValue(value) : text;
    cell.title = title || "";
  }

  const LOOP_ROWS = [
    "gain_margin",
    "phase_margin",
    "crossover_frequency",
    "delay_margin",
    "sensitivity_peak",
    "complementary_peak",
  ];

  function render() {
    for (let axis = 0; axis < 3; axis++) {
      const loop = latest.loops[axis];
      const stableCell = $(`td[data-quantity="loop_stable"][data-axis="${data.axes[axis]}"]`);
      if (stableCell) {
        stableCell.dataset.value = JSON.stringify(loop.stable);
        stableCell.textContent = loop.stable ? "stable" : loop.stable === null ? "—" : "unstable";
        stableCell.title = loop.reason || "";
        stableCell.classList.toggle("flag-fail", loop.stable === false);
        stableCell.classList.toggle("flag-pass", loop.stable === true);
      }
      const reason = $(`[data-quantity="loop_reason"][data-axis="${data.axes[axis]}"]`);
      if (reason) {
        reason.textContent = loop.stable === false ? `${data.axes[axis]}: unstable, ${loop.reason}` : "";
      }
      for (const key of LOOP_ROWS) {
        setCell(`loop_${key}`, axis, loop.stable ? loop[key] : null);
      }
      setCell("loop_epsilon_stable", axis, loop.stable ? loop.epsilon_stable : null, loop.stable ? formatValue(loop.epsilon_stable) : "—");
      const noise = loop.stable ? loop.estimate_noise_rms : null;
      setCell(
        "estimate_noise_rms",
        axis,
        noise,
        cockpit.loop.gyro_std > 0 ? formatValue(noise) : "no gyro noise",
        cockpit.loop.gyro_std > 0 ? `RMS of d̂ from white gyro noise σ = ${cockpit.loop.gyro_std} rad/s per sample` : "",
      );
      for (const name of ["nominal", "mismatch"]) {
        const run = latest.runs ? latest.runs[name] : null;
        const late = run ? run.metrics.max_error_after_transient[axis] : null;
        const text = !run ? "—" : run.diverged ? "diverged" : formatValue(late);
        setCell(`late_error_${name}`, axis, late, text, run && run.diverged ? run.divergence.reason : "");
      }
      const nominal = latest.runs ? latest.runs.nominal : null;
      setCell("settling_time_nominal", axis, nominal ? nominal.metrics.settling_time[axis] : null);
      setCell("peak_torque_nominal", axis, nominal ? nominal.metrics.peak_torque[axis] : null);
    }
    const status = $("#sim-status");
    if (status) {
      const parts = [];
      if (latest.runs) {
        for (const [name, run] of Object.entries(latest.runs)) {
          if (run.diverged) {
            parts.push(`${name} run diverged at t = ${run.divergence.time.toPrecision(3)} s: ${run.divergence.reason}`);
          }
        }
      } else {
        parts.push("no run: the gains are not finite numbers");
      }
      status.textContent = parts.join(" · ");
      status.dataset.value = JSON.stringify(parts);
    }
  }

  // ------------------------------------------------------------ inputs
  function syncEpsilon(except) {
    data.axes.forEach((axisName, axis) => {
      for (const role of ["slider", "number"]) {
        const input = $(`input[data-quantity="epsilon"][data-role="${role}"][data-axis="${axisName}"]`);
        if (input && input !== except) {
          input.value = String(Number(state.epsilon[axis].toPrecision(6)));
        }
      }
    });
  }

  function bindEpsilon(update) {
    data.axes.forEach((axisName, axis) => {
      for (const role of ["slider", "number"]) {
        const input = $(`input[data-quantity="epsilon"][data-role="${role}"][data-axis="${axisName}"]`);
        input.addEventListener("input", () => {
          const value = Number(input.value);
          const ok = input.value.trim() !== "" && Number.isFinite(value) && value > -1;
          input.classList.toggle("invalid", !ok);
          if (ok) {
            state.epsilon[axis] = value;
            syncEpsilon(input);
            update();
          }
        });
      }
    });
    syncEpsilon(null);
  }

  function init(payload, current, update) {
    data = payload;
    cockpit = payload.cockpit;
    state = current;
    state.epsilon = cockpit.simulation.mismatch_epsilon.slice();
    bindEpsilon(update);
    if (window.PidobCockpitCharts) {
      window.PidobCockpitCharts.init(payload, current);
    }
  }

  window.PidobCockpit = Object.freeze({
    init: init,
    schedule: schedule,
    requirementCell: requirementCell,
    gainsOf: gainsOf,
    analyseLoops: analyseLoops,
    latest: () => latest,
    computeNow: () => {
      if (timer) {
        window.clearTimeout(timer);
        timer = 0;
      }
      compute();
    },
  });
})();
