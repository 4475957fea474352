/*
 * pidob explorer: the closed loop (plant, observer, backstepping law, actuator, ZOH) simulated
 * in the page, with the semantics of pidob_design.sim (closedloop.py, engine.py): the same
 * fixed-step RK4, step plan, state layout, controller ticks, mixer clipping and motor lag, the
 * same sensor-noise draws (embedded from the design's seed), divergence rule and metrics.
 * The browser tests compare the late attitude error with the Python engine.
 *
 * State (one run): 0:3 attitude (rad), 3:6 body rates (rad/s), 6:9 rate estimate, 9:12
 * disturbance estimate (rad/s^2), then 12:16 rotor speeds (rotor lag) or 12:15 torque (torque
 * lag). In a sampled loop columns 6:12 hold the observer's values at the last tick.
 */
(function (root) {
  "use strict";

  const LA = root.PidobLinalg;
  const DIV = root.PidobDivergence;

  function decodeFloat64(text) {
    const bytes = Uint8Array.from(atob(text), (char) => char.charCodeAt(0));
    return new Float64Array(bytes.buffer);
  }

  /** c with -J^-1 (w x J w) = c * (q r, p r, p q) for a diagonal J. */
  function gyroscopicCoefficients(j) {
    return [(j[1] - j[2]) / j[0], (j[2] - j[0]) / j[1], (j[0] - j[1]) / j[2]];
  }

  function rateProducts(w) {
    return [w[1] * w[2], w[0] * w[2], w[0] * w[1]];
  }

  function eulerRates(a, w, kinematics) {
    if (kinematics === "paper") {
      return w.slice();
    }
    const sinRoll = Math.sin(a[0]);
    const cosRoll = Math.cos(a[0]);
    const cosPitch = Math.cos(a[1]);
    const tanPitch = Math.tan(a[1]);
    const lateral = sinRoll * w[1] + cosRoll * w[2];
    return [w[0] + tanPitch * lateral, cosRoll * w[1] - sinRoll * w[2], lateral / cosPitch];
  }

  function bodyRatesFromEuler(a, d) {
    const sinRoll = Math.sin(a[0]);
    const cosRoll = Math.cos(a[0]);
    const sinPitch = Math.sin(a[1]);
    const cosPitch = Math.cos(a[1]);
    return [
      d[0] - sinPitch * d[2],
      cosRoll * d[1] + sinRoll * cosPitch * d[2],
      -sinRoll * d[1] + cosRoll * cosPitch * d[2],
    ];
  }

  function bodyAccelerationFromEuler(a, d, v) {
    const sinRoll = Math.sin(a[0]);
    const cosRoll = Math.cos(a[0]);
    const sinPitch = Math.sin(a[1]);
    const cosPitch = Math.cos(a[1]);
    const mapped = bodyRatesFromEuler(a, v);
    const coriolis = [
      -cosPitch * d[1] * d[2],
      -sinRoll * d[0] * d[1] + cosRoll * cosPitch * d[0] * d[2] - sinRoll * sinPitch * d[1] * d[2],
      -cosRoll * d[0] * d[1] - sinRoll * cosPitch * d[0] * d[2] - cosRoll * sinPitch * d[1] * d[2],
    ];
    return [mapped[0] + coriolis[0], mapped[1] + coriolis[1], mapped[2] + coriolis[2]];
  }

  function switchingFunction(z2, variant, width) {
    if (variant === "sign") {
      return Math.sign(z2);
    }
    if (variant === "boundary-layer") {
      return Math.tanh(z2 / width);
    }
    return Math.min(Math.max(z2 / width, -1), 1);
  }

  // ------------------------------------------------------------ disturbance expressions
  const UNARY = {
    sin: Math.sin,
    cos: Math.cos,
    tan: Math.tan,
    exp: Math.exp,
    tanh: Math.tanh,
    abs: Math.abs,
    sqrt: Math.sqrt,
    sign: Math.sign,
  };

  /** Minimum/maximum propagating NaN, as numpy.minimum/maximum. */
  function nanMin(a, b) {
    return Number.isNaN(a) || Number.isNaN(b) ? NaN : Math.min(a, b);
  }

  function nanMax(a, b) {
    return Number.isNaN(a) || Number.isNaN(b) ? NaN : Math.max(a, b);
  }

  /** Evaluate an expression tree of whitelisted nodes (built in Python; never text). */
  function evaluateTree(node, values) {
    switch (node[0]) {
      case "num":
        return node[1];
      case "var":
        return values[node[1]];
      case "neg":
        return -evaluateTree(node[1], values);
      case "bin": {
        const left = evaluateTree(node[2], values);
        const right = evaluateTree(node[3], values);
        switch (node[1]) {
          case "+":
            return left + right;
          case "-":
            return left - right;
          case "*":
            return left * right;
          case "/":
            return left / right;
          default:
            return Math.pow(left, right);
        }
      }
      case "call": {
        const args = node[2].map((item) => evaluateTree(item, values));
        if (node[1] === "min") {
          return args.reduce(nanMin);
        }
        if (node[1] === "max") {
          return args.reduce(nanMax);
        }
        return UNARY[node[1]](args[0]);
      }
      default:
        throw new Error("unknown expression node " + node[0]);
    }
  }

  /** d(t, attitude, rates) in rad/s^2 written into ``out`` (paper eq. 15, terms, expressions). */
  function disturbanceFunction(spec) {
    const terms = spec.terms;
    const expressions = spec.expressions;
    const values = { t: 0, phi: 0, theta: 0, psi: 0, p: 0, q: 0, r: 0 };
    return function (t, a, w, out) {
      if (spec.model === "paper") {
        const tilt = a[0] + a[1];
        out[0] = Math.sin(tilt) + (0.5 + 0.2 * Math.sin(t));
        out[1] = Math.sin(0.5 * tilt) + (0.5 + 0.2 * Math.sin(2 * t));
        out[2] = 0.25;
      } else {
        out[0] = 0;
        out[1] = 0;
        out[2] = 0;
      }
      if (spec.has_constant) {
        for (let i = 0; i < 3; i++) {
          out[i] += spec.constant[i];
        }
      }
      for (let index = 0; index < terms.length; index++) {
        const term = terms[index];
        for (let i = 0; i < 3; i++) {
          let value = 0;
          if (term.kind === "step") {
            value = t >= term.start ? term.value[i] : 0;
          } else if (term.kind === "ramp") {
            value = term.value[i] * Math.max(t - term.start, 0);
          } else if (term.kind === "sinusoid") {
            value = term.value[i] * Math.sin(term.frequency[i] * t + term.phase[i]);
          }
          out[i] = out[i] + value;
        }
      }
      if (expressions) {
        values.t = t;
        values.phi = a[0];
        values.theta = a[1];
        values.psi = a[2];
        values.p = w[0];
        values.q = w[1];
        values.r = w[2];
        for (let i = 0; i < 3; i++) {
          out[i] += evaluateTree(expressions[i].tree, values);
        }
      }
    };
  }

  // ------------------------------------------------------------ mixer
  /** out = vector[0] m[:,0] + vector[1] m[:,1] + ..., term by term as the Python mixer. */
  function timesTranspose(vector, matrix, out) {
    const rows = matrix.length;
    for (let i = 0; i < rows; i++) {
      out[i] = vector[0] * matrix[i][0];
    }
    for (let column = 1; column < vector.length; column++) {
      for (let i = 0; i < rows; i++) {
        out[i] = out[i] + vector[column] * matrix[i][column];
      }
    }
    return out;
  }

  /** Allocate a torque command at hover thrust: clipped thrusts, speeds and delivered torque. */
  function allocate(mixer, torque, result) {
    const out = result || { wrench: new Float64Array(4), thrust: new Float64Array(4), speed: new Float64Array(4), torque: new Float64Array(3) };
    out.wrench[0] = mixer.hover_thrust;
    out.wrench[1] = torque[0];
    out.wrench[2] = torque[1];
    out.wrench[3] = torque[2];
    timesTranspose(out.wrench, mixer.wrench_to_thrusts, out.thrust);
    const high = mixer.thrust_high === null ? Infinity : mixer.thrust_high;
    for (let i = 0; i < 4; i++) {
      out.thrust[i] = Math.min(Math.max(out.thrust[i], mixer.thrust_low), high);
      out.speed[i] = Math.sqrt(out.thrust[i] / mixer.thrust_constant);
    }
    timesTranspose(out.thrust, mixer.thrusts_to_torque, out.torque);
    return out;
  }

  // ------------------------------------------------------------ the loop
  function vector(n) {
    return new Float64Array(n);
  }

  /**
   * The closed loop of a design (payload ``cockpit.simulation``) with gains k1, k2 (three
   * each) and observer inertia error epsilon (three), composite compensation.
   */
  function createModel(spec, k1, k2, epsilon) {
    const inertia = spec.inertia;
    const observerInertia = inertia.map((value, i) => value * (1 + epsilon[i]));
    const width = 12 + (spec.lag_mode === "rotor" ? 4 : spec.lag_mode === "torque" ? 3 : 0);
    const model = {
      spec: spec,
      k1: k1,
      k2: k2,
      inertia: inertia,
      observerInertia: observerInertia,
      plantCoefficients: gyroscopicCoefficients(inertia),
      observerCoefficients: gyroscopicCoefficients(observerInertia),
      lawCoefficients: gyroscopicCoefficients(inertia),
      disturbance: disturbanceFunction(spec.disturbance),
      sampled: spec.sample_period !== null,
      mixer: spec.mixer,
      lagMode: spec.lag_mode,
      lag: spec.lag,
      width: width,
      scratch: {
        attitude: vector(3),
        rates: vector(3),
        disturbance: vector(3),
        products: vector(3),
        measuredRates: vector(3),
        measuredProducts: vector(3),
        measuredAttitude: vector(3),
        command: vector(3),
        torque: vector(3),
        estimate: vector(3),
        wanted: vector(3),
        speeds: vector(4),
        squares: vector(4),
        allocation: allocate(spec.mixer || { hover_thrust: 0, wrench_to_thrusts: [[0]], thrusts_to_torque: [[0]], thrust_low: 0, thrust_high: 0, thrust_constant: 1 }, [0, 0, 0]),
        derivative: [vector(width), vector(width), vector(width), vector(width)],
        stage: vector(width),
      },
    };
    if (model.sampled) {
      const transition = [];
      const integral = [];
      for (let axis = 0; axis < 3; axis++) {
        const pair = LA.zohPair(
          [[-k1[axis], 1], [-k2[axis], 0]],
          [[1, 0], [0, 1]],
          spec.sample_period,
        );
        transition.push(pair.transition);
        integral.push(pair.integral);
      }
      model.zoh = { transition: transition, integral: integral };
    }
    return model;
  }

  function rateProductsInto(w, out) {
    out[0] = w[1] * w[2];
    out[1] = w[0] * w[2];
    out[2] = w[0] * w[1];
    return out;
  }

  /** The law's torque (paper eqs. 11-13 in vector form) into ``out``, N*m. */
  function lawTorque(model, attitude, rates, compensated, products, out) {
    const spec = model.spec;
    const attitudeRates = spec.kinematics === "paper" ? rates : eulerRates(attitude, rates, spec.kinematics);
    const wanted = model.scratch.wanted;
    for (let i = 0; i < 3; i++) {
      const attitudeError = spec.target[i] - attitude[i];
      const rateError = spec.alpha_odd[i] * attitudeError - attitudeRates[i];
      const feedback =
        spec.law === "switching"
          ? spec.beta[i] * switchingFunction(rateError, spec.switching, spec.boundary_layer)
          : spec.alpha_even[i] * rateError;
      wanted[i] = feedback - spec.alpha_odd[i] * spec.alpha_odd[i] * attitudeError;
    }
    const acceleration =
      spec.kinematics === "paper" ? wanted : bodyAccelerationFromEuler(attitude, attitudeRates, wanted);
    for (let i = 0; i < 3; i++) {
      const gyroscopic = model.lawCoefficients[i] * products[i];
      out[i] = model.inertia[i] * (acceleration[i] - gyroscopic - compensated[i]);
    }
    return out;
  }

  /**
   * The command clipped per axis to +-vehicle.max_torque (into ``out``; the command itself when
   * the design sets no limit): applied before the mixer, and told to the observer.
   */
  function clipTorque(model, command, out) {
    const limit = model.spec.max_torque;
    if (!limit) {
      return command;
    }
    for (let i = 0; i < 3; i++) {
      out[i] = Math.min(Math.max(command[i], -limit[i]), limit[i]);
    }
    return out;
  }

  /** One controller tick of a sampled loop: torque from d_hat_k, observer to k+1 (exact ZOH). */
  function tick(model, state, held, observer) {
    for (let i = 0; i < 3; i++) {
      state[6 + i] = observer.rate[i];
      state[9 + i] = observer.disturbance[i];
    }
    const measuredAttitude = [0, 1, 2].map((i) => state[i] + held.attitudeNoise[i]);
    const measuredRates = [0, 1, 2].map((i) => state[3 + i] + held.rateNoise[i]);
    const products = rateProducts(measuredRates);
    const command = lawTorque(model, measuredAttitude, measuredRates, observer.disturbance, products, [0, 0, 0]);
    let observerTorque = clipTorque(model, command, [0, 0, 0]);
    if (model.mixer) {
      const allocation = allocate(model.mixer, observerTorque);
      observerTorque = Array.from(allocation.torque);
      held.speedCommand = Array.from(allocation.speed);
    }
    const rate = [0, 0, 0];
    const disturbance = [0, 0, 0];
    for (let i = 0; i < 3; i++) {
      const modelAcceleration =
        model.observerCoefficients[i] * products[i] + observerTorque[i] / model.observerInertia[i];
      const forcingRate = modelAcceleration + model.k1[i] * measuredRates[i];
      const forcingDisturbance = model.k2[i] * measuredRates[i];
      const phi = model.zoh.transition[i];
      const gamma = model.zoh.integral[i];
      rate[i] =
        phi[0][0] * observer.rate[i] + phi[0][1] * observer.disturbance[i] + gamma[0][0] * forcingRate + gamma[0][1] * forcingDisturbance;
      disturbance[i] =
        phi[1][0] * observer.rate[i] + phi[1][1] * observer.disturbance[i] + gamma[1][0] * forcingRate + gamma[1][1] * forcingDisturbance;
    }
    observer.rate = rate;
    observer.disturbance = disturbance;
    held.command = command;
    held.observerTorque = observerTorque;
  }

  /**
   * State derivative at (t, x) into ``derivative``; the applied torque, the true disturbance
   * and the estimate are left in the model's scratch (``torque``, ``disturbance``, ``estimate``).
   */
  function evaluate(model, t, x, held, derivative) {
    const spec = model.spec;
    const s = model.scratch;
    const attitude = s.attitude;
    const rates = s.rates;
    for (let i = 0; i < 3; i++) {
      attitude[i] = x[i];
      rates[i] = x[3 + i];
      s.estimate[i] = x[9 + i];
    }
    model.disturbance(t, attitude, rates, s.disturbance);
    const disturbance = s.disturbance;
    const products = rateProductsInto(rates, s.products);
    const noisy = held.noisy;
    let measuredRates = rates;
    let measuredProducts = products;
    if (noisy) {
      measuredRates = s.measuredRates;
      for (let i = 0; i < 3; i++) {
        measuredRates[i] = rates[i] + held.rateNoise[i];
      }
      measuredProducts = rateProductsInto(measuredRates, s.measuredProducts);
    }
    let observerTorque;
    let speedCommand;
    if (model.sampled) {
      observerTorque = held.observerTorque;
      speedCommand = held.speedCommand;
    } else {
      let measuredAttitude = attitude;
      if (noisy) {
        measuredAttitude = s.measuredAttitude;
        for (let i = 0; i < 3; i++) {
          measuredAttitude[i] = attitude[i] + held.attitudeNoise[i];
        }
      }
      const command = lawTorque(model, measuredAttitude, measuredRates, s.estimate, measuredProducts, s.command);
      observerTorque = clipTorque(model, command, command);
      if (model.mixer) {
        const allocation = allocate(model.mixer, observerTorque, s.allocation);
        observerTorque = allocation.torque;
        speedCommand = allocation.speed;
      }
    }
    let torque;
    if (model.lagMode === "rotor") {
      const speeds = s.speeds;
      for (let i = 0; i < 4; i++) {
        speeds[i] = x[12 + i];
        s.squares[i] = model.mixer.thrust_constant * (speeds[i] * speeds[i]);
      }
      torque = timesTranspose(s.squares, model.mixer.thrusts_to_torque, s.torque);
      for (let i = 0; i < 4; i++) {
        derivative[12 + i] = (speedCommand[i] - speeds[i]) / model.lag;
      }
    } else if (model.lagMode === "torque") {
      torque = s.torque;
      for (let i = 0; i < 3; i++) {
        torque[i] = x[12 + i];
        derivative[12 + i] = (observerTorque[i] - torque[i]) / model.lag;
      }
    } else {
      torque = s.torque;
      for (let i = 0; i < 3; i++) {
        torque[i] = observerTorque[i];
      }
    }
    const attitudeRates = spec.kinematics === "paper" ? rates : eulerRates(attitude, rates, spec.kinematics);
    for (let i = 0; i < 3; i++) {
      derivative[i] = attitudeRates[i];
      derivative[3 + i] = model.plantCoefficients[i] * products[i] + torque[i] / model.inertia[i] + disturbance[i];
    }
    if (model.sampled) {
      for (let i = 6; i < 12; i++) {
        derivative[i] = 0;
      }
    } else {
      for (let i = 0; i < 3; i++) {
        const modelAcceleration =
          model.observerCoefficients[i] * measuredProducts[i] + observerTorque[i] / model.observerInertia[i];
        const innovation = measuredRates[i] - x[6 + i];
        derivative[6 + i] = modelAcceleration + model.k1[i] * innovation + x[9 + i];
        derivative[9 + i] = model.k2[i] * innovation;
      }
    }
    return derivative;
  }

  /** One classical RK4 step from (t, x) with the first slope already evaluated; into ``out``. */
  function rk4(model, t, x, h, held, first, out) {
    const half = 0.5 * h;
    const n = x.length;
    const s = model.scratch;
    const stage = s.stage;
    for (let i = 0; i < n; i++) {
      stage[i] = x[i] + half * first[i];
    }
    const k2 = evaluate(model, t + half, stage, held, s.derivative[1]);
    for (let i = 0; i < n; i++) {
      stage[i] = x[i] + half * k2[i];
    }
    const k3 = evaluate(model, t + half, stage, held, s.derivative[2]);
    for (let i = 0; i < n; i++) {
      stage[i] = x[i] + h * k3[i];
    }
    const k4 = evaluate(model, t + h, stage, held, s.derivative[3]);
    const factor = h / 6;
    for (let i = 0; i < n; i++) {
      let total = k2[i] + k3[i];
      total *= 2;
      total += first[i];
      total += k4[i];
      total *= factor;
      total += x[i];
      out[i] = total;
    }
    return out;
  }

  // ------------------------------------------------------------ one run
  /**
   * Simulate one run. ``options``: k1, k2, epsilon (arrays of 3), ``points`` (traces kept,
   * decimated; the metrics use every step). Returns traces, metrics per axis and divergence.
   */
  function simulate(spec, options) {
    const model = createModel(spec, options.k1, options.k2, options.epsilon);
    const steps = spec.steps;
    const step = spec.step;
    const substeps = spec.substeps;
    const x0 = new Float64Array(model.width);
    spec.initial_state.forEach((value, i) => {
      x0[i] = value;
    });
    let x = x0;
    let spare = new Float64Array(model.width);
    const scratch = model.scratch;
    const columnAxes = [0, 1, 2, 0, 1, 2, 0, 1, 2, 0, 1, 2];
    if (model.lagMode === "rotor") {
      columnAxes.push(-1, -1, -1, -1);
    } else if (model.lagMode === "torque") {
      columnAxes.push(0, 1, 2);
    }
    const monitor = DIV.createMonitor(spec, columnAxes);
    const noise = spec.noise && options.noise !== false ? spec.noise : null;
    const noiseValues = noise ? (noise.decoded || (noise.decoded = decodeFloat64(noise.values))) : null;
    let draw = 0;
    const held = {
      noisy: false,
      attitudeNoise: [0, 0, 0],
      rateNoise: [0, 0, 0],
      command: null,
      observerTorque: null,
      speedCommand: null,
      saturated: null,
    };
    const observer = {
      rate: spec.initial_rate_estimate.slice(),
      disturbance: spec.initial_disturbance_estimate.slice(),
    };
    const every = Math.max(1, Math.ceil(steps / (options.points || 1500)));
    const traces = { time: [], attitude: [[], [], []], disturbance: [[], [], []], estimate: [[], [], []], torque: [[], [], []] };
    const maxLate = [0, 0, 0];
    const peakTorque = [0, 0, 0];
    const maxEstimation = [0, 0, 0];
    const settle = [0, 0, 0];
    const lastOutside = [-1, -1, -1];
    let stop = steps;
    for (let index = 0; index <= steps; index++) {
      const t = index * step;
      if (index < steps && index % substeps === 0) {
        if (noise) {
          const offset = 6 * draw;
          held.attitudeNoise = [noiseValues[offset], noiseValues[offset + 1], noiseValues[offset + 2]];
          held.rateNoise = [noiseValues[offset + 3], noiseValues[offset + 4], noiseValues[offset + 5]];
          held.noisy = true;
          draw += 1;
        }
        if (model.sampled) {
          tick(model, x, held, observer);
        }
      }
      const slope = evaluate(model, t, x, held, scratch.derivative[0]);
      const torque = scratch.torque;
      DIV.observe(monitor, spec, t, x, torque);
      if (index === steps) {
        DIV.finishMonitor(monitor, spec, t);
      }
      for (let i = 0; i < 3; i++) {
        const error = Math.abs(spec.target[i] - x[i]);
        if (error > spec.band) {
          lastOutside[i] = index;
        }
        if (t >= spec.transient) {
          maxLate[i] = Math.max(maxLate[i], error);
        }
        peakTorque[i] = Math.max(peakTorque[i], Math.abs(torque[i]));
        if (t >= spec.estimation_start) {
          maxEstimation[i] = Math.max(maxEstimation[i], Math.abs(scratch.disturbance[i] - scratch.estimate[i]));
        }
      }
      if (index % every === 0 || index === steps || (monitor.diverged && monitor.time <= t)) {
        traces.time.push(t);
        for (let i = 0; i < 3; i++) {
          traces.attitude[i].push(x[i]);
          traces.disturbance[i].push(scratch.disturbance[i]);
          traces.estimate[i].push(scratch.estimate[i]);
          traces.torque[i].push(torque[i]);
        }
      }
      if (index === steps || (monitor.diverged && monitor.time <= t)) {
        stop = index;
        break;
      }
      rk4(model, t, x, step, held, slope, spare);
      DIV.checkState(monitor, spec, t + step, spare);
      const previous = x;
      x = spare;
      spare = previous;
    }
    for (let i = 0; i < 3; i++) {
      if (spec.band <= 0) {
        settle[i] = NaN;
      } else if (lastOutside[i] === steps) {
        settle[i] = NaN;
      } else {
        settle[i] = lastOutside[i] < 0 ? 0 : (lastOutside[i] + 1) * step;
      }
    }
    const diverged = monitor.diverged;
    const invalid = [NaN, NaN, NaN];
    return {
      traces: traces,
      stop: stop,
      diverged: diverged,
      divergence: diverged
        ? { time: monitor.time, cause: monitor.cause, axis: monitor.axis, reason: DIV.describe(monitor) }
        : null,
      metrics: {
        max_error_after_transient: diverged ? invalid : maxLate,
        settling_time: diverged ? invalid : settle,
        peak_torque: diverged ? invalid : peakTorque,
        max_estimation_error_after_te: diverged ? invalid : maxEstimation,
      },
      noise: Boolean(noise),
    };
  }

  root.PidobSim = Object.freeze({
    simulate: simulate,
    evaluateTree: evaluateTree,
    decodeFloat64: decodeFloat64,
    allocate: allocate,
  });
})(typeof window !== "undefined" ? window : globalThis);
