/*
 * pidob explorer: pinned candidates. Up to four gain sets are kept, drawn on the cockpit's
 * charts and the map, compared in a table (late error, peak torque, margins, eps interval, d_hat
 * noise), and downloaded as a complete design file: the design as resolved (embedded TOML) with
 * the candidate's name and [observer] table, gains rounded to 4 significant digits, ready for
 * `pidob validate`, `pidob report` and `pidob compare`.
 */
(function () {
  "use strict";

  const LIMIT = 4;
  const COLORS = ["#0d9488", "#c2410c", "#7c3aed", "#be123c"];
  const LETTERS = ["A", "B", "C", "D"];

  let data = null;
  let candidates = [];
  let onChange = null;

  const $ = (selector) => document.querySelector(selector);

  /** A float rounded to 4 significant digits, as a TOML float literal. */
  function tomlFloat(value) {
    const rounded = Number(value.toPrecision(4));
    if (Number.isInteger(rounded) && Math.abs(rounded) < 1e15) {
      return rounded.toFixed(1);
    }
    return String(rounded);
  }

  /** A TOML basic string (JSON escapes are TOML escapes; DEL is escaped as well). */
  function tomlString(text) {
    return JSON.stringify(text).replace(/\u007f/g, "\\u007F");
  }

  function designFile(candidate) {
    const template = data.cockpit.candidate;
    const lines = [
      `# ${candidate.name.replace(/[\r\n]+/g, " ")}: a candidate pinned in the pidob explorer`,
      `name = ${tomlString(candidate.name)}`,
      `description = ${tomlString(`Candidate ${candidate.letter} from the explorer of "${template.name}": k1 = ${candidate.k1.map(tomlFloat).join(", ")}, k2 = ${candidate.k2.map(tomlFloat).join(", ")}.`)}`,
      "",
      template.body.trimEnd(),
      "",
      "[observer]",
      `k1 = [${candidate.k1.map(tomlFloat).join(", ")}]    # 1/s (roll, pitch, yaw)`,
      `k2 = [${candidate.k2.map(tomlFloat).join(", ")}]    # 1/s²`,
      "",
    ];
    return lines.join("\n");
  }

  function downloadable(candidate) {
    const positive = [...candidate.k1, ...candidate.k2].every((value) => Number.isFinite(value) && value > 0);
    return positive ? "" : "gains must be positive numbers to make a design file";
  }

  function download(candidate) {
    const text = designFile(candidate);
    const blob = new Blob([text], { type: "application/toml" });
    const link = document.createElement("a");
    link.href = URL.createObjectURL(blob);
    link.download = `${data.cockpit.candidate.slug}-candidate-${candidate.letter}.toml`;
    document.body.appendChild(link);
    link.click();
    link.remove();
    window.setTimeout(() => URL.revokeObjectURL(link.href), 1000);
  }

  function pin(gains) {
    if (candidates.length >= LIMIT) {
      return null;
    }
    const used = new Set(candidates.map((item) => item.letter));
    const index = LETTERS.findIndex((letter) => !used.has(letter));
    const candidate = {
      letter: LETTERS[index],
      color: COLORS[index],
      name: `${data.cockpit.candidate.name} candidate ${LETTERS[index]}`,
      k1: gains.k1.map((value) => Number(value.toPrecision(4))),
      k2: gains.k2.map((value) => Number(value.toPrecision(4))),
      results: null,
    };
    candidates.push(candidate);
    render();
    if (onChange) {
      onChange();
    }
    return candidate;
  }

  function remove(letter) {
    candidates = candidates.filter((item) => item.letter !== letter);
    render();
    if (onChange) {
      onChange();
    }
  }

  function worst(values, pick) {
    const finite = values.filter((value) => value !== null && !Number.isNaN(value));
    return finite.length === values.length && finite.length ? pick(...finite) : NaN;
  }

  function summary(candidate) {
    const results = candidate.results;
    if (!results) {
      return null;
    }
    const loops = results.loops;
    const runs = results.runs || {};
    const nominal = runs.nominal;
    const mismatch = runs.mismatch;
    const intervals = loops.map((loop) => loop.epsilon_stable || [NaN, NaN]);
    return {
      late: nominal && !nominal.diverged ? Math.max(...nominal.metrics.max_error_after_transient) : NaN,
      lateMismatch: mismatch ? (mismatch.diverged ? NaN : Math.max(...mismatch.metrics.max_error_after_transient)) : null,
      torque: nominal && !nominal.diverged ? Math.max(...nominal.metrics.peak_torque) : NaN,
      phase: worst(loops.map((loop) => (loop.stable ? loop.phase_margin : NaN)), Math.min),
      ms: worst(loops.map((loop) => (loop.stable ? loop.sensitivity_peak : NaN)), Math.max),
      epsilon: [Math.max(...intervals.map((item) => item[0])), Math.min(...intervals.map((item) => item[1]))],
      noise: worst(loops.map((loop) => (loop.stable ? loop.estimate_noise_rms : NaN)), Math.max),
      stable: loops.every((loop) => loop.stable),
      diverged: Object.values(runs).some((run) => run.diverged),
    };
  }

  function cell(row, text, value, quantity) {
    const td = document.createElement("td");
    td.textContent = text;
    if (quantity) {
      td.dataset.quantity = quantity;
      td.dataset.value = JSON.stringify(value === undefined ? null : value);
    }
    row.appendChild(td);
    return td;
  }

  function render() {
    const body = $("#candidates-body");
    if (!body) {
      return;
    }
    const format = window.PidobExplorer.formatNumber;
    const finite = (value) => (value === null || value === undefined || Number.isNaN(value) ? "—" : value === Infinity ? "∞" : format(value));
    body.innerHTML = "";
    for (const candidate of candidates) {
      const row = document.createElement("tr");
      row.dataset.candidate = candidate.letter;
      const head = document.createElement("th");
      head.scope = "row";
      const swatch = document.createElement("span");
      swatch.className = "swatch";
      swatch.style.background = candidate.color;
      head.append(swatch, candidate.letter);
      row.appendChild(head);
      cell(row, candidate.k1.map((value) => format(value)).join(", "), candidate.k1, "candidate_k1");
      cell(row, candidate.k2.map((value) => format(value)).join(", "), candidate.k2, "candidate_k2");
      const s = summary(candidate);
      if (s) {
        cell(row, s.diverged ? "diverged" : finite(s.late), s.late, "candidate_late_error");
        cell(row, s.lateMismatch === null ? "—" : finite(s.lateMismatch), s.lateMismatch, "candidate_late_error_mismatch");
        cell(row, finite(s.torque), s.torque, "candidate_peak_torque");
        cell(row, s.stable ? finite(s.phase) : "unstable", s.phase, "candidate_phase_margin");
        cell(row, s.stable ? finite(s.ms) : "—", s.ms, "candidate_sensitivity_peak");
        cell(row, s.stable ? `(${finite(s.epsilon[0])}, ${finite(s.epsilon[1])})` : "—", s.epsilon, "candidate_epsilon");
        cell(row, finite(s.noise), s.noise, "candidate_noise");
      } else {
        for (let i = 0; i < 7; i++) {
          cell(row, "…");
        }
      }
      const actions = cell(row, "");
      actions.className = "actions";
      const problem = downloadable(candidate);
      const buttons = [
        ["use", "Use", () => window.PidobExplorer.setGains(candidate.k1, candidate.k2)],
        ["download", "Download .toml", () => download(candidate)],
        ["remove", "Remove", () => remove(candidate.letter)],
      ];
      for (const [action, label, handler] of buttons) {
        const button = document.createElement("button");
        button.type = "button";
        button.dataset.action = `candidate-${action}`;
        button.dataset.candidate = candidate.letter;
        button.textContent = label;
        if (action === "download" && problem) {
          button.disabled = true;
          button.title = problem;
        }
        button.addEventListener("click", handler);
        actions.appendChild(button);
      }
      body.appendChild(row);
    }
    const pinButton = $("#pin-candidate");
    pinButton.disabled = candidates.length >= LIMIT;
    pinButton.title = candidates.length >= LIMIT ? "four candidates are pinned: remove one first" : "";
    $("#candidates-empty").hidden = candidates.length > 0;
  }

  /** Recompute each candidate's results with ``evaluate`` (the cockpit's runs and loops). */
  function refresh(evaluate) {
    for (const candidate of candidates) {
      candidate.results = evaluate(candidate);
    }
    render();
  }

  function init(payload, currentGains, changed) {
    data = payload;
    onChange = changed;
    $("#pin-candidate").addEventListener("click", () => pin(currentGains()));
    render();
  }

  window.PidobCandidates = Object.freeze({
    init: init,
    pin: pin,
    remove: remove,
    list: () => candidates.slice(),
    refresh: refresh,
    designFile: designFile,
  });
})();
