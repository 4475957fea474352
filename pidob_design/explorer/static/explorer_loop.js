/*
 * pidob explorer: the linearised closed loop of one axis, as pidob_design.lti.loop_model builds
 * it (plant, first-order motor lag, law with the true J, observer with J_hat = J(1 + eps) told
 * the commanded torque; the ZOH and tick structure of the sampled simulator), and its readouts:
 * gain, phase and delay margins with the loop broken at the torque input (python-control's
 * conventions, as pidob_design.lti.loop_margins), the sensitivity peaks Ms and Mt, the
 * closed-loop poles (s- or z-plane), the interval of eps with a stable loop, and the RMS of
 * d_hat that the design's gyro noise causes. The browser tests compare them with `pidob loop`.
 */
(function (root) {
  "use strict";

  const LA = root.PidobLinalg;
  const P = root.PidobPolynomial;
  const GRID_POINTS = 2000;

  /** Closed-loop pieces of one axis: A(mu) = A0 + mu A1 with mu = 1/(1 + eps), B, C, noise. */
  function axisModel(p) {
    const build = (epsilon) => matrices(Object.assign({}, p, { epsilon: epsilon }));
    const one = build(0);
    const two = build(-0.5);
    const n = one.A.length;
    const slope = LA.add(closedLoop(two), closedLoop(one), -1);
    const constant = LA.add(closedLoop(one), slope, -1);
    return { base: one, n: n, constant: constant, slope: slope, build: build };
  }

  /** The open loop broken at the torque input: {A, B (column), C (row), noise (column)}. */
  function matrices(p) {
    const J = p.inertia;
    const lag = p.motorTimeConstant;
    let plantA;
    let plantB;
    let plantE;
    if (lag > 0) {
      plantA = [[0, 1, 0], [0, 0, 1 / J], [0, 0, -1 / lag]];
      plantB = [0, 0, 1 / lag];
      plantE = [0, 1, 0];
    } else {
      plantA = [[0, 1], [0, 0]];
      plantB = [0, 1 / J];
      plantE = [0, 1];
    }
    const size = plantA.length;
    const stiffness = p.alphaOdd * (p.alphaEven - p.alphaOdd);
    const plantRow = new Array(size).fill(0);
    plantRow[0] = -J * stiffness;
    plantRow[1] = -J * p.alphaEven;
    const observerRow = [0, -J];
    const gain = 1 / (J * (1 + p.epsilon));
    const n = size + 2;
    const A = LA.zeros(n, n);
    const B = new Array(n).fill(0);
    const C = plantRow.concat(observerRow);
    const noise = new Array(n).fill(0);
    if (p.samplePeriod === null) {
      for (let i = 0; i < size; i++) {
        for (let j = 0; j < size; j++) {
          A[i][j] = plantA[i][j];
        }
        B[i] = plantB[i];
      }
      A[size][1] = p.k1;
      A[size + 1][1] = p.k2;
      A[size][size] = -p.k1;
      A[size][size + 1] = 1;
      A[size + 1][size] = -p.k2;
      for (let j = 0; j < size; j++) {
        A[size][j] += gain * plantRow[j];
      }
      A[size][size] += gain * observerRow[0];
      A[size][size + 1] += gain * observerRow[1];
      // rate noise n in the measured w: the law's rate term, the told torque, the innovation
      for (let i = 0; i < size; i++) {
        noise[i] = B[i] * C[1];
      }
      noise[size] = gain * C[1] + p.k1;
      noise[size + 1] = p.k2;
      return { A: A, B: B, C: C, noise: noise, period: null, disturbance: plantE.concat([0, 0]) };
    }
    const period = p.samplePeriod;
    const inputs = plantA.map((_, i) => [plantB[i], plantE[i]]);
    const held = LA.zohPair(plantA, inputs, period);
    for (let i = 0; i < size; i++) {
      for (let j = 0; j < size; j++) {
        A[i][j] = held.transition[i][j];
      }
      B[i] = held.integral[i][0];
    }
    const observer = LA.zohPair([[-p.k1, 1], [-p.k2, 0]], [[1, 0], [0, 1]], period);
    const phi = observer.transition;
    const gamma = observer.integral;
    for (let r = 0; r < 2; r++) {
      for (let c = 0; c < 2; c++) {
        A[size + r][size + c] = phi[r][c];
      }
      A[size + r][1] += gamma[r][0] * p.k1 + gamma[r][1] * p.k2;
      for (let j = 0; j < n; j++) {
        A[size + r][j] += gamma[r][0] * gain * C[j];
      }
    }
    for (let i = 0; i < size; i++) {
      noise[i] = B[i] * C[1];
    }
    for (let r = 0; r < 2; r++) {
      noise[size + r] = gamma[r][0] * p.k1 + gamma[r][1] * p.k2 + gamma[r][0] * gain * C[1];
    }
    const disturbance = held.integral.map((row) => row[1]).concat([0, 0]);
    return { A: A, B: B, C: C, noise: noise, period: period, disturbance: disturbance };
  }

  function closedLoop(m) {
    return m.A.map((row, i) => row.map((value, j) => value + m.B[i] * m.C[j]));
  }

  /** max Re(lambda) (continuous) or max |z| - 1 (sampled) of a closed-loop matrix. */
  function stabilityMeasure(matrix, sampled) {
    let worst = -Infinity;
    for (const [re, im] of LA.eigenvalues(matrix)) {
      worst = Math.max(worst, sampled ? Math.hypot(re, im) - 1 : re);
    }
    return worst;
  }

  /** L(j w) = -C (jw I - A)^-1 B, or at z = e^{jwT} when sampled: [re, im]. */
  function loopValue(m, omega) {
    let zr = 0;
    let zi = omega;
    if (m.period !== null) {
      zr = Math.cos(omega * m.period);
      zi = Math.sin(omega * m.period);
    }
    const [xr, xi] = LA.shiftedSolve(m.A, m.B, zr, zi);
    let re = 0;
    let im = 0;
    for (let i = 0; i < xr.length; i++) {
      re -= m.C[i] * xr[i];
      im -= m.C[i] * xi[i];
    }
    return [re, im];
  }

  /** Logarithmic grid from 1e-3 x the slowest to 1e3 x the fastest pole, below pi/T if sampled. */
  function frequencyGrid(m, closed) {
    const roots = LA.eigenvalues(m.A).concat(LA.eigenvalues(closed));
    const sizes = [];
    for (const [re, im] of roots) {
      let size = Math.hypot(re, im);
      if (m.period !== null) {
        if (size <= 1e-12) {
          continue;
        }
        size = Math.hypot(Math.log(size), Math.atan2(im, re)) / m.period;
      }
      if (size > 1e-9 && Number.isFinite(size)) {
        sizes.push(size);
      }
    }
    let low = 1e-3 * (sizes.length ? Math.min(...sizes) : 1);
    let high = 1e3 * (sizes.length ? Math.max(...sizes) : 1);
    if (m.period !== null) {
      high = Math.min(high, (Math.PI / m.period) * (1 - 1e-9));
      low = Math.min(low, high * 1e-6);
    }
    const out = new Array(GRID_POINTS);
    const a = Math.log10(low);
    const b = Math.log10(high);
    for (let i = 0; i < GRID_POINTS; i++) {
      out[i] = Math.pow(10, a + ((b - a) * i) / (GRID_POINTS - 1));
    }
    return out;
  }

  /** A root of f(log w) between two grid points with a sign change, by bisection. */
  function refine(f, lowLog, highLog) {
    let lo = lowLog;
    let hi = highLog;
    let fLo = f(lo);
    for (let i = 0; i < 200; i++) {
      const mid = 0.5 * (lo + hi);
      if (mid <= lo || mid >= hi) {
        break;
      }
      const fMid = f(mid);
      if (fMid === 0) {
        return Math.exp(mid);
      }
      if (Math.sign(fMid) === Math.sign(fLo)) {
        lo = mid;
        fLo = fMid;
      } else {
        hi = mid;
      }
    }
    return Math.exp(0.5 * (lo + hi));
  }

  /** Maximum of g(log w) near a grid maximum, by golden-section search. */
  function goldenMaximum(g, lowLog, highLog) {
    const ratio = (Math.sqrt(5) - 1) / 2;
    let a = lowLog;
    let b = highLog;
    let c = b - ratio * (b - a);
    let d = a + ratio * (b - a);
    let gc = g(c);
    let gd = g(d);
    for (let i = 0; i < 100 && b - a > 1e-12; i++) {
      if (gc > gd) {
        b = d;
        d = c;
        gd = gc;
        c = b - ratio * (b - a);
        gc = g(c);
      } else {
        a = c;
        c = d;
        gc = gd;
        d = a + ratio * (b - a);
        gd = g(d);
      }
    }
    const x = 0.5 * (a + b);
    return [g(x), Math.exp(x)];
  }

  function peak(values, grid, magnitude) {
    let index = 0;
    for (let i = 1; i < values.length; i++) {
      if (values[i] > values[index]) {
        index = i;
      }
    }
    const low = Math.log(grid[Math.max(index - 1, 0)]);
    const high = Math.log(grid[Math.min(index + 1, grid.length - 1)]);
    if (!(high > low)) {
      return [values[index], grid[index]];
    }
    const [best, at] = goldenMaximum((x) => magnitude(Math.exp(x)), low, high);
    return best > values[index] ? [best, at] : [values[index], grid[index]];
  }

  /** Margins of L: python-control's conventions (gain margin as 1/|L| at a phase crossover). */
  function margins(m, closed) {
    const grid = frequencyGrid(m, closed);
    const values = grid.map((w) => loopValue(m, w));
    const logs = grid.map(Math.log);
    const imaginary = (x) => loopValue(m, Math.exp(x))[1];
    const logGain = (x) => {
      const [re, im] = loopValue(m, Math.exp(x));
      return Math.log(Math.hypot(re, im));
    };
    const phaseCrossings = [];
    const gainCrossings = [];
    for (let i = 0; i + 1 < grid.length; i++) {
      const [r0, i0] = values[i];
      const [r1, i1] = values[i + 1];
      if (Math.sign(i0) * Math.sign(i1) < 0) {
        const w = refine(imaginary, logs[i], logs[i + 1]);
        if (loopValue(m, w)[0] < 0) {
          phaseCrossings.push(w);
        }
      }
      const g0 = Math.log(Math.hypot(r0, i0));
      const g1 = Math.log(Math.hypot(r1, i1));
      if (Math.sign(g0) * Math.sign(g1) < 0) {
        gainCrossings.push(refine(logGain, logs[i], logs[i + 1]));
      }
    }
    let gainMargin = Infinity;
    let phaseCrossover = NaN;
    let bestLog = Infinity;
    for (const w of phaseCrossings) {
      const [re, im] = loopValue(m, w);
      const gm = 1 / Math.hypot(re, im);
      if (Number.isFinite(gm) && gm > 0 && Math.abs(Math.log(gm)) < bestLog) {
        bestLog = Math.abs(Math.log(gm));
        gainMargin = gm;
        phaseCrossover = w;
      }
    }
    let phaseMargin = Infinity;
    let crossover = NaN;
    let delayMargin = Infinity;
    for (const w of gainCrossings) {
      const [re, im] = loopValue(m, w);
      const angle = (Math.atan2(im, re) * 180) / Math.PI;
      const pm = (((angle % 360) + 360) % 360) - 180;
      if (Math.abs(pm) < Math.abs(phaseMargin)) {
        phaseMargin = pm;
        crossover = w;
      }
      const wrapped = (((pm * Math.PI) / 180) % (2 * Math.PI) + 2 * Math.PI) % (2 * Math.PI);
      delayMargin = Math.min(delayMargin, wrapped / w);
    }
    const sensitivity = (w) => {
      const [re, im] = loopValue(m, w);
      return 1 / Math.hypot(1 + re, im);
    };
    const complementary = (w) => {
      const [re, im] = loopValue(m, w);
      return Math.hypot(re, im) / Math.hypot(1 + re, im);
    };
    const [ms, msAt] = peak(values.map(([re, im]) => 1 / Math.hypot(1 + re, im)), grid, sensitivity);
    const [mt, mtAt] = peak(values.map(([re, im]) => Math.hypot(re, im) / Math.hypot(1 + re, im)), grid, complementary);
    return {
      gain_margin: gainMargin,
      phase_margin: phaseMargin,
      phase_crossover_frequency: phaseCrossover,
      crossover_frequency: crossover,
      delay_margin: delayMargin,
      sensitivity_peak: ms,
      sensitivity_peak_frequency: msAt,
      complementary_peak: mt,
      complementary_peak_frequency: mtAt,
      grid: grid,
      loop_values: values,
    };
  }

  /**
   * Every eps > -1 at which a closed-loop pole lies on the stability boundary (unpolished,
   * sorted). A(mu) = A0 + mu A1 with A1 of rank one, so det(lambda I - A(mu)) = p0 + mu p1
   * (docs/theory.md §10); on lambda = j omega (or z = e^{j theta}, through the bilinear map, with
   * z = -1 on its own) mu = -p0/p1 is real only at the real roots of Im(p1 conj p0).
   */
  function epsilonCrossings(model) {
    const sampled = model.base.period !== null;
    const closed = LA.add(model.constant, model.slope, 1);
    let scale = 1;
    if (!sampled) {
      scale = Math.max(Math.max(...LA.eigenvalues(closed).map(([re, im]) => Math.hypot(re, im))), 1e-9);
    }
    const p0 = P.characteristicPolynomial(LA.scale(model.constant, 1 / scale));
    const p1 = P.polyAdd(P.characteristicPolynomial(LA.scale(closed, 1 / scale)), p0, -1);
    const values = [];
    let q0 = p0;
    let q1 = p1;
    if (sampled) {
      q0 = P.bilinear(p0);
      q1 = P.bilinear(p1);
      const atMinusOne = P.polyValue(p1, [-1, 0])[0];
      if (atMinusOne) {
        values.push(-P.polyValue(p0, [-1, 0])[0] / atMinusOne);
      }
    }
    const [r0, i0] = P.imaginaryAxisParts(q0);
    const [r1, i1] = P.imaginaryAxisParts(q1);
    let condition = P.polyAdd(P.polyMultiply(r0, i1), P.polyMultiply(i0, r1), -1);
    const largest = Math.max(...condition.map(Math.abs), 1e-300);
    while (condition.length > 1 && Math.abs(condition[condition.length - 1]) <= 1e-14 * largest) {
      condition = condition.slice(0, -1);
    }
    const roots = condition.length > 1 ? P.polyRoots(condition) : [[0, 0]];
    roots.push([0, 0]);
    for (const [re, im] of roots) {
      if (Math.abs(im) > 1e-6 * Math.max(1, Math.abs(re))) {
        continue;
      }
      const point = [0, Math.abs(re)];
      const [dr, di] = P.polyValue(q1, point);
      const size = dr * dr + di * di;
      if (!(Math.sqrt(size) >= 1e-300)) {
        continue;
      }
      const [nr, ni] = P.polyValue(q0, point);
      values.push(-(nr * dr + ni * di) / size);
    }
    const crossings = [];
    const sorted = values
      .filter((mu) => mu > 0 && Number.isFinite(mu))
      .map((mu) => 1 / mu - 1)
      .sort((a, b) => a - b);
    for (const value of sorted) {
      const last = crossings[crossings.length - 1];
      const close = last !== undefined && Math.abs(value - last) <= Math.max(1e-9 * Math.max(Math.abs(value), Math.abs(last)), 1e-12);
      if (!close) {
        crossings.push(value);
      }
    }
    return crossings;
  }

  /** The sign change of ``measure`` bisected to the last bits between two bracketing values. */
  function bisectBoundary(measure, stable, unstable) {
    let lo = stable;
    let hi = unstable;
    for (let i = 0; i < 200; i++) {
      const mid = 0.5 * (lo + hi);
      if (mid === lo || mid === hi) {
        break;
      }
      if (measure(mid) < 0) {
        lo = mid;
      } else {
        hi = mid;
      }
    }
    return 0.5 * (lo + hi);
  }

  /** A crossing refined on the measure when a small bracket around the guess exists. */
  function polish(measure, guess) {
    for (const width of [1e-9, 1e-7, 1e-5, 1e-3]) {
      const step = width * Math.max(1, Math.abs(guess));
      const low = Math.max(guess - step, -1 + 1e-12);
      const high = guess + step;
      const fLow = measure(low);
      const fHigh = measure(high);
      if (fLow === 0) {
        return low;
      }
      if (fLow * fHigh < 0) {
        return fLow < 0 ? bisectBoundary(measure, low, high) : bisectBoundary(measure, high, low);
      }
    }
    return guess;
  }

  /**
   * The interval (low, high) of eps around 0 with a stable loop, exactly: every boundary
   * crossing (epsilonCrossings) polished on the spectral abscissa (or radius), and the nearest
   * one on each side beyond which the loop is unstable taken as the end (a pole that touches
   * the boundary and returns does not end it); -1 or Infinity when none does. NaN when the
   * loop is unstable at eps = 0.
   */
  function epsilonInterval(model) {
    const sampled = model.base.period !== null;
    const measure = (epsilon) => stabilityMeasure(LA.add(model.constant, model.slope, 1 / (1 + epsilon)), sampled);
    if (!(measure(0) < 0)) {
      return [NaN, NaN];
    }
    const crossings = epsilonCrossings(model).map((value) => polish(measure, value));
    const above = crossings.filter((value) => value > 0).sort((a, b) => a - b);
    const below = crossings.filter((value) => value < 0).sort((a, b) => b - a);
    let high = Infinity;
    for (let index = 0; index < above.length; index++) {
      const beyond = index + 1 < above.length ? above[index + 1] : 2 * above[index] + 1;
      if (!(measure(0.5 * (above[index] + beyond)) < 0)) {
        high = above[index];
        break;
      }
    }
    let low = -1;
    for (let index = 0; index < below.length; index++) {
      const beyond = index + 1 < below.length ? below[index + 1] : -1;
      if (!(measure(0.5 * (below[index] + beyond)) < 0)) {
        low = below[index];
        break;
      }
    }
    return [low, high];
  }

  /** Stationary RMS of d_hat from white rate noise of std sigma held per tick (or per step). */
  function estimateNoise(m, closed, sigma, step) {
    if (!(sigma > 0)) {
      return null;
    }
    const n = closed.length;
    let transition = closed;
    let input = m.noise;
    if (m.period === null) {
      const pair = LA.zohPair(closed, m.noise.map((value) => [value]), step);
      transition = pair.transition;
      input = pair.integral.map((row) => row[0]);
    }
    const q = LA.zeros(n, n);
    for (let i = 0; i < n; i++) {
      for (let j = 0; j < n; j++) {
        q[i][j] = input[i] * input[j] * sigma * sigma;
      }
    }
    const p = LA.discreteLyapunov(transition, q);
    return p === null ? null : Math.sqrt(p[n - 1][n - 1]);
  }

  /**
   * Everything the page shows for one axis's loop. ``p``: inertia, alphaOdd, alphaEven, k1,
   * k2, motorTimeConstant, samplePeriod, plus gyroStd and noiseStep for the noise readout.
   * Non-positive gains give {stable: false, reason} without margins.
   */
  function analyseLoop(p) {
    if (!(p.k1 > 0 && p.k2 > 0)) {
      return {
        stable: false,
        reason: `the observer needs k1 > 0 and k2 > 0 (s² + k1 s + k2 Hurwitz); got k1 = ${p.k1}, k2 = ${p.k2}`,
        poles: [],
      };
    }
    const model = axisModel(p);
    const m = model.base;
    const closed = closedLoop(m);
    const sampled = m.period !== null;
    const poles = LA.eigenvalues(closed);
    const measure = stabilityMeasure(closed, sampled);
    const stable = measure < 0;
    const result = {
      stable: stable,
      plane: sampled ? "z" : "s",
      poles: poles,
      stability_measure: measure,
      reason: stable
        ? ""
        : sampled
          ? `a closed-loop pole lies at |z| = ${(measure + 1).toPrecision(4)} ≥ 1`
          : `a closed-loop pole has Re s = ${measure.toPrecision(4)} ≥ 0`,
    };
    Object.assign(result, margins(m, closed));
    result.epsilon_stable = stable ? epsilonInterval(model) : [NaN, NaN];
    result.estimate_noise_rms = stable ? estimateNoise(m, closed, p.gyroStd, p.noiseStep) : null;
    return result;
  }

  /**
   * The loop at (k1, k2): ``stable`` and ``tolerant`` are the negated stability measures (max
   * Re s, or max |z| - 1) at eps = 0 and the worst over eps = 0 and ``epsilons`` (positive:
   * stable), so that their zero contours are the region boundaries; ``noise`` the d_hat RMS.
   */
  function regionPoint(p, epsilons) {
    if (!(p.k1 > 0 && p.k2 > 0)) {
      return { stable: -1, tolerant: -1, noise: null };
    }
    const model = axisModel(p);
    const sampled = model.base.period !== null;
    const stable = -stabilityMeasure(LA.add(model.constant, model.slope, 1), sampled);
    let tolerant = stable;
    for (const epsilon of epsilons || []) {
      const margin = -stabilityMeasure(LA.add(model.constant, model.slope, 1 / (1 + epsilon)), sampled);
      tolerant = Math.min(tolerant, margin);
    }
    let noise = null;
    if (stable > 0 && p.gyroStd > 0) {
      noise = estimateNoise(model.base, closedLoop(model.base), p.gyroStd, p.noiseStep);
    }
    return { stable: stable, tolerant: tolerant, noise: noise };
  }

  root.PidobLoop = Object.freeze({
    matrices: matrices,
    closedLoop: closedLoop,
    analyseLoop: analyseLoop,
    regionPoint: regionPoint,
    loopValue: loopValue,
  });
})(typeof window !== "undefined" ? window : globalThis);
