/*
 * pidob explorer: the cockpit's charts (uPlot, x-y mode): attitude, d against d_hat and the
 * applied torque of the plotted axis over the simulated runs, and the closed-loop poles of the
 * linearised loop of every axis (z-plane with the unit circle when the design is sampled,
 * s-plane otherwise). Pinned candidates are drawn thin in their own colours.
 */
(function () {
  "use strict";

  const K = window.PidobChartKit;
  const { AXIS_COLORS, axisOptions, sizeOf, lineSeries, markerSeries, equalAspectRanges, setColor, showSeries } = K;
  const LETTERS = ["A", "B", "C", "D"];
  const CANDIDATES = LETTERS.length;

  /** The pinned candidates by slot: candidate A is always drawn by the first candidate series. */
  function slots(candidates) {
    return LETTERS.map((letter) => candidates.find((item) => item.letter === letter) || null);
  }

  let data = null;
  let charts = {};

  function timeChart(element, unit, extra) {
    const series = [{}, ...extra];
    series.push(lineSeries("nominal", "#2563eb", { width: 2 }));
    series.push(lineSeries("with ε", "#2563eb", { width: 1.6, dash: [6, 4] }));
    for (let index = 0; index < CANDIDATES; index++) {
      series.push(lineSeries(`candidate ${LETTERS[index]}`, "#94a3b8", { width: 1.1, show: false }));
    }
    const options = Object.assign(sizeOf(element), {
      mode: 2,
      focus: { alpha: 1 },
      cursor: { drag: { x: false, y: false, setScale: false }, points: { show: false } },
      legend: { live: false },
      scales: { x: { time: false }, y: {} },
      axes: [axisOptions("t  (s)"), axisOptions(unit, { size: 60 })],
      series: series,
    });
    return new uPlot(options, [null, ...series.slice(1).map(() => [[], []])], element);
  }

  function createPoles(element) {
    const series = [
      {},
      lineSeries("stability boundary", "#0f172a", { width: 1, dash: [3, 3] }),
    ];
    data.axes.forEach((axis, index) => {
      series.push(markerSeries(axis, AXIS_COLORS[axis], AXIS_COLORS[axis], [6, 4.2, 2.4][index]));
    });
    for (let index = 0; index < CANDIDATES; index++) {
      series.push(markerSeries(`candidate ${LETTERS[index]}`, "#ffffff", "#94a3b8", 3.5));
      series[series.length - 1].show = false;
    }
    const ranges = { x: [-1.2, 1.2], y: [-1.2, 1.2] };
    const sampled = data.cockpit.loop.sample_period !== null;
    const options = Object.assign(sizeOf(element), {
      mode: 2,
      focus: { alpha: 1 },
      cursor: { drag: { x: false, y: false, setScale: false }, points: { show: false } },
      legend: { live: false },
      scales: { x: { time: false, range: () => ranges.x }, y: { range: () => ranges.y } },
      axes: [
        axisOptions(sampled ? "Re z" : "Re s  (1/s)"),
        axisOptions(sampled ? "Im z" : "Im s  (rad/s)", { size: 56 }),
      ],
      series: series,
    });
    const u = new uPlot(options, [null, ...series.slice(1).map(() => [[], []])], element);
    u.ranges = ranges;
    u.sampled = sampled;
    return u;
  }

  function traceOf(run, signal, axis) {
    if (!run) {
      return [[], []];
    }
    return [run.traces.time, run.traces[signal][axis]];
  }

  function setTimeData(u, signal, axis, latest, candidates, first) {
    const runs = latest.runs || {};
    const rows = [null, ...first];
    rows.push(traceOf(runs.nominal, signal, axis));
    rows.push(traceOf(runs.mismatch, signal, axis));
    const color = AXIS_COLORS[data.axes[axis]];
    const base = first.length + 1;
    setColor(u, base, "stroke", color);
    setColor(u, base + 1, "stroke", color);
    for (let index = 0; index < CANDIDATES; index++) {
      const candidate = candidates[index];
      const series = base + 2 + index;
      const run = candidate && candidate.results && candidate.results.runs ? candidate.results.runs.nominal : null;
      rows.push(traceOf(run, signal, axis));
      if (candidate) {
        setColor(u, series, "stroke", candidate.color);
      }
      showSeries(u, series, Boolean(candidate));
    }
    u.setData(rows);
  }

  function updatePoles(u, latest, candidates) {
    const all = [];
    const rows = [null];
    if (u.sampled) {
      const angles = Array.from({ length: 181 }, (_, i) => (2 * Math.PI * i) / 180);
      rows.push([angles.map(Math.cos), angles.map(Math.sin)]);
    } else {
      rows.push([[0, 0], [-1e6, 1e6]]);
    }
    latest.loops.forEach((loop) => {
      const poles = loop.poles || [];
      poles.forEach((p) => all.push(p));
      rows.push([poles.map((p) => p[0]), poles.map((p) => p[1])]);
    });
    for (let index = 0; index < CANDIDATES; index++) {
      const candidate = candidates[index];
      const loops = candidate && candidate.results ? candidate.results.loops : [];
      const poles = loops.flatMap((loop) => loop.poles || []);
      rows.push([poles.map((p) => p[0]), poles.map((p) => p[1])]);
      if (candidate) {
        setColor(u, 2 + data.axes.length + index, "stroke", candidate.color);
      }
      showSeries(u, 2 + data.axes.length + index, Boolean(candidate));
    }
    let box;
    if (u.sampled) {
      box = { x: [-1.1, 1.1], y: [-1.1, 1.1] };
      for (const [re, im] of all) {
        box.x = [Math.min(box.x[0], re * 1.05), Math.max(box.x[1], re * 1.05)];
        box.y = [Math.min(box.y[0], -Math.abs(im) * 1.05), Math.max(box.y[1], Math.abs(im) * 1.05)];
      }
    } else {
      let extent = 1;
      for (const [re, im] of all) {
        extent = Math.max(extent, Math.hypot(re, im));
      }
      box = { x: [-1.15 * extent, 0.25 * extent], y: [-0.7 * extent, 0.7 * extent] };
    }
    const ranges = equalAspectRanges(u, box);
    u.ranges.x = ranges.x;
    u.ranges.y = ranges.y;
    u.setData(rows);
  }

  function init(payload) {
    data = payload;
    const element = (name) => document.querySelector(`[data-chart="${name}"]`);
    charts = {
      attitude: timeChart(element("sim-attitude"), "attitude  (rad)", [
        lineSeries("target", "#94a3b8", { width: 1, dash: [2, 3] }),
      ]),
      estimate: timeChart(element("sim-estimate"), "rad/s²", [
        lineSeries("d (true)", "#0f172a", { width: 1.4 }),
      ]),
      torque: timeChart(element("sim-torque"), "applied torque  (N·m)", [
        lineSeries("deliverable limit", "#b91c1c", { width: 1, dash: [4, 3] }),
      ]),
      poles: createPoles(element("loop-poles")),
    };
    const observer = new ResizeObserver(() => {
      for (const [name, chart] of Object.entries(charts)) {
        const target = element(name === "poles" ? "loop-poles" : `sim-${name}`);
        const size = sizeOf(target);
        if (size.width !== chart.width) {
          chart.setSize(size);
        }
      }
    });
    ["sim-attitude", "sim-estimate", "sim-torque", "loop-poles"].forEach((name) => observer.observe(element(name)));
  }

  function update(state, latest, cockpit) {
    const axis = state.plotAxis;
    const candidates = slots(window.PidobCandidates ? window.PidobCandidates.list() : []);
    const duration = cockpit.simulation.duration;
    const target = cockpit.simulation.target[axis];
    setTimeData(charts.attitude, "attitude", axis, latest, candidates, [[[0, duration], [target, target]]]);
    const nominal = latest.runs ? latest.runs.nominal : null;
    setTimeData(charts.estimate, "estimate", axis, latest, candidates, [traceOf(nominal, "disturbance", axis)]);
    // the deliverable torque is drawn when the run comes within a factor 2 of it
    const limit = cockpit.simulation.divergence.torque_limit;
    const peak = nominal && !nominal.diverged ? nominal.metrics.peak_torque[axis] : Infinity;
    const near = limit && peak >= 0.5 * limit[axis];
    const limitRows = near ? [[0, duration, null, 0, duration], [limit[axis], limit[axis], null, -limit[axis], -limit[axis]]] : [[], []];
    setTimeData(charts.torque, "torque", axis, latest, candidates, [limitRows]);
    updatePoles(charts.poles, latest, candidates);
  }

  window.PidobCockpitCharts = Object.freeze({ init: init, update: update, charts: () => charts });
})();
