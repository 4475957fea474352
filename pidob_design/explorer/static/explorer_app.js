/*
 * pidob explorer: page state, inputs, readouts, requirement verdicts and the TOML block.
 * The numbers come from PidobMath (explorer_math.js); the plots from PidobCharts.
 */
(function () {
  "use strict";

  const M = window.PidobMath;
  const data = JSON.parse(document.getElementById("pidob-explorer-data").textContent);
  const AXES = data.axes;

  const LAW_FORMULAS = {
    linear: "k1 = ρ·k1⁰,  k2 = ρ·k2⁰   (paper eq. 5)",
    "high-gain": "k1 = ρ·k1⁰,  k2 = ρ²·k2⁰",
    bandwidth: "ωo = ρ·√k2⁰,  k1 = 2ωo,  k2 = ωo²   (k1⁰ unused)",
  };

  const state = {
    linked: data.linked,
    k1Base: data.gains.k1_base.slice(),
    k2Base: data.gains.k2_base.slice(),
    law: data.gains.law,
    rho: data.gains.rho,
    bZeta: data.b_zeta.values.slice(),
    ts: data.ts.value,
    plotAxis: 0,
    analysis: [],
  };

  const $ = (selector, rootNode) => (rootNode || document).querySelector(selector);
  const $$ = (selector, rootNode) => Array.from((rootNode || document).querySelectorAll(selector));

  function quantityInput(quantity, role, axis) {
    let selector = `input[data-quantity="${quantity}"][data-role="${role}"]`;
    if (axis !== undefined) {
      selector += `[data-axis="${axis}"]`;
    }
    return $(selector);
  }

  /** Short, readable number: 4 significant digits, exponent form outside [1e-3, 1e5). */
  function formatNumber(value, digits) {
    if (value === null || value === undefined || !Number.isFinite(value)) {
      return "—";
    }
    const sig = digits || 4;
    const size = Math.abs(value);
    if (value !== 0 && (size >= 1e5 || size < 1e-3)) {
      const [mantissa, exponent] = value.toExponential(sig - 1).split("e");
      return `${mantissa}e${Number(exponent)}`.replace(/-/g, "−");
    }
    return String(Number(value.toPrecision(sig))).replace(/-/g, "−");
  }

  function formatInputValue(value) {
    return String(Number(value.toPrecision(6)));
  }

  function formatPoles(poles) {
    const [[re1, im1], [re2, im2]] = poles;
    if (im1 !== 0) {
      return `${formatNumber(re1)} ± ${formatNumber(Math.abs(im1))}j`;
    }
    return `${formatNumber(re1)}, ${formatNumber(re2)}`;
  }

  /** TOML literal of a float rounded to 4 significant digits, always with a '.' or exponent. */
  function tomlNumber(value) {
    const rounded = Number(value.toPrecision(4));
    if (Number.isInteger(rounded) && Math.abs(rounded) < 1e15) {
      return rounded.toFixed(1);
    }
    return String(rounded);
  }

  function tomlVector(values) {
    if (values.every((item) => item === values[0])) {
      return tomlNumber(values[0]);
    }
    return `[${values.map(tomlNumber).join(", ")}]`;
  }

  function effectiveGains(axis) {
    return M.scaledGains(state.law, state.rho, state.k1Base[axis], state.k2Base[axis]);
  }

  function requirementValue(requirement, axis, result) {
    const value = result[requirement.quantity];
    return value === null || value === undefined ? null : value;
  }

  /**
   * The verdict of one requirement on one axis from the live analysis, by the toolbox's rule
   * (M.judge): "pass", "fail", or "not evaluated" (no value: an unstable observer, or a
   * requirement the page cannot compute, which the report checks on its own basis).
   */
  function verdict(requirement, result) {
    if (!requirement.evaluable || !result.stable) {
      return "not evaluated";
    }
    return M.judge(requirementValue(requirement, 0, result), requirement.limit, requirement.direction);
  }

  const BADGE_CLASS = { pass: "pass", fail: "fail", "not evaluated": "na" };

  function analyse() {
    state.analysis = AXES.map((_, axis) => {
      const [k1, k2] = effectiveGains(axis);
      const result = M.analyseAxis(k1, k2, {
        ts: state.ts,
        bZeta: state.bZeta[axis],
        controllerBandwidth: data.controller.bandwidth[axis],
      });
      const attitudeGain = data.controller.attitude_gain ? data.controller.attitude_gain[axis] : null;
      result.attitude_bound =
        result.error_bound !== null && attitudeGain !== null ? result.error_bound * attitudeGain : null;
      return result;
    });
  }

  function setReadout(quantity, axis, value, text) {
    const cell = $(`td[data-quantity="${quantity}"][data-axis="${AXES[axis]}"]`);
    if (!cell) {
      return;
    }
    cell.dataset.value = JSON.stringify(value === undefined ? null : value);
    cell.textContent = text;
  }

  function renderReadouts() {
    state.analysis.forEach((result, axis) => {
      setReadout("gain_k1", axis, result.k1, formatNumber(result.k1, 5));
      setReadout("gain_k2", axis, result.k2, formatNumber(result.k2, 5));
      setReadout("poles", axis, result.poles, formatPoles(result.poles));
      const polesCell = $(`td[data-quantity="poles"][data-axis="${AXES[axis]}"]`);
      polesCell.classList.toggle("flag-fail", !result.stable);
      polesCell.title = result.stable ? "" : "unstable: k1 and k2 must both be positive";
      for (const key of [
        "wn",
        "zeta",
        "bandwidth",
        "rejection_bandwidth",
        "ramp_error",
        "noise_peak_gain",
        "noise_peak_frequency",
        "peak_gain_zeta_to_e",
        "settling_time",
        "error_bound",
        "attitude_bound",
        "separation_ratio",
        "euler_max_period",
      ]) {
        setReadout(key, axis, result[key], formatNumber(result[key]));
      }
      const radius = result.euler_spectral_radius;
      const cell = $(`td[data-quantity="discrete_stable"][data-axis="${AXES[axis]}"]`);
      if (cell) {
        cell.dataset.value = JSON.stringify(result.euler_stable);
        cell.dataset.spectralRadius = JSON.stringify(radius);
        cell.textContent = `${formatNumber(radius)} ${result.euler_stable ? "✓" : "✗ unstable"}`;
        cell.classList.toggle("flag-pass", result.euler_stable);
        cell.classList.toggle("flag-fail", !result.euler_stable);
      }
    });
  }

  function renderRequirements() {
    let checked = 0;
    let met = 0;
    for (const requirement of data.requirements) {
      AXES.forEach((axisName, axis) => {
        const cell = $(
          `td[data-quantity="requirement"][data-requirement="${requirement.key}"][data-axis="${axisName}"]`,
        );
        const live = window.PidobCockpit ? window.PidobCockpit.requirementCell(requirement, axis) : null;
        const outcome = live ? live.outcome : verdict(requirement, state.analysis[axis]);
        const value = live ? live.value : requirementValue(requirement, axis, state.analysis[axis]);
        cell.dataset.pass = outcome;
        cell.dataset.value = JSON.stringify(value);
        let label = `${outcome === "pass" ? "✓" : "✗"} ${live ? live.text : formatNumber(value, 3)}`;
        let title = live ? live.title : `${requirement.label} ${requirement.limit_text}`;
        if (outcome === "not evaluated" && live) {
          label = live.text;
        } else if (outcome === "not evaluated") {
          label = requirement.evaluable ? "unstable" : requirement.basis;
          title = requirement.evaluable
            ? "not evaluated: the observer is unstable, the metric does not exist"
            : `not evaluated here: checked on its ${requirement.basis} basis in the report`;
        }
        cell.innerHTML = "";
        const badge = document.createElement("span");
        badge.className = BADGE_CLASS[outcome];
        badge.textContent = label;
        badge.title = title;
        cell.appendChild(badge);
      });
      const cockpit = window.PidobCockpit && (requirement.basis === "simulation" || requirement.basis === "loop");
      if (requirement.evaluable || cockpit) {
        checked += 1;
        const outcomes = AXES.map((_, axis) =>
          cockpit ? window.PidobCockpit.requirementCell(requirement, axis).outcome : verdict(requirement, state.analysis[axis]),
        );
        if (outcomes.every((outcome) => outcome === "pass")) {
          met += 1;
        }
      }
    }
    const summary = $("#requirements-summary");
    summary.dataset.value = JSON.stringify({ checked: checked, met: met });
    summary.textContent = checked
      ? `${met} of ${checked} checked here are met on every axis`
      : "none can be checked from the gains alone";
  }

  function renderToml() {
    const gains = AXES.map((_, axis) => effectiveGains(axis));
    const k1 = gains.map((pair) => pair[0]);
    const k2 = gains.map((pair) => pair[1]);
    const focus = state.analysis[0];
    const lines = [
      `# pidob explorer, from "${data.design.name.replace(/[\r\n]+/g, " ")}"`,
      `# roll: ζ ${formatNumber(focus.zeta)}, ωn ${formatNumber(focus.wn)} rad/s, ` +
        `ω_bw ${formatNumber(focus.bandwidth)} rad/s`,
      "[observer]",
    ];
    const scaled = state.law !== "linear" || state.rho !== 1;
    if (!scaled) {
      lines.push(`k1 = ${tomlVector(k1)}    # 1/s (roll, pitch, yaw)`, `k2 = ${tomlVector(k2)}    # 1/s²`);
    } else {
      // the loader derives k1, k2 from the (rounded) scaling law; they are shown, not set
      lines.push(`# gives k1 = ${tomlVector(k1)} 1/s, k2 = ${tomlVector(k2)} 1/s²`);
      lines.push(
        "",
        "[observer.scaling]",
        `law = "${state.law}"`,
        `rho = ${tomlNumber(state.rho)}`,
        `k1_base = ${tomlVector(state.k1Base)}`,
        `k2_base = ${tomlVector(state.k2Base)}`,
      );
    }
    $("#toml-block").textContent = lines.join("\n") + "\n";
  }

  function syncInputs(except) {
    AXES.forEach((axisName, axis) => {
      for (const [quantity, values] of [
        ["k1", state.k1Base],
        ["k2", state.k2Base],
      ]) {
        const slider = quantityInput(quantity, "slider", axisName);
        const number = quantityInput(quantity, "number", axisName);
        if (slider !== except) {
          slider.value = values[axis] > 0 ? String(Math.log10(values[axis])) : slider.min;
        }
        if (number !== except) {
          number.value = formatInputValue(values[axis]);
          number.classList.remove("invalid");
        }
        number.classList.toggle("unstable-gain", !(values[axis] > 0));
      }
      const bZeta = quantityInput("b_zeta", "number", axisName);
      if (bZeta !== except) {
        bZeta.value = formatInputValue(state.bZeta[axis]);
      }
    });
    for (const [quantity, value] of [
      ["rho", state.rho],
      ["ts", state.ts],
    ]) {
      const slider = quantityInput(quantity, "slider");
      const number = quantityInput(quantity, "number");
      if (slider !== except) {
        slider.value = String(Math.log10(value));
      }
      if (number !== except) {
        number.value = formatInputValue(value);
        number.classList.remove("invalid");
      }
    }
    $("#law-select").value = state.law;
    $("#link-axes").checked = state.linked;
    $("#law-formula").textContent = LAW_FORMULAS[state.law];
    const k1Disabled = state.law === "bandwidth";
    $$('input[data-quantity="k1"]').forEach((input) => {
      input.disabled = k1Disabled;
      input.title = k1Disabled ? "the bandwidth law sets k1 = 2ρ√k2⁰" : "";
    });
  }

  let chartFrame = 0;
  let updates = 0;

  function update(except) {
    analyse();
    syncInputs(except);
    renderReadouts();
    renderRequirements();
    renderToml();
    if (window.PidobCockpit) {
      window.PidobCockpit.schedule(state);
    }
    updates += 1;
    document.body.dataset.updates = String(updates);
    if (window.PidobCharts && !chartFrame) {
      chartFrame = window.requestAnimationFrame(() => {
        chartFrame = 0;
        window.PidobCharts.update(state);
      });
    }
  }

  function setBaseGain(quantity, axis, value) {
    const values = quantity === "k1" ? state.k1Base : state.k2Base;
    const targets = state.linked ? AXES.map((_, index) => index) : [axis];
    for (const index of targets) {
      values[index] = value;
    }
  }

  /** Set the effective gains of an axis (the map click): invert the law where it can be. */
  function setEffectiveGains(axis, k1, k2) {
    if (state.law === "bandwidth") {
      state.law = "linear";
      state.rho = 1;
    }
    const [k1Base, k2Base] = M.unscaledGains(state.law, state.rho, k1, k2);
    setBaseGain("k1", axis, k1Base);
    setBaseGain("k2", axis, k2Base);
    update();
  }

  function parsePositive(input, allowZero) {
    const value = Number(input.value);
    const ok = input.value.trim() !== "" && Number.isFinite(value) && (value > 0 || (allowZero && value === 0));
    input.classList.toggle("invalid", !ok);
    return ok ? value : null;
  }

  function bindInputs() {
    AXES.forEach((axisName, axis) => {
      for (const quantity of ["k1", "k2"]) {
        const slider = quantityInput(quantity, "slider", axisName);
        slider.addEventListener("input", () => {
          setBaseGain(quantity, axis, Math.pow(10, Number(slider.value)));
          update(slider);
        });
        const number = quantityInput(quantity, "number", axisName);
        number.addEventListener("input", () => {
          // any finite gain is taken: zero or negative gains are shown as unstable, with why
          const value = Number(number.value);
          const ok = number.value.trim() !== "" && Number.isFinite(value);
          number.classList.toggle("invalid", !ok);
          if (ok) {
            setBaseGain(quantity, axis, value);
            update(number);
          }
        });
        number.addEventListener("change", () => update());
      }
      const bZeta = quantityInput("b_zeta", "number", axisName);
      bZeta.addEventListener("input", () => {
        const value = parsePositive(bZeta, true);
        if (value !== null) {
          state.bZeta[axis] = value;
          update(bZeta);
        }
      });
    });
    for (const quantity of ["rho", "ts"]) {
      const slider = quantityInput(quantity, "slider");
      const number = quantityInput(quantity, "number");
      slider.addEventListener("input", () => {
        state[quantity] = Math.pow(10, Number(slider.value));
        update(slider);
      });
      number.addEventListener("input", () => {
        const value = parsePositive(number);
        if (value !== null) {
          state[quantity] = value;
          update(number);
        }
      });
      number.addEventListener("change", () => update());
    }
    $("#law-select").addEventListener("change", (event) => {
      state.law = event.target.value;
      update();
    });
    $("#link-axes").addEventListener("change", (event) => {
      state.linked = event.target.checked;
      if (state.linked) {
        const source = state.plotAxis;
        state.k1Base = state.k1Base.map(() => state.k1Base[source]);
        state.k2Base = state.k2Base.map(() => state.k2Base[source]);
      }
      update();
    });
    $$('button[data-quantity="plot_axis"]').forEach((button) => {
      button.addEventListener("click", () => {
        state.plotAxis = AXES.indexOf(button.dataset.axis);
        $$('button[data-quantity="plot_axis"]').forEach((other) =>
          other.setAttribute("aria-checked", String(other === button)),
        );
        update();
      });
    });
    $("#copy-toml").addEventListener("click", copyToml);
  }

  function copyToml() {
    const text = $("#toml-block").textContent;
    const status = $("#copy-status");
    const selectBlock = () => {
      const range = document.createRange();
      range.selectNodeContents($("#toml-block"));
      const selection = window.getSelection();
      selection.removeAllRanges();
      selection.addRange(range);
    };
    const done = (message) => {
      status.textContent = message;
      status.dataset.copied = "true";
    };
    const policy = document.permissionsPolicy || document.featurePolicy;
    const allowed = !policy || policy.allowsFeature("clipboard-write");
    if (navigator.clipboard && window.isSecureContext && allowed) {
      navigator.clipboard.writeText(text).then(
        () => done("Copied the [observer] block to the clipboard."),
        () => {
          selectBlock();
          done("The clipboard is not available here: the block is selected, press Ctrl+C.");
        },
      );
    } else {
      selectBlock();
      done("The clipboard is not available here: the block is selected, press Ctrl+C.");
    }
  }

  window.PidobExplorer = {
    data: data,
    state: state,
    update: update,
    setEffectiveGains: setEffectiveGains,
    formatNumber: formatNumber,
    renderRequirements: renderRequirements,
    setGains: setGains,
  };

  /** Set the gains used on every axis (a candidate): the linear law at ρ = 1, axes unlinked
   * unless the gains agree. */
  function setGains(k1, k2) {
    state.law = "linear";
    state.rho = 1;
    state.k1Base = k1.slice();
    state.k2Base = k2.slice();
    state.linked = k1.every((value) => value === k1[0]) && k2.every((value) => value === k2[0]);
    update();
  }

  if (window.PidobCockpit) {
    window.PidobCockpit.init(data, state, () => update());
    window.PidobCandidates.init(data, () => window.PidobCockpit.gainsOf(state), () => update());
    window.PidobRegions.init(data, () => window.PidobCharts && window.PidobCharts.update(state));
    document.getElementById("map-regions-legend").textContent = window.PidobRegions.legend();
  }
  bindInputs();
  update();
  if (window.PidobCharts) {
    window.PidobCharts.init(data, state, setEffectiveGains);
    window.PidobCharts.update(state);
  }
  document.body.dataset.ready = "true";
})();
