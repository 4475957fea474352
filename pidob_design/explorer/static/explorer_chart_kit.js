/*
 * pidob explorer: shared chart helpers on top of uPlot (colours, axes, mode-2 path builders).
 */
(function () {
  "use strict";

  const AXIS_COLORS = { roll: "#2563eb", pitch: "#db2777", yaw: "#d97706" };
  const ALL_MET_COLOR = "#15803d";
  const GRID = { stroke: "#edf1f6", width: 1 };
  const TICKS = { stroke: "#cbd5e1", width: 1, size: 4 };
  const FONT = "11px system-ui, sans-serif";
  const LABEL_FONT = "12px system-ui, sans-serif";
  const HEIGHT = 320;
  const MAP_HEIGHT = 400;


  function axisOptions(label, extra) {
    return Object.assign(
      { label: label, stroke: "#475569", grid: GRID, ticks: TICKS, font: FONT, labelFont: LABEL_FONT, labelSize: 18 },
      extra || {},
    );
  }

  /** The legend row of series ``index`` (uPlot leaves the x series out of a time legend). */
  function legendRow(u, index) {
    const rows = u.root.querySelectorAll(".u-legend .u-series");
    return rows[index - (u.series.length - rows.length)];
  }

  /** Show or hide a series, and its legend row with it (an empty slot is not listed). */
  function showSeries(u, index, show) {
    if (u.series[index].show !== show) {
      u.setSeries(index, { show: show });
    }
    const row = legendRow(u, index);
    if (row) {
      row.style.display = show ? "" : "none";
    }
  }

  /** Recolour a series; uPlot reads series.stroke/fill as functions at draw time. */
  function setColor(u, index, key, color) {
    u.series[index][key] = () => color;
    const row = legendRow(u, index);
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

  function timeValue(unit) {
    return (u, v) => (v === null ? "—" : `${Number(v.toPrecision(4))} ${unit}`);
  }

  window.PidobChartKit = Object.freeze({
    AXIS_COLORS: AXIS_COLORS,
    ALL_MET_COLOR: ALL_MET_COLOR,
    axisOptions: axisOptions,
    setColor: setColor,
    showSeries: showSeries,
    hexAlpha: hexAlpha,
    sizeOf: sizeOf,
    decadeSplits: decadeSplits,
    logTickValues: logTickValues,
    lineSeries: lineSeries,
    markerSeries: markerSeries,
    equalAspectRanges: equalAspectRanges,
    drawVerticalMarkers: drawVerticalMarkers,
    timeValue: timeValue,
  });
})();
