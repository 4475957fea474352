/*
 * pidob explorer: loop regions on the k1-k2 map, from the linearised loop (PidobLoop) of the
 * plotted axis at the design's sample period and motor lag: where the loop is unstable (grey),
 * where it is stable at eps = 0 but not over the required eps interval (amber hatching; checked
 * at nine values of eps spread over the interval, ends included), and contours of the RMS of
 * d_hat caused by the design's gyro noise (rad/s^2), or, without gyro noise, of the noise peak
 * gain k2/k1 (1/s). The grid is computed in slices between frames, once per axis.
 */
(function () {
  "use strict";

  const LOOP = window.PidobLoop;
  const POINTS = 36;
  const CHECKS = 9;

  let data = null;
  let layers = {};
  let job = null;
  let redraw = null;

  function requiredInterval() {
    const loop = data.cockpit.loop;
    return loop.required_epsilon || loop.mismatch_interval;
  }

  function epsilonChecks() {
    const [low, high] = requiredInterval();
    const values = [];
    for (let i = 0; i < CHECKS; i++) {
      values.push(low + ((high - low) * i) / (CHECKS - 1));
    }
    return values.filter((value) => value !== 0);
  }

  function axes() {
    const map = data.map;
    const k1 = [];
    const k2 = [];
    for (let i = 0; i < POINTS; i++) {
      k1.push(Math.pow(10, map.k1_log10[0] + ((map.k1_log10[1] - map.k1_log10[0]) * i) / (POINTS - 1)));
      k2.push(Math.pow(10, map.k2_log10[0] + ((map.k2_log10[1] - map.k2_log10[0]) * i) / (POINTS - 1)));
    }
    return { k1: k1, k2: k2 };
  }

  function start(axis) {
    const loop = data.cockpit.loop;
    const grid = axes();
    const layer = {
      axis: axis,
      grid: grid,
      stable: new Float32Array(POINTS * POINTS),
      tolerant: new Float32Array(POINTS * POINTS),
      noise: new Float32Array(POINTS * POINTS).fill(NaN),
      done: false,
    };
    layers[axis] = layer;
    const checks = epsilonChecks();
    let index = 0;
    const slice = () => {
      const until = Math.min(index + 90, POINTS * POINTS);
      for (; index < until; index++) {
        const i1 = index % POINTS;
        const i2 = Math.floor(index / POINTS);
        const point = LOOP.regionPoint(
          {
            inertia: loop.inertia[axis],
            alphaOdd: loop.alpha_odd[axis],
            alphaEven: loop.alpha_even[axis],
            k1: grid.k1[i1],
            k2: grid.k2[i2],
            epsilon: 0,
            motorTimeConstant: loop.motor_time_constant,
            samplePeriod: loop.sample_period,
            gyroStd: loop.gyro_std,
            noiseStep: loop.noise_step,
          },
          checks,
        );
        layer.stable[index] = point.stable;
        layer.tolerant[index] = point.tolerant;
        layer.noise[index] = loop.gyro_std > 0 ? (point.noise === null ? NaN : point.noise) : grid.k2[i2] / grid.k1[i1];
      }
      if (index < POINTS * POINTS) {
        job = window.setTimeout(slice, 0);
      } else {
        layer.done = true;
        job = null;
        document.body.dataset.regions = String(axis);
        if (redraw) {
          redraw();
        }
      }
    };
    job = window.setTimeout(slice, 0);
  }

  /** Make sure the regions of ``axis`` are (being) computed. */
  function request(axis) {
    if (!data.cockpit.loop.linearisable || layers[axis]) {
      return;
    }
    if (job) {
      window.clearTimeout(job);
      job = null;
      for (const key of Object.keys(layers)) {
        if (!layers[key].done) {
          delete layers[key];
        }
      }
    }
    start(axis);
  }

  /** Segments of the level set value = level (marching squares on the grid's index space). */
  function levelSegments(values, level) {
    const segments = [];
    const at = (i1, i2) => values[i2 * POINTS + i1] - level;
    for (let i2 = 0; i2 < POINTS - 1; i2++) {
      for (let i1 = 0; i1 < POINTS - 1; i1++) {
        const corners = [
          [i1, i2, at(i1, i2)],
          [i1 + 1, i2, at(i1 + 1, i2)],
          [i1 + 1, i2 + 1, at(i1 + 1, i2 + 1)],
          [i1, i2 + 1, at(i1, i2 + 1)],
        ];
        if (corners.some((corner) => Number.isNaN(corner[2]))) {
          continue;
        }
        const crossings = [];
        for (let edge = 0; edge < 4; edge++) {
          const [xa, ya, va] = corners[edge];
          const [xb, yb, vb] = corners[(edge + 1) % 4];
          if ((va >= 0) !== (vb >= 0)) {
            const f = va / (va - vb);
            crossings.push([xa + f * (xb - xa), ya + f * (yb - ya)]);
          }
        }
        for (let k = 0; k + 1 < crossings.length; k += 2) {
          segments.push([crossings[k], crossings[k + 1]]);
        }
      }
    }
    return segments;
  }

  function noiseLevels(values) {
    const finite = Array.from(values).filter((value) => Number.isFinite(value) && value > 0);
    if (!finite.length) {
      return [];
    }
    const low = Math.floor(Math.log10(Math.min(...finite)));
    const high = Math.ceil(Math.log10(Math.max(...finite)));
    const levels = [];
    for (let e = low; e <= high; e++) {
      for (const m of [1, 3]) {
        levels.push(m * Math.pow(10, e));
      }
    }
    return levels;
  }

  /** One pixel per grid point: grey where unstable, amber where stable but not tolerant. */
  function shading(layer) {
    const canvas = document.createElement("canvas");
    canvas.width = POINTS;
    canvas.height = POINTS;
    const context = canvas.getContext("2d");
    const image = context.createImageData(POINTS, POINTS);
    for (let i2 = 0; i2 < POINTS; i2++) {
      for (let i1 = 0; i1 < POINTS; i1++) {
        const index = i2 * POINTS + i1;
        const offset = 4 * ((POINTS - 1 - i2) * POINTS + i1);
        let color = null;
        if (!(layer.stable[index] > 0)) {
          color = [71, 85, 105, 72];
        } else if (!(layer.tolerant[index] > 0)) {
          color = [217, 119, 6, 42];
        }
        if (color) {
          image.data.set(color, offset);
        }
      }
    }
    context.putImageData(image, 0, 0);
    return canvas;
  }

  function draw(u, axis) {
    const layer = layers[axis];
    if (!layer || !layer.done) {
      return;
    }
    const grid = layer.grid;
    const lo1 = Math.log10(grid.k1[0]);
    const lo2 = Math.log10(grid.k2[0]);
    const step1 = (Math.log10(grid.k1[POINTS - 1]) - lo1) / (POINTS - 1);
    const step2 = (Math.log10(grid.k2[POINTS - 1]) - lo2) / (POINTS - 1);
    const toPixels = ([f1, f2]) => [
      u.valToPos(Math.pow(10, lo1 + f1 * step1), "x", true),
      u.valToPos(Math.pow(10, lo2 + f2 * step2), "y", true),
    ];
    const context = u.ctx;
    const { left, top, width, height } = u.bbox;
    const ratio = window.devicePixelRatio;
    context.save();
    context.beginPath();
    context.rect(left, top, width, height);
    context.clip();
    if (!layer.image) {
      layer.image = shading(layer);
    }
    const [xa, ya] = toPixels([-0.5, POINTS - 0.5]);
    const [xb, yb] = toPixels([POINTS - 0.5, -0.5]);
    context.imageSmoothingEnabled = true;
    context.drawImage(layer.image, xa, ya, xb - xa, yb - ya);
    const stroke = (segments, color, widthPx, dash) => {
      context.strokeStyle = color;
      context.lineWidth = widthPx * ratio;
      context.setLineDash(dash.map((value) => value * ratio));
      context.beginPath();
      for (const [from, to] of segments) {
        const [x1, y1] = toPixels(from);
        const [x2, y2] = toPixels(to);
        context.moveTo(x1, y1);
        context.lineTo(x2, y2);
      }
      context.stroke();
    };
    stroke(levelSegments(layer.stable, 0), "#334155", 1.6, []);
    stroke(levelSegments(layer.tolerant, 0), "#b45309", 1.4, [5, 3]);
    context.font = `${10 * ratio}px system-ui, sans-serif`;
    context.fillStyle = "#64748b";
    for (const level of noiseLevels(layer.noise)) {
      const segments = levelSegments(layer.noise, level);
      if (!segments.length) {
        continue;
      }
      stroke(segments, "rgba(100, 116, 139, 0.7)", 0.9, [1.5, 2.5]);
      const [x, y] = toPixels(segments[Math.floor(segments.length / 2)][0]);
      context.fillText(String(Number(level.toPrecision(2))), x + 2 * ratio, y - 2 * ratio);
    }
    context.restore();
  }

  function init(payload, changed) {
    data = payload;
    redraw = changed;
  }

  function legend() {
    const loop = data.cockpit.loop;
    const [low, high] = requiredInterval();
    const noise =
      loop.gyro_std > 0
        ? `dotted: RMS of d̂ from the gyro noise (σ = ${loop.gyro_std} rad/s), rad/s²`
        : "dotted: noise peak gain k2/k1, 1/s (the design has no gyro noise)";
    const timing = loop.sample_period === null ? "continuous time" : `Tₛ = ${Number(loop.sample_period.toPrecision(4))} s`;
    return (
      `grey: loop unstable (${timing}${loop.motor_time_constant > 0 ? `, motor lag ${loop.motor_time_constant} s` : ""}); ` +
      `amber: stable but not for every ε in [${low}, ${high}] (${loop.required_epsilon_source}); ${noise}`
    );
  }

  window.PidobRegions = Object.freeze({ init: init, request: request, draw: draw, legend: legend, layers: () => layers });
})();
