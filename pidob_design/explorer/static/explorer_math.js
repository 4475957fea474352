/*
 * pidob explorer: closed-form analysis of one axis of the PI disturbance observer.
 *
 * Per axis the observer error obeys s^2 + k1 s + k2 (docs/theory.md §3), with the transfer
 * functions d -> d_hat = k2/(s^2+k1 s+k2), zeta -> e = (s+k1)/(s^2+k1 s+k2) and
 * n -> d_hat = k2 s/(s^2+k1 s+k2) (docs/theory.md §4). Every function here is a closed form
 * of those polynomials; the browser tests compare each one with `pidob analyze --json`.
 * Units: k1 in 1/s, k2 in 1/s^2, frequencies in rad/s, times in s.
 */
(function (root) {
  "use strict";

  const DB_DROP = -3.0;
  /** |G(jw)|/|G(0)| at the -3 dB point, exactly as python-control's bandwidth(dbdrop=-3). */
  const DROP_RATIO = Math.pow(10, DB_DROP / 20);

  function isStableGains(k1, k2) {
    return k1 > 0 && k2 > 0 && Number.isFinite(k1) && Number.isFinite(k2);
  }

  /**
   * Roots of s^2 + k1 s + k2 as [[re, im], [re, im]], the faster (more negative) first for
   * real roots and the positive imaginary part first for a complex pair. Real roots use the
   * cancellation-free form q = -(k1 + sign(k1) sqrt(disc))/2, roots q and k2/q.
   */
  function observerPoles(k1, k2) {
    const disc = k1 * k1 - 4 * k2;
    if (disc >= 0) {
      const sq = Math.sqrt(disc);
      const q = -0.5 * (k1 + (k1 >= 0 ? sq : -sq));
      if (q === 0) {
        return [[0, 0], [0, 0]];
      }
      const a = q;
      const b = k2 / q;
      return Math.abs(a) >= Math.abs(b) ? [[a, 0], [b, 0]] : [[b, 0], [a, 0]];
    }
    const re = -0.5 * k1;
    const sk2 = Math.sqrt(k2);
    // 4 k2 - k1^2 = (2 sqrt(k2) - k1)(2 sqrt(k2) + k1): avoids squaring large gains.
    const im = 0.5 * Math.sqrt((2 * sk2 - k1) * (2 * sk2 + k1));
    return [[re, im], [re, -im]];
  }

  /** omega_n = sqrt(k2), rad/s. */
  function naturalFrequency(k1, k2) {
    return Math.sqrt(k2);
  }

  /** zeta = k1 / (2 sqrt(k2)). */
  function dampingRatio(k1, k2) {
    return k1 / (2 * Math.sqrt(k2));
  }

  /**
   * Positive root x of x^2 + b x + c = 0 with c < 0 (the product of the roots is negative,
   * so exactly one root is positive), without cancellation.
   */
  function positiveRoot(b, c) {
    const sq = Math.sqrt(b * b - 4 * c);
    return b > 0 ? (-2 * c) / (b + sq) : 0.5 * (sq - b);
  }

  /**
   * -3 dB bandwidth of d -> d_hat = k2/(s^2 + k1 s + k2), rad/s: the frequency where |G(jw)|
   * first drops 3 dB below the DC gain (python-control's control.bandwidth). With x = w^2,
   * |G|^2 = k2^2 / ((k2 - x)^2 + k1^2 x) = r^2 gives x^2 + (k1^2 - 2 k2) x + k2^2 (1 - 1/r^2) = 0,
   * which has one positive root: the crossing is unique even when the response peaks.
   */
  function bandwidth(k1, k2) {
    const b = k1 * k1 - 2 * k2;
    const c = k2 * k2 * (1 - 1 / (DROP_RATIO * DROP_RATIO));
    return Math.sqrt(positiveRoot(b, c));
  }

  /**
   * Disturbance-rejection bandwidth, rad/s: where |e/d| of d -> e = s(s + k1)/(s^2 + k1 s + k2)
   * first rises to -3 dB of its high-frequency gain 1. With x = w^2 and r = 10^(-3/20):
   * (1 - r^2) x^2 + (k1^2 (1 - r^2) + 2 r^2 k2) x - r^2 k2^2 = 0, one positive root.
   */
  function rejectionBandwidth(k1, k2) {
    const r2 = DROP_RATIO * DROP_RATIO;
    const a = 1 - r2;
    const b = k1 * k1 * (1 - r2) + 2 * r2 * k2;
    const c = -r2 * k2 * k2;
    return Math.sqrt(positiveRoot(b / a, c / a));
  }

  /** Steady estimation error per unit ramp slope, k1/k2 in s (docs/theory.md §5). */
  function rampError(k1, k2) {
    return k1 / k2;
  }

  /** Peak gain of n -> d_hat, k2/k1 in 1/s, reached at w = sqrt(k2) (docs/theory.md §4). */
  function noisePeakGain(k1, k2) {
    return k2 / k1;
  }

  function noisePeakFrequency(k1, k2) {
    return Math.sqrt(k2);
  }

  /**
   * ||h||_1 of zeta -> e = (s + k1)/(s^2 + k1 s + k2), in s: the exact peak-to-peak gain, so
   * |e| <= b_zeta ||h||_1 (docs/theory.md §7). For zeta >= 1 the impulse response is positive
   * and ||h||_1 is the DC gain k1/k2. Below zeta = 1, h = (wn/wd) e^(-s t) cos(wd t - phi),
   * phi = atan2(s, wd), s = k1/2; the step response y = integral of h has extrema
   * y(t_n) - k1/k2 = (-r)^n e^(-s t0)/wn at the zeros t_n = t0 + n pi/wd of h, with
   * t0 = (phi + pi/2)/wd and r = e^(-s pi/wd). Summing the lobes:
   * ||h||_1 = k1/k2 + (2/wn) e^(-s t0) / (1 - r).
   */
  function zetaToErrorL1(k1, k2) {
    const dc = k1 / k2;
    const wn = Math.sqrt(k2);
    const sigma = 0.5 * k1;
    if (sigma >= wn) {
      return dc;
    }
    const wd = Math.sqrt((wn - sigma) * (wn + sigma));
    const t0 = (Math.atan2(sigma, wd) + 0.5 * Math.PI) / wd;
    const oneMinusR = -Math.expm1((-sigma * Math.PI) / wd);
    return dc + ((2 / wn) * Math.exp(-sigma * t0)) / oneMinusR;
  }

  const LOG_SETTLING = Math.log(50); // ln(1/0.02): the 2 % band

  /** Root of a decreasing f on [lo, hi] with f(lo) >= 0 >= f(hi), by bisection to the last bit. */
  function bisect(f, lo, hi) {
    for (let i = 0; i < 200; i++) {
      const mid = 0.5 * (lo + hi);
      if (mid <= lo || mid >= hi) {
        break;
      }
      if (f(mid) > 0) {
        lo = mid;
      } else {
        hi = mid;
      }
    }
    return 0.5 * (lo + hi);
  }

  /** u_c with (1 + u_c) e^(-u_c) = 0.02: the critically damped settling time times wn. */
  const CRITICAL_SETTLING = bisect((u) => Math.log1p(u) - u + LOG_SETTLING, LOG_SETTLING, 20);

  /**
   * Exact 2 % settling time of e = d - d_hat after a unit step in d, s: the last time
   * |e(t)| = 0.02 (python-control's step_info SettlingTime for d -> d_hat). e is the impulse
   * response of (s + k1)/(s^2 + k1 s + k2).
   * zeta < 1, cos(chi) = zeta: e = e^(-sigma t) sin(wd t + chi)/sin(chi), extrema
   * e^(-n pi cot chi) at wd t = n pi, so the last crossing is in lobe
   * n* = ceil(ln 50 tan(chi)/pi) - 1 at a phase theta in (0, pi - chi).
   * zeta >= 1, slow and fast poles -a, -b, kappa = (b - a)/a, u = a t:
   * e = e^(-u)(1 + (1 - e^(-kappa u))/kappa), decreasing, root in [ln 50, u_c].
   */
  function settlingTime(k1, k2) {
    const wn = Math.sqrt(k2);
    const zeta = k1 / (2 * wn);
    if (zeta < 1) {
      const chi = Math.acos(zeta);
      const cotChi = zeta / Math.sqrt((1 - zeta) * (1 + zeta));
      const lobe = Math.max(Math.ceil(LOG_SETTLING / (Math.PI * cotChi)) - 1, 0);
      const offset = -Math.log(Math.sin(chi)) - cotChi * lobe * Math.PI + LOG_SETTLING;
      const f = (theta) => Math.log(Math.sin(theta + chi)) - cotChi * theta + offset;
      const theta = bisect(f, 0, Math.PI - chi);
      return (lobe * Math.PI + theta) / (wn * Math.sin(chi));
    }
    const sigma = zeta * wn;
    const nu = wn * Math.sqrt((zeta - 1) * (zeta + 1));
    const slow = k2 / (sigma + nu);
    const kappa = (2 * nu) / slow;
    const f = (u) => {
      const rise = kappa > 0 ? -Math.expm1(-kappa * u) / kappa : u;
      return -u + Math.log1p(rise) + LOG_SETTLING;
    };
    return bisect(f, LOG_SETTLING, CRITICAL_SETTLING) / slow;
  }

  /**
   * Forward-Euler eigenvalues 1 + Ts*lambda of the sampled observer, [[re, im], [re, im]].
   */
  function eulerPoles(k1, k2, ts) {
    return observerPoles(k1, k2).map(([re, im]) => [1 + ts * re, ts * im]);
  }

  /** Spectral radius of the forward-Euler discretisation at period ts (stable below 1). */
  function eulerSpectralRadius(k1, k2, ts) {
    return Math.max(...eulerPoles(k1, k2, ts).map(([re, im]) => Math.hypot(re, im)));
  }

  /**
   * Largest period for which forward Euler is stable, s: |1 + Ts lambda| < 1 for every pole
   * lambda with Re(lambda) < 0 means Ts < -2 Re(lambda)/|lambda|^2 (k1/k2 for a complex pair).
   */
  function eulerMaxStablePeriod(k1, k2) {
    if (!isStableGains(k1, k2)) {
      return 0;
    }
    return Math.min(
      ...observerPoles(k1, k2).map(([re, im]) => (-2 * re) / (re * re + im * im)),
    );
  }

  /**
   * Gains from a rho-scaling law, the same formulas as pidob_design.design.laws.scaled_gains:
   * linear k = rho k0 (paper eq. 5); high-gain k1 = rho k1_0, k2 = rho^2 k2_0;
   * bandwidth w_o = rho sqrt(k2_0), k1 = 2 w_o, k2 = w_o^2 (Gao 2003).
   */
  function scaledGains(law, rho, k1Base, k2Base) {
    if (law === "linear") {
      return [rho * k1Base, rho * k2Base];
    }
    if (law === "high-gain") {
      return [rho * k1Base, rho * rho * k2Base];
    }
    if (law === "bandwidth") {
      const omega = rho * Math.sqrt(k2Base);
      return [2 * omega, omega * omega];
    }
    throw new Error("unknown scaling law " + law);
  }

  /** Base gains (k1_0, k2_0) that give (k1, k2) at rho under a linear or high-gain law. */
  function unscaledGains(law, rho, k1, k2) {
    if (law === "linear") {
      return [k1 / rho, k2 / rho];
    }
    if (law === "high-gain") {
      return [k1 / rho, k2 / (rho * rho)];
    }
    throw new Error("the " + law + " law cannot be inverted for both gains");
  }

  /** |k2/((jw)^2 + k1 jw + k2)|. */
  function disturbanceToEstimateMagnitude(k1, k2, w) {
    return k2 / Math.hypot(k2 - w * w, k1 * w);
  }

  /** |k2 jw/((jw)^2 + k1 jw + k2)|, 1/s. */
  function noiseToEstimateMagnitude(k1, k2, w) {
    return (k2 * w) / Math.hypot(k2 - w * w, k1 * w);
  }

  /**
   * e^(sigma t) times the two functions that span the homogeneous solutions of
   * y'' + 2 sigma y' + wn^2 y = 0: C = cosh(delta t), S = sinh(delta t)/delta with
   * delta^2 = sigma^2 - wn^2, written so they stay smooth through zeta = 1 (delta -> 0, S -> t).
   */
  function modalPair(delta2, t) {
    if (delta2 > 0) {
      const d = Math.sqrt(delta2);
      const x = d * t;
      return [Math.cosh(x), x < 1e-8 ? t : Math.sinh(x) / d];
    }
    if (delta2 < 0) {
      const d = Math.sqrt(-delta2);
      const x = d * t;
      return [Math.cos(x), x < 1e-8 ? t : Math.sin(x) / d];
    }
    return [1, t];
  }

  /**
   * d_hat(t) for a unit step d = 1(t) rad/s^2 from rest: the step response of k2/(s^2+k1 s+k2),
   * y = 1 - e^(-sigma t)(C + sigma S).
   */
  function stepResponse(k1, k2, times) {
    const sigma = 0.5 * k1;
    const delta2 = sigma * sigma - k2;
    return times.map((t) => {
      const [c, s] = modalPair(delta2, t);
      return 1 - Math.exp(-sigma * t) * (c + sigma * s);
    });
  }

  /**
   * d_hat(t) for a unit-slope ramp d = t rad/s^2 from rest:
   * y = t - k1/k2 + e^(-sigma t)((k1/k2) C - (1 - k1^2/(2 k2)) S), so d - d_hat -> k1/k2.
   */
  function rampResponse(k1, k2, times) {
    const sigma = 0.5 * k1;
    const delta2 = sigma * sigma - k2;
    const a = k1 / k2;
    const b = 1 - (k1 * k1) / (2 * k2);
    return times.map((t) => {
      const [c, s] = modalPair(delta2, t);
      return t - a + Math.exp(-sigma * t) * (a * c - b * s);
    });
  }

  /** n points from 10^lo to 10^hi, equally spaced in log10. */
  function logspace(lo, hi, n) {
    const out = new Array(n);
    for (let i = 0; i < n; i++) {
      out[i] = Math.pow(10, lo + ((hi - lo) * i) / (n - 1));
    }
    return out;
  }

  function linspace(lo, hi, n) {
    const out = new Array(n);
    for (let i = 0; i < n; i++) {
      out[i] = lo + ((hi - lo) * i) / (n - 1);
    }
    return out;
  }

  /**
   * Everything the page shows for one axis, as plain numbers. Non-positive gains are
   * reported as unstable with the frequency-domain quantities set to null.
   */
  function analyseAxis(k1, k2, options) {
    const ts = options.ts;
    const poles = observerPoles(k1, k2);
    const stable = isStableGains(k1, k2);
    const result = {
      k1: k1,
      k2: k2,
      poles: poles,
      stable: stable,
      wn: k2 >= 0 ? naturalFrequency(k1, k2) : null,
      zeta: k2 > 0 ? dampingRatio(k1, k2) : null,
      bandwidth: null,
      rejection_bandwidth: null,
      ramp_error: null,
      noise_peak_gain: null,
      noise_peak_frequency: null,
      peak_gain_zeta_to_e: null,
      settling_time: null,
      error_bound: null,
      separation_ratio: null,
      euler_spectral_radius: ts > 0 ? eulerSpectralRadius(k1, k2, ts) : null,
      euler_max_period: eulerMaxStablePeriod(k1, k2),
      euler_stable: false,
    };
    result.euler_stable = result.euler_spectral_radius !== null && result.euler_spectral_radius < 1;
    if (!stable) {
      return result;
    }
    result.bandwidth = bandwidth(k1, k2);
    result.rejection_bandwidth = rejectionBandwidth(k1, k2);
    result.ramp_error = rampError(k1, k2);
    result.noise_peak_gain = noisePeakGain(k1, k2);
    result.noise_peak_frequency = noisePeakFrequency(k1, k2);
    result.peak_gain_zeta_to_e = zetaToErrorL1(k1, k2);
    result.settling_time = settlingTime(k1, k2);
    result.error_bound = options.bZeta * result.peak_gain_zeta_to_e;
    if (options.controllerBandwidth > 0) {
      result.separation_ratio = result.bandwidth / options.controllerBandwidth;
    }
    return result;
  }

  /**
   * The toolbox's one pass/fail rule (pidob_design.design.requirements.judge), for a value the
   * page computes: "not evaluated" when there is none (null, NaN), else "pass" or "fail" by the
   * requirement's direction from the payload ("max": value <= limit, "min": value >= limit,
   * "interval": limit[0] <= value <= limit[1]).
   */
  function judge(value, limit, direction) {
    if (value === null || value === undefined || Number.isNaN(value)) {
      return "not evaluated";
    }
    let passed;
    if (direction === "interval") {
      passed = value >= limit[0] && value <= limit[1];
    } else if (direction === "min") {
      passed = value >= limit;
    } else {
      passed = value <= limit;
    }
    return passed ? "pass" : "fail";
  }

  /**
   * Signed log-margin of a positive value against a one-sided limit: log(value/limit) for
   * "min", log(limit/value) for "max"; >= 0 exactly where judge() passes (NaN: no value).
   */
  function logMargin(value, limit, direction) {
    const g = Math.log(value / limit);
    return direction === "max" ? -g : g;
  }

  root.PidobMath = Object.freeze({
    judge: judge,
    logMargin: logMargin,
    DB_DROP: DB_DROP,
    isStableGains: isStableGains,
    observerPoles: observerPoles,
    naturalFrequency: naturalFrequency,
    dampingRatio: dampingRatio,
    bandwidth: bandwidth,
    rejectionBandwidth: rejectionBandwidth,
    rampError: rampError,
    noisePeakGain: noisePeakGain,
    noisePeakFrequency: noisePeakFrequency,
    zetaToErrorL1: zetaToErrorL1,
    settlingTime: settlingTime,
    eulerPoles: eulerPoles,
    eulerSpectralRadius: eulerSpectralRadius,
    eulerMaxStablePeriod: eulerMaxStablePeriod,
    scaledGains: scaledGains,
    unscaledGains: unscaledGains,
    disturbanceToEstimateMagnitude: disturbanceToEstimateMagnitude,
    noiseToEstimateMagnitude: noiseToEstimateMagnitude,
    stepResponse: stepResponse,
    rampResponse: rampResponse,
    logspace: logspace,
    linspace: linspace,
    analyseAxis: analyseAxis,
  });
})(typeof window !== "undefined" ? window : globalThis);
