/*
 * pidob explorer: the uPlot charts other than the map (explorer_map.js): s-plane with the
 * rho-locus, Bode magnitudes, step and ramp responses and the sampled observer, all from
 * PidobMath (live); the design's own rho-loci come from the sweep engine (embedded JSON).
 * Pinned candidates (PidobCandidates) are drawn thin in their own colours on every chart, from
 * the same PidobMath functions as the current gains, on the plotted axis.
 */
(function () {
  "use strict";

  const M = window.PidobMath;
  const K = window.PidobChartKit;
  const { AXIS_COLORS, axisOptions, setColor, showSeries, sizeOf, decadeSplits, logTickValues } = K;
  const { lineSeries, markerSeries, equalAspectRanges, drawVerticalMarkers, timeValue } = K;

  let data = null;
  let charts = {};
  let latest = null;

  const LETTERS = ["A", "B", "C", "D"];

  /** The pinned candidates by slot: candidate A is always drawn by the first candidate series. */
  function candidateSlots() {
    const pinned = window.PidobCandidates ? window.PidobCandidates.list() : [];
    return LETTERS.map((letter) => pinned.find((item) => item.letter === letter) || null);
  }

  /** The candidate's effective gains [k1, k2] on one axis (1/s, 1/s²). */
  function candidateGains(candidate, axis) {
    return [candidate.k1[axis], candidate.k2[axis]];
  }

  /** Colour a candidate series as in the candidates table, and show it only when pinned. */
  function showCandidate(u, index, candidate) {
    if (candidate) {
      setColor(u, index, "stroke", candidate.color);
    }
    showSeries(u, index, Boolean(candidate));
  }

  /** Hidden series, one per candidate slot, for a chart sharing its x values. */
  function candidateLineSeries(suffix, options) {
    return LETTERS.map((letter) =>
      Object.assign({ label: `candidate ${letter}${suffix}`, stroke: "#94a3b8", width: 1.1, show: false }, options || {}),
    );
  }

  // ---------------------------------------------------------------- s-plane
  function createSPlane(element) {
    const series = [
      {},
      lineSeries("ρ-locus", "#0f172a", { width: 1.8 }),
      lineSeries("design ρ-locus (engine)", "#94a3b8", { width: 1.2, dash: [5, 4] }),
      lineSeries("ρ→∞ limit, linear law", "#b91c1c", { width: 1, dash: [3, 3] }),
      lineSeries("ζ limit", "#16a34a", { width: 1, dash: [6, 3] }),
    ];
    data.axes.forEach((axis, index) => {
      // concentric when the axes coincide: roll outermost, yaw innermost
      series.push(markerSeries(axis, AXIS_COLORS[axis], AXIS_COLORS[axis], [7, 4.8, 2.6][index]));
    });
    LETTERS.forEach((letter) => {
      series.push(Object.assign(markerSeries(`candidate ${letter}`, "#ffffff", "#94a3b8", 3.5), { show: false }));
    });
    const ranges = { x: [-20, 2], y: [-10, 10] };
    const options = Object.assign(sizeOf(element), {
      focus: { alpha: 1 },
      mode: 2,
      cursor: { drag: { x: false, y: false, setScale: false }, points: { show: false } },
      legend: { live: false },
      scales: { x: { time: false, range: () => ranges.x }, y: { range: () => ranges.y } },
      axes: [axisOptions("Re s  (1/s)"), axisOptions("Im s  (rad/s)", { size: 56 })],
      series: series,
    });
    const u = new uPlot(options, [null, ...series.slice(1).map(() => [[], []])], element);
    u.ranges = ranges;
    return u;
  }

  function gapJoin(branches) {
    const xs = [];
    const ys = [];
    branches.forEach((branch, index) => {
      if (index > 0) {
        xs.push(null);
        ys.push(null);
      }
      xs.push(...branch[0]);
      ys.push(...branch[1]);
    });
    return [xs, ys];
  }

  function locusBranches(poleList) {
    return [0, 1].map((branch) => [poleList.map((p) => p[branch][0]), poleList.map((p) => p[branch][1])]);
  }

  function updateSPlane(u, state) {
    const axis = state.plotAxis;
    const axisName = data.axes[axis];
    const rhos = M.logspace(Math.log10(state.rho) - 2, Math.log10(state.rho) + 2, 301);
    if (state.law === "linear") {
      // the double pole where (rho k1)^2 = 4 rho k2: include it so the branches meet exactly
      const breakaway = (4 * state.k2Base[axis]) / (state.k1Base[axis] * state.k1Base[axis]);
      if (breakaway > rhos[0] && breakaway < rhos[rhos.length - 1]) {
        rhos.push(breakaway);
        rhos.sort((a, b) => a - b);
      }
    }
    const poleList = rhos.map((rho) => {
      const [k1, k2] = M.scaledGains(state.law, rho, state.k1Base[axis], state.k2Base[axis]);
      return M.observerPoles(k1, k2);
    });
    const candidates = candidateSlots();
    const candidatePoles = candidates.map((candidate) =>
      candidate ? M.observerPoles(...candidateGains(candidate, axis)) : [],
    );
    let extent = 0;
    let imagExtent = 0;
    [...state.analysis.map((result) => result.poles), ...candidatePoles].forEach((poles) => {
      poles.forEach(([re, im]) => {
        extent = Math.max(extent, Math.hypot(re, im));
        imagExtent = Math.max(imagExtent, Math.abs(im));
      });
    });
    extent = extent || 1;
    const box = { x: [-1.3 * extent, 0.15 * extent], y: [-1.15 * Math.max(imagExtent, 0.3 * extent), 1.15 * Math.max(imagExtent, 0.3 * extent)] };
    const ranges = equalAspectRanges(u, box);
    u.ranges.x = ranges.x;
    u.ranges.y = ranges.y;
    const loci = data.loci[state.law] || {};
    let design = loci[axisName] || null;
    if (design && design.same_as) {
      design = loci[design.same_as];
    }
    const designLocus = design ? gapJoin(locusBranches(design.poles)) : [[], []];
    let limit = [[], []];
    if (state.law === "linear") {
      const position = -state.k2Base[axis] / state.k1Base[axis];
      limit = [[position, position], [ranges.y[0] * 2, ranges.y[1] * 2]];
    }
    let rays = [[], []];
    if (data.damping_limit) {
      const zeta = data.damping_limit;
      const far = 4 * extent;
      const sine = Math.sqrt(Math.max(0, 1 - zeta * zeta));
      rays = [[-zeta * far, 0, -zeta * far], [sine * far, 0, -sine * far]];
    }
    const seriesData = [null, gapJoin(locusBranches(poleList)), designLocus, limit, rays];
    state.analysis.forEach((result) => {
      seriesData.push([result.poles.map((p) => p[0]), result.poles.map((p) => p[1])]);
    });
    candidatePoles.forEach((poles, index) => {
      seriesData.push([poles.map((p) => p[0]), poles.map((p) => p[1])]);
      showCandidate(u, 5 + state.analysis.length + index, candidates[index]);
    });
    setColor(u, 1, "stroke", AXIS_COLORS[axisName]);
    u.setData(seriesData);
  }

  // ---------------------------------------------------------------- Bode magnitudes
  function createBode(element) {
    const options = Object.assign(sizeOf(element), {
      focus: { alpha: 1 },
      scales: { x: { time: false, distr: 3, log: 10 }, y: {}, noise: {} },
      axes: [
        axisOptions("ω  (rad/s)", { splits: decadeSplits, values: logTickValues }),
        axisOptions("|d → d̂|  (dB)", { size: 52 }),
        axisOptions("|n → d̂|  (dB re 1/s)", { scale: "noise", side: 1, grid: { show: false }, size: 52 }),
      ],
      series: [
        { label: "ω", value: (u, v) => (v === null ? "—" : `${Number(v.toPrecision(4))} rad/s`) },
        { label: "|d → d̂|", stroke: "#2563eb", width: 2, value: (u, v) => (v === null ? "—" : `${v.toFixed(2)} dB`) },
        { label: "|n → d̂|", stroke: "#2563eb", width: 1.6, dash: [6, 4], scale: "noise", value: (u, v) => (v === null ? "—" : `${v.toFixed(2)} dB`) },
        ...candidateLineSeries(" |d → d̂|", { value: (u, v) => (v === null ? "—" : `${v.toFixed(2)} dB`) }),
        ...candidateLineSeries(" |n → d̂|", {
          dash: [6, 4],
          scale: "noise",
          value: (u, v) => (v === null ? "—" : `${v.toFixed(2)} dB`),
        }),
      ],
      hooks: { draw: [drawVerticalMarkers] },
    });
    const u = new uPlot(options, [[1, 10], ...options.series.slice(1).map(() => [0, 0])], element);
    return u;
  }

  function updateBode(u, state) {
    const axis = state.plotAxis;
    const color = AXIS_COLORS[data.axes[axis]];
    const result = state.analysis[axis];
    const wn = Math.max(result.wn || 1, 1e-12);
    const low = Math.min(Math.log10(data.frequency_range[0]), Math.log10(wn) - 2);
    const high = Math.max(Math.log10(data.frequency_range[1]), Math.log10(wn) + 2);
    const omega = M.logspace(low, high, 500);
    const db = (value) => 20 * Math.log10(value);
    const dToDhat = omega.map((w) => db(M.disturbanceToEstimateMagnitude(result.k1, result.k2, w)));
    const noise = omega.map((w) => db(M.noiseToEstimateMagnitude(result.k1, result.k2, w)));
    const candidates = candidateSlots();
    const curves = candidates.map((candidate) => {
      if (!candidate) {
        return [omega.map(() => null), omega.map(() => null)];
      }
      const [k1, k2] = candidateGains(candidate, axis);
      return [
        omega.map((w) => db(M.disturbanceToEstimateMagnitude(k1, k2, w))),
        omega.map((w) => db(M.noiseToEstimateMagnitude(k1, k2, w))),
      ];
    });
    candidates.forEach((candidate, index) => {
      showCandidate(u, 3 + index, candidate);
      showCandidate(u, 3 + LETTERS.length + index, candidate);
    });
    setColor(u, 1, "stroke", color);
    setColor(u, 2, "stroke", color);
    u.markers = result.stable
      ? [
          { value: result.bandwidth, label: `ω_bw ${Number(result.bandwidth.toPrecision(4))}`, color: "#0f172a" },
          { value: result.noise_peak_frequency, label: `noise peak ${Number(result.noise_peak_gain.toPrecision(4))} /s`, color: "#64748b" },
        ]
      : [];
    u.setData([omega, dToDhat, noise, ...curves.map((pair) => pair[0]), ...curves.map((pair) => pair[1])]);
  }

  // ---------------------------------------------------------------- time responses
  function responseHorizon(result) {
    const slowest = Math.min(...result.poles.map(([re]) => Math.abs(re)).filter((value) => value > 0));
    return Number.isFinite(slowest) ? 6 / slowest : 1;
  }

  function createStep(element) {
    const options = Object.assign(sizeOf(element), {
      focus: { alpha: 1 },
      scales: { x: { time: false } },
      axes: [axisOptions("t  (s)"), axisOptions("rad/s²", { size: 52 })],
      series: [
        { label: "t", value: timeValue("s") },
        { label: "d", stroke: "#94a3b8", width: 1.5, dash: [5, 4], value: timeValue("rad/s²") },
        { label: "d̂", stroke: "#2563eb", width: 2, value: timeValue("rad/s²") },
        ...candidateLineSeries(" d̂", { value: timeValue("rad/s²") }),
      ],
    });
    return new uPlot(options, [[0, 1], [1, 1], ...options.series.slice(2).map(() => [0, 0])], element);
  }

  /** A candidate's response on the current chart's times, or nulls where it is unstable. */
  function candidateResponses(u, state, times, first, response) {
    return candidateSlots().map((candidate, index) => {
      showCandidate(u, first + index, candidate);
      const gains = candidate ? candidateGains(candidate, state.plotAxis) : null;
      return gains && M.isStableGains(...gains) ? response(...gains) : times.map(() => null);
    });
  }

  function updateStep(u, state) {
    const result = state.analysis[state.plotAxis];
    const hidden = LETTERS.map(() => [null, null]);
    if (!result.stable) {
      u.setData([[0, 1], [1, 1], [null, null], ...hidden]);
      return;
    }
    const times = M.linspace(0, responseHorizon(result), 600);
    setColor(u, 2, "stroke", AXIS_COLORS[data.axes[state.plotAxis]]);
    const candidates = candidateResponses(u, state, times, 3, (k1, k2) => M.stepResponse(k1, k2, times));
    u.setData([times, times.map(() => 1), M.stepResponse(result.k1, result.k2, times), ...candidates]);
  }

  function createRamp(element) {
    const options = Object.assign(sizeOf(element), {
      focus: { alpha: 1 },
      scales: { x: { time: false }, y: {}, error: {} },
      axes: [
        axisOptions("t  (s)"),
        axisOptions("d, d̂  (rad/s²)", { size: 52 }),
        axisOptions("e = d − d̂  (rad/s²)", { scale: "error", side: 1, grid: { show: false }, size: 58, stroke: "#b91c1c" }),
      ],
      series: [
        { label: "t", value: timeValue("s") },
        { label: "d", stroke: "#94a3b8", width: 1.5, dash: [5, 4], value: timeValue("rad/s²") },
        { label: "d̂", stroke: "#2563eb", width: 2, value: timeValue("rad/s²") },
        { label: "e (right axis)", stroke: "#b91c1c", width: 1.6, scale: "error", value: timeValue("rad/s²") },
        { label: "k1/k2", stroke: "#b91c1c", width: 1, dash: [2, 3], scale: "error", value: timeValue("rad/s²") },
        ...candidateLineSeries(" e", { scale: "error", value: timeValue("rad/s²") }),
      ],
    });
    return new uPlot(options, [[0, 1], [0, 1], ...options.series.slice(2).map(() => [0, 0])], element);
  }

  function updateRamp(u, state) {
    const result = state.analysis[state.plotAxis];
    if (!result.stable) {
      u.setData([[0, 1], [0, 1], [null, null], [null, null], [null, null], ...LETTERS.map(() => [null, null])]);
      return;
    }
    const times = M.linspace(0, responseHorizon(result), 600);
    const estimate = M.rampResponse(result.k1, result.k2, times);
    setColor(u, 2, "stroke", AXIS_COLORS[data.axes[state.plotAxis]]);
    const errors = candidateResponses(u, state, times, 5, (k1, k2) => {
      const candidateEstimate = M.rampResponse(k1, k2, times);
      return times.map((t, i) => t - candidateEstimate[i]);
    });
    u.setData([
      times,
      times,
      estimate,
      times.map((t, i) => t - estimate[i]),
      times.map(() => result.ramp_error),
      ...errors,
    ]);
  }

  // ---------------------------------------------------------------- sampled observer
  function createSampling(element) {
    const series = [{ label: "Tₛ", value: timeValue("s") }];
    data.axes.forEach((axis) => {
      series.push({ label: `${axis} Euler`, stroke: AXIS_COLORS[axis], width: 1.8, value: (u, v) => (v === null ? "—" : v.toFixed(4)) });
    });
    series.push(
      { label: "exact (ZOH)", stroke: "#64748b", width: 1.4, dash: [6, 4], value: (u, v) => (v === null ? "—" : v.toFixed(4)) },
      { label: "|z| = 1", stroke: "#0f172a", width: 1, dash: [2, 3], value: () => "1" },
      ...candidateLineSeries(" Euler", { value: (u, v) => (v === null ? "—" : v.toFixed(4)) }),
    );
    const options = Object.assign(sizeOf(element), {
      focus: { alpha: 1 },
      scales: { x: { time: false, distr: 3, log: 10 }, y: { range: (u, min, max) => [Math.min(0, min), Math.max(1.25, Math.min(max, 2.5))] } },
      axes: [
        axisOptions("Tₛ  (s)", { splits: decadeSplits, values: logTickValues }),
        axisOptions("spectral radius |z|max", { size: 52 }),
      ],
      series: series,
      hooks: { draw: [drawVerticalMarkers] },
    });
    const initial = [[1e-3, 1e-2]];
    for (let i = 1; i < series.length; i++) {
      initial.push([1, 1]);
    }
    return new uPlot(options, initial, element);
  }

  function updateSampling(u, state) {
    const limits = state.analysis.map((result) => result.euler_max_period).filter((value) => value > 0);
    const largest = limits.length ? Math.max(...limits) : 1;
    const smallest = limits.length ? Math.min(...limits) : 1e-3;
    const low = Math.min(Math.log10(smallest) - 2, Math.log10(state.ts) - 0.5);
    const high = Math.max(Math.log10(largest) + 0.6, Math.log10(state.ts) + 0.5);
    const periods = M.logspace(low, high, 400);
    const seriesData = [periods];
    state.analysis.forEach((result) => {
      seriesData.push(periods.map((ts) => (result.stable || result.k2 > 0 ? M.eulerSpectralRadius(result.k1, result.k2, ts) : null)));
    });
    const focus = state.analysis[state.plotAxis];
    const slowest = Math.max(...focus.poles.map(([re]) => re));
    seriesData.push(periods.map((ts) => Math.exp(slowest * ts)));
    seriesData.push(periods.map(() => 1));
    const first = seriesData.length;
    candidateSlots().forEach((candidate, index) => {
      showCandidate(u, first + index, candidate);
      const gains = candidate ? candidateGains(candidate, state.plotAxis) : null;
      const drawn = gains && (M.isStableGains(...gains) || gains[1] > 0);
      seriesData.push(periods.map((ts) => (drawn ? M.eulerSpectralRadius(gains[0], gains[1], ts) : null)));
    });
    u.markers = [{ value: state.ts, label: `Tₛ ${Number(state.ts.toPrecision(3))} s`, color: "#0f172a" }];
    if (focus.euler_max_period > 0) {
      u.markers.push({
        value: focus.euler_max_period,
        label: `Euler limit ${Number(focus.euler_max_period.toPrecision(3))} s`,
        color: "#b91c1c",
      });
    }
    u.setData(seriesData);
  }

  // ---------------------------------------------------------------- wiring
  function init(payload, state, setEffectiveGains) {
    data = payload;
    latest = state;
    const element = (name) => document.querySelector(`[data-chart="${name}"]`);
    charts = {
      map: window.PidobMap.create(element("map"), payload, state, setEffectiveGains),
      splane: createSPlane(element("splane")),
      bode: createBode(element("bode")),
      step: createStep(element("step")),
      ramp: createRamp(element("ramp")),
      sampling: createSampling(element("sampling")),
    };
    const observer = new ResizeObserver(() => {
      for (const [name, chart] of Object.entries(charts)) {
        const size = sizeOf(element(name));
        if (size.width !== chart.width) {
          chart.setSize(size);
        }
      }
      if (latest) {
        update(latest);
      }
    });
    Object.keys(charts).forEach((name) => observer.observe(element(name)));
  }

  function update(state) {
    latest = state;
    window.PidobMap.update(charts.map, state);
    updateSPlane(charts.splane, state);
    updateBode(charts.bode, state);
    updateStep(charts.step, state);
    updateRamp(charts.ramp, state);
    updateSampling(charts.sampling, state);
  }

  window.PidobCharts = { init: init, update: update, charts: () => charts };
})();
