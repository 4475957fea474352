/*
 * pidob explorer: real polynomials as ascending coefficient arrays (c[k] multiplies x^k), for
 * the exact eps stability interval (explorer_loop.js): products, sums, complex evaluation, the
 * characteristic polynomial of a matrix, roots (companion eigenvalues), the bilinear map and
 * the real and imaginary parts on the imaginary axis. Numbers from PidobLinalg.
 */
(function (root) {
  "use strict";

  const LA = root.PidobLinalg;

  function polyMultiply(a, b) {
    const out = new Array(a.length + b.length - 1).fill(0);
    a.forEach((x, i) => b.forEach((y, j) => (out[i + j] += x * y)));
    return out;
  }

  function polyAdd(a, b, scaleB) {
    const out = new Array(Math.max(a.length, b.length)).fill(0);
    a.forEach((x, i) => (out[i] += x));
    b.forEach((y, i) => (out[i] += (scaleB === undefined ? 1 : scaleB) * y));
    return out;
  }

  /** p(x) at a complex x = [re, im], as [re, im] (Horner). */
  function polyValue(coefficients, x) {
    let re = 0;
    let im = 0;
    for (let k = coefficients.length - 1; k >= 0; k--) {
      [re, im] = [re * x[0] - im * x[1] + coefficients[k], re * x[1] + im * x[0]];
    }
    return [re, im];
  }

  /** det(lambda I - A) from the eigenvalues of A (as numpy.poly): real ascending coefficients. */
  function characteristicPolynomial(matrix) {
    let re = [1];
    let im = [0];
    for (const [a, b] of LA.eigenvalues(matrix)) {
      const nextRe = new Array(re.length + 1).fill(0);
      const nextIm = new Array(re.length + 1).fill(0);
      for (let k = 0; k < re.length; k++) {
        nextRe[k + 1] += re[k];
        nextIm[k + 1] += im[k];
        nextRe[k] -= a * re[k] - b * im[k];
        nextIm[k] -= a * im[k] + b * re[k];
      }
      re = nextRe;
      im = nextIm;
    }
    return re;
  }

  /** Roots of a real polynomial as [[re, im], ...]: eigenvalues of its companion matrix. */
  function polyRoots(coefficients) {
    const degree = coefficients.length - 1;
    if (degree < 1) {
      return [];
    }
    const lead = coefficients[degree];
    const companion = Array.from({ length: degree }, (_, i) =>
      Array.from({ length: degree }, (_, j) => (j === degree - 1 ? -coefficients[i] / lead : i === j + 1 ? 1 : 0)),
    );
    return LA.eigenvalues(companion);
  }

  /** q(w) = (1 - w)^n p((1 + w)/(1 - w)) for p of degree n: the unit circle onto Re w = 0. */
  function bilinear(coefficients) {
    const degree = coefficients.length - 1;
    let result = new Array(degree + 1).fill(0);
    coefficients.forEach((value, power) => {
      let term = [1];
      for (let k = 0; k < power; k++) {
        term = polyMultiply(term, [1, 1]);
      }
      for (let k = power; k < degree; k++) {
        term = polyMultiply(term, [1, -1]);
      }
      result = polyAdd(result, term, value);
    });
    return result;
  }

  /** Real polynomials R, I in omega with p(j omega) = R(omega) + j I(omega). */
  function imaginaryAxisParts(coefficients) {
    const real = coefficients.map((c, k) => (k % 2 === 0 ? (k % 4 === 0 ? c : -c) : 0));
    const imag = coefficients.map((c, k) => (k % 2 === 1 ? (k % 4 === 1 ? c : -c) : 0));
    return [real, imag];
  }

  root.PidobPolynomial = Object.freeze({
    polyMultiply: polyMultiply,
    polyAdd: polyAdd,
    polyValue: polyValue,
    characteristicPolynomial: characteristicPolynomial,
    polyRoots: polyRoots,
    bilinear: bilinear,
    imaginaryAxisParts: imaginaryAxisParts,
  });
})(typeof window !== "undefined" ? window : globalThis);
