/* The case 1 closed loop written by hand in C: the speed robtrack's kernel is measured against.

   The same equations as reference_loop.py (docs/control-law.md): the planar 2-link plant with
   friction and switched loads, the high-gain observer, the Theorem 1 law, fixed-step RK4 with the
   load frozen over each step. It also does the kernel's per-step chores, so that the two loops do
   the same work: a divergence check of the state, the error and the torque every step, and a
   record every `stride` steps of time, q, dq, e, the observer states, tau and the estimate.
   Built by benchmarks/c_reference.py with the flags of robtrack's own generated C
   (robtrack.compiled.c_build.CFLAGS: IEEE arithmetic, no -ffast-math) and called through ctypes. */

#include <math.h>

typedef struct {
    double J1, J2, a, alpha[6];
} Load;

static const double P21[2][2] = {{0.1509, 0.0}, {0.0, 0.1509}};
static const double P22[2][2] = {{0.1041, 0.0}, {0.0, 0.1041}};
static const double KP = 12.0, KV = 12.0, GAMMA = 0.7;

static void desired(double t, double qd[2], double dqd[2], double ddqd[2]) {
    double s1 = sin(t), c1 = cos(t), s3 = sin(3.0 * t), c3 = cos(3.0 * t);
    qd[0] = 0.5 * s1;
    qd[1] = s3;
    dqd[0] = 0.5 * c1;
    dqd[1] = 3.0 * c3;
    ddqd[0] = -0.5 * s1;
    ddqd[1] = -9.0 * s3;
}

static double sgn(double x) { return (x > 0.0) - (x < 0.0); }

/* the regressor Psi = W(q, w, v), 2 x 9: inertial columns, then friction per joint */
static void regressor(const double q[2], const double w[2], const double v[2], double Psi[2][9]) {
    double c = cos(q[1] - q[0]), s = sin(q[1] - q[0]);
    for (int i = 0; i < 2; i++)
        for (int k = 0; k < 9; k++) Psi[i][k] = 0.0;
    Psi[0][0] = v[0];
    Psi[0][2] = c * v[1] - s * w[1] * w[1];
    Psi[1][1] = v[1];
    Psi[1][2] = c * v[0] + s * w[0] * w[0];
    for (int j = 0; j < 2; j++) {
        double sg = sgn(w[j]), m = fabs(w[j]);
        Psi[j][3 + 3 * j] = sg;
        Psi[j][4 + 3 * j] = -sg * sqrt(m);
        Psi[j][5 + 3 * j] = sg * m;
    }
}

/* dx = f(t, x) under load L; the torque goes to tau */
static void rhs(double t, const double *x, const Load *L, double eps, double *dx, double tau[2]) {
    const double *q = x, *dq = x + 2, *e1 = x + 4, *e2 = x + 6;
    double phi = x[8];
    double qd[2], dqd[2], ddqd[2];
    desired(t, qd, dqd, ddqd);
    double e[2] = {q[0] - qd[0], q[1] - qd[1]};
    double z[2], v[2], w[2];
    for (int i = 0; i < 2; i++) {
        z[i] = P21[i][0] * e[0] + P21[i][1] * e[1] + P22[i][0] * e2[0] + P22[i][1] * e2[1];
        v[i] = ddqd[i] - KP * e[i] - KV * e2[i];
        w[i] = dqd[i] + e2[i];
    }
    double Psi[2][9];
    regressor(q, w, v, Psi);
    double g[9], ng2 = 0.0;
    for (int k = 0; k < 9; k++) {
        g[k] = Psi[0][k] * z[0] + Psi[1][k] * z[1];
        ng2 += g[k] * g[k];
    }
    double ng = sqrt(ng2);
    double b = 0.5 * exp(-0.1 * t);
    double scale = phi * phi / (phi * ng + b);
    for (int i = 0; i < 2; i++) {
        double Pg = 0.0;
        for (int k = 0; k < 9; k++) Pg += Psi[i][k] * g[k];
        tau[i] = v[i] - (z[i] / (2.0 * GAMMA * GAMMA) + scale * Pg);
    }
    double omega = 2.0 * exp(-0.5 * t) * sin(5.0 * t);
    double c = cos(q[1] - q[0]), s = sin(q[1] - q[0]);
    double rhs0 = tau[0] + omega - (L->a * s * -dq[1]) * dq[1];
    double rhs1 = tau[1] + omega - (L->a * s * dq[0]) * dq[0];
    for (int j = 0; j < 2; j++) {
        double m = fabs(dq[j]);
        double F = sgn(dq[j]) * (L->alpha[3 * j] - L->alpha[3 * j + 1] * sqrt(m) +
                                 L->alpha[3 * j + 2] * m);
        if (j == 0) rhs0 -= F; else rhs1 -= F;
    }
    double M01 = L->a * c, det = L->J1 * L->J2 - M01 * M01;
    dx[0] = dq[0];
    dx[1] = dq[1];
    dx[2] = (L->J2 * rhs0 - M01 * rhs1) / det;
    dx[3] = (L->J1 * rhs1 - M01 * rhs0) / det;
    for (int i = 0; i < 2; i++) {
        double innovation = e[i] - e1[i];
        dx[4 + i] = e2[i] + 2.0 / eps * innovation;
        dx[6 + i] = innovation / (eps * eps);
    }
    dx[8] = GAMMA * ng;
}

/* Integrates n_steps of dt from x (9 values, overwritten by the final state). Loads: loads[0]
   before switch_times[0], loads[k] from switch_times[k-1] on (1-based load numbers into
   `params`, 9 per load: J1, J2, a, alpha[6]). Records 1 + n_steps / stride rows of
   (t, q, dq, e, e1, e2, tau, phi) = 14 values into `record`. Returns the steps done (fewer if
   the loop left robtrack's bounds: |q_j|, |e_j|, |tau_j|, |phi| beyond the given bounds, or a
   state not finite). */
long run_case1(double *x, double dt, long n_steps, long stride, double eps,
               const double *params, const double *switch_times, const int *loads,
               long n_switches, double position_bound, double error_bound,
               double torque_bound, double estimate_bound, double *record) {
    double k1[9], k2[9], k3[9], k4[9], xs[9], tau[2], qd[2], dqd[2], ddqd[2];
    long next = 0, row = 0;
    Load L;
    for (long k = 0; k <= n_steps; k++) {
        double t = k * dt;
        while (next < n_switches && switch_times[next] <= t) next++;
        const double *p = params + 9 * (loads[next] - 1);
        L.J1 = p[0];
        L.J2 = p[1];
        L.a = p[2];
        for (int i = 0; i < 6; i++) L.alpha[i] = p[3 + i];
        rhs(t, x, &L, eps, k1, tau);
        desired(t, qd, dqd, ddqd);
        double e0 = x[0] - qd[0], e1 = x[1] - qd[1];
        int bad = !(fabs(x[0]) <= position_bound && fabs(x[1]) <= position_bound &&
                    fabs(e0) <= error_bound && fabs(e1) <= error_bound &&
                    fabs(tau[0]) <= torque_bound && fabs(tau[1]) <= torque_bound &&
                    fabs(x[8]) <= estimate_bound);
        for (int i = 2; i < 8; i++) bad |= !isfinite(x[i]);
        if (k % stride == 0) {
            double *r = record + 14 * row++;
            r[0] = t;
            r[1] = x[0]; r[2] = x[1]; r[3] = x[2]; r[4] = x[3];
            r[5] = e0; r[6] = e1;
            r[7] = x[4]; r[8] = x[5]; r[9] = x[6]; r[10] = x[7];
            r[11] = tau[0]; r[12] = tau[1]; r[13] = x[8];
        }
        if (bad) return k;
        if (k == n_steps) break;
        for (int i = 0; i < 9; i++) xs[i] = x[i] + 0.5 * dt * k1[i];
        rhs(t + 0.5 * dt, xs, &L, eps, k2, tau);
        for (int i = 0; i < 9; i++) xs[i] = x[i] + 0.5 * dt * k2[i];
        rhs(t + 0.5 * dt, xs, &L, eps, k3, tau);
        for (int i = 0; i < 9; i++) xs[i] = x[i] + dt * k3[i];
        rhs(t + dt, xs, &L, eps, k4, tau);
        for (int i = 0; i < 9; i++) x[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    }
    return n_steps;
}
