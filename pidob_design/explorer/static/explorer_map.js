/*
 * pidob explorer: the k1-k2 design-space map. The metric grids come from the vectorised engine
 * (pidob_design.lti.design_map.gain_grid); the page only thresholds them with the design's
 * limits (and the live b_zeta), shades each requirement's feasible side and traces its boundary.
 */
(function () {
  "use strict";

  const M = window.PidobMath;
  const K = window.PidobChartKit;
  const { AXIS_COLORS, ALL_MET_COLOR, axisOptions, hexAlpha, sizeOf, decadeSplits } = K;
  const { logTickValues, lineSeries, markerSeries, setColor } = K;

  let data = null;
  let grid = null;
  let layerCache = { key: null, layers: [] };
  let mapAxisIndex = 0;
  let latest = null;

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

  /** Signed margin M.logMargin per grid point (direction from the payload): >= 0 where it passes. */
  function marginGrid(requirement, axis, state) {
    const values = grid.metrics[requirement.grid_metric];
    const factor = requirementFactor(requirement, axis, state);
    const margin = new Float32Array(values.length);
    for (let i = 0; i < values.length; i++) {
      const g = M.logMargin(values[i] * factor, requirement.limit, requirement.direction);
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
    const requirements = data.requirements.filter((item) => item.grid_metric && grid.metrics[item.grid_metric]);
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
      // the grid's own extent: the view may be wider (autoscaled to the current point)
      const x0 = u.valToPos(grid.x[0], "x", true);
      const x1 = u.valToPos(grid.x[1], "x", true);
      const y0 = u.valToPos(grid.y[1], "y", true);
      const y1 = u.valToPos(grid.y[0], "y", true);
      context.drawImage(layer.image, x0, y0, x1 - x0, y1 - y0);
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
    if (window.PidobRegions) {
      window.PidobRegions.draw(u, mapAxisIndex);
    }
  }

  /** The grid's extent, widened by half a decade beyond any shown point outside it. */
  function viewRange(range, values) {
    let [low, high] = range;
    for (const value of values) {
      if (value > 0 && Number.isFinite(value)) {
        low = Math.min(low, value / 3.16);
        high = Math.max(high, value * 3.16);
      }
    }
    return [low, high];
  }

  const view = { x: null, y: null };

  function createMap(element, setEffectiveGains) {
    const requirements = data.requirements.filter((item) => item.grid_metric && grid.metrics[item.grid_metric]);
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
      markerSeries("pinned", "#ffffff", "#0f172a", 4.5),
      markerSeries("current", "#2563eb", "#ffffff", 6),
    );
    const options = Object.assign(sizeOf(element), {
      focus: { alpha: 1 },
      mode: 2,
      cursor: { drag: { x: false, y: false, setScale: false }, points: { show: false } },
      legend: { live: false },
      scales: {
        x: { time: false, distr: 3, log: 10, range: () => view.x || grid.x },
        y: { distr: 3, log: 10, range: () => view.y || grid.y },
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
    const pinned = window.PidobCandidates ? window.PidobCandidates.list() : [];
    seriesData.push([pinned.map((item) => item.k1[axis]), pinned.map((item) => item.k2[axis])]);
    seriesData.push([[current.k1], [current.k2]]);
    view.x = viewRange(grid.x, [current.k1, ...pinned.map((item) => item.k1[axis])]);
    view.y = viewRange(grid.y, [current.k2, ...pinned.map((item) => item.k2[axis])]);
    if (window.PidobRegions) {
      window.PidobRegions.request(axis);
    }
    setColor(u, u.series.length - 1, "fill", AXIS_COLORS[axisName]);
    u.setData(seriesData);
    u.root.dataset.currentK1 = String(current.k1);
    u.root.dataset.currentK2 = String(current.k2);
  }

  function create(element, payload, state, setEffectiveGains) {
    data = payload;
    grid = decodeGrid(payload.map);
    latest = state;
    return createMap(element, setEffectiveGains);
  }

  function update(u, state) {
    latest = state;
    updateMap(u, state);
  }

  window.PidobMap = Object.freeze({ create: create, update: update });
})();
