/*
 * pidob explorer: the six uPlot charts. Data come from PidobMath (live) and from the grids
 * and loci that pidob_design precomputed with its vectorised sweep engine (embedded JSON).
 */
(function () {
  "use strict";

  const M = window.PidobMath;
  const AXIS_COLORS = { roll: "#2563eb", pitch: "#db2777", yaw: "#d97706" };
  const ALL_MET_COLOR = "#15803d";
  const GRID = { stroke: "#edf1f6", width: 1 };
  const TICKS = { stroke: "#cbd5e1", width: 1, size: 4 };
  const FONT = "11px system-ui, sans-serif";
  const LABEL_FONT = "12px system-ui, sans-serif";
  const HEIGHT = 320;
  const MAP_HEIGHT = 400;

  let data = null;
  let charts = {};
  let grid = null;
  let layerCache = { key: null, layers: [] };
  let mapAxisIndex = 0;
  let latest = null;

  function axisOptions(label, extra) {
    return Object.assign(
      { label: label, stroke: "#475569", grid: GRID, ticks: TICKS, font: FONT, labelFont: LABEL_FONT, labelSize: 18 },
      extra || {},
    );
  }

  /** Recolour a series; uPlot reads series.stroke/fill as functions at draw time. */
  function setColor(u, index, key, color) {
    u.series[index][key] = () => color;
    const rows = u.root.querySelectorAll(".u-legend .u-series");
    const row = rows[index - (u.series.length - rows.length)];
    const marker = row && row.querySelector(".u-marker");
    if (marker) {
      marker.style[key === "stroke" ? "borderColor" : "background"] = color;
    }
  }

  function hexAlpha(color, alpha) {
    const value = parseInt(color.slice(1), 16);
    return `rgba(${(value >> 16) & 255}, ${(value >> 8) & 255}, ${value & 255}, ${alpha})`;
  }

  function sizeOf(element) {
    const height = element.dataset.chart === "map" ? MAP_HEIGHT : HEIGHT;
    return { width: Math.max(280, Math.floor(element.clientWidth)), height: height };
  }

  /** Decade ticks of a log axis between ``min`` and ``max``. */
  function decadeSplits(u, axisIndex, min, max) {
    const splits = [];
    for (let e = Math.ceil(Math.log10(min) - 1e-9); e <= Math.floor(Math.log10(max) + 1e-9); e++) {
      splits.push(Math.pow(10, e));
    }
    return splits;
  }

  function logTickValues(u, splits) {
    return splits.map((value) => {
      if (value === null || !(value > 0)) {
        return "";
      }
      const exponent = Math.log10(value);
      if (Math.abs(exponent - Math.round(exponent)) > 1e-9) {
        return "";
      }
      return Math.abs(exponent) <= 3 ? String(Number(value.toPrecision(3))) : `1e${Math.round(exponent)}`;
    });
  }

  /** Path builder for mode-2 (x, y) lines: straight segments, a null breaks the line. */
  function xyLinePaths(u, seriesIndex) {
    const [xs, ys] = u.data[seriesIndex];
    const series = u.series[seriesIndex];
    const path = new Path2D();
    let drawing = false;
    for (let i = 0; i < xs.length; i++) {
      if (xs[i] === null || ys[i] === null || !Number.isFinite(xs[i]) || !Number.isFinite(ys[i])) {
        drawing = false;
        continue;
      }
      const x = u.valToPos(xs[i], series.facets[0].scale, true);
      const y = u.valToPos(ys[i], series.facets[1].scale, true);
      if (drawing) {
        path.lineTo(x, y);
      } else {
        path.moveTo(x, y);
        drawing = true;
      }
    }
    return { stroke: path, fill: null, clip: null, band: null, gaps: null, flags: 0 };
  }

  /** Path builder for mode-2 markers: one circle of ``radius`` CSS px per (x, y). */
  function xyMarkerPaths(radius) {
    return (u, seriesIndex) => {
      const [xs, ys] = u.data[seriesIndex];
      const series = u.series[seriesIndex];
      const r = radius * window.devicePixelRatio;
      const path = new Path2D();
      for (let i = 0; i < xs.length; i++) {
        if (!Number.isFinite(xs[i]) || !Number.isFinite(ys[i])) {
          continue;
        }
        const x = u.valToPos(xs[i], series.facets[0].scale, true);
        const y = u.valToPos(ys[i], series.facets[1].scale, true);
        path.moveTo(x + r, y);
        path.arc(x, y, r, 0, 2 * Math.PI);
      }
      return { stroke: path, fill: path, clip: null, band: null, gaps: null, flags: 0 };
    };
  }

  function lineSeries(label, color, options) {
    return Object.assign(
      { label: label, stroke: color, width: 1.5, paths: xyLinePaths, points: { show: false } },
      options || {},
    );
  }

  /** A marker series: filled with ``fill``, outlined with ``stroke``. */
  function markerSeries(label, fill, stroke, radius) {
    return {
      label: label,
      stroke: stroke,
      fill: fill,
      width: 1.5,
      paths: xyMarkerPaths(radius || 5),
      points: { show: false },
    };
  }

  /** Set x/y ranges with one unit per pixel on both axes, so angles and circles look right. */
  function equalAspectRanges(u, box) {
    const width = u.bbox.width || 400;
    const height = u.bbox.height || 220;
    const perPixel = Math.max((box.x[1] - box.x[0]) / width, (box.y[1] - box.y[0]) / height);
    const cx = 0.5 * (box.x[0] + box.x[1]);
    const cy = 0.5 * (box.y[0] + box.y[1]);
    return {
      x: [cx - 0.5 * perPixel * width, cx + 0.5 * perPixel * width],
      y: [cy - 0.5 * perPixel * height, cy + 0.5 * perPixel * height],
    };
  }

  // ---------------------------------------------------------------- design-space map
  function decodeGrid(map) {
    const metrics = {};
    for (const [name, encoded] of Object.entries(map.metrics)) {
      const bytes = Uint8Array.from(atob(encoded), (char) => char.charCodeAt(0));
      metrics[name] = new Float32Array(bytes.buffer);
    }
    const step1 = (map.k1_log10[1] - map.k1_log10[0]) / (map.n1 - 1);
    const step2 = (map.k2_log10[1] - map.k2_log10[0]) / (map.n2 - 1);
    return {
      n1: map.n1,
      n2: map.n2,
      lo1: map.k1_log10[0],
      lo2: map.k2_log10[0],
      step1: step1,
      step2: step2,
      x: [Math.pow(10, map.k1_log10[0] - step1 / 2), Math.pow(10, map.k1_log10[1] + step1 / 2)],
      y: [Math.pow(10, map.k2_log10[0] - step2 / 2), Math.pow(10, map.k2_log10[1] + step2 / 2)],
      metrics: metrics,
    };
  }

  function requirementFactor(requirement, axis, state) {
    switch (requirement.scaling) {
      case "per_controller_bandwidth":
        return 1 / data.controller.bandwidth[axis];
      case "times_b_zeta":
        return state.bZeta[axis];
      case "times_b_zeta_attitude":
        return state.bZeta[axis] * data.controller.attitude_gain[axis];
      default:
        return 1;
    }
  }

  /** Signed margin log(value/limit) (min) or log(limit/value) (max): >= 0 where it passes. */
  function marginGrid(requirement, axis, state) {
    const values = grid.metrics[requirement.metric];
    const factor = requirementFactor(requirement, axis, state);
    const margin = new Float32Array(values.length);
    for (let i = 0; i < values.length; i++) {
      const value = values[i] * factor;
      let g = Math.log(value / requirement.limit);
      if (requirement.sense === "max") {
        g = -g;
      }
      margin[i] = Number.isNaN(g) ? -50 : Math.max(-50, Math.min(50, g));
    }
    return margin;
  }

  function maskImage(margin, color, alpha) {
    const canvas = document.createElement("canvas");
    canvas.width = grid.n1;
    canvas.height = grid.n2;
    const context = canvas.getContext("2d");
    const image = context.createImageData(grid.n1, grid.n2);
    const value = parseInt(color.slice(1), 16);
    for (let i2 = 0; i2 < grid.n2; i2++) {
      for (let i1 = 0; i1 < grid.n1; i1++) {
        if (margin[i2 * grid.n1 + i1] >= 0) {
          const offset = 4 * ((grid.n2 - 1 - i2) * grid.n1 + i1);
          image.data[offset] = (value >> 16) & 255;
          image.data[offset + 1] = (value >> 8) & 255;
          image.data[offset + 2] = value & 255;
          image.data[offset + 3] = Math.round(255 * alpha);
        }
      }
    }
    context.putImageData(image, 0, 0);
    return canvas;
  }

  const CASES = [
    [], [["L", "B"]], [["B", "R"]], [["L", "R"]], [["R", "T"]], [["L", "B"], ["R", "T"]],
    [["B", "T"]], [["L", "T"]], [["L", "T"]], [["B", "T"]], [["B", "R"], ["L", "T"]],
    [["R", "T"]], [["L", "R"]], [["B", "R"]], [["L", "B"]], [],
  ];

  /** Marching squares on a margin grid: the requirement's boundary as index-space segments. */
  function contourSegments(margin) {
    const n1 = grid.n1;
    const segments = [];
    for (let i2 = 0; i2 < grid.n2 - 1; i2++) {
      for (let i1 = 0; i1 < n1 - 1; i1++) {
        const a = margin[i2 * n1 + i1];
        const b = margin[i2 * n1 + i1 + 1];
        const c = margin[(i2 + 1) * n1 + i1 + 1];
        const d = margin[(i2 + 1) * n1 + i1];
        const code = (a >= 0 ? 1 : 0) | (b >= 0 ? 2 : 0) | (c >= 0 ? 4 : 0) | (d >= 0 ? 8 : 0);
        if (code === 0 || code === 15) {
          continue;
        }
        const edge = {
          B: () => [i1 + a / (a - b), i2],
          R: () => [i1 + 1, i2 + b / (b - c)],
          T: () => [i1 + d / (d - c), i2 + 1],
          L: () => [i1, i2 + a / (a - d)],
        };
        for (const [from, to] of CASES[code]) {
          segments.push([edge[from](), edge[to]()]);
        }
      }
    }
    return segments;
  }

  function mapLayers(state) {
    const axis = mapAxisIndex;
    const key = `${axis}|${state.bZeta.join(",")}`;
    if (layerCache.key === key) {
      return layerCache.layers;
    }
    const requirements = data.requirements.filter((item) => item.metric && grid.metrics[item.metric]);
    const layers = requirements.map((requirement) => {
      const margin = marginGrid(requirement, axis, state);
      return {
        color: requirement.color,
        image: maskImage(margin, requirement.color, 0.07),
        segments: contourSegments(margin),
      };
    });
    if (requirements.length > 0) {
      const combined = new Float32Array(grid.n1 * grid.n2).fill(50);
      requirements.forEach((requirement) => {
        const margin = marginGrid(requirement, axis, state);
        for (let i = 0; i < combined.length; i++) {
          combined[i] = Math.min(combined[i], margin[i]);
        }
      });
      layers.push({
        color: ALL_MET_COLOR,
        image: maskImage(combined, ALL_MET_COLOR, 0.3),
        segments: contourSegments(combined),
        bold: true,
      });
    }
    layerCache = { key: key, layers: layers };
    return layers;
  }

  function drawMapLayers(u) {
    if (!latest || !grid) {
      return;
    }
    const layers = mapLayers(latest);
    const context = u.ctx;
    const { left, top, width, height } = u.bbox;
    context.save();
    context.beginPath();
    context.rect(left, top, width, height);
    context.clip();
    context.imageSmoothingEnabled = true;
    layers.forEach((layer, index) => {
      const series = u.series[1 + index];
      if (series && !series.show) {
        return;
      }
      context.drawImage(layer.image, left, top, width, height);
    });
    const toPixels = ([f1, f2]) => [
      u.valToPos(Math.pow(10, grid.lo1 + f1 * grid.step1), "x", true),
      u.valToPos(Math.pow(10, grid.lo2 + f2 * grid.step2), "y", true),
    ];
    layers.forEach((layer, index) => {
      const series = u.series[1 + index];
      if (series && !series.show) {
        return;
      }
      context.strokeStyle = layer.color;
      context.lineWidth = (layer.bold ? 2.2 : 1.4) * window.devicePixelRatio;
      context.beginPath();
      for (const [from, to] of layer.segments) {
        const [x1, y1] = toPixels(from);
        const [x2, y2] = toPixels(to);
        context.moveTo(x1, y1);
        context.lineTo(x2, y2);
      }
      context.stroke();
    });
    context.restore();
  }

  function createMap(element, setEffectiveGains) {
    const requirements = data.requirements.filter((item) => item.metric && grid.metrics[item.metric]);
    const series = [{}];
    for (const requirement of requirements) {
      series.push({
        label: requirement.short_label,
        stroke: requirement.color,
        fill: hexAlpha(requirement.color, 0.25),
        paths: () => null,
        points: { show: false },
      });
    }
    if (requirements.length) {
      series.push({
        label: "all met",
        stroke: ALL_MET_COLOR,
        fill: hexAlpha(ALL_MET_COLOR, 0.35),
        paths: () => null,
        points: { show: false },
      });
    }
    series.push(
      lineSeries("ζ = 1", "#94a3b8", { width: 1, dash: [4, 4] }),
      lineSeries("ρ-path", "#0f172a", { width: 1.2, dash: [2, 3] }),
      markerSeries("design", "#ffffff", "#0f172a", 5),
      markerSeries("current", "#2563eb", "#ffffff", 6),
    );
    const options = Object.assign(sizeOf(element), {
      focus: { alpha: 1 },
      mode: 2,
      cursor: { drag: { x: false, y: false, setScale: false }, points: { show: false } },
      legend: { live: false },
      scales: {
        x: { time: false, distr: 3, log: 10, range: () => grid.x },
        y: { distr: 3, log: 10, range: () => grid.y },
      },
      axes: [
        axisOptions("k1  (1/s)", { splits: decadeSplits, values: logTickValues }),
        axisOptions("k2  (1/s²)", { splits: decadeSplits, values: logTickValues, size: 56 }),
      ],
      series: series,
      hooks: { drawClear: [drawMapLayers] },
    });
    const empty = series.slice(1).map(() => [[], []]);
    const u = new uPlot(options, [null, ...empty], element);
    u.over.addEventListener("click", (event) => {
      const rect = u.over.getBoundingClientRect();
      const k1 = u.posToVal(event.clientX - rect.left, "x");
      const k2 = u.posToVal(event.clientY - rect.top, "y");
      if (k1 > 0 && k2 > 0 && Number.isFinite(k1) && Number.isFinite(k2)) {
        u.root.dataset.clickK1 = String(k1);
        u.root.dataset.clickK2 = String(k2);
        setEffectiveGains(mapAxisIndex, k1, k2);
      }
    });
    u.requirementSeries = requirements.length ? requirements.length + 1 : 0;
    return u;
  }

  function updateMap(u, state) {
    mapAxisIndex = state.plotAxis;
    const axis = state.plotAxis;
    const axisName = data.axes[axis];
    const count = u.requirementSeries;
    const seriesData = [null];
    for (let i = 0; i < count; i++) {
      seriesData.push([[], []]);
    }
    const k1Line = M.logspace(Math.log10(grid.x[0]), Math.log10(grid.x[1]), 60);
    seriesData.push([k1Line, k1Line.map((k1) => (k1 * k1) / 4)]);
    const rhos = M.logspace(-3, 3, 241);
    const path = rhos.map((rho) => M.scaledGains(state.law, rho, state.k1Base[axis], state.k2Base[axis]));
    seriesData.push([path.map((p) => p[0]), path.map((p) => p[1])]);
    seriesData.push([[data.gains.k1[axis]], [data.gains.k2[axis]]]);
    const current = state.analysis[axis];
    seriesData.push([[current.k1], [current.k2]]);
    setColor(u, u.series.length - 1, "fill", AXIS_COLORS[axisName]);
    u.setData(seriesData);
    u.root.dataset.currentK1 = String(current.k1);
    u.root.dataset.currentK2 = String(current.k2);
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
    let extent = 0;
    let imagExtent = 0;
    state.analysis.forEach((result) => {
      result.poles.forEach(([re, im]) => {
        extent = Math.max(extent, Math.hypot(re, im));
        imagExtent = Math.max(imagExtent, Math.abs(im));
      });
    });
    extent = extent || 1;
    const box = { x: [-1.3 * extent, 0.15 * extent], y: [-1.15 * Math.max(imagExtent, 0.3 * extent), 1.15 * Math.max(imagExtent, 0.3 * extent)] };
    const ranges = equalAspectRanges(u, box);
    u.ranges.x = ranges.x;
    u.ranges.y = ranges.y;
    const design = data.loci[state.law] ? data.loci[state.law][axisName] : null;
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
    setColor(u, 1, "stroke", AXIS_COLORS[axisName]);
    u.setData(seriesData);
  }

  // ---------------------------------------------------------------- Bode magnitudes
  function drawVerticalMarkers(u) {
    if (!u.markers) {
      return;
    }
    const context = u.ctx;
    const { top, height } = u.bbox;
    const ratio = window.devicePixelRatio;
    context.save();
    context.font = `${11 * ratio}px system-ui, sans-serif`;
    u.markers.forEach((marker, index) => {
      const x = u.valToPos(marker.value, "x", true);
      if (!Number.isFinite(x) || x < u.bbox.left || x > u.bbox.left + u.bbox.width) {
        return;
      }
      context.strokeStyle = marker.color;
      context.fillStyle = marker.color;
      context.lineWidth = ratio;
      context.setLineDash([4 * ratio, 3 * ratio]);
      context.beginPath();
      context.moveTo(x, top);
      context.lineTo(x, top + height);
      context.stroke();
      context.setLineDash([]);
      context.fillText(marker.label, x + 4 * ratio, top + height - (8 + 14 * index) * ratio);
    });
    context.restore();
  }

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
      ],
      hooks: { draw: [drawVerticalMarkers] },
    });
    const u = new uPlot(options, [[1, 10], [0, 0], [0, 0]], element);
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
    setColor(u, 1, "stroke", color);
    setColor(u, 2, "stroke", color);
    u.markers = result.stable
      ? [
          { value: result.bandwidth, label: `ω_bw ${Number(result.bandwidth.toPrecision(4))}`, color: "#0f172a" },
          { value: result.noise_peak_frequency, label: `noise peak ${Number(result.noise_peak_gain.toPrecision(4))} /s`, color: "#64748b" },
        ]
      : [];
    u.setData([omega, dToDhat, noise]);
  }

  // ---------------------------------------------------------------- time responses
  function responseHorizon(result) {
    const slowest = Math.min(...result.poles.map(([re]) => Math.abs(re)).filter((value) => value > 0));
    return Number.isFinite(slowest) ? 6 / slowest : 1;
  }

  function timeValue(unit) {
    return (u, v) => (v === null ? "—" : `${Number(v.toPrecision(4))} ${unit}`);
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
      ],
    });
    return new uPlot(options, [[0, 1], [1, 1], [0, 0]], element);
  }

  function updateStep(u, state) {
    const result = state.analysis[state.plotAxis];
    if (!result.stable) {
      u.setData([[0, 1], [1, 1], [null, null]]);
      return;
    }
    const times = M.linspace(0, responseHorizon(result), 600);
    setColor(u, 2, "stroke", AXIS_COLORS[data.axes[state.plotAxis]]);
    u.setData([times, times.map(() => 1), M.stepResponse(result.k1, result.k2, times)]);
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
      ],
    });
    return new uPlot(options, [[0, 1], [0, 1], [0, 0], [0, 0], [0, 0]], element);
  }

  function updateRamp(u, state) {
    const result = state.analysis[state.plotAxis];
    if (!result.stable) {
      u.setData([[0, 1], [0, 1], [null, null], [null, null], [null, null]]);
      return;
    }
    const times = M.linspace(0, responseHorizon(result), 600);
    const estimate = M.rampResponse(result.k1, result.k2, times);
    setColor(u, 2, "stroke", AXIS_COLORS[data.axes[state.plotAxis]]);
    u.setData([
      times,
      times,
      estimate,
      times.map((t, i) => t - estimate[i]),
      times.map(() => result.ramp_error),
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
    grid = decodeGrid(payload.map);
    latest = state;
    const element = (name) => document.querySelector(`[data-chart="${name}"]`);
    charts = {
      map: createMap(element("map"), setEffectiveGains),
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
    updateMap(charts.map, state);
    updateSPlane(charts.splane, state);
    updateBode(charts.bode, state);
    updateStep(charts.step, state);
    updateRamp(charts.ramp, state);
    updateSampling(charts.sampling, state);
  }

  window.PidobCharts = { init: init, update: update, charts: () => charts };
})();
