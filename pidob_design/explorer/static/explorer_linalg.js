/*
 * pidob explorer: small dense linear algebra for the live loop and simulation (matrices of a
 * few states, as arrays of rows). The matrix exponential is Higham's scaling and squaring with
 * Pade approximants (SIAM J. Matrix Anal. Appl. 26, 2005), the algorithm behind
 * scipy.linalg.expm; eigenvalues come from balancing, Hessenberg reduction and the shifted QR
 * iteration (EISPACK balanc/elmhes/hqr). The browser tests compare the results with scipy.
 */
(function (root) {
  "use strict";

  function zeros(rows, columns) {
    const out = new Array(rows);
    for (let i = 0; i < rows; i++) {
      out[i] = new Array(columns).fill(0);
    }
    return out;
  }

  function identity(n) {
    const out = zeros(n, n);
    for (let i = 0; i < n; i++) {
      out[i][i] = 1;
    }
    return out;
  }

  function copy(a) {
    return a.map((row) => row.slice());
  }

  function multiply(a, b) {
    const n = a.length;
    const m = b[0].length;
    const inner = b.length;
    const out = zeros(n, m);
    for (let i = 0; i < n; i++) {
      for (let k = 0; k < inner; k++) {
        const value = a[i][k];
        if (value === 0) {
          continue;
        }
        for (let j = 0; j < m; j++) {
          out[i][j] += value * b[k][j];
        }
      }
    }
    return out;
  }

  function add(a, b, scaleB) {
    const s = scaleB === undefined ? 1 : scaleB;
    return a.map((row, i) => row.map((value, j) => value + s * b[i][j]));
  }

  function scale(a, factor) {
    return a.map((row) => row.map((value) => value * factor));
  }

  function norm1(a) {
    let best = 0;
    for (let j = 0; j < a[0].length; j++) {
      let sum = 0;
      for (let i = 0; i < a.length; i++) {
        sum += Math.abs(a[i][j]);
      }
      best = Math.max(best, sum);
    }
    return best;
  }

  /** Solve A X = B (B a matrix) by Gaussian elimination with partial pivoting. */
  function solve(a, b) {
    const n = a.length;
    const m = b[0].length;
    const lu = copy(a);
    const x = copy(b);
    for (let k = 0; k < n; k++) {
      let pivot = k;
      for (let i = k + 1; i < n; i++) {
        if (Math.abs(lu[i][k]) > Math.abs(lu[pivot][k])) {
          pivot = i;
        }
      }
      if (pivot !== k) {
        [lu[k], lu[pivot]] = [lu[pivot], lu[k]];
        [x[k], x[pivot]] = [x[pivot], x[k]];
      }
      const diagonal = lu[k][k];
      for (let i = k + 1; i < n; i++) {
        const factor = lu[i][k] / diagonal;
        if (factor === 0) {
          continue;
        }
        for (let j = k; j < n; j++) {
          lu[i][j] -= factor * lu[k][j];
        }
        for (let j = 0; j < m; j++) {
          x[i][j] -= factor * x[k][j];
        }
      }
    }
    for (let k = n - 1; k >= 0; k--) {
      for (let j = 0; j < m; j++) {
        let sum = x[k][j];
        for (let i = k + 1; i < n; i++) {
          sum -= lu[k][i] * x[i][j];
        }
        x[k][j] = sum / lu[k][k];
      }
    }
    return x;
  }

  const THETA = [1.495585217958292e-2, 2.539398330063230e-1, 9.504178996162932e-1, 2.097847961257068, 5.371920351148152];
  const PADE = {
    3: [120, 60, 12, 1],
    5: [30240, 15120, 3360, 420, 30, 1],
    7: [17297280, 8648640, 1995840, 277200, 25200, 1512, 56, 1],
    9: [17643225600, 8821612800, 2075673600, 302702400, 30270240, 2162160, 110880, 3960, 90, 1],
    13: [
      64764752532480000, 32382376266240000, 7771770303897600, 1187353796428800, 129060195264000,
      10559470521600, 670442572800, 33522128640, 1323241920, 40840800, 960960, 16380, 182, 1,
    ],
  };

  function padeLow(a, m) {
    const b = PADE[m];
    const n = a.length;
    const a2 = multiply(a, a);
    let power = identity(n);
    let u = scale(identity(n), b[1]);
    let v = scale(identity(n), b[0]);
    for (let k = 2; k <= m; k += 2) {
      power = multiply(power, a2);
      v = add(v, power, b[k]);
      u = add(u, power, b[k + 1]);
    }
    return [multiply(a, u), v];
  }

  function pade13(a) {
    const b = PADE[13];
    const n = a.length;
    const eye = identity(n);
    const a2 = multiply(a, a);
    const a4 = multiply(a2, a2);
    const a6 = multiply(a4, a2);
    const inner = add(add(scale(a6, b[13]), a4, b[11]), a2, b[9]);
    let u = add(add(add(add(multiply(a6, inner), a6, b[7]), a4, b[5]), a2, b[3]), eye, b[1]);
    u = multiply(a, u);
    const innerV = add(add(scale(a6, b[12]), a4, b[10]), a2, b[8]);
    const v = add(add(add(add(multiply(a6, innerV), a6, b[6]), a4, b[4]), a2, b[2]), eye, b[0]);
    return [u, v];
  }

  /** e^A of a square matrix (Higham 2005 scaling and squaring). */
  function expm(a) {
    const size = norm1(a);
    const orders = [3, 5, 7, 9];
    for (let index = 0; index < orders.length; index++) {
      if (size <= THETA[index]) {
        const [u, v] = padeLow(a, orders[index]);
        return solve(add(v, u, -1), add(v, u));
      }
    }
    const squarings = Math.max(0, Math.ceil(Math.log2(size / THETA[4])));
    const [u, v] = pade13(scale(a, Math.pow(2, -squarings)));
    let result = solve(add(v, u, -1), add(v, u));
    for (let i = 0; i < squarings; i++) {
      result = multiply(result, result);
    }
    return result;
  }

  /**
   * (e^{A t}, integral_0^t e^{A s} ds B) from one exponential of [[A, B], [0, 0]] t: the ZOH
   * pair of the simulator and the loop model.
   */
  function zohPair(a, b, t) {
    const n = a.length;
    const m = b[0].length;
    const augmented = zeros(n + m, n + m);
    for (let i = 0; i < n; i++) {
      for (let j = 0; j < n; j++) {
        augmented[i][j] = a[i][j] * t;
      }
      for (let j = 0; j < m; j++) {
        augmented[i][n + j] = b[i][j] * t;
      }
    }
    const e = expm(augmented);
    return {
      transition: e.slice(0, n).map((row) => row.slice(0, n)),
      integral: e.slice(0, n).map((row) => row.slice(n)),
    };
  }

  /** Eigenvalues of a real square matrix as [[re, im], ...] (balance, Hessenberg, QR). */
  function eigenvalues(matrix) {
    const n = matrix.length;
    const a = copy(matrix);
    // balance (EISPACK balanc, radix 2)
    const radix = 2;
    let done = false;
    while (!done) {
      done = true;
      for (let i = 0; i < n; i++) {
        let r = 0;
        let c = 0;
        for (let j = 0; j < n; j++) {
          if (j !== i) {
            c += Math.abs(a[j][i]);
            r += Math.abs(a[i][j]);
          }
        }
        if (c !== 0 && r !== 0) {
          let g = r / radix;
          let f = 1;
          const s = c + r;
          while (c < g) {
            f *= radix;
            c *= radix * radix;
          }
          g = r * radix;
          while (c > g) {
            f /= radix;
            c /= radix * radix;
          }
          if ((c + r) / f < 0.95 * s) {
            done = false;
            g = 1 / f;
            for (let j = 0; j < n; j++) {
              a[i][j] *= g;
            }
            for (let j = 0; j < n; j++) {
              a[j][i] *= f;
            }
          }
        }
      }
    }
    // reduce to upper Hessenberg form (elmhes)
    for (let m = 1; m < n - 1; m++) {
      let x = 0;
      let i = m;
      for (let j = m; j < n; j++) {
        if (Math.abs(a[j][m - 1]) > Math.abs(x)) {
          x = a[j][m - 1];
          i = j;
        }
      }
      if (i !== m) {
        for (let j = m - 1; j < n; j++) {
          [a[i][j], a[m][j]] = [a[m][j], a[i][j]];
        }
        for (let j = 0; j < n; j++) {
          [a[j][i], a[j][m]] = [a[j][m], a[j][i]];
        }
      }
      if (x !== 0) {
        for (i = m + 1; i < n; i++) {
          let y = a[i][m - 1];
          if (y !== 0) {
            y /= x;
            a[i][m - 1] = y;
            for (let j = m; j < n; j++) {
              a[i][j] -= y * a[m][j];
            }
            for (let j = 0; j < n; j++) {
              a[j][m] += y * a[j][i];
            }
          }
        }
      }
    }
    for (let i = 2; i < n; i++) {
      for (let j = 0; j < i - 1; j++) {
        a[i][j] = 0;
      }
    }
    return hqr(a);
  }

  /** Eigenvalues of an upper Hessenberg matrix by the shifted QR iteration (EISPACK hqr). */
  function hqr(a) {
    const n = a.length;
    const out = [];
    let anorm = 0;
    for (let i = 0; i < n; i++) {
      for (let j = Math.max(i - 1, 0); j < n; j++) {
        anorm += Math.abs(a[i][j]);
      }
    }
    let nn = n - 1;
    let t = 0;
    let p = 0;
    let q = 0;
    let r = 0;
    let s = 0;
    let w = 0;
    let x = 0;
    let y = 0;
    let z = 0;
    while (nn >= 0) {
      let its = 0;
      let l;
      do {
        for (l = nn; l >= 1; l--) {
          s = Math.abs(a[l - 1][l - 1]) + Math.abs(a[l][l]);
          if (s === 0) {
            s = anorm;
          }
          if (Math.abs(a[l][l - 1]) + s === s) {
            a[l][l - 1] = 0;
            break;
          }
        }
        x = a[nn][nn];
        if (l === nn) {
          out.push([x + t, 0]);
          nn -= 1;
        } else {
          y = a[nn - 1][nn - 1];
          w = a[nn][nn - 1] * a[nn - 1][nn];
          if (l === nn - 1) {
            p = 0.5 * (y - x);
            q = p * p + w;
            z = Math.sqrt(Math.abs(q));
            x += t;
            if (q >= 0) {
              z = p + (p >= 0 ? Math.abs(z) : -Math.abs(z));
              const first = x + z;
              const second = z !== 0 ? x - w / z : first;
              out.push([first, 0], [second, 0]);
            } else {
              out.push([x + p, z], [x + p, -z]);
            }
            nn -= 2;
          } else {
            if (its === 60) {
              throw new Error("eigenvalues: QR iteration did not converge");
            }
            if (its === 10 || its === 20) {
              t += x;
              for (let i = 0; i <= nn; i++) {
                a[i][i] -= x;
              }
              s = Math.abs(a[nn][nn - 1]) + Math.abs(a[nn - 1][nn - 2]);
              x = 0.75 * s;
              y = x;
              w = -0.4375 * s * s;
            }
            its += 1;
            let m;
            for (m = nn - 2; m >= l; m--) {
              z = a[m][m];
              r = x - z;
              s = y - z;
              p = (r * s - w) / a[m + 1][m] + a[m][m + 1];
              q = a[m + 1][m + 1] - z - r - s;
              r = a[m + 2][m + 1];
              s = Math.abs(p) + Math.abs(q) + Math.abs(r);
              p /= s;
              q /= s;
              r /= s;
              if (m === l) {
                break;
              }
              const u = Math.abs(a[m][m - 1]) * (Math.abs(q) + Math.abs(r));
              const v = Math.abs(p) * (Math.abs(a[m - 1][m - 1]) + Math.abs(z) + Math.abs(a[m + 1][m + 1]));
              if (u + v === v) {
                break;
              }
            }
            for (let i = m + 2; i <= nn; i++) {
              a[i][i - 2] = 0;
              if (i !== m + 2) {
                a[i][i - 3] = 0;
              }
            }
            for (let k = m; k <= nn - 1; k++) {
              if (k !== m) {
                p = a[k][k - 1];
                q = a[k + 1][k - 1];
                r = 0;
                if (k !== nn - 1) {
                  r = a[k + 2][k - 1];
                }
                x = Math.abs(p) + Math.abs(q) + Math.abs(r);
                if (x !== 0) {
                  p /= x;
                  q /= x;
                  r /= x;
                }
              }
              const magnitude = Math.sqrt(p * p + q * q + r * r);
              s = p >= 0 ? magnitude : -magnitude;
              if (s !== 0) {
                if (k === m) {
                  if (l !== m) {
                    a[k][k - 1] = -a[k][k - 1];
                  }
                } else {
                  a[k][k - 1] = -s * x;
                }
                p += s;
                x = p / s;
                y = q / s;
                z = r / s;
                q /= p;
                r /= p;
                for (let j = k; j <= nn; j++) {
                  p = a[k][j] + q * a[k + 1][j];
                  if (k !== nn - 1) {
                    p += r * a[k + 2][j];
                    a[k + 2][j] -= p * z;
                  }
                  a[k + 1][j] -= p * y;
                  a[k][j] -= p * x;
                }
                const last = nn < k + 3 ? nn : k + 3;
                for (let i = l; i <= last; i++) {
                  p = x * a[i][k] + y * a[i][k + 1];
                  if (k !== nn - 1) {
                    p += z * a[i][k + 2];
                    a[i][k + 2] -= p * r;
                  }
                  a[i][k + 1] -= p * q;
                  a[i][k] -= p;
                }
              }
            }
          }
        }
      } while (l < nn - 1);
    }
    return out;
  }

  /**
   * x = (z I - A)^-1 b for a complex z = (zr, zi), real A (n x n) and real column b: complex
   * Gaussian elimination with partial pivoting. Returns [re[], im[]].
   */
  function shiftedSolve(a, b, zr, zi) {
    const n = a.length;
    const re = a.map((row, i) => row.map((value, j) => (i === j ? zr : 0) - value));
    const im = a.map((row, i) => row.map((_, j) => (i === j ? zi : 0)));
    const xr = b.slice();
    const xi = new Array(n).fill(0);
    for (let k = 0; k < n; k++) {
      let pivot = k;
      let best = Math.hypot(re[k][k], im[k][k]);
      for (let i = k + 1; i < n; i++) {
        const size = Math.hypot(re[i][k], im[i][k]);
        if (size > best) {
          best = size;
          pivot = i;
        }
      }
      if (pivot !== k) {
        [re[k], re[pivot]] = [re[pivot], re[k]];
        [im[k], im[pivot]] = [im[pivot], im[k]];
        [xr[k], xr[pivot]] = [xr[pivot], xr[k]];
        [xi[k], xi[pivot]] = [xi[pivot], xi[k]];
      }
      const dr = re[k][k];
      const di = im[k][k];
      const d2 = dr * dr + di * di;
      for (let i = k + 1; i < n; i++) {
        // factor = a[i][k] / a[k][k]
        const fr = (re[i][k] * dr + im[i][k] * di) / d2;
        const fi = (im[i][k] * dr - re[i][k] * di) / d2;
        if (fr === 0 && fi === 0) {
          continue;
        }
        for (let j = k; j < n; j++) {
          const ar = re[k][j];
          const ai = im[k][j];
          re[i][j] -= fr * ar - fi * ai;
          im[i][j] -= fr * ai + fi * ar;
        }
        xr[i] -= fr * xr[k] - fi * xi[k];
        xi[i] -= fr * xi[k] + fi * xr[k];
      }
    }
    for (let k = n - 1; k >= 0; k--) {
      let sr = xr[k];
      let si = xi[k];
      for (let j = k + 1; j < n; j++) {
        sr -= re[k][j] * xr[j] - im[k][j] * xi[j];
        si -= re[k][j] * xi[j] + im[k][j] * xr[j];
      }
      const dr = re[k][k];
      const di = im[k][k];
      const d2 = dr * dr + di * di;
      xr[k] = (sr * dr + si * di) / d2;
      xi[k] = (si * dr - sr * di) / d2;
    }
    return [xr, xi];
  }

  function transpose(a) {
    return a[0].map((_, j) => a.map((row) => row[j]));
  }

  /**
   * Solution P of the discrete Lyapunov equation P = A P A^T + Q for a Schur-stable A, by the
   * doubling iteration (P_{k+1} = P_k + A_k P_k A_k^T, A_{k+1} = A_k^2), to relative 1e-15.
   */
  function discreteLyapunov(a, q) {
    let power = copy(a);
    let p = copy(q);
    for (let iteration = 0; iteration < 200; iteration++) {
      const increment = multiply(multiply(power, p), transpose(power));
      p = add(p, increment);
      power = multiply(power, power);
      if (norm1(increment) <= 1e-16 * norm1(p)) {
        return p;
      }
      if (!Number.isFinite(norm1(p))) {
        break;
      }
    }
    return null;
  }

  root.PidobLinalg = Object.freeze({
    zeros: zeros,
    identity: identity,
    multiply: multiply,
    add: add,
    scale: scale,
    solve: solve,
    expm: expm,
    zohPair: zohPair,
    eigenvalues: eigenvalues,
    shiftedSolve: shiftedSolve,
    transpose: transpose,
    discreteLyapunov: discreteLyapunov,
  });
})(typeof window !== "undefined" ? window : globalThis);
